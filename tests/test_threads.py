"""Designs give identical results whether or not other threads run."""

import threading

import numpy as np

import multirate as mr
from multirate import hdd, signals
from multirate.models.discretize import zoh_blocks


def _design():
    poles = np.exp(np.array([-2500.0, -2600.0]) * hdd.SAMPLING_PERIOD)
    pdr = mr.design_pdr(
        hdd.nominal_plant(),
        hdd.timing(inputs=4),
        signals.step_model() + signals.sinusoid_model(120.0),
        regulator=mr.PlaceFramePoles(poles),
    )
    return np.concatenate([pdr.F.ravel(), np.asarray(pdr.feedback.C).ravel()])


def test_results_do_not_depend_on_other_threads():
    alone = _design()
    stop = threading.Event()

    def busy(k):
        rng = np.random.default_rng(k)
        a = rng.standard_normal((200, 200))
        while not stop.is_set():
            if k == 0:
                a = a @ a.T / 200.0  # threaded BLAS work
            else:  # takes the one-thread limit most of the time (it failed this way: 1e-6)
                zoh_blocks([[0.0, 1.0], [-1.0, -0.1]], [[0.0], [1.0]], np.linspace(0, 1, 50))

    threads = [threading.Thread(target=busy, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    try:
        together = [_design() for _ in range(10)]
    finally:
        stop.set()
        for t in threads:
            t.join()
    for r in together:
        np.testing.assert_array_equal(r, alone)
