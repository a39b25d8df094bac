"""Hypothesis-driven properties over random plants, timings and delays."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from multirate import (
    FrameTiming,
    Plant,
    design_ptc,
    design_zpetc,
    desired_state,
    open_loop_response,
    seek_trajectory,
)
from reference import random_ptc_fractions, random_relative_degree_n_plant


def _plant(rng, n, delay):
    return random_relative_degree_n_plant(rng, n, poles=(-2.0, 0.5), gain=(0.5, 3.0), delay=delay)


def _timing(rng, n, M):
    mu, nu = random_ptc_fractions(rng, n, M, edge=0.02, gap=0.03)
    return FrameTiming(float(rng.uniform(0.3, 1.5)), mu, nu)


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(1, 3),
    M=st.integers(1, 3),
    delay_frac=st.floats(0.0, 2.5),
    seed=st.integers(0, 2**31 - 1),
)
def test_ptc_tracks_exactly_for_any_plant_timing_and_delay(n, M, delay_frac, seed):
    rng = np.random.default_rng(seed)
    timing = _timing(rng, n, M)
    plant = _plant(rng, n, delay_frac * timing.period)
    ptc = design_ptc(plant, timing)
    traj = seek_trajectory(1.0, 0.3 / timing.period)
    ff = ptc.feedforward(traj, 8)
    te = ff.t_eval.reshape(-1)
    r = open_loop_response(ptc.lifted, ff.u0, initial_state=ff.initial_state, t0=ff.t[0], times=te)
    want = desired_state(plant, traj, te)
    scale = np.maximum(np.max(np.abs(want), axis=0), 1e-300)
    assert np.all(np.abs(r.x_fine - want) <= 1e-8 * scale)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 4), delay_frac=st.floats(0.0, 2.0), seed=st.integers(0, 2**31 - 1))
def test_zpetc_is_zero_phase_with_unit_dc_gain_for_any_stable_plant(n, delay_frac, seed):
    rng = np.random.default_rng(seed)
    roots = -rng.uniform(0.2, 3.0, n)
    T = 0.25
    plant = Plant.from_tf([float(np.prod(-roots))], np.poly(roots), delay=delay_frac * T)
    z = design_zpetc(plant, T)
    f = np.linspace(0.01, 0.5, 20) / T
    g = z.command_response(f)
    assert np.max(np.abs(g.imag)) <= 1e-8 * max(1.0, np.max(np.abs(g.real)))
    assert np.all(g.real >= -1e-9)
    assert abs(z.command_response([1e-5 / T])[0] - 1.0) < 1e-6
