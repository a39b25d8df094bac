"""The paper's HDD study (section 3), computed: seeks (Table 3, Figs. 8-9) and following (Fig. 11).

Everything here is computation; :mod:`multirate.plotting` draws the figures and
:mod:`multirate.report` writes the files. Assumptions (documented in the report):

* design model ``K e^{-s T_d} / s^2``; simulation ("actual") plant with the 2.7 kHz
  resonance documented in :mod:`multirate.hdd.drive`, varied from drive to drive
  (:class:`multirate.hdd.PlantVariation`);
* white measurement noise of ``noise`` trk at the samples;
* the same single-rate PI-lead feedback for PTC and ZPETC, tuned on the nominal
  delayed plant to ``feedback_crossover_hz`` and ``feedback_phase_margin_deg``; the
  "conventional" settling control switches into the same feedback at the start of the
  seek with initial value compensation (:mod:`multirate.settling`);
* seek time as documented in the conventions, on the fine grid and on the samples.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validation import check_integer, check_scalar
from ..analysis.loops import loop_margins, loop_response, sinusoidal_steady_state
from ..designs.dob import design_single_rate_dob
from ..designs.inversion import desired_state
from ..designs.pdr import design_pdr
from ..designs.pilead import PILeadController, design_pi_lead
from ..designs.ptc import PerfectTrackingController, design_ptc
from ..designs.settling import SettlingController, design_settling_control
from ..designs.zpetc import ZeroPhaseController, design_zpetc
from ..signals.exogenous import sinusoid
from ..simulation.metrics import seek_time
from ..simulation.response import open_loop_response
from ..simulation.results import SimulationResult
from ..simulation.simulate import Disturbances, simulate
from . import drive as hdd

__all__ = ["ReproduceConfig", "Reproduction", "SeekStats", "reproduce", "seek_table"]

Progress = Callable[[int], None]


@dataclass(frozen=True)
class ReproduceConfig:
    """Settings of the reproduction; every default is documented in the report.

    Attributes
    ----------
    seeks : int
        Monte Carlo seeks per method and condition (the paper's experiment: 2000).
    seed : int
        Seed of the plant variation and the noise.
    noise : float
        Standard deviation of the measurement noise (trk).
    variation : hdd.PlantVariation
    feedback_crossover_hz, feedback_phase_margin_deg : float
        PI-lead seeking-mode feedback for both PTC and ZPETC.
    seek_frames : int
        Frames simulated from the start of a seek (5.5 ms at 40).
    points_per_frame : int
        Fine-grid points per frame, the same for both methods.
    sensitivity_seeks : int
        Seeks per setting of the resonance-sensitivity table.
    resonance : dict
        The actual plant's first mode (``resonance_hz``, ``zeta``, ``kappa``); default
        :data:`multirate.hdd.RESONANCE`. The sensitivity table varies it.
    batch : int
        Seeks simulated at once (bounds memory; one progress step each).
    """

    seeks: int = 2000
    seed: int = 0
    noise: float = 0.01
    variation: hdd.PlantVariation = field(default_factory=hdd.PlantVariation)
    feedback_crossover_hz: float = 400.0
    feedback_phase_margin_deg: float = 35.0
    seek_frames: int = 40
    points_per_frame: int = 40
    sensitivity_seeks: int = 200
    batch: int = 500
    resonance: dict[str, float] = field(default_factory=lambda: dict(hdd.RESONANCE))

    def __post_init__(self) -> None:
        unknown = set(self.resonance) - set(hdd.RESONANCE)
        if unknown:
            raise ValueError(
                f"resonance keys must be among {sorted(hdd.RESONANCE)}; got {sorted(unknown)}"
            )
        object.__setattr__(self, "resonance", {**hdd.RESONANCE, **self.resonance})
        check_integer("seeks", self.seeks, minimum=1)
        check_integer("seed", self.seed, minimum=0)
        check_scalar("noise", self.noise, nonnegative=True)
        check_integer("seek_frames", self.seek_frames, minimum=10)
        check_integer("points_per_frame", self.points_per_frame, minimum=4)
        check_integer("sensitivity_seeks", self.sensitivity_seeks, minimum=1)
        check_integer("batch", self.batch, minimum=1)


@dataclass(frozen=True)
class SeekStats:
    """Seek-time statistics of one method and condition (seconds and ``T_s``)."""

    mean_ms: float
    mean_Ts: float
    std_Ts: float
    fine_mean_ms: float
    fine_mean_Ts: float
    fine_std_Ts: float
    settled: float  # fraction of seeks that settled within the simulated window
    samples_Ts: NDArray[np.float64] = field(repr=False)  # per-seek sampled seek times
    fine_samples_Ts: NDArray[np.float64] = field(repr=False)  # per-seek continuous ones

    def as_dict(self) -> dict[str, float]:
        """The numbers, for JSON."""
        return {
            "mean_ms": self.mean_ms,
            "mean_Ts": self.mean_Ts,
            "std_Ts": self.std_Ts,
            "fine_mean_ms": self.fine_mean_ms,
            "fine_mean_Ts": self.fine_mean_Ts,
            "fine_std_Ts": self.fine_std_Ts,
            "settled_fraction": self.settled,
        }


@dataclass(frozen=True)
class Reproduction:
    """All numbers and signals of the study (input to the figures and the report)."""

    config: ReproduceConfig
    feedback: PILeadController
    ptc: PerfectTrackingController
    zpetc: ZeroPhaseController
    settling: SettlingController
    table3: dict[str, dict[str, SeekStats]]
    nominal_seek_Ts: dict[str, dict[str, dict[str, float]]]
    example: dict[str, SimulationResult]  # condition A, actual plant, no noise
    command_freq_hz: NDArray[np.float64]
    command: dict[str, NDArray[np.complex128]]
    following: dict[str, Any]
    sensitivity: list[dict[str, Any]]
    ptc_tracking_error: float  # nominal PTC, max |x - x*| at the evaluation instants


# ---------------------------------------------------------------------- seeking
def _seek_batch(
    method: str,
    plants: list[Any],
    cond: hdd.SeekCondition,
    designs: dict[str, Any],
    cfg: ReproduceConfig,
    rng: np.random.Generator,
    noise: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    traj = cond.trajectory()
    ff, timing = designs[(method, cond.name)]
    fine = cfg.points_per_frame // timing.N
    sim = simulate(
        plants,
        timing,
        feedforward=ff,
        feedback=designs["feedback"].feedback,
        reference=traj,
        disturbances=Disturbances(noise_std=noise),
        seed=rng,
        fine=fine,
    )
    st = seek_time(sim, cond.amplitude, tolerance=hdd.SEEK_TOLERANCE, period=hdd.SAMPLING_PERIOD)
    return np.atleast_1d(st.sampled_s), np.atleast_1d(st.fine_s)


def _stats(sampled: NDArray[np.float64], fine: NDArray[np.float64]) -> SeekStats:
    T = hdd.SAMPLING_PERIOD
    ok = np.isfinite(sampled) & np.isfinite(fine)
    s, f = sampled[ok], fine[ok]
    return SeekStats(
        mean_ms=float(np.mean(s) * 1e3) if s.size else float("nan"),
        mean_Ts=float(np.mean(s) / T) if s.size else float("nan"),
        std_Ts=float(np.std(s) / T) if s.size else float("nan"),
        fine_mean_ms=float(np.mean(f) * 1e3) if f.size else float("nan"),
        fine_mean_Ts=float(np.mean(f) / T) if f.size else float("nan"),
        fine_std_Ts=float(np.std(f) / T) if f.size else float("nan"),
        settled=float(np.mean(ok)),
        samples_Ts=sampled / T,
        fine_samples_Ts=fine / T,
    )


def _designs(cfg: ReproduceConfig) -> dict[Any, Any]:
    T = hdd.SAMPLING_PERIOD
    nominal = hdd.nominal_plant()
    feedback = design_pi_lead(
        nominal,
        T,
        crossover_hz=cfg.feedback_crossover_hz,
        phase_margin_deg=cfg.feedback_phase_margin_deg,
    )
    ptc = design_ptc(nominal, hdd.timing())
    zp = design_zpetc(nominal, T)
    settling = design_settling_control(nominal, T, feedback.feedback)
    out: dict[Any, Any] = {"feedback": feedback, "ptc": ptc, "zpetc": zp, "settling": settling}
    # beyond the paper: PTC designed on the 4th-order model with the (nominal) resonance,
    # by exact stable inversion, within the drive's N = 4 (so M = N / n = 1); without a
    # resonance the true model is the rigid body (M = 2, the paper's design)
    model = hdd.actual_plant(**cfg.resonance) if cfg.resonance["kappa"] else hdd.nominal_plant()
    resonant_timing = hdd.timing(inputs=4, states=4 // model.order)
    ptc_res = design_ptc(model, resonant_timing)
    out["ptc_resonance"] = ptc_res
    for name, cond in hdd.CONDITIONS.items():
        traj = cond.trajectory()
        out[("PTC", name)] = (ptc.feedforward(traj, cfg.seek_frames), hdd.timing())
        out[(RESONANT, name)] = (ptc_res.feedforward(traj, cfg.seek_frames), resonant_timing)
        out[("ZPETC", name)] = (zp.feedforward(traj, cfg.seek_frames + 1), hdd.timing(inputs=1))
        out[("Conventional", name)] = (
            settling.feedforward(cond.amplitude, cfg.seek_frames),
            hdd.timing(inputs=1),
        )
    return out


RESONANT = "PTC, resonance model"
METHODS = ("PTC", "ZPETC", "Conventional", RESONANT)


def _monte_carlo(
    designs: dict[Any, Any],
    cfg: ReproduceConfig,
    seeks: int,
    seed: int,
    resonance: dict[str, float],
    progress: Progress | None,
    methods: tuple[str, ...] = METHODS,
) -> dict[str, dict[str, SeekStats]]:
    table: dict[str, dict[str, SeekStats]] = {}
    for name, cond in hdd.CONDITIONS.items():
        table[name] = {}
        for method in methods:
            # the same drives and noise realizations for both methods (paired comparison)
            rng_plants = np.random.default_rng([seed, ord(name)])
            rng_noise = np.random.default_rng([seed, ord(name), 7])
            sampled, fine = [], []
            done = 0
            while done < seeks:
                count = min(cfg.batch, seeks - done)
                plants = hdd.perturbed_plants(
                    count, rng_plants, variation=cfg.variation, **resonance
                )
                s, f = _seek_batch(method, plants, cond, designs, cfg, rng_noise, cfg.noise)
                sampled.append(s)
                fine.append(f)
                done += count
                if progress is not None:
                    progress(count)
            table[name][method] = _stats(np.concatenate(sampled), np.concatenate(fine))
    return table


def _nominal_seeks(designs: dict[Any, Any], cfg: ReproduceConfig, **resonance: float) -> dict:
    """Noise-free seek times on one plant (nominal variation), in T_s."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    plant = hdd.actual_plant(**resonance)
    for name, cond in hdd.CONDITIONS.items():
        out[name] = {}
        for method in METHODS:
            s, f = _seek_batch(method, [plant], cond, designs, cfg, np.random.default_rng(0), 0.0)
            T = hdd.SAMPLING_PERIOD
            out[name][method] = {"sampled_Ts": float(s[0] / T), "fine_Ts": float(f[0] / T)}
    return out


# ---------------------------------------------------------------------- following
def _following(cfg: ReproduceConfig, progress: Progress | None) -> dict[str, Any]:
    T = hdd.SAMPLING_PERIOD
    nominal = hdd.nominal_plant()
    tau = nominal.delay
    controllers: dict[str, tuple[Any, Any]] = {}
    for model in ("A", "B"):
        dm = hdd.disturbance_model(model)
        for N in (2, 4):
            timing = hdd.timing(inputs=N)
            controllers[f"{model}, N={N}"] = (design_pdr(nominal, timing, dm).feedback, timing)
        timing1 = hdd.timing(inputs=1)
        controllers[f"{model}, single-rate"] = (
            design_single_rate_dob(nominal, T, dm).feedback,
            timing1,
        )
    freq = np.geomspace(1.0, 0.5 / T, 400)
    loops, margins, steady, transient, checks = {}, {}, {}, {}, {}
    frames = 1200  # 0.17 s: the transient of 120 Hz runout from t = 0 and the steady state
    for key, (ctrl, timing) in controllers.items():
        loops[key] = loop_response(nominal, timing, ctrl, freq)
        margins[key] = {
            "nominal": loop_margins(nominal, timing, ctrl),
            "actual": loop_margins(hdd.actual_plant(**cfg.resonance), timing, ctrl),
        }
        prof = sinusoidal_steady_state(
            nominal,
            timing,
            ctrl,
            freq_hz=hdd.RRO_HZ,
            amplitude=hdd.RRO_AMPLITUDE,
            fine=40 // timing.N,
        )
        steady[key] = prof
        multirate = timing.N > 1
        eval_offsets = np.sort((tau + timing.nu * T) % T) if multirate else np.zeros(1)
        at_eval = sinusoidal_steady_state(
            nominal,
            timing,
            ctrl,
            freq_hz=hdd.RRO_HZ,
            amplitude=hdd.RRO_AMPLITUDE,
            offsets=eval_offsets,
        )
        checks[key] = {
            "evaluation_instants": float(np.max(at_eval.amplitude)),
            "samples": prof.sampled_amplitude,
            "between": float(np.max(prof.amplitude)),
            "crossover_hz": margins[key]["nominal"].crossover_hz,
            "phase_margin_deg": margins[key]["nominal"].phase_margin_deg,
            "gain_margin_db": margins[key]["nominal"].gain_margin_db,
            "actual_stable": margins[key]["actual"].stable,
        }
        if key.startswith("A"):
            transient[key] = simulate(
                nominal,
                timing,
                frames=frames,
                feedback=ctrl,
                fine=40 // timing.N,
                disturbances=Disturbances(output=sinusoid(hdd.RRO_AMPLITUDE, hdd.RRO_HZ)),
            )
        if progress is not None:
            progress(1)
    return {
        "freq_hz": freq,
        "loops": loops,
        "margins": margins,
        "steady": steady,
        "transient": transient,
        "checks": checks,
    }


# ---------------------------------------------------------------------- sensitivity
SENSITIVITY_SETTINGS: list[dict[str, float]] = [
    {},
    {"resonance_hz": 2400.0},
    {"resonance_hz": 3000.0},
    {"zeta": 0.02},
    {"zeta": 0.10},
    {"kappa": -0.1},
    {"kappa": -0.5},
    {"kappa": 0.0},
]


def _sensitivity(designs: dict[Any, Any], cfg: ReproduceConfig, progress: Progress | None) -> list:
    rows = []
    seeks = min(cfg.sensitivity_seeks, cfg.seeks)
    for change in SENSITIVITY_SETTINGS:
        resonance = {**cfg.resonance, **change}
        table = _monte_carlo(designs, cfg, seeks, cfg.seed + 1, resonance, None, ("PTC", "ZPETC"))
        rows.append(
            {
                "change": change,
                "resonance": resonance,
                "seeks": seeks,
                "A": {m: table["A"][m].as_dict() for m in ("PTC", "ZPETC")},
                "B": {m: table["B"][m].as_dict() for m in ("PTC", "ZPETC")},
            }
        )
        if progress is not None:
            progress(1)
    return rows


# ---------------------------------------------------------------------- the study
def seek_table(cfg: ReproduceConfig | None = None) -> dict[str, dict[str, SeekStats]]:
    """Only the Monte Carlo of Table 3 (both conditions, PTC and ZPETC)."""
    cfg = cfg if cfg is not None else ReproduceConfig()
    return _monte_carlo(_designs(cfg), cfg, cfg.seeks, cfg.seed, cfg.resonance, None)


def progress_total(cfg: ReproduceConfig) -> int:
    """Number of progress steps :func:`reproduce` reports."""
    return 2 * len(METHODS) * cfg.seeks + 6 + len(SENSITIVITY_SETTINGS)


def reproduce(
    cfg: ReproduceConfig | None = None, *, progress: Progress | None = None
) -> Reproduction:
    """Run the whole HDD study of section 3.

    Parameters
    ----------
    cfg : ReproduceConfig, optional
    progress : callable, optional
        Called with the number of steps done since the last call (see
        :func:`progress_total`), e.g. a progress bar's ``update``.
    """
    cfg = cfg if cfg is not None else ReproduceConfig()
    designs = _designs(cfg)
    table3 = _monte_carlo(designs, cfg, cfg.seeks, cfg.seed, cfg.resonance, progress)
    nominal = _nominal_seeks(designs, cfg, **cfg.resonance)
    ptc: PerfectTrackingController = designs["ptc"]
    zp: ZeroPhaseController = designs["zpetc"]
    example = {}
    for method in ("PTC", "ZPETC"):
        ff, timing = designs[(method, "A")]
        example[method] = simulate(
            hdd.actual_plant(**cfg.resonance),
            timing,
            feedforward=ff,
            feedback=designs["feedback"].feedback,
            reference=hdd.CONDITIONS["A"].trajectory(),
            fine=cfg.points_per_frame // timing.N,
        )
    freq = np.linspace(10.0, 0.5 / hdd.SAMPLING_PERIOD, 300)
    command = {
        "PTC (samples)": ptc.command_response(freq),
        "PTC (evaluation instants)": ptc.command_response(freq, at="evaluation"),
        "ZPETC": zp.command_response(freq),
    }
    # nominal PTC, no feedback needed: exact at the evaluation instants
    ff_a = ptc.feedforward(hdd.CONDITIONS["A"].trajectory(), cfg.seek_frames)
    te = ff_a.t_eval.reshape(-1)
    r = open_loop_response(
        ptc.lifted, ff_a.u0, initial_state=ff_a.initial_state, t0=ff_a.t[0], t_eval=te
    )
    x_star = desired_state(ptc.lifted.plant, hdd.CONDITIONS["A"].trajectory(), te)
    ptc_err = float(np.max(np.abs(r.x_fine[:, 0] - x_star[:, 0])))
    following = _following(cfg, progress)
    sensitivity = _sensitivity(designs, cfg, progress)
    return Reproduction(
        config=cfg,
        feedback=designs["feedback"],
        ptc=ptc,
        zpetc=zp,
        settling=designs["settling"],
        table3=table3,
        nominal_seek_Ts=nominal,
        example=example,
        command_freq_hz=freq,
        command=command,
        following=following,
        sensitivity=sensitivity,
        ptc_tracking_error=ptc_err,
    )
