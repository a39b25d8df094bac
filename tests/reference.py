"""Independent references used only by the tests.

`integrate` advances x' = A x + B u(t) with scipy's DOP853 integrator across the
breakpoints of a piecewise-constant input; nothing here shares code with the
library's matrix-exponential path.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from scipy.integrate import solve_ivp

from multirate import Trajectory

RTOL = 1e-13
ATOL = 1e-15


def integrate(A, B, x0, segments, t0, t1):
    """x(t1) from x(t0) = x0 under inputs held on segments [(start, end, value), ...]."""
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(A.shape[0], -1)[:, 0]
    cuts = {t0, t1}
    for a, b, _ in segments:
        for c in (a, b):
            if t0 < c < t1:
                cuts.add(c)
    grid = sorted(cuts)
    x = np.array(x0, float)
    scale = max(1.0, float(np.max(np.abs(x))))
    for lo, hi in pairwise(grid):
        mid = 0.5 * (lo + hi)
        u = sum(v for a, b, v in segments if a <= mid < b)
        sol = solve_ivp(
            lambda _t, xx, u=u: A @ xx + B * u,
            (lo, hi),
            x,
            method="DOP853",
            rtol=RTOL,
            atol=ATOL * scale,
        )
        x = sol.y[:, -1]
    return x


def random_plant_matrices(rng, n, *, scale=1.5):
    """A random SISO (A, B, C) whose modes are O(1) per unit time."""
    A = rng.standard_normal((n, n)) * scale / np.sqrt(n)
    B = rng.standard_normal((n, 1))
    C = rng.standard_normal((1, n))
    return A, B, C


def random_timing_fractions(rng, N, M):
    """Random valid mu (N+1 values) and nu (M values) with margins between points."""
    mu = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 0.95, N - 1)), [1.0]])
    while N > 1 and np.min(np.diff(mu)) < 0.02:
        mu = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 0.95, N - 1)), [1.0]])
    nu = np.concatenate([np.sort(rng.uniform(0.05, 0.95, M - 1)), [1.0]])
    while M > 1 and np.min(np.diff(nu)) < 0.02:
        nu = np.concatenate([np.sort(rng.uniform(0.05, 0.95, M - 1)), [1.0]])
    return mu, nu


class SineTrajectory(Trajectory):
    """sin(w t) with all its derivatives in closed form (not at rest: a test signal)."""

    def __init__(self, w):
        self.w = w
        self.start = 0.0
        self.smoothness = 50

    def derivatives(self, t, order):
        t = np.asarray(t, float)
        return np.array([self.w**k * np.sin(self.w * t + k * np.pi / 2) for k in range(order + 1)])


def random_relative_degree_n_plant(rng, n, *, poles, gain, delay=0.0):
    """k / prod(s - p_i) with real poles drawn in ``poles`` and k in ``gain``."""
    from multirate import Plant

    roots = rng.uniform(*poles, n)
    return Plant.from_tf([float(rng.uniform(*gain))], np.poly(roots), delay=delay)


def random_ptc_fractions(rng, n, M, *, edge, gap):
    """mu (N = n M changes, spacing > gap) and nu with n input changes before each nu_k."""
    N = n * M
    for _ in range(10_000):
        mu = np.concatenate([[0.0], np.sort(rng.uniform(edge, 1 - edge, N - 1)), [1.0]])
        if np.min(np.diff(mu)) > gap:
            break
    nu = [mu[n * k - 1] + rng.uniform(0.2, 0.9) * (mu[n * k] - mu[n * k - 1]) for k in range(1, M)]
    return mu, [*nu, 1.0]
