"""Propagation of the frame-rate loop: one linear recursion, or frame by frame.

The loop itself (its matrix and how the measurement enters) is
:class:`multirate.models.closed_loop.FrameLoop`; this module advances it for a batch of
runs, with the runs as the last, contiguous axis.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._recursion import recurse_driven
from ..models.closed_loop import FrameLoop

__all__ = ["run_linear", "run_stepwise", "runs_first", "runs_last"]


def run_linear(
    loop: FrameLoop,
    U0: NDArray[np.float64],
    m_bar: NDArray[np.float64],
    dU: NDArray[np.float64] | None,
    z0: NDArray[np.float64],
    q0: NDArray[np.float64],
    batch: tuple[int, ...],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Without actuator nonlinearity: one linear recursion in ``w = [z; q]``.

    ``w[i+1] = A_cl w[i] + Bx x[i]`` with the exogenous ``x = [U0; m_bar; d_u]``
    (:func:`multirate._recursion.recurse_driven`); then
    ``u = U0 + spread D_c m_bar + spread D_c H z + spread C_c q``.

    Returns
    -------
    v : ndarray, shape (n_frames, n_z + N, R)
        The frame vectors ``[z[i]; u[i]]`` (frame state and inputs) with the runs
        last (``R = 1`` without a batch); see :func:`runs_first`.
    y : ndarray, shape (n_frames, R)
        The sampled output ``H z[i]``.
    """
    Phi, Gam, H, ctrl, spread = loop.Phi, loop.Gam, loop.H, loop.feedback, loop.spread
    n_z, q, N = Phi.shape[-1], ctrl.nstates, Gam.shape[-1]
    nw, n_frames = n_z + q, U0.shape[-2]
    R = batch[0] if batch else 1
    spread_D = spread @ np.asarray(ctrl.D)
    nd = 0 if dU is None or loop.Gd is None else N
    nx = N + 1 + nd
    # one array for the whole trajectory: per frame [w; U0; m_bar; d_u], runs last
    traj = np.empty((n_frames, nw + nx, R))
    traj[0, :nw, :] = np.concatenate([z0, q0], axis=-1).reshape(-1, nw).T
    traj[:, nw : nw + N, :] = runs_last(U0, 2)
    traj[:, nw + N, :] = runs_last(m_bar, 1)
    if dU is not None and loop.Gd is not None:
        traj[:, nw + N + 1 :, :] = runs_last(dU, 2)
    lead = Gam.shape[:-2]
    Bx = np.zeros((*lead, nw, nx))
    Bx[..., :n_z, :N] = Gam
    Bx[..., N] = loop.measurement_gain()
    if dU is not None and loop.Gd is not None:
        Bx[..., :n_z, N + 1 :] = loop.Gd
    recurse_driven(loop.matrix(), Bx, traj)
    # [z; u] = P [w; x]: z is the first part of w;
    # u = spread (D_c H z + C_c q) + U0 + spread D_c m_bar
    P = np.zeros((*lead, n_z + N, nw + nx))
    P[..., :n_z, :n_z] = np.eye(n_z)
    P[..., n_z:, :n_z] = spread_D @ H[..., None, :]
    P[..., n_z:, n_z:nw] = spread @ np.asarray(ctrl.C)
    P[..., n_z:, nw : nw + N] = np.eye(N)
    P[..., n_z:, nw + N] = spread_D[:, 0]
    if lead:  # one plant per run: P[r] and H[r] act on run r
        V = np.einsum("rmk,fkr->fmr", P, traj)
        y = np.einsum("rk,fkr->fr", H, traj[:, :n_z, :])
    else:
        V = P @ traj
        y = H @ traj[:, :n_z, :]
    return V, y


def run_stepwise(
    loop: FrameLoop,
    U0: NDArray[np.float64],
    m_bar: NDArray[np.float64],
    dU: NDArray[np.float64] | None,
    z0: NDArray[np.float64],
    q0: NDArray[np.float64],
    batch: tuple[int, ...],
    apply: Callable[[NDArray[np.float64]], NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """With an actuator nonlinearity ``apply``: frame by frame, vectorized over runs.

    Returns the frame vectors ``[z; u]`` and ``y`` as :func:`run_linear` does.
    """
    Phi, Gam, H, ctrl, spread = loop.Phi, loop.Gam, loop.H, loop.feedback, loop.spread
    n_frames, N, n_z = U0.shape[-2], Gam.shape[-1], Phi.shape[-1]
    spread_C, spread_D = spread @ np.asarray(ctrl.C), spread @ np.asarray(ctrl.D)
    V = np.empty((*batch, n_frames, n_z + N))
    m_all = np.broadcast_to(m_bar, (*batch, n_frames))
    z, qk = z0.copy(), q0.copy()
    for i in range(n_frames):
        V[..., i, :n_z] = z
        m = np.einsum("...j,...j->...", H, z) + m_all[..., i]
        ui = apply(U0[..., i, :] + qk @ spread_C.T + m[..., None] * spread_D[:, 0])
        V[..., i, n_z:] = ui
        qk = qk @ np.asarray(ctrl.A).T + m[..., None] * np.asarray(ctrl.B)[:, 0]
        z = np.einsum("...ij,...j->...i", Phi, z) + np.einsum("...ij,...j->...i", Gam, ui)
        if dU is not None and loop.Gd is not None:
            z = z + np.einsum("...ij,...j->...i", loop.Gd, dU[..., i, :])
    y = np.einsum("...j,...fj->...f", H, V[..., :n_z])
    return runs_last(V, 2), runs_last(y, 1)


def runs_last(a: ArrayLike, core: int) -> NDArray[np.float64]:
    """View of ``a`` with its run axis moved last: (R, F, ...) to (F, ..., R).

    ``core`` is the number of dimensions of one run's array; an ``a`` without the run
    axis gets a last axis of length 1, which broadcasts over the runs.
    """
    a = np.asarray(a)
    return np.moveaxis(a, 0, -1) if a.ndim == core + 1 else a[..., None]


def runs_first(a: NDArray[np.float64], batch: tuple[int, ...]) -> NDArray[np.float64]:
    """Inverse of :func:`runs_last`: (F, ..., R) to ``(*batch, F, ...)``, as a view."""
    return np.moveaxis(a, -1, 0) if batch else a[..., 0]
