"""Exact hybrid simulation of a continuous plant under a multirate digital controller.

The loops of the paper's Figs. 1, 6 and 10: a continuous true plant (with its own
delay, resonances and gain error), an offline feedforward ``(u0, y0)``, a frame-rate
feedback controller, input and output disturbances, measurement noise, and an
actuator with optional saturation and DAC quantization.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_vector, check_integer, check_scalar, fmt
from .discretize import held_input_gains
from .disturbance import DisturbanceModel, augment
from .lifting import LiftedPlant, lift
from .loop import FrameLoop, frame_feedback, runs_first, runs_last
from .plant import Plant, as_plant
from .response import fine_offsets
from .signals import Signal
from .timing import FrameTiming, _ensure_timing
from .trajectory import Trajectory

__all__ = [
    "Actuator",
    "Disturbances",
    "Feedforward",
    "SimulationResult",
    "simulate",
]

SignalLike = Signal | Callable[[NDArray[np.float64]], ArrayLike]

# From this many numbers per frame (runs x frame-vector length) on, the fine grid is one
# product per frame for all runs, written in place; below it, the frame vectors are first
# put runs-first and all frames of all runs are one product.
_WIDE = 1024


@dataclass(frozen=True, eq=False)
class Feedforward:
    """A feedforward to replay: frame instants ``t``, inputs ``u0``, nominal output ``y0``.

    Any object with these three attributes (e.g. :class:`multirate.PTCFeedforward`)
    is accepted by :func:`simulate`.

    Attributes
    ----------
    t : array_like, shape (F,)
        Frame instants (s), spaced by the frame period.
    u0 : array_like, shape (F, N) or (R, F, N)
    y0 : array_like, shape (F,) or (R, F)
        The output the feedback compares the measurement with.
    """

    t: NDArray[np.float64]
    u0: NDArray[np.float64]
    y0: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Disturbances:
    """Exogenous signals of the loop (Fig. 10).

    Parameters
    ----------
    input : Signal or array_like, optional
        ``d_u``: the plant input is ``u(t - tau) - d_u(t)`` (eq. 19; the disturbance is
        not delayed). A :class:`multirate.signals.Signal` is simulated exactly by
        appending its generator to the plant state. An array of shape (F, N) or
        (R, F, N) is held on the input intervals ``[mu_{j-1}, mu_j)`` of each frame
        (e.g. sampled force noise), also exact.
    output : Signal or callable, optional
        ``d_y(t)``: track runout. The head position relative to the track is
        ``y - d_y``; it is what the sensor measures. Evaluated exactly at every
        sample and fine-grid instant; a callable must accept an array of times.
    noise_std : float, optional
        Standard deviation of white measurement noise added at the samples
        (seeded by ``seed`` of :func:`simulate`).
    noise : array_like, optional
        Explicit noise samples, shape (F,) or (R, F); overrides ``noise_std``.
    """

    input: Signal | ArrayLike | None = None
    output: SignalLike | None = None
    noise_std: float = 0.0
    noise: ArrayLike | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "noise_std", check_scalar("noise_std", self.noise_std, nonnegative=True)
        )
        if self.output is not None and not callable(self.output):
            raise TypeError(
                "output disturbance must be a multirate Signal or a callable d_y(t); got "
                f"{type(self.output).__name__}"
            )


@dataclass(frozen=True, eq=False)
class Actuator:
    """Actuator nonlinearities applied to the commanded input before the plant.

    Parameters
    ----------
    limit : float, optional
        Saturation ``|u| <= limit``.
    step : float, optional
        DAC quantization step: ``u -> step * round(u / step)``.
    """

    limit: float | None = None
    step: float | None = None

    def __post_init__(self) -> None:
        if self.limit is not None:
            object.__setattr__(self, "limit", check_scalar("limit", self.limit, positive=True))
        if self.step is not None:
            object.__setattr__(self, "step", check_scalar("step", self.step, positive=True))

    @property
    def is_linear(self) -> bool:
        """True when neither saturation nor quantization is set."""
        return self.limit is None and self.step is None

    def apply(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The input the plant actually receives."""
        if self.step is not None:
            u = self.step * np.round(u / self.step)
        if self.limit is not None:
            u = np.clip(u, -self.limit, self.limit)
        return u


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
    _dy_fine: NDArray[np.float64] = field(repr=False, default=None)  # type: ignore[assignment]
    _ref_fine: NDArray[np.float64] = field(repr=False, default=None)  # type: ignore[assignment]
    _fine_vectors: NDArray[np.float64] = field(repr=False, default=None)  # type: ignore[assignment]
    _fine_map: NDArray[np.float64] = field(repr=False, default=None)  # type: ignore[assignment]

    @cached_property
    def pe_fine(self) -> NDArray[np.float64]:
        """``y - d_y`` on the fine grid, shape (..., P)."""
        if self._dy_fine is None:
            return self.y_fine
        return _frozen(self.y_fine - self._dy_fine)

    @cached_property
    def e_fine(self) -> NDArray[np.float64]:
        """Tracking error ``y* - (y - d_y)`` on the fine grid, shape (..., P)."""
        ref = 0.0 if self._ref_fine is None else self._ref_fine
        return _frozen(ref - self.pe_fine)

    @cached_property
    def x_fine(self) -> NDArray[np.float64]:
        """Plant state on the fine grid, shape (..., P, n)."""
        v, fmap = self._fine_vectors, self._fine_map
        n = self.x.shape[-1]
        batch = self.y.shape[:-1]
        if v is None:
            return _frozen(np.zeros((*batch, 0, n)))
        return _frozen((v @ fmap).reshape(*batch, self.t_fine.size, n))

    @property
    def runs(self) -> int | None:
        """Number of runs, or None for a single run."""
        return None if self.y.ndim == 1 else int(self.y.shape[0])


def _plants(plant: Any) -> tuple[list[Plant], bool]:
    if isinstance(plant, Sequence) and not isinstance(plant, str):
        plants = [as_plant(p, f"plant[{i}]") for i, p in enumerate(plant)]
        if not plants:
            raise ValueError("plant must not be an empty sequence")
        batched = True
    else:
        plants = [as_plant(plant)]
        batched = False
    first = plants[0]
    for i, p in enumerate(plants):
        p.require_siso(f"plant[{i}]" if batched else "plant")
        if p.order != first.order or p.delay != first.delay:
            raise ValueError(
                "all plants of a batch must have the same order and delay (they share the "
                f"frame-rate state layout); plant[0] has order {first.order}, delay "
                f"{first.delay:g} s, plant[{i}] has order {p.order}, delay {p.delay:g} s"
            )
    return plants, batched


def _augment(plant: Plant, signal: Signal | None) -> Plant:
    """Append the input-disturbance generator to the plant state (eq. 22, ``u - d``)."""
    if signal is None or signal.order == 0:
        return plant
    Ad, cd, _ = signal.generator()
    return augment(plant, DisturbanceModel(Ad, cd))


def _runs_of(name: str, arr: NDArray[np.float64], single_ndim: int) -> int | None:
    if arr.ndim == single_ndim:
        return None
    if arr.ndim == single_ndim + 1:
        return int(arr.shape[0])
    raise ValueError(
        f"{name} has {arr.ndim} dimensions; expected {single_ndim} or {single_ndim + 1}"
    )


def simulate(
    plant: Any,
    timing: FrameTiming,
    *,
    frames: int | None = None,
    feedforward: Any = None,
    feedback: Any = None,
    reference: Trajectory | Callable[[NDArray[np.float64]], ArrayLike] | None = None,
    disturbances: Disturbances | None = None,
    actuator: Actuator | None = None,
    fine: int | ArrayLike | None = 10,
    runs: int | None = None,
    seed: int | np.random.Generator | None = None,
    x0: ArrayLike | None = None,
    feedback_state0: ArrayLike | None = None,
) -> SimulationResult:
    """Simulate the sampled-data loop exactly, for one run or a batch of runs.

    Parameters
    ----------
    plant : Plant, python-control system, or sequence of them
        The continuous *true* plant (its own delay). A sequence gives one run per
        plant (perturbed plants for a Monte Carlo); they must share order and delay.
    timing : FrameTiming
        Frame period and input instants ``mu`` (``nu`` is not used here).
    frames : int, optional
        Number of frames, from ``t = 0``. Taken from ``feedforward`` when given.
    feedforward : object with ``t``, ``u0``, ``y0``, optional
        E.g. :class:`multirate.PTCFeedforward` or :class:`Feedforward`. ``u0`` may
        carry a leading run dimension.
    feedback : DiscreteSystem or python-control system, optional
        Frame-rate controller at dt = T_f with one input and 1 or N outputs, in the
        paper's sign convention (eq. 12): ``u[i] = u0[i] + C2(y_meas[i] - y0[i])``.
        A conventional negative-feedback controller ``C`` enters as ``-C``. A
        one-output controller is single-rate: its output is held over the frame.
        Its direct feedthrough acts within the frame (the computation delay belongs
        in the plant's delay).
    reference : Trajectory or callable, optional
        ``y*(t)`` for the error signals ``e`` and ``e_fine``.
    disturbances : Disturbances, optional
    actuator : Actuator, optional
    fine : int, array_like or None, optional
        Points per input interval on the fine grid (default 10), or explicit offsets
        (s) in ``[0, T_f)`` from every frame instant (e.g. ``(tau + nu_k T_f) mod T_f``
        for the evaluation instants); ``None`` keeps only frame-rate signals (bounded
        memory for long runs).
    runs : int, optional
        Number of runs when only the noise differs between them.
    seed : int or numpy.random.Generator, optional
        Seed of the measurement noise.
    x0 : array_like, shape (n,) or (R, n), optional
        True plant state at the first frame instant (default: at rest); no inputs
        are in flight then.
    feedback_state0 : array_like, shape (q,) or (R, q), optional
        Initial state of the feedback controller (default zero), e.g. the initial
        value compensation of a mode switch (:func:`multirate.design_settling_control`).

    Returns
    -------
    SimulationResult

    Notes
    -----
    The plant is propagated with its exact lifted model (:func:`multirate.lift`,
    block matrix exponentials computed once per plant); the fine-grid signals are
    matrix products with precomputed exact state maps, vectorized over frames and
    runs. Without actuator nonlinearity the closed loop is one linear recursion,
    run in chunks (see :func:`multirate.response.recurse`); with saturation or
    quantization it is stepped frame by frame, still vectorized over runs.

    Examples
    --------
    A nominal perfect-tracking seek of the paper's HDD, without feedback:

    >>> import numpy as np
    >>> from multirate import design_ptc, hdd, seek_trajectory, simulate
    >>> ptc = design_ptc(hdd.nominal_plant(), hdd.timing())
    >>> traj = seek_trajectory(1.0, 2800.0)
    >>> ff = ptc.feedforward(traj, 10)
    >>> sim = simulate(hdd.nominal_plant(), hdd.timing(), feedforward=ff, reference=traj)
    >>> sim.y.shape, sim.u.shape, sim.y_fine.shape
    ((11,), (11, 4), (440,))
    >>> bool(np.max(np.abs(sim.e_fine)) < 2e-3)   # inter-sample error, tracks
    True
    """
    t_ = _ensure_timing(timing)
    T, N = t_.period, t_.N
    dist = disturbances if disturbances is not None else Disturbances()
    if not isinstance(dist, Disturbances):
        raise TypeError(f"disturbances must be a multirate Disturbances; got {type(dist).__name__}")
    act = actuator if actuator is not None else Actuator()
    if not isinstance(act, Actuator):
        raise TypeError(f"actuator must be a multirate Actuator; got {type(act).__name__}")
    plants, plant_batched = _plants(plant)
    n = plants[0].order
    run_counts: dict[str, int] = {}
    if plant_batched:
        run_counts["plant"] = len(plants)

    # ---------------------------------------------------------- feedforward
    if feedforward is not None:
        try:
            t_ff = np.asarray(feedforward.t, dtype=float).reshape(-1)
            U0 = np.asarray(feedforward.u0, dtype=float)
            Y0 = np.asarray(feedforward.y0, dtype=float)
        except AttributeError:
            raise TypeError(
                "feedforward must have attributes t, u0 and y0 (e.g. a PTCFeedforward); got "
                f"{type(feedforward).__name__}"
            ) from None
        F = t_ff.size
        if frames is not None and check_integer("frames", frames, minimum=1) != F:
            raise ValueError(f"frames = {frames} does not match the feedforward's {F} frames")
        if F < 1:
            raise ValueError("feedforward has no frames")
        if F > 1 and not np.allclose(np.diff(t_ff), T, rtol=1e-9, atol=0):
            raise ValueError(
                f"feedforward frames must be spaced by the frame period {T:.6g} s; got spacing "
                f"{fmt(np.unique(np.round(np.diff(t_ff), 15)))} s"
            )
        if U0.shape[-2:] != (F, N):
            raise ValueError(
                f"feedforward u0 must have shape ({F}, N) with N = {N} (timing.N), or "
                f"(runs, {F}, {N}); got {U0.shape}"
            )
        if Y0.shape[-1:] != (F,):
            raise ValueError(
                f"feedforward y0 must have shape ({F},) or (runs, {F}); got {Y0.shape}"
            )
        r = _runs_of("feedforward u0", U0, 2)
        if r is not None:
            run_counts["feedforward u0"] = r
        r = _runs_of("feedforward y0", Y0, 1)
        if r is not None:
            run_counts["feedforward y0"] = r
        t0 = float(t_ff[0])
    else:
        if frames is None:
            raise ValueError("frames is required when no feedforward is given")
        F = check_integer("frames", frames, minimum=1)
        t0 = 0.0
        U0 = np.zeros((F, N))
        Y0 = np.zeros(F)
    for name, arr in (("feedforward u0", U0), ("feedforward y0", Y0)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must contain only finite numbers; got NaN or inf")
    t = t0 + T * np.arange(F)

    # ---------------------------------------------------------- disturbances
    d_in = dist.input
    held = None
    gen: Signal | None = None
    if isinstance(d_in, Signal):
        gen = d_in
    elif d_in is not None:
        held = np.asarray(d_in, dtype=float)
        if held.shape[-2:] != (F, N) or not np.all(np.isfinite(held)):
            raise ValueError(
                f"input disturbance array must be finite with shape ({F}, {N}) or (runs, {F}, "
                f"{N}); got shape {held.shape}"
            )
        r = _runs_of("input disturbance", held, 2)
        if r is not None:
            run_counts["input disturbance"] = r
    if dist.noise is not None:
        noise = np.asarray(dist.noise, dtype=float)
        if noise.shape[-1:] != (F,) or not np.all(np.isfinite(noise)):
            raise ValueError(
                f"noise must be finite with shape ({F},) or (runs, {F}); got shape {noise.shape}"
            )
        r = _runs_of("noise", noise, 1)
        if r is not None:
            run_counts["noise"] = r
    else:
        noise = None
    if runs is not None:
        run_counts["runs"] = check_integer("runs", runs, minimum=1)
    counts = set(run_counts.values())
    if len(counts) > 1:
        raise ValueError(f"inconsistent numbers of runs: {run_counts}")
    R = counts.pop() if counts else None
    batch = () if R is None else (R,)
    if noise is None and dist.noise_std > 0:
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        noise = dist.noise_std * rng.standard_normal((*batch, F))

    # ---------------------------------------------------------- plant models
    if np.any(plants[0].D):
        raise ValueError(
            "simulate needs a strictly proper plant (D = 0): servo plants have no direct "
            f"feedthrough; got D = {fmt(plants[0].D)}"
        )
    lifted = [lift(_augment(p, gen), t_) for p in plants]
    L0 = lifted[0]
    n_z = L0.n_z

    def per_plant(fn: Callable[[LiftedPlant], NDArray[np.float64]]) -> NDArray[np.float64]:
        return _per_plant(lifted, fn)

    Phi = per_plant(lambda L: L.frame_A)
    Gam = per_plant(lambda L: L.frame_B)
    H = per_plant(lambda L: L.frame_C[0])
    mu = t_.mu
    if held is not None:
        Gd = per_plant(
            lambda L: held_input_gains(L.plant.A, -L.plant.B, mu[:-1] * T, mu[1:] * T, [[0.0, T]])[
                0
            ]
        )
        Gd_full = np.zeros((*Gd.shape[:-2], n_z, N))
        Gd_full[..., : Gd.shape[-2], :] = Gd
    z0 = np.zeros((*batch, n_z))
    if x0 is not None:
        X0 = np.asarray(x0, dtype=float)
        if X0.shape[-1:] != (n,) or not np.all(np.isfinite(X0)):
            raise ValueError(f"x0 must be finite with shape ({n},) or (runs, {n}); got {X0.shape}")
        z0[..., :n] = X0
    if gen is not None:
        z0[..., n : n + gen.order] = gen.state(t0)

    # ---------------------------------------------------------- controller
    K, S = frame_feedback(feedback, T, N)
    q = K.order
    q0 = np.zeros((*batch, q))
    if feedback_state0 is not None:
        Q0 = np.asarray(feedback_state0, dtype=float)
        if Q0.shape[-1:] != (q,) or not np.all(np.isfinite(Q0)):
            raise ValueError(
                f"feedback_state0 must be finite with shape ({q},) or (runs, {q}) for a "
                f"controller of order {q}; got shape {Q0.shape}"
            )
        q0 = np.broadcast_to(Q0, (*batch, q)).copy()

    # ---------------------------------------------------------- exogenous per frame
    dy = np.zeros(F) if dist.output is None else _eval_signal(dist.output, t, "output disturbance")
    # controller input m[i] = H z[i] + m_bar[i]; u[i] = U0[i] + S (C_K q[i] + D_K m[i])
    m_bar = -dy - Y0 if noise is None else noise - dy - Y0  # (..., F)
    dU = None if held is None else np.broadcast_to(held, (*batch, F, N))

    loop = FrameLoop(Phi, Gam, H, K, S, None if dU is None else Gd_full)
    if act.is_linear:
        V_last, y_last = loop.run_linear(U0, m_bar, dU, z0, q0, batch)
    else:
        V_last, y_last = loop.run_stepwise(U0, m_bar, dU, z0, q0, batch, act.apply)
    V, y = runs_first(V_last, batch), runs_first(y_last, batch)  # views, runs first
    zs, U = V[..., :n_z], V[..., n_z:]

    y_meas = y - dy + (0.0 if noise is None else noise)
    y_ref = np.zeros(F) if reference is None else _eval_signal(reference, t, "reference")
    pe = y - dy
    e = y_ref - pe

    # ---------------------------------------------------------- fine grid
    fine_vectors = fine_map = dy_fine = ref_fine = None
    if fine is None:
        t_fine = np.zeros(0)
        y_fine = np.zeros((*batch, 0))
    else:
        s = _fine_grid(L0, fine)
        fine_vectors, fine_map, y_fine = _fine_outputs(lifted, s, n, V_last, dU, batch)
        t_fine = (t[:, None] + s[None, :]).reshape(-1)
        if dist.output is not None:
            dy_fine = _frozen(_eval_signal(dist.output, t_fine, "output"))
        if reference is not None:
            ref_fine = _frozen(_eval_signal(reference, t_fine, "reference"))

    return SimulationResult(
        t=_frozen(t),
        y=_frozen(y),
        y_meas=_frozen(y_meas),
        pe=_frozen(pe),
        e=_frozen(e),
        u=_frozen(U),
        t_u=_frozen(t[:, None] + mu[None, :-1] * T),
        x=_frozen(zs[..., :n]),
        t_fine=_frozen(t_fine),
        y_fine=_frozen(y_fine),
        _dy_fine=dy_fine,
        _ref_fine=ref_fine,
        _fine_vectors=fine_vectors,
        _fine_map=fine_map,
    )


def _per_plant(
    lifted: list[LiftedPlant], fn: Callable[[LiftedPlant], NDArray[np.float64]]
) -> NDArray[np.float64]:
    """``fn`` of the one lifted plant, or stacked over the plants of a batch."""
    return np.stack([fn(L) for L in lifted]) if len(lifted) > 1 else fn(lifted[0])


def _fine_grid(lifted: LiftedPlant, fine: Any) -> NDArray[np.float64]:
    """Offsets of the fine grid: K points per input interval, or explicit offsets."""
    if isinstance(fine, numbers.Integral) and not isinstance(fine, bool):
        return fine_offsets(lifted, fine)
    s = as_vector("fine", fine)
    T = lifted.period
    if s.size == 0 or np.any(s < 0) or np.any(s >= T):
        raise ValueError(
            f"fine offsets must lie in [0, T_f) = [0, {T:.6g}) s; got {fmt(s)} "
            "(or pass an integer number of points per input interval)"
        )
    return s


def _frozen(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mark an array the simulator created itself as read-only, without a copy.

    Views of the simulator's own work buffers are frozen in place; the buffers are
    not reachable from the result except through ``.base``.
    """
    arr = np.asarray(arr)
    arr.setflags(write=False)
    return arr


def _fine_outputs(
    lifted: list[LiftedPlant],
    s: NDArray[np.float64],
    n: int,
    V_last: NDArray[np.float64],
    dU: NDArray[np.float64] | None,
    batch: tuple[int, ...],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Fine-grid output, and what the lazy fine-grid state needs.

    ``x(t_i + s_k) = Psi_k [z_i; u_i (; d_u,i)]``: one matrix for all offsets, so the
    fine grid of every frame and run is a matrix product. ``V_last`` holds the frame
    vectors ``[z; u]`` with the runs last (F, n_z + N, R). Returns the frame vectors
    with the runs first, the state map (for ``x_fine``) and ``y_fine``.
    """
    stack = len(lifted) > 1
    mu, T = lifted[0].timing.mu, lifted[0].period

    def per_plant(fn: Callable[[LiftedPlant], NDArray[np.float64]]) -> NDArray[np.float64]:
        return _per_plant(lifted, fn)

    psi = per_plant(lambda L: L.state_map(s)[:, :n, :])  # (..., K, n, n_z + N)
    if dU is not None:
        window = np.column_stack([np.zeros_like(s), s])
        gd = per_plant(
            lambda L: held_input_gains(L.plant.A, -L.plant.B, mu[:-1] * T, mu[1:] * T, window)[
                :, :n, :
            ]
        )
        psi = np.concatenate([psi, gd], axis=-1)
        F, _, R = V_last.shape
        d_last = np.broadcast_to(runs_last(dU, 2), (F, dU.shape[-1], R))
        V_last = np.concatenate([V_last, d_last], axis=1)
    F, m, R = V_last.shape
    Kf = s.size
    fine_map = np.moveaxis(psi, -1, -3).reshape(*psi.shape[:-3], m, Kf * n)
    out_map = np.einsum("...kam,a->...mk", psi, lifted[0].plant.C[0, :n])  # (..., m, K)
    y_fine = np.empty((R, F, Kf))
    if stack or R * m < _WIDE:
        # runs first, then one product (one per run for a batch of plants)
        vectors = np.ascontiguousarray(np.moveaxis(V_last, -1, 0))  # (R, F, m)
        np.matmul(vectors, out_map, out=y_fine)
    else:
        # many runs: one product per frame, all runs at once, straight into place
        for i in range(F):
            np.matmul(V_last[i].T, out_map, out=y_fine[:, i, :])
        vectors = np.moveaxis(V_last, -1, 0)
    if not batch:
        vectors, y_fine = vectors[0], y_fine[0]
    return vectors, fine_map, y_fine.reshape(*batch, F * Kf)


def _eval_signal(sig: Any, t: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    if isinstance(sig, Trajectory):
        out = sig(t)
    elif callable(sig):
        out = np.asarray(sig(t), dtype=float)
    else:
        raise TypeError(
            f"{name} must be a Signal, Trajectory or callable of t; got {type(sig).__name__}"
        )
    if out.shape != t.shape or not np.all(np.isfinite(out)):
        what = "non-finite values" if out.shape == t.shape else f"shape {out.shape}"
        raise ValueError(
            f"{name} must return finite values shaped like t {t.shape} when called on "
            f"times; got {what}"
        )
    return out
