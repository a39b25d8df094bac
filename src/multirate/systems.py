"""Discrete-time LTI systems at the frame rate (controllers, factors, filters)."""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_matrix, check_scalar, fmt, readonly

__all__ = ["DiscreteSystem", "as_discrete", "fir"]


@dataclass(frozen=True, eq=False)
class DiscreteSystem:
    """Discrete-time state-space system ``x[i+1] = A x + B u``, ``y = C x + D u``.

    Parameters
    ----------
    A, B, C, D : array_like
        Shapes (q, q), (q, m), (p, q), (p, m); ``q = 0`` (a static gain) is allowed.
    dt : float
        Sampling period in seconds (> 0). The timebase is part of the system:
        combining systems with different ``dt`` is an error.

    Examples
    --------
    >>> from multirate.systems import DiscreteSystem
    >>> g = DiscreteSystem([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1)
    >>> g.dc_gain()
    array([[2.]])
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    dt: float

    def __post_init__(self) -> None:
        D = as_matrix("D", self.D)
        p, m = D.shape
        A = np.asarray(self.A, dtype=float)
        q = 0 if A.size == 0 else as_matrix("A", A).shape[0]
        A = np.zeros((0, 0)) if q == 0 else as_matrix("A", A, rows=q, cols=q)
        B = np.zeros((q, m)) if q == 0 else as_matrix("B", self.B, rows=q, cols=m)
        C = np.zeros((p, q)) if q == 0 else as_matrix("C", self.C, rows=p, cols=q)
        dt = check_scalar("dt", self.dt, positive=True, unit="s")
        for name, value in (("A", A), ("B", B), ("C", C), ("D", D)):
            object.__setattr__(self, name, readonly(value))
        object.__setattr__(self, "dt", dt)

    @property
    def order(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return int(self.D.shape[1])

    @property
    def n_outputs(self) -> int:
        """Number of outputs."""
        return int(self.D.shape[0])

    def to_control(self) -> Any:
        """As a discrete ``control.StateSpace`` with the same ``dt``."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, self.dt)

    @classmethod
    def from_control(cls, sys: Any) -> DiscreteSystem:
        """From a discrete python-control ``StateSpace`` or ``TransferFunction``."""
        import control

        if not isinstance(sys, control.StateSpace | control.TransferFunction):
            raise TypeError(
                "sys must be a control.StateSpace or control.TransferFunction; "
                f"got {type(sys).__name__}"
            )
        if sys.dt is None or sys.dt is True or not sys.dt:
            raise ValueError(
                f"sys must be discrete-time with a numeric sampling period; got dt={sys.dt!r}"
            )
        ss = control.ss(sys)
        return cls(ss.A, ss.B, ss.C, ss.D, float(ss.dt))

    def frequency_response(self, freq_hz: ArrayLike) -> NDArray[np.complex128]:
        """Complex response ``C (zI - A)^{-1} B + D`` at ``z = exp(j 2 pi f dt)``.

        Returns an array of shape (len(freq_hz), p, m); ``inf`` exactly on a pole.
        """
        f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
        z = np.exp(1j * 2 * np.pi * f * self.dt)
        q = self.order
        out = np.empty((f.size, self.n_outputs, self.n_inputs), dtype=complex)
        for i, zi in enumerate(z):
            if not q:
                out[i] = self.D
                continue
            try:
                X = np.linalg.solve(zi * np.eye(q) - self.A, self.B)
            except np.linalg.LinAlgError:  # exactly on a pole
                out[i] = np.inf
                continue
            out[i] = self.C @ X + self.D
        return out

    def dc_gain(self) -> NDArray[np.float64]:
        """Static gain ``C (I - A)^{-1} B + D`` (inf where there is a pole at z = 1)."""
        return np.real(self.frequency_response([0.0])[0])

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``A``."""
        return np.linalg.eigvals(self.A) if self.order else np.zeros(0, dtype=complex)

    def __repr__(self) -> str:
        return (
            f"DiscreteSystem(order={self.order}, inputs={self.n_inputs}, "
            f"outputs={self.n_outputs}, dt={self.dt!r})"
        )


def as_discrete(value: Any, name: str, *, dt: float) -> DiscreteSystem:
    """Accept a DiscreteSystem, a discrete python-control system or a static gain.

    The sampling period must equal ``dt`` (relative tolerance 1e-9).
    """
    if isinstance(value, DiscreteSystem):
        sys = value
    elif isinstance(value, numbers.Real | np.ndarray | list) and not isinstance(value, bool):
        D = as_matrix(name, value)
        return DiscreteSystem(
            np.zeros((0, 0)), np.zeros((0, D.shape[1])), np.zeros((D.shape[0], 0)), D, dt
        )
    else:
        try:
            sys = DiscreteSystem.from_control(value)
        except TypeError:
            raise TypeError(
                f"{name} must be a multirate DiscreteSystem, a discrete control.StateSpace or "
                f"control.TransferFunction, or a static gain; got {type(value).__name__}"
            ) from None
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    if not np.isclose(sys.dt, dt, rtol=1e-9, atol=0):
        raise ValueError(
            f"{name} must have sampling period dt = {dt:.6g} s (the frame period); "
            f"got dt = {sys.dt:.6g} s"
        )
    return sys


def fir(taps: list[NDArray[np.float64]], dt: float) -> DiscreteSystem:
    """Finite impulse response ``sum_k taps[k] z^{-k}`` as a shift-register realization.

    ``taps[k]`` has shape (p, m); the realization has ``m (len(taps) - 1)`` states
    holding ``u[i-1], ..., u[i-K]``.
    """
    if not taps:
        raise ValueError(f"taps must not be empty; got {fmt(taps)}")
    T = [np.atleast_2d(np.asarray(t, dtype=float)) for t in taps]
    p, m = T[0].shape
    K = len(T) - 1
    q = m * K
    A = np.zeros((q, q))
    B = np.zeros((q, m))
    C = np.zeros((p, q))
    if K:
        B[:m] = np.eye(m)
        for k in range(1, K):
            A[k * m : (k + 1) * m, (k - 1) * m : k * m] = np.eye(m)
        for k in range(1, K + 1):
            C[:, (k - 1) * m : k * m] = T[k]
    return DiscreteSystem(A, B, C, T[0], dt)
