"""Typed results of the time-domain computations: open-loop responses and closed-loop runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

__all__ = ["OpenLoopResponse", "SimulationResult"]


def frozen(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mark an array the simulator created itself as read-only, without a copy.

    Views of the simulator's own work buffers are frozen in place; the buffers are
    not reachable from the result except through ``.base``.

    Parameters
    ----------
    arr : ndarray

    Returns
    -------
    ndarray
        ``arr``, read-only.
    """
    arr = np.asarray(arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class OpenLoopResponse:
    """Exact response at the frame instants and on a fine grid.

    Leading batch dimensions ``...`` of the input are kept in every signal.

    Attributes
    ----------
    t : ndarray, shape (F,)
        Hardware frame instants ``t0 + i T_f`` (s).
    x : ndarray, shape (..., F, n)
        Plant state ``x(t_i)``.
    y : ndarray, shape (..., F)
        Sampled output ``y(t_i)``.
    u : ndarray, shape (..., F, N)
        The input, as given (``u[i, j-1]`` issued at ``t_i + mu_{j-1} T_f``).
    t_fine : ndarray, shape (P,)
        Fine-grid instants (s).
    x_fine : ndarray, shape (..., P, n)
        Plant state at ``t_fine``, exact.
    y_fine : ndarray, shape (..., P)
        Plant output at ``t_fine``, exact.
    final_state : ndarray, shape (..., n_z)
        Frame-rate state ``z`` after the last frame (plant state and the inputs still
        in flight), to continue a simulation.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    t_fine: NDArray[np.float64]
    x_fine: NDArray[np.float64]
    y_fine: NDArray[np.float64]
    final_state: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Signals of a closed-loop simulation; leading ``...`` is the run dimension if any.

    Attributes
    ----------
    t : ndarray, shape (F,)
        Frame (output sampling) instants (s).
    y : ndarray, shape (..., F)
        True plant output ``y(t_i)`` (the plant must be strictly proper).
    y_meas : ndarray, shape (..., F)
        What the controller sees: ``y - d_y + noise``.
    pe : ndarray, shape (..., F)
        Head position relative to the track, ``y - d_y``, at the samples (noise-free).
    e : ndarray, shape (..., F)
        Tracking error ``y* - pe`` at the samples (``y* = 0`` without reference).
    u : ndarray, shape (..., F, N)
        Plant input as applied (after the actuator), issued at ``t_u``.
    t_u : ndarray, shape (F, N)
        Issue instants ``t_i + mu_{j-1} T_f`` of the inputs (s).
    x : ndarray, shape (..., F, n)
        True plant state at ``t_i``.
    t_fine : ndarray, shape (P,)
        Fine-grid instants (empty if ``fine=None``).
    y_fine : ndarray, shape (..., P)
        Exact plant output on the fine grid.
    pe_fine : ndarray, shape (..., P)
        Exact ``y - d_y`` on the fine grid (computed on first access).
    e_fine : ndarray, shape (..., P)
        Exact tracking error on the fine grid (computed on first access).
    x_fine : ndarray, shape (..., P, n)
        Exact plant state on the fine grid, computed on first access (it is the
        largest array; Monte Carlo runs that need only outputs never build it).
    runout_fine, reference_fine : ndarray, shape (P,), optional
        ``d_y`` and ``y*`` on the fine grid (None when absent).
    fine_vectors, fine_map : ndarray, optional
        Frame vectors and the exact state map that give ``x_fine`` on demand.
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    y_meas: NDArray[np.float64]
    pe: NDArray[np.float64]
    e: NDArray[np.float64]
    u: NDArray[np.float64]
    t_u: NDArray[np.float64]
    x: NDArray[np.float64]
    t_fine: NDArray[np.float64]
    y_fine: NDArray[np.float64]
    runout_fine: NDArray[np.float64] | None = field(repr=False, default=None)
    reference_fine: NDArray[np.float64] | None = field(repr=False, default=None)
    fine_vectors: NDArray[np.float64] | None = field(repr=False, default=None)
    fine_map: NDArray[np.float64] | None = field(repr=False, default=None)

    @cached_property
    def pe_fine(self) -> NDArray[np.float64]:
        """``y - d_y`` on the fine grid, shape (..., P)."""
        if self.runout_fine is None:
            return self.y_fine
        return frozen(self.y_fine - self.runout_fine)

    @cached_property
    def e_fine(self) -> NDArray[np.float64]:
        """Tracking error ``y* - (y - d_y)`` on the fine grid, shape (..., P)."""
        ref = 0.0 if self.reference_fine is None else self.reference_fine
        return frozen(ref - self.pe_fine)

    @cached_property
    def x_fine(self) -> NDArray[np.float64]:
        """Plant state on the fine grid, shape (..., P, n)."""
        v, fmap = self.fine_vectors, self.fine_map
        n = self.x.shape[-1]
        batch = self.y.shape[:-1]
        if v is None or fmap is None:
            return frozen(np.zeros((*batch, 0, n)))
        return frozen((v @ fmap).reshape(*batch, self.t_fine.size, n))

    @property
    def diverged(self) -> bool | NDArray[np.bool_]:
        """Per run (or for the one run): whether the signals left the finite numbers.

        A diverged run (an unstable loop that overflowed) has inf or NaN samples; the
        metrics of :mod:`multirate.metrics` return NaN for it, never a number.
        """
        bad = ~np.all(np.isfinite(self.y), axis=-1)
        if np.ndim(bad) == 0:
            return bool(bad)
        bad.setflags(write=False)
        return bad

    @property
    def runs(self) -> int | None:
        """Number of runs, or None for a single run."""
        return None if self.y.ndim == 1 else int(self.y.shape[0])
