"""The frame-rate feedback loop: a lifted plant closed by a frame-rate controller.

Its state matrix, and its propagation (one linear recursion, or frame by frame when
the actuator is nonlinear). Shared by the simulator, the loop analysis and the
settling-control design, so that they agree on one sign convention (the paper's
eq. 12: ``u = C2 y``) and one state ordering (``[z; q]``: plant frame state, then
controller state).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .response import recurse_driven
from .systems import DiscreteSystem, as_discrete

__all__ = ["FrameLoop", "closed_loop_matrix", "frame_feedback", "runs_first", "runs_last"]


def frame_feedback(
    feedback: Any, period: float, N: int
) -> tuple[DiscreteSystem, NDArray[np.float64]]:
    """The feedback as a frame-rate system and its output map ``S`` onto the N inputs.

    A one-output (single-rate) controller drives all inputs: ``S = ones((N, 1))``.
    ``None`` is no feedback (a zero gain).
    """
    if feedback is None:
        return as_discrete(0.0, "feedback", dt=period), np.ones((N, 1))
    K = as_discrete(feedback, "feedback", dt=period)
    if K.n_inputs != 1 or K.n_outputs not in (1, N):
        raise ValueError(
            f"feedback must have 1 input (the measured output) and 1 or N = {N} outputs; got "
            f"{K.n_inputs} inputs and {K.n_outputs} outputs"
        )
    return K, (np.ones((N, 1)) if K.n_outputs == 1 else np.eye(N))


def closed_loop_matrix(
    Phi: NDArray[np.float64],
    Gam: NDArray[np.float64],
    H: NDArray[np.float64],
    K: DiscreteSystem,
    S: NDArray[np.float64],
) -> NDArray[np.float64]:
    """State matrix of the frame-rate loop ``u = S (C_K q + D_K y)`` around ``(Phi, Gam, H)``.

    The state is ``[z; q]`` (plant frame state, controller state); leading batch
    dimensions of ``Phi``, ``Gam`` and ``H`` are kept.
    """
    n_z, q = Phi.shape[-1], K.order
    A_cl = np.zeros((*Phi.shape[:-2], n_z + q, n_z + q))
    A_cl[..., :n_z, :n_z] = Phi + Gam @ (S @ K.D) @ H[..., None, :]
    A_cl[..., :n_z, n_z:] = Gam @ (S @ K.C)
    A_cl[..., n_z:, :n_z] = K.B @ H[..., None, :]
    A_cl[..., n_z:, n_z:] = K.A
    return A_cl


@dataclass(frozen=True, eq=False)
class FrameLoop:
    """A lifted plant ``(Phi, Gam, H)`` closed by the controller ``u = S (C_K q + D_K m)``.

    ``m = H z + m_bar`` is the controller input (measured output minus reference). A
    held input disturbance enters through ``Gd``. Leading dimensions of the plant
    matrices, if any, are one plant per run.
    """

    Phi: NDArray[np.float64]
    Gam: NDArray[np.float64]
    H: NDArray[np.float64]
    K: DiscreteSystem
    S: NDArray[np.float64]
    Gd: NDArray[np.float64] | None = None

    def matrix(self) -> NDArray[np.float64]:
        """State matrix ``A_cl`` of ``w = [z; q]``."""
        return closed_loop_matrix(self.Phi, self.Gam, self.H, self.K, self.S)

    def measurement_gain(self) -> NDArray[np.float64]:
        """``g_m``: how an offset ``m_bar`` of the controller input enters ``w[i+1]``.

        ``[Gam S D_K; B_K]``; runout ``d`` is the offset ``-d``.
        """
        Gam, K = self.Gam, self.K
        return np.concatenate(
            [
                (Gam @ (self.S @ K.D))[..., 0],
                np.broadcast_to(K.B[:, 0], (*Gam.shape[:-2], K.order)),
            ],
            axis=-1,
        )

    def run_linear(
        self,
        U0: NDArray[np.float64],
        m_bar: NDArray[np.float64],
        dU: NDArray[np.float64] | None,
        z0: NDArray[np.float64],
        q0: NDArray[np.float64],
        batch: tuple[int, ...],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Without actuator nonlinearity: one linear recursion in ``w = [z; q]``.

        ``w[i+1] = A_cl w[i] + Bx x[i]`` with the exogenous ``x = [U0; m_bar; d_u]``
        (:func:`multirate.response.recurse_driven`); then
        ``u = U0 + S D_K m_bar + S D_K H z + S C_K q``.

        Returns
        -------
        v : ndarray, shape (F, n_z + N, R)
            The frame vectors ``[z[i]; u[i]]`` (frame state and inputs) with the runs
            last (``R = 1`` without a batch); see :func:`runs_first`.
        y : ndarray, shape (F, R)
            The sampled output ``H z[i]``.
        """
        Phi, Gam, H, K, S = self.Phi, self.Gam, self.H, self.K, self.S
        n_z, q, N = Phi.shape[-1], K.order, Gam.shape[-1]
        nw, F = n_z + q, U0.shape[-2]
        R = batch[0] if batch else 1
        SD = S @ K.D
        nd = 0 if dU is None or self.Gd is None else N
        nx = N + 1 + nd
        # one array for the whole trajectory: per frame [w; U0; m_bar; d_u], runs last
        traj = np.empty((F, nw + nx, R))
        traj[0, :nw, :] = np.concatenate([z0, q0], axis=-1).reshape(-1, nw).T
        traj[:, nw : nw + N, :] = runs_last(U0, 2)
        traj[:, nw + N, :] = runs_last(m_bar, 1)
        if nd:
            traj[:, nw + N + 1 :, :] = runs_last(dU, 2)
        lead = Gam.shape[:-2]
        Bx = np.zeros((*lead, nw, nx))
        Bx[..., :n_z, :N] = Gam
        Bx[..., N] = self.measurement_gain()
        if nd:
            Bx[..., :n_z, N + 1 :] = self.Gd
        recurse_driven(self.matrix(), Bx, traj)
        # [z; u] = P [w; x]: z is the first part of w; u = S D_K H z + S C_K q + U0 + S D_K m
        P = np.zeros((*lead, n_z + N, nw + nx))
        P[..., :n_z, :n_z] = np.eye(n_z)
        P[..., n_z:, :n_z] = SD @ H[..., None, :]
        P[..., n_z:, n_z:nw] = S @ K.C
        P[..., n_z:, nw : nw + N] = np.eye(N)
        P[..., n_z:, nw + N] = SD[:, 0]
        if lead:  # one plant per run: P[r] and H[r] act on run r
            V = np.einsum("rmk,fkr->fmr", P, traj)
            y = np.einsum("rk,fkr->fr", H, traj[:, :n_z, :])
        else:
            V = P @ traj
            y = H @ traj[:, :n_z, :]
        return V, y

    def run_stepwise(
        self,
        U0: NDArray[np.float64],
        m_bar: NDArray[np.float64],
        dU: NDArray[np.float64] | None,
        z0: NDArray[np.float64],
        q0: NDArray[np.float64],
        batch: tuple[int, ...],
        apply: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """With an actuator nonlinearity ``apply``: frame by frame, vectorized over runs.

        Returns the frame vectors ``[z; u]`` and ``y`` as :meth:`run_linear` does.
        """
        Phi, Gam, H, K, S = self.Phi, self.Gam, self.H, self.K, self.S
        F, N, n_z = U0.shape[-2], Gam.shape[-1], Phi.shape[-1]
        SC, SD = S @ K.C, S @ K.D
        V = np.empty((*batch, F, n_z + N))
        m_all = np.broadcast_to(m_bar, (*batch, F))
        z, qk = z0.copy(), q0.copy()
        for i in range(F):
            V[..., i, :n_z] = z
            m = np.einsum("...j,...j->...", H, z) + m_all[..., i]
            ui = apply(U0[..., i, :] + qk @ SC.T + m[..., None] * SD[:, 0])
            V[..., i, n_z:] = ui
            qk = qk @ K.A.T + m[..., None] * K.B[:, 0]
            z = np.einsum("...ij,...j->...i", Phi, z) + np.einsum("...ij,...j->...i", Gam, ui)
            if dU is not None and self.Gd is not None:
                z = z + np.einsum("...ij,...j->...i", self.Gd, dU[..., i, :])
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
