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
from numpy.typing import NDArray

from .response import recurse
from .systems import DiscreteSystem, as_discrete

__all__ = ["FrameLoop", "closed_loop_matrix", "frame_feedback", "step_batched"]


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
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Without actuator nonlinearity: one linear recursion in ``w = [z; q]``.

        ``w[i+1] = A_cl w[i] + G_u U0[i] + g_m m_bar[i] (+ G_d d_u[i])``; then
        ``u = U0 + S D_K m_bar + C_u w``. Returns the frame states ``z``, the inputs
        ``u`` and the sampled output ``y``.
        """
        Phi, Gam, H, K, S = self.Phi, self.Gam, self.H, self.K, self.S
        n_z, q, N = Phi.shape[-1], K.order, Gam.shape[-1]
        SC, SD = S @ K.C, S @ K.D
        A_cl = self.matrix()
        nw = n_z + q
        G_u = np.zeros((*Gam.shape[:-2], nw, N))
        G_u[..., :n_z, :] = Gam
        g_m = self.measurement_gain()
        b = (U0 @ np.swapaxes(G_u, -1, -2)) + np.asarray(m_bar)[..., None] * g_m[..., None, :]
        b = np.broadcast_to(b, (*batch, U0.shape[-2], nw))
        if dU is not None and self.Gd is not None:
            b = b + dU @ np.swapaxes(self.Gd, -1, -2) @ np.eye(n_z, nw)
        w0 = np.concatenate([z0, q0], axis=-1)
        w = step_batched(A_cl, w0, b) if Phi.ndim > 2 else recurse(A_cl, w0, b)[0]
        zs = w[..., :n_z]
        C_u = np.zeros((*H.shape[:-1], N, nw))  # u = ... + (S D_K H_w + [0, S C_K]) w
        C_u[..., :, :n_z] = SD @ H[..., None, :]
        C_u[..., :, n_z:] = SC
        U = U0 + np.asarray(m_bar)[..., None] * SD[:, 0] + w @ np.swapaxes(C_u, -1, -2)
        return zs, U, (zs @ H[..., None])[..., 0]

    def run_stepwise(
        self,
        U0: NDArray[np.float64],
        m_bar: NDArray[np.float64],
        dU: NDArray[np.float64] | None,
        z0: NDArray[np.float64],
        q0: NDArray[np.float64],
        batch: tuple[int, ...],
        apply: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """With an actuator nonlinearity ``apply``: frame by frame, vectorized over runs."""
        Phi, Gam, H, K, S = self.Phi, self.Gam, self.H, self.K, self.S
        F, N, n_z = U0.shape[-2], Gam.shape[-1], Phi.shape[-1]
        SC, SD = S @ K.C, S @ K.D
        zs = np.empty((*batch, F, n_z))
        U = np.empty((*batch, F, N))
        m_all = np.broadcast_to(m_bar, (*batch, F))
        z, qk = z0.copy(), q0.copy()
        for i in range(F):
            zs[..., i, :] = z
            m = np.einsum("...j,...j->...", H, z) + m_all[..., i]
            ui = apply(U0[..., i, :] + qk @ SC.T + m[..., None] * SD[:, 0])
            U[..., i, :] = ui
            qk = qk @ K.A.T + m[..., None] * K.B[:, 0]
            z = np.einsum("...ij,...j->...i", Phi, z) + np.einsum("...ij,...j->...i", Gam, ui)
            if dU is not None and self.Gd is not None:
                z = z + np.einsum("...ij,...j->...i", self.Gd, dU[..., i, :])
        return zs, U, np.einsum("...j,...fj->...f", H, zs)


def step_batched(
    A: NDArray[np.float64], w0: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``w[i+1] = A_r w[i] + b[i]`` with one matrix per run (shape (R, q, q))."""
    F = b.shape[-2]
    w = np.empty_like(b)
    x = np.array(w0, dtype=float)
    for i in range(F):
        w[:, i, :] = x
        x = np.einsum("rij,rj->ri", A, x) + b[:, i, :]
    return w
