"""Zero phase error tracking control (Tomizuka, 1987): the single-rate feedforward baseline."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from .._recursion import propagate
from .._validation import as_vector, check_integer, check_scalar, fmt, readonly
from ..models.lifting import lift
from ..models.plant import Plant, PlantLike, as_plant
from ..models.timing import FrameTiming
from ..signals.trajectory import Trajectory
from .feedforward import Feedforward

if TYPE_CHECKING:
    import control

__all__ = ["ZPETCFeedforward", "ZeroPhaseController", "design_zpetc"]


@dataclass(frozen=True, eq=False, kw_only=True)
class ZPETCFeedforward(Feedforward):
    """Single-rate ZPETC feedforward: a :class:`Feedforward` with the desired output.

    Attributes
    ----------
    t : ndarray, shape (F,)
        Issue instants ``k T`` of the inputs (s); the first ``preview`` are negative.
    u0 : ndarray, shape (F, 1)
        Inputs, ``u0[k]`` issued at ``t[k]`` and held for one period (plugs into
        :func:`multirate.simulate` with a one-input timing).
    y0 : ndarray, shape (F,)
        Nominal sampled output of the design model under ``u0`` (the reference for the
        feedback in the structure of Fig. 6, the same as for PTC).
    y_desired : ndarray, shape (F,)
        The desired output at ``t``.
    preview : int
        Samples before ``t = 0``.
    """

    y_desired: NDArray[np.float64]
    preview: int


@dataclass(frozen=True, eq=False)
class ZeroPhaseController:
    """ZPETC for the exact ZOH model ``P(z^-1) = z^-d B(z^-1) / A(z^-1)``; see :func:`design_zpetc`.

    Attributes
    ----------
    plant : Plant
    period : float
        Sampling (and control) period ``T`` (s).
    d : int
        Pure delay of the pulse transfer function in samples (its relative degree).
    A : ndarray
        Denominator ``A(z^-1)`` coefficients (ascending powers of ``z^-1``, monic).
    B_a : ndarray
        Cancellable numerator factor including the gain.
    B_u : ndarray
        Uncancellable factor ``B_u(z^-1)``, monic (``[1.0]`` if none).
    zeros_cancelled, zeros_kept : ndarray
        Zeros of ``B(z)`` put in ``B_a`` and ``B_u``.
    margin : float
        Zeros with ``|z| >= 1 - margin`` are not cancelled.
    """

    plant: Plant
    period: float
    d: int
    A: NDArray[np.float64]
    B_a: NDArray[np.float64]
    B_u: NDArray[np.float64]
    zeros_cancelled: NDArray[np.complex128]
    zeros_kept: NDArray[np.complex128]
    margin: float

    @property
    def preview(self) -> int:
        """Preview ``d + s`` in samples (``s = deg B_u``)."""
        return self.d + self.B_u.size - 1

    def filter(self) -> control.StateSpace:
        """The causal filter ``A B_u* / (B_a B_u(1)^2)`` applied to ``y_d[k + d + s]``.

        Returns
        -------
        control.StateSpace
            dt = T; its input is ``y_d`` advanced by ``preview`` samples.
        """
        import control

        num, den = self._filter_coefficients()
        ss = scipy.signal.tf2ss(*_z_to_positive(num, den))
        return control.ss(*ss, self.period)

    def to_control(self) -> control.StateSpace:
        """The filter as ``control.StateSpace`` (dt = T): the same as :meth:`filter`.

        Returns
        -------
        control.StateSpace
        """
        return self.filter()

    def _filter_coefficients(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        bu_star = self.B_u[::-1]
        bu1 = float(np.sum(self.B_u))
        num = np.convolve(self.A, bu_star) / bu1**2
        return num, self.B_a

    def command_response(self, freq_hz: ArrayLike) -> NDArray[np.complex128]:
        """``y / y_d`` of the nominal model with the preview: ``|B_u(e^{jw})|^2 / B_u(1)^2``.

        Parameters
        ----------
        freq_hz : array_like
            Frequencies (Hz).

        Returns
        -------
        ndarray, complex
            Real and non-negative at every frequency (zero phase), 1 at DC. Computed from
            the designed polynomials and the model (not from the formula), so that it
            tests the design.
        """
        f = as_vector("freq_hz", freq_hz)
        zi = np.exp(-2j * np.pi * f * self.period)  # z^-1 on the unit circle
        num, den = self._filter_coefficients()
        H = np.polyval(num[::-1], zi) / np.polyval(den[::-1], zi)
        Bfull = np.convolve(self.B_a, self.B_u)
        P = zi**self.d * np.polyval(Bfull[::-1], zi) / np.polyval(self.A[::-1], zi)
        return P * H * zi ** (-self.preview)

    def feedforward(
        self, y_desired: ArrayLike | Trajectory, frames: int | None = None
    ) -> ZPETCFeedforward:
        """Inputs for a desired output at the sampling instants ``k T``.

        Parameters
        ----------
        y_desired : array_like or Trajectory
            Samples ``y_d[k] = y_d(k T)``, k = 0..K-1 (at rest before the first, held
            after the last), or a trajectory object (sampled for ``frames`` periods).
        frames : int, optional
            Number of sampling periods (frames of the single-rate loop) from ``t = 0``
            when ``y_desired`` is a trajectory.

        Returns
        -------
        ZPETCFeedforward
            Starts ``preview`` samples before ``t = 0``.
        """
        T = self.period
        pv = self.preview
        if isinstance(y_desired, Trajectory):
            if frames is None:
                raise ValueError("frames must be an integer >= 1 for a trajectory; got None")
            frames = check_integer("frames", frames, minimum=1)
            yd = y_desired(np.arange(frames + pv) * T)
        else:
            yd = as_vector("y_desired", y_desired)
            if yd.size < 1:
                raise ValueError("y_desired must have at least one sample")
            yd = np.concatenate([yd, np.full(pv, yd[-1])])
        K = yd.size - pv  # outputs from t = 0 on
        # u0 at k = -pv .. K-1 needs y_d[k + pv]: y_d at 0 .. K-1+pv (rest at y_d[0] before)
        num, den = self._filter_coefficients()
        v = yd  # v[j] = y_d[j] drives u0[j - pv]
        # remove the rest value so that the filter starts from equilibrium, then add back
        # the input that holds y_d[0] (zero for a plant with an integrator)
        y_rest = yd[0]
        u_rest = _dc_input(self, y_rest)
        u0 = scipy.signal.lfilter(num, den, v - y_rest) + u_rest
        t = (np.arange(K + pv, dtype=np.float64) - pv) * T
        y_des = np.concatenate([np.full(pv, y_rest), yd[:K]])
        y0 = self._nominal_output(u0, u_rest, y_rest)
        return ZPETCFeedforward(
            t=readonly(t),
            u0=readonly(u0[:, None]),
            y0=readonly(y0),
            y_desired=readonly(y_des),
            preview=pv,
        )

    def _nominal_output(
        self, u0: NDArray[np.float64], u_rest: float, y_rest: float
    ) -> NDArray[np.float64]:
        L = lift(self.plant, FrameTiming.uniform(self.period, inputs=1))
        # at rest on y_rest under the rest input: z = A z + B u_rest, C z = y_rest
        M = np.vstack([np.eye(L.n_z) - L.frame_A, L.frame_C])
        rhs = np.concatenate([L.frame_B[:, 0] * u_rest, [y_rest]])
        z0 = np.linalg.lstsq(M, rhs, rcond=None)[0]
        zs, _ = propagate(L.frame_A, L.frame_B, z0, u0[:, None])
        return zs @ L.frame_C[0]

    def __repr__(self) -> str:
        return (
            f"ZeroPhaseController(period={self.period!r}, d={self.d}, "
            f"kept_zeros={fmt(self.zeros_kept)}, preview={self.preview})"
        )


def _dc_input(z: ZeroPhaseController, y: float) -> float:
    """Constant input that holds the output at ``y`` (0 if the plant has an integrator)."""
    a1 = float(np.sum(z.A))
    if abs(a1) < 1e-12 * np.sum(np.abs(z.A)) or y == 0.0:
        return 0.0
    b1 = float(np.sum(np.convolve(z.B_a, z.B_u)))
    return y * a1 / b1


def _z_to_positive(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Coefficients in ascending powers of z^-1 -> descending powers of z (same length)."""
    m = max(num.size, den.size)
    return np.pad(num, (0, m - num.size)), np.pad(den, (0, m - den.size))


def design_zpetc(plant: PlantLike, period: float, *, margin: float = 0.1) -> ZeroPhaseController:
    """Tomizuka's zero phase error tracking controller on the exact ZOH model.

    Parameters
    ----------
    plant : Plant or python-control system
        Continuous SISO plant; its input delay is included exactly (a fractional
        delay adds a zero: the HDD's delayed double integrator has one near -7.3).
    period : float
        Sampling period ``T`` (s): the ZPETC input changes once per sample.
    margin : float, optional
        Zeros with ``|z| >= 1 - margin`` (outside, on, or too close to the unit circle,
        where inverting them rings) are kept in ``B_u`` rather than cancelled.
        Default 0.1.

    Returns
    -------
    ZeroPhaseController

    Notes
    -----
    With ``P(z^-1) = z^-d B_a(z^-1) B_u(z^-1) / A(z^-1)``, the feedforward is
    ``u[k] = A(z^-1) B_u*(z^-1) / (B_a(z^-1) B_u(1)^2) y_d[k + d + s]``, where
    ``B_u*(z^-1) = z^-s B_u(z)`` reverses the coefficients of ``B_u`` (degree ``s``).
    The command response is ``B_u(z^-1) B_u(z) / B_u(1)^2``: real on the unit circle
    (zero phase) and 1 at DC; with no uncancelled zero it is exact inversion.

    Examples
    --------
    >>> from multirate import design_zpetc, hdd
    >>> z = design_zpetc(hdd.nominal_plant(), hdd.SAMPLING_PERIOD)
    >>> z.zeros_kept.real.round(2), z.preview
    (array([-7.29]), 2)
    """
    p = as_plant(plant).require_siso()
    T = check_scalar("period", period, positive=True, unit="s")
    mg = check_scalar("margin", margin, nonnegative=True)
    if mg >= 1:
        raise ValueError(f"margin must be in [0, 1); got {mg}")
    L = lift(p, FrameTiming.uniform(T, inputs=1))
    num, den = scipy.signal.ss2tf(L.frame_A, L.frame_B, L.frame_C, L.frame_D)
    num = np.trim_zeros(np.real_if_close(num[0]), "f")
    num = num[np.argmax(np.abs(num) > 1e-14 * np.max(np.abs(num))) :]
    zeros = np.roots(num) if num.size > 1 else np.zeros(0)
    poles = np.roots(den) if den.size > 1 else np.zeros(0)
    # cancel common pole-zero pairs of the (non-minimal) lifted realization
    zeros, poles = _cancel_common(zeros, poles)
    gain = num[0]
    d = poles.size - zeros.size
    if d < 1:
        raise ValueError("the sampled plant must be strictly proper (relative degree >= 1)")
    keep = np.abs(zeros) >= 1 - mg
    zu, za = zeros[keep], zeros[~keep]
    A = np.atleast_1d(np.real(np.poly(poles)))
    B_a = gain * np.atleast_1d(np.real(np.poly(za)))
    B_u = np.atleast_1d(np.real(np.poly(zu)))
    return ZeroPhaseController(
        plant=p,
        period=T,
        d=int(d),
        A=readonly(A),
        B_a=readonly(B_a),
        B_u=readonly(B_u),
        zeros_cancelled=readonly(za),
        zeros_kept=readonly(zu),
        margin=mg,
    )


def _cancel_common(
    zeros: NDArray[np.inexact[Any]], poles: NDArray[np.inexact[Any]], tol: float = 1e-7
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    zl, pl = list(zeros), list(poles)
    for zv in list(zl):
        for i, pv in enumerate(pl):
            if abs(zv - pv) <= tol * max(1.0, abs(pv)):
                zl.remove(zv)
                pl.pop(i)
                break
    return np.array(zl, dtype=complex), np.array(pl, dtype=complex)
