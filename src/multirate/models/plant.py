"""Continuous-time LTI plant with an input delay (paper eq. 3 and eq. 35).

The plant is ``x' = A x + B u(t - delay)``, ``y = C x + D u(t - delay)``. The delay
is any real number of seconds ``>= 0``; it is kept exactly (never replaced by a Pade
approximation) and handled exactly by :func:`multirate.lift`.
"""

from __future__ import annotations

from dataclasses import KW_ONLY, dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_matrix, as_vector, check_scalar, fmt, readonly

if TYPE_CHECKING:
    import control

__all__ = ["Plant", "PlantLike", "as_plant"]

#: Anything a function that takes a plant accepts: a :class:`Plant` (which carries the
#: input delay) or a continuous-time python-control system (delay-free; give the delay
#: with ``Plant.from_control(sys, delay=...)``).
PlantLike: TypeAlias = "Plant | control.StateSpace | control.TransferFunction"


@dataclass(frozen=True, eq=False)
class Plant:
    """Continuous-time state-space plant with an input delay.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix ``A_c``.
    B : array_like, shape (n, m)
        Input matrix ``b_c``.
    C : array_like, shape (p, n)
        Output matrix ``c_c``.
    D : array_like, shape (p, m), optional
        Feedthrough; zero when omitted.
    delay : float, keyword-only
        Input delay ``tau >= 0`` in seconds: the plant sees ``u(t - tau)``.

    Raises
    ------
    ValueError
        For inconsistent shapes, NaN/inf entries, or a negative or NaN delay.
    TypeError
        For non-numeric matrices.

    Examples
    --------
    The nominal HDD model of the paper, ``K e^{-s T_d} / s^2`` in tracks per volt:

    >>> from multirate import Plant
    >>> p = Plant.from_tf([2.337e8], [1, 0, 0], delay=76.7e-6)
    >>> p.order, p.delay
    (2, 7.67e-05)
    >>> hdd = Plant([[0, 1], [0, 0]], [[0], [2.337e8]], [[1, 0]], delay=76.7e-6)
    >>> hdd.is_siso
    True
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    # None (the default) is replaced by zeros((p, m)) in __post_init__, so the attribute
    # is always an array
    D: NDArray[np.float64] = None  # type: ignore[assignment]
    _: KW_ONLY
    delay: float = 0.0

    def __post_init__(self) -> None:
        A = as_matrix("A", self.A)
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A must be square; got shape {A.shape}")
        B_in = self.B
        if np.ndim(B_in) == 1:
            # a 1-D B is a column (one input), as in control.ss
            B_in = np.reshape(B_in, (-1, 1))
        B = as_matrix("B", B_in, rows=n)
        C = as_matrix("C", self.C, cols=n)
        m, p = B.shape[1], C.shape[0]
        D = np.zeros((p, m)) if self.D is None else as_matrix("D", self.D, rows=p, cols=m)
        delay = check_scalar("delay", self.delay, nonnegative=True, unit="s")
        for name, value in (("A", A), ("B", B), ("C", C), ("D", D)):
            object.__setattr__(self, name, readonly(value))
        object.__setattr__(self, "delay", delay)

    # ----------------------------------------------------------------- shape info
    @property
    def order(self) -> int:
        """Number of states ``n``."""
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of inputs ``m``."""
        return int(self.B.shape[1])

    @property
    def n_outputs(self) -> int:
        """Number of outputs ``p``."""
        return int(self.C.shape[0])

    @property
    def is_siso(self) -> bool:
        """True for one input and one output."""
        return self.n_inputs == 1 and self.n_outputs == 1

    def require_siso(self, name: str = "plant") -> Plant:
        """Return ``self``, or raise a ValueError naming the shape if not SISO."""
        if not self.is_siso:
            raise ValueError(
                f"{name} must be SISO (1 input, 1 output) here; got {self.n_inputs} inputs "
                f"and {self.n_outputs} outputs"
            )
        return self

    def with_delay(self, delay: float) -> Plant:
        """The same dynamics with another input delay (s)."""
        return Plant(self.A, self.B, self.C, self.D, delay=delay)

    # ------------------------------------------------------------- constructors
    @classmethod
    def from_tf(cls, num: ArrayLike, den: ArrayLike, *, delay: float = 0.0) -> Plant:
        """Plant from SISO transfer-function coefficients (descending powers of s).

        Parameters
        ----------
        num, den : array_like
            Numerator and denominator coefficients; ``den`` must not be shorter than
            ``num`` (proper transfer function).
        delay : float, optional
            Input delay in seconds.
        """
        num_v = np.trim_zeros(as_vector("num", num), "f")
        den_v = np.trim_zeros(as_vector("den", den), "f")
        if den_v.size == 0:
            raise ValueError(f"den must have a non-zero coefficient; got {fmt(den)}")
        if num_v.size > den_v.size:
            raise ValueError(
                f"the transfer function must be proper (deg num <= deg den); got num={fmt(num)}"
                f", den={fmt(den)}"
            )
        if den_v.size == 1:
            raise ValueError(f"den must have degree >= 1 (a plant with states); got {fmt(den)}")
        import control

        return cls.from_control(control.tf(num_v, den_v), delay=delay)

    @classmethod
    def from_control(cls, sys: PlantLike, *, delay: float | None = None) -> Plant:
        """Plant from a python-control ``StateSpace`` or ``TransferFunction``.

        Parameters
        ----------
        sys : control.StateSpace or control.TransferFunction or Plant
            A continuous-time system. A ``Plant`` is returned as is (or with the new
            ``delay``).
        delay : float, optional
            Input delay in seconds. python-control 0.10 systems carry no delay, so
            by default a ``delay`` attribute of ``sys`` is used if it has one, else 0.

        Raises
        ------
        ValueError
            If ``sys`` is discrete-time.
        TypeError
            If ``sys`` is not a python-control LTI system.
        """
        if isinstance(sys, Plant):
            return sys if delay is None else sys.with_delay(delay)
        import control

        if not isinstance(sys, control.StateSpace | control.TransferFunction):
            raise TypeError(
                "sys must be a control.StateSpace, control.TransferFunction or "
                f"multirate.Plant; got {type(sys).__name__}"
            )
        if not control.isctime(sys, strict=True):
            raise ValueError(
                f"sys must be continuous-time (dt=0); got dt={sys.dt!r}. Discrete systems are "
                "the result of a discretization, not a plant."
            )
        if delay is None:
            delay = float(getattr(sys, "delay", 0.0) or 0.0)
        ss = control.ss(sys)
        return cls(ss.A, ss.B, ss.C, ss.D, delay=delay)

    @classmethod
    def modal(
        cls,
        gain: float,
        freq_hz: ArrayLike,
        zeta: ArrayLike,
        kappa: ArrayLike,
        *,
        delay: float = 0.0,
    ) -> Plant:
        """Servo plant as a sum of modes, ``K sum_i kappa_i / (s^2 + 2 zeta_i w_i s + w_i^2)``.

        Parameters
        ----------
        gain : float
            Overall gain ``K`` (e.g. tracks per volt-second^2 for an HDD).
        freq_hz : array_like, shape (r,)
            Natural frequencies ``w_i / (2 pi)`` in Hz; ``0`` is a rigid-body mode
            ``1/s^2``.
        zeta : array_like, shape (r,)
            Damping ratios (>= 0).
        kappa : array_like, shape (r,)
            Modal gains (residues).
        delay : float, optional
            Input delay in seconds.

        Returns
        -------
        Plant
            Order ``2 r``; state ``[q_1, q_1', q_2, q_2', ...]``, one position and one
            velocity per mode, output ``y = sum q_i``. A single rigid mode with
            ``kappa = 1`` gives the coordinates ``[position, velocity]``.

        Examples
        --------
        The project's HDD "actual plant": rigid body plus a 2.7 kHz resonance.

        >>> from multirate import Plant
        >>> p = Plant.modal(2.337e8, [0, 2700], [0, 0.05], [1, -0.3], delay=76.7e-6)
        >>> p.order
        4
        """
        K = check_scalar("gain", gain)
        f = as_vector("freq_hz", freq_hz)
        z = as_vector("zeta", zeta, size=f.size)
        k = as_vector("kappa", kappa, size=f.size)
        if np.any(f < 0):
            raise ValueError(f"freq_hz must be >= 0 Hz; got {fmt(f)}")
        if np.any(z < 0):
            raise ValueError(f"zeta must be >= 0; got {fmt(z)}")
        r = f.size
        A = np.zeros((2 * r, 2 * r))
        B = np.zeros((2 * r, 1))
        C = np.zeros((1, 2 * r))
        for i, (fi, zi, ki) in enumerate(zip(f, z, k, strict=True)):
            w = 2 * np.pi * fi
            A[2 * i, 2 * i + 1] = 1.0
            A[2 * i + 1, 2 * i] = -(w**2)
            A[2 * i + 1, 2 * i + 1] = -2 * zi * w
            B[2 * i + 1, 0] = K * ki
            C[0, 2 * i] = 1.0
        return cls(A, B, C, delay=delay)

    # ---------------------------------------------------------------- conversion
    def to_control(self) -> control.StateSpace:
        """The delay-free part as a continuous ``control.StateSpace``.

        Returns
        -------
        control.StateSpace
            ``(A, B, C, D)`` with ``dt = 0``. python-control has no exact time-delay
            element, so the delay is not included (it is ``self.delay``); use
            :func:`multirate.lift` for the exact discrete model with the delay, and
            ``Plant.from_control(sys, delay=...)`` to come back.
        """
        import control

        return control.ss(self.A, self.B, self.C, self.D)

    def __repr__(self) -> str:
        return (
            f"Plant(order={self.order}, inputs={self.n_inputs}, outputs={self.n_outputs}, "
            f"delay={self.delay!r})"
        )


def as_plant(value: PlantLike, name: str = "plant", *, delay: float | None = None) -> Plant:
    """Accept a :class:`Plant` or a continuous python-control system; return a :class:`Plant`.

    Parameters
    ----------
    value : Plant or control.StateSpace or control.TransferFunction
        The plant.
    name : str, optional
        Parameter name for error messages.
    delay : float, optional
        Input delay (s) to set; by default a ``Plant`` keeps its own and a python-control
        system gets 0.

    Returns
    -------
    Plant
    """
    if isinstance(value, Plant):
        return value if delay is None else value.with_delay(delay)
    try:
        return Plant.from_control(value, delay=delay)
    except TypeError:
        raise TypeError(
            f"{name} must be a multirate.Plant, control.StateSpace or control.TransferFunction; "
            f"got {type(value).__name__}"
        ) from None
