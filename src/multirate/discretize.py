"""Exact zero-order-hold integrals by block (Van Loan) matrix exponentials.

Everything in the library that maps a continuous plant to sampled data goes through
:func:`zoh_blocks` and :func:`held_input_gains`; no ODE solver and no Pade
approximation is used anywhere.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._validation import as_matrix

__all__ = ["held_input_gains", "zoh_blocks"]


def zoh_blocks(
    A: ArrayLike, B: ArrayLike, times: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """State transition and held-input integral for many interval lengths.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    times : array_like, shape (k,)
        Interval lengths ``s >= 0`` in seconds.

    Returns
    -------
    Phi : ndarray, shape (k, n, n)
        ``e^{A s}``.
    Gamma : ndarray, shape (k, n, m)
        ``int_0^s e^{A sigma} d sigma B``: the state reached from rest after a unit
        input held for ``s``.

    Notes
    -----
    Van Loan's block exponential gives both at once and exactly (to rounding):

    ``expm([[A, B], [0, 0]] s) = [[e^{A s}, int_0^s e^{A sigma} d sigma B], [0, I]]``.

    All exponentials are computed in one batched ``scipy.linalg.expm`` call over
    the distinct values of ``s``.

    Examples
    --------
    >>> from multirate.discretize import zoh_blocks
    >>> Phi, Gamma = zoh_blocks([[0, 1], [0, 0]], [[0], [1]], [0.5])
    >>> Phi[0]
    array([[1. , 0.5],
           [0. , 1. ]])
    >>> Gamma[0]
    array([[0.125],
           [0.5  ]])
    """
    A = as_matrix("A", A)
    B = as_matrix("B", B, rows=A.shape[0])
    s = np.asarray(times, dtype=float).reshape(-1)
    n, m = B.shape
    uniq, inverse = np.unique(s, return_inverse=True)
    block = np.zeros((uniq.size, n + m, n + m))
    block[:, :n, :n] = A
    block[:, :n, n:] = B
    block *= uniq[:, None, None]
    E = scipy.linalg.expm(block) if uniq.size else block
    return E[inverse, :n, :n], E[inverse, :n, n:]


def held_input_gains(
    A: ArrayLike,
    B: ArrayLike,
    starts: ArrayLike,
    ends: ArrayLike,
    window: ArrayLike,
) -> NDArray[np.float64]:
    """Effect on ``x(t1)`` of unit inputs held on ``[a, b)``, propagating from ``t0``.

    Parameters
    ----------
    A, B : array_like
        Continuous plant matrices, shapes (n, n) and (n, m).
    starts, ends : array_like, shape (p,)
        Interval ``[a_e, b_e)`` on which input ``e`` acts on the plant (s).
    window : array_like, shape (k, 2)
        Rows ``(t0, t1)``: propagation from ``x(t0)`` to ``x(t1)``, ``t0 <= t1``.

    Returns
    -------
    ndarray, shape (k, n, p * m)
        ``G[w, :, e]`` such that ``x(t1) = e^{A (t1 - t0)} x(t0) + sum_e G[w, :, e] u_e``.

    Notes
    -----
    Only the part of ``[a, b)`` inside ``[t0, t1]`` matters. With the clipped ends
    ``a'``, ``b'`` the gain is ``e^{A (t1 - b')} Gamma(b' - a')``: the input builds up
    the state for ``b' - a'`` seconds, then the state evolves freely. This single
    formula gives eq. (6) and all three cases of eq. (11) of the paper.
    """
    a = np.asarray(starts, dtype=float).reshape(-1)
    b = np.asarray(ends, dtype=float).reshape(-1)
    win = np.asarray(window, dtype=float).reshape(-1, 2)
    t0 = win[:, :1]
    t1 = win[:, 1:]
    a_c = np.clip(a[None, :], t0, t1)
    b_c = np.clip(b[None, :], t0, t1)
    free = (t1 - b_c).reshape(-1)
    held = (b_c - a_c).reshape(-1)
    Phi, Gam = zoh_blocks(A, B, np.concatenate([free, held]))  # one batched expm
    gains = np.einsum("kij,kjm->kim", Phi[: free.size], Gam[free.size :])  # (k*p, n, m)
    k, p = win.shape[0], a.size
    n, m = gains.shape[1], gains.shape[2]
    return gains.reshape(k, p, n, m).transpose(0, 2, 1, 3).reshape(k, n, p * m)
