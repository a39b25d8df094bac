"""The block-exponential integrals behind every model: against solve_ivp and closed forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from multirate.models.discretize import held_input_gains, response_from_rest
from reference import integrate, random_plant_matrices


def _gain_one_window(A, B, a, b, t0, t1):
    """e^{A (t1 - b')} int_0^{b' - a'} e^{A s} ds B, with [a', b'] = [a, b] clipped to
    [t0, t1]; the integral by a plain Van Loan block written out here."""
    lo, hi = np.clip(a, t0, t1), np.clip(b, t0, t1)
    n = A.shape[0]
    blk = np.zeros((n + 1, n + 1))
    blk[:n, :n], blk[:n, n:] = A, B
    gam = expm(blk * (hi - lo))[:n, n:]
    return expm(A * (t1 - hi)) @ gam


def _random_case(rng, n, p):
    A, B, _ = random_plant_matrices(rng, n)
    a = rng.uniform(-1.0, 3.0, p)
    b = a + rng.uniform(0.0, 1.5, p)  # intervals may overlap, start before t0, end after t
    t0 = float(rng.uniform(-0.5, 0.5))
    times = np.concatenate([[t0], t0 + rng.uniform(0.0, 3.0, 7), [t0 + 3.0]])
    return A, B, a, b, t0, times


@pytest.mark.parametrize("seed", range(6))
def test_response_from_rest_equals_per_window_formula(seed):
    rng = np.random.default_rng(seed)
    A, B, a, b, t0, times = _random_case(rng, n=1 + seed % 4, p=2 + seed)
    Phi, G = response_from_rest(A, B, a, b, t0, times)
    for k, t in enumerate(times):
        np.testing.assert_allclose(Phi[k], expm(A * (t - t0)), rtol=1e-12, atol=1e-13)
        for e in range(a.size):
            ref = _gain_one_window(A, B, a[e], b[e], t0, t)
            np.testing.assert_allclose(G[k][:, e : e + 1], ref, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("seed", range(4))
def test_response_from_rest_matches_solve_ivp(seed):
    rng = np.random.default_rng(100 + seed)
    A, B, a, b, t0, times = _random_case(rng, n=2 + seed % 3, p=4)
    u = rng.standard_normal(a.size)
    x0 = rng.standard_normal(A.shape[0])
    Phi, G = response_from_rest(A, B, a, b, t0, times)
    segments = [(a[e], b[e], u[e]) for e in range(a.size)]
    for k, t in enumerate(times):
        ref = integrate(A, B, x0, segments, t0, t)
        np.testing.assert_allclose(Phi[k] @ x0 + G[k] @ u, ref, rtol=1e-9, atol=1e-11)


def test_held_input_gains_common_start_equals_general_path():
    """Windows sharing t0 take the cut-based path; different starts, the per-window one."""
    rng = np.random.default_rng(7)
    A, B, a, b, t0, times = _random_case(rng, n=3, p=5)
    common = held_input_gains(A, B, a, b, np.column_stack([np.full_like(times, t0), times]))
    shifted = np.column_stack([np.full_like(times, t0), times])
    shifted = np.vstack([[t0 - 1e-3, t0 - 1e-3], shifted])  # a second start: general path
    general = held_input_gains(A, B, a, b, shifted)[1:]
    np.testing.assert_allclose(common, general, rtol=1e-12, atol=1e-13)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 5),
    p=st.integers(1, 6),
)
def test_response_from_rest_semigroup(seed, n, p):
    """x(t) = Phi(t - s) x(s) + (response of the inputs from s): propagation composes."""
    rng = np.random.default_rng(seed)
    A, B, a, b, t0, times = _random_case(rng, n, p)
    mid = float(np.median(times))
    late = times[times >= mid]
    Phi, G = response_from_rest(A, B, a, b, t0, late)
    Phi_m, G_m = response_from_rest(A, B, a, b, t0, [mid])
    Phi_r, G_r = response_from_rest(A, B, a, b, mid, late)
    # rounding is relative to each matrix's scale, not to each entry: an entry near zero
    # (a cancellation inside the product) carries the absolute error of its neighbours
    for got, want in ((Phi, Phi_r @ Phi_m[0]), (G, Phi_r @ G_m[0] + G_r)):
        scale = np.max(np.abs(want), axis=(1, 2), keepdims=True)
        np.testing.assert_array_less(
            np.abs(got - want), np.broadcast_to(1e-11 * scale + 1e-300, got.shape)
        )


def test_response_from_rest_rejects_times_before_start():
    with pytest.raises(ValueError, match=r"times must be >= t0 = 1"):
        response_from_rest([[0.0]], [[1.0]], [0.0], [1.0], 1.0, [0.5, 2.0])


def test_exponentials_leave_the_blas_thread_counts_as_they_were():
    """zoh_blocks runs expm single-threaded and restores the caller's settings, also when
    called from several threads at once."""
    from concurrent.futures import ThreadPoolExecutor

    from threadpoolctl import threadpool_info

    from multirate.models.discretize import zoh_blocks

    before = [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]
    A, B = [[0.0, 1.0], [-2.0, -0.3]], [[0.0], [1.0]]
    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda k: zoh_blocks(A, B, np.linspace(0, 1, 5 + k)), range(40)))
    after = [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]
    assert after == before
