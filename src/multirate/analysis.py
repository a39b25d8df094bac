"""Analysis of simulations and loops: seek time, error and PES statistics, frequency responses.

All functions are pure; they take results of :func:`multirate.simulate` or a loop
description (true plant, timing, frame-rate feedback) and return named results.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_vector, check_integer, check_scalar, readonly
from .lifting import lift
from .loop import FrameLoop, closed_loop_matrix, frame_feedback
from .plant import as_plant
from .response import fine_offsets
from .simulation import SimulationResult
from .timing import FrameTiming, _ensure_timing

__all__ = [
    "ErrorStats",
    "LoopMargins",
    "LoopResponse",
    "PESStatistics",
    "SeekTime",
    "SteadyStateProfile",
    "loop_margins",
    "loop_response",
    "pes_statistics",
    "seek_time",
    "settling_time",
    "sinusoidal_steady_state",
    "tracking_error",
]


# --------------------------------------------------------------------- seek time
def settling_time(
    t: ArrayLike, remaining: ArrayLike, tolerance: float, *, start: float = 0.0
) -> NDArray[np.float64]:
    """Time from ``start`` until ``|remaining| < tolerance`` for good.

    Parameters
    ----------
    t : array_like, shape (P,)
        Increasing instants (s).
    remaining : array_like, shape (..., P)
        Remaining distance (target minus position); leading dimensions are runs.
    tolerance : float
        Band half-width (same unit as ``remaining``).
    start : float, optional
        Start of the manoeuvre (s).

    Returns
    -------
    ndarray, shape (...)
        The first instant of the record from which every later value (from ``start``
        on) is inside the band, minus ``start``; ``nan`` where the last value is
        still outside (not settled within the record).

    Examples
    --------
    >>> import numpy as np
    >>> from multirate.analysis import settling_time
    >>> t = np.arange(6.0)
    >>> settling_time(t, [1.0, 0.5, 0.05, 0.2, 0.01, 0.0], 0.1).item()
    4.0
    """
    tt = as_vector("t", t)
    rem = np.asarray(remaining, dtype=float)
    if rem.shape[-1:] != tt.shape:
        raise ValueError(f"remaining must end with the length of t, {tt.size}; got {rem.shape}")
    tol = check_scalar("tolerance", tolerance, positive=True)
    keep = tt >= start
    tk, rk = tt[keep], rem[..., keep]
    outside = np.abs(rk) >= tol
    # index of the last violation; settled from the next instant on
    rev = outside[..., ::-1]
    any_out = rev.any(axis=-1)
    last = tk.size - 1 - np.argmax(rev, axis=-1)
    nxt = np.where(any_out, last + 1, 0)
    settled = nxt < tk.size
    idx = np.minimum(nxt, tk.size - 1)
    return np.where(settled, tk[idx] - start, np.nan)


@dataclass(frozen=True)
class SeekTime:
    """Seek time (NOTES.md): on the continuous response and on the sampled output.

    Attributes
    ----------
    fine_s, sampled_s : float or ndarray
        Seconds from the start of the seek (per run for a batch; ``nan`` if not
        settled within the simulation).
    period_s : float
        Sampling period ``T_s`` used for the ``*_periods`` values.
    """

    fine_s: Any
    sampled_s: Any
    period_s: float

    @property
    def fine_periods(self) -> Any:
        """Fine-grid seek time in units of ``T_s``."""
        return self.fine_s / self.period_s

    @property
    def sampled_periods(self) -> Any:
        """Sampled seek time in units of ``T_s``."""
        return self.sampled_s / self.period_s


def seek_time(
    result: SimulationResult,
    target: float,
    *,
    tolerance: float,
    period: float,
    start: float = 0.0,
) -> SeekTime:
    """Seek time of a simulated seek: until ``|target - (y - d_y)| < tolerance`` for good.

    Parameters
    ----------
    result : SimulationResult
        Needs a fine grid for ``fine_s`` (``nan`` otherwise).
    target : float
        Destination relative to the track (e.g. 1 trk).
    tolerance : float
        Band (e.g. 0.4 um in tracks, ``0.4 / 3.608``), for the remaining distance
        and the overshoot alike.
    period : float
        Sampling period ``T_s`` (s) for the ``*_periods`` values.
    start : float, optional
        Start of the seek (s).

    Notes
    -----
    On the fine grid the resolution is the fine spacing, on the samples it is
    ``T_s``: the sampled seek time is the first sample from which the drive sees
    the head inside the band for good.
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult; got {type(result).__name__}")
    T = check_scalar("period", period, positive=True, unit="s")
    tgt = check_scalar("target", target)
    sampled = settling_time(result.t, tgt - result.pe, tolerance, start=start)
    if result.t_fine.size:
        fine = settling_time(result.t_fine, tgt - result.pe_fine, tolerance, start=start)
    else:
        fine = np.full(sampled.shape, np.nan)
    as_out = (lambda a: float(a)) if np.ndim(sampled) == 0 else (lambda a: readonly(a))
    return SeekTime(as_out(fine), as_out(sampled), T)


# ---------------------------------------------------------------- error statistics
@dataclass(frozen=True)
class ErrorStats:
    """Max and RMS of the tracking error at the samples and on the fine grid."""

    max_sampled: Any
    rms_sampled: Any
    max_fine: Any
    rms_fine: Any


def tracking_error(
    result: SimulationResult, *, start: float | None = None, stop: float | None = None
) -> ErrorStats:
    """Statistics of ``e = y* - (y - d_y)`` over ``[start, stop]`` (s), per run."""
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result must be a SimulationResult; got {type(result).__name__}")
    lo = -np.inf if start is None else start
    hi = np.inf if stop is None else stop

    def stats(t: NDArray[np.float64], e: NDArray[np.float64]) -> tuple[Any, Any]:
        sel = (t >= lo) & (t <= hi)
        if not sel.any():
            nan = np.full(e.shape[:-1], np.nan)
            return nan, nan
        es = e[..., sel]
        return np.max(np.abs(es), axis=-1), np.sqrt(np.mean(es**2, axis=-1))

    ms, rs = stats(result.t, result.e)
    mf, rf = stats(result.t_fine, result.e_fine)
    return ErrorStats(ms, rs, mf, rf)


@dataclass(frozen=True)
class PESStatistics:
    """Track-following scores (the NSS HDD benchmark's definitions).

    Attributes
    ----------
    rro_pp : float or ndarray
        Peak-to-peak of the repeatable part (per-sector mean over revolutions).
    nrro_3sigma : float or ndarray
        ``3 sqrt(mean over sectors of the per-sector variance)`` of the rest.
    rpe : ndarray, shape (..., sectors)
        The repeatable position error per sector.
    """

    rro_pp: Any
    nrro_3sigma: Any
    rpe: NDArray[np.float64]


def pes_statistics(
    pes: ArrayLike, samples_per_revolution: int, *, discard: int = 0
) -> PESStatistics:
    """RRO peak-to-peak and NRRO 3-sigma of a position error signal.

    Parameters
    ----------
    pes : array_like, shape (..., P)
        PES at the servo samples; leading dimensions are runs.
    samples_per_revolution : int
        Servo sectors per revolution.
    discard : int, optional
        Initial samples to drop (transient).

    Examples
    --------
    >>> import numpy as np
    >>> from multirate.analysis import pes_statistics
    >>> k = np.arange(400)
    >>> s = pes_statistics(np.sin(2 * np.pi * k / 100), 100)
    >>> round(float(s.rro_pp), 6), round(float(s.nrro_3sigma), 6)
    (2.0, 0.0)
    """
    x = np.asarray(pes, dtype=float)
    spr = check_integer("samples_per_revolution", samples_per_revolution, minimum=2)
    d = check_integer("discard", discard, minimum=0)
    x = x[..., d:]
    revs = x.shape[-1] // spr
    if revs < 2:
        raise ValueError(
            f"pes needs at least 2 whole revolutions of {spr} samples after discarding {d}; "
            f"got {x.shape[-1]} samples"
        )
    x = x[..., : revs * spr].reshape(*x.shape[:-1], revs, spr)
    rpe = x.mean(axis=-2)
    var = x.var(axis=-2, ddof=1)
    rro = rpe.max(axis=-1) - rpe.min(axis=-1)
    nrro = 3.0 * np.sqrt(var.mean(axis=-1))
    return PESStatistics(rro, nrro, readonly(rpe))


# ------------------------------------------------------------ loop frequency domain
def _loop(plant: Any, timing: FrameTiming, feedback: Any) -> tuple[Any, Any, Any, Any]:
    t_ = _ensure_timing(timing)
    L = lift(as_plant(plant), t_)
    K, S = frame_feedback(feedback, t_.period, t_.N)
    return L, K, S, t_


def _runout_loop(L: Any, K: Any, S: NDArray[np.float64]) -> tuple[Any, Any, Any]:
    """Frame-rate closed loop driven by runout ``d``: ``w[i+1] = A_cl w + b d``.

    The measurement is ``y - d``; ``pe = H_w w - d`` is the position error.
    """
    loop = FrameLoop(L.frame_A, L.frame_B, L.frame_C[0], K, S)
    H_w = np.concatenate([loop.H, np.zeros(K.order)])
    return loop.matrix(), -loop.measurement_gain(), H_w


@dataclass(frozen=True)
class LoopResponse:
    """Frequency responses of a frame-rate loop at the plant output (Fig. 11a).

    ``open_loop`` is ``L = -P[z] C2[z]`` (standard negative-feedback sign), the
    sensitivity ``S = (1 - P C2)^{-1} = 1 / (1 + L)`` (the paper's ``S[z]``: from
    runout to position error) and ``T = 1 - S``, each at ``z = exp(j 2 pi f T_f)``.
    ``S`` is computed from the closed-loop realization, so it is accurate at the
    internal-model frequencies (``L`` is infinite there).
    """

    freq_hz: NDArray[np.float64]
    open_loop: NDArray[np.complex128]
    sensitivity: NDArray[np.complex128]
    complementary: NDArray[np.complex128]


def loop_response(
    plant: Any, timing: FrameTiming, feedback: Any, freq_hz: ArrayLike
) -> LoopResponse:
    """S and T at the plant output of a multirate loop, at the frame rate.

    Parameters
    ----------
    plant : Plant or python-control system
        Continuous plant (with delay) seen by the loop.
    timing : FrameTiming
        Input instants ``mu``.
    feedback : frame-rate controller
        One input (measured output), 1 or N outputs, paper sign (``u = C2 y``).
    freq_hz : array_like
        Frequencies (Hz) up to the Nyquist frequency ``1 / (2 T_f)``.
    """
    L, K, S, t_ = _loop(plant, timing, feedback)
    f = as_vector("freq_hz", freq_hz)
    from .systems import DiscreteSystem

    P = DiscreteSystem(L.frame_A, L.frame_B, L.frame_C, L.frame_D, t_.period).frequency_response(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        loop = -np.einsum("fij,jk,fkl->f", P, S, K.frequency_response(f))
    # S from the closed-loop realization: finite and exact at the internal-model
    # frequencies, where L itself is infinite
    A_cl, b, H_w = _runout_loop(L, K, S)
    zs = np.exp(2j * np.pi * f * t_.period)
    eye = np.eye(A_cl.shape[0])
    sens = np.array([1.0 - H_w @ np.linalg.solve(z * eye - A_cl, b) for z in zs])
    return LoopResponse(readonly(f), readonly(loop), readonly(sens), readonly(1.0 - sens))


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of the frame-rate loop ``L = -P C2``.

    Attributes
    ----------
    crossover_hz : float
        Gain (0 dB) crossover frequency.
    phase_margin_deg : float
    gain_margin_db : float
        How much the loop gain may grow: the smallest ``-20 log10 |L|`` at a -180 deg
        crossing where ``|L| < 1`` (``inf`` if there is none). The gain-reduction
        margins of conditionally stable loops (type 2 and higher, such as a double
        integrator with integral action) are not reported.
    phase_crossover_hz : float
    stable : bool
        All closed-loop frame-rate poles strictly inside the unit circle.
    spectral_radius : float
        Largest closed-loop pole magnitude.
    """

    crossover_hz: float
    phase_margin_deg: float
    gain_margin_db: float
    phase_crossover_hz: float
    stable: bool
    spectral_radius: float


def loop_margins(plant: Any, timing: FrameTiming, feedback: Any) -> LoopMargins:
    """Crossover, phase and gain margins and closed-loop stability of a multirate loop.

    Evaluated on the exact SISO frame-rate loop ``L = -P[z] S C2[z]`` (delay
    included), up to the Nyquist frequency ``1 / (2 T_f)``.

    Notes
    -----
    Crossings are bracketed on a dense logarithmic grid (4000 points) and refined
    with Brent's method on the exact frequency response. (python-control's default
    polynomial method is unreliable on the lifted realization, whose inputs in
    flight add poles at z = 0; its ``method="frd"`` agrees with this to 1e-9.) With several gain
    crossovers the one with the smallest phase margin is reported; with several
    phase crossovers the smallest gain margin.
    """
    from scipy.optimize import brentq

    L, K, S, t_ = _loop(plant, timing, feedback)
    from .systems import DiscreteSystem

    P = DiscreteSystem(L.frame_A, L.frame_B, L.frame_C, L.frame_D, t_.period)

    def loop(f: NDArray[np.float64]) -> NDArray[np.complex128]:
        return -np.einsum("fij,jk,fkl->f", P.frequency_response(f), S, K.frequency_response(f))

    nyq = 0.5 / t_.period
    grid = np.geomspace(nyq * 1e-5, nyq, 4000)
    Lg = loop(grid)
    mag = np.abs(Lg) - 1.0
    crossings = []
    for k in np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:])):
        fc = brentq(lambda x: abs(loop(np.array([x]))[0]) - 1.0, grid[k], grid[k + 1], xtol=1e-12)
        crossings.append((float(np.degrees(np.angle(-loop(np.array([fc]))[0]))), fc))
    im = Lg.imag
    phase_cross = []
    for k in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])):
        if Lg.real[k] >= 0 and Lg.real[k + 1] >= 0:
            continue
        fp = brentq(lambda x: loop(np.array([x]))[0].imag, grid[k], grid[k + 1], xtol=1e-12)
        val = loop(np.array([fp]))[0]
        if val.real < 0 and abs(val) < 1.0:  # room for the loop gain to grow
            phase_cross.append((float(-20 * np.log10(abs(val))), fp))
    pm, fc = min(crossings) if crossings else (float("inf"), float("nan"))
    gm, fp = min(phase_cross) if phase_cross else (float("inf"), float("nan"))
    A_cl = closed_loop_matrix(L.frame_A, L.frame_B, L.frame_C[0], K, S)
    rho = float(np.max(np.abs(np.linalg.eigvals(A_cl))))
    return LoopMargins(
        crossover_hz=fc,
        phase_margin_deg=pm,
        gain_margin_db=gm,
        phase_crossover_hz=fp,
        stable=bool(rho < 1.0),
        spectral_radius=rho,
    )


@dataclass(frozen=True)
class SteadyStateProfile:
    """Exact steady-state response to a sinusoidal runout, across one frame.

    In steady state the head position relative to the track at ``i T_f + s`` is
    ``Im(P(s) e^{j w i T_f})`` for a runout ``a sin(w t)``; ``amplitude`` is ``|P(s)|``,
    the envelope of the inter-sample error at offset ``s`` over all frames.

    Attributes
    ----------
    offsets : ndarray, shape (K,)
        Offsets ``s`` (s) from the frame (sampling) instant, covering ``[0, T_f)``.
    phasor : ndarray, shape (K,)
        ``P(s)``: the steady state is ``Im(P(s) e^{j w i T_f})`` at ``i T_f + s``.
    amplitude : ndarray, shape (K,)
        ``|P(s)|``, same unit as the runout.
    sampled_amplitude : float
        ``|P(0)|``: what the drive's own samples show.
    freq_hz : float
    """

    offsets: NDArray[np.float64]
    phasor: NDArray[np.complex128]
    amplitude: NDArray[np.float64]
    sampled_amplitude: float
    freq_hz: float


def sinusoidal_steady_state(
    plant: Any,
    timing: FrameTiming,
    feedback: Any,
    *,
    freq_hz: float,
    amplitude: float = 1.0,
    fine: int = 20,
    offsets: ArrayLike | None = None,
) -> SteadyStateProfile:
    """Exact steady-state inter-sample error of a loop under sinusoidal runout.

    Parameters
    ----------
    plant, timing, feedback
        As for :func:`loop_response`.
    freq_hz : float
        Runout frequency (Hz), e.g. 120 Hz RRO.
    amplitude : float, optional
        Runout amplitude ``a`` (e.g. 1 trk).
    fine : int, optional
        Points per input interval when ``offsets`` is not given.
    offsets : array_like, optional
        Offsets (s) in ``[0, T_f + tau]`` from the sampling instant.

    Notes
    -----
    Solved in the frequency domain, with no simulation: the frame-rate closed loop
    ``w[i+1] = A_cl w[i] + b d[i]`` has the steady state ``W = (e^{j w T} I - A_cl)^{-1} b a``,
    and the state at ``i T_f + s`` follows from the exact state map of the lifted
    plant. The loop must be stable.
    """
    L, K, S, t_ = _loop(plant, timing, feedback)
    T = t_.period
    f = check_scalar("freq_hz", freq_hz, positive=True, unit="Hz")
    a = check_scalar("amplitude", amplitude)
    s = fine_offsets(L, fine) if offsets is None else as_vector("offsets", offsets)
    H = L.frame_C[0]
    A_cl, b, _ = _runout_loop(L, K, S)
    if np.max(np.abs(np.linalg.eigvals(A_cl))) >= 1.0:
        raise ValueError("the loop is not stable: a steady state does not exist")
    n_z, q = L.n_z, K.order
    SD, SC = S @ K.D, S @ K.C
    z1 = np.exp(1j * 2 * np.pi * f * T)
    W = np.linalg.solve(z1 * np.eye(n_z + q) - A_cl, b * a)
    Z, Q = W[:n_z], W[n_z:]
    U = SD[:, 0] * (H @ Z - a) + SC @ Q
    psi = L.state_map(s)  # (K, n, n_z + N)
    X = psi @ np.concatenate([Z, U])  # (K, n)
    pe = X @ L.plant.C[0] - a * np.exp(1j * 2 * np.pi * f * s)
    amp = np.abs(pe)
    sampled = float(np.abs(H @ Z - a))
    return SteadyStateProfile(readonly(s), readonly(pe), readonly(amp), sampled, f)
