"""Files of the reproduction: Table 3 (JSON, CSV, Markdown), figures and one HTML report.

:func:`write_outputs` writes into an existing, empty folder; the CLI gives it a
temporary folder and moves it into place only when everything is written, so that a
folder the user asked for is never left half-written.
"""

from __future__ import annotations

import csv
import html
import json
import platform
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from . import drive as hdd
from .study import RESONANT, Reproduction

__all__ = ["OUTPUT_FILES", "table3_dict", "write_outputs"]

OUTPUT_FILES = (
    "table3.json",
    "table3.csv",
    "table3.md",
    "fig8.png",
    "fig9.png",
    "fig11.png",
    "results.json",
    "report.html",
)


def table3_dict(rep: Reproduction) -> dict[str, Any]:
    """``{"A": {"PTC": {...}, "ZPETC": {...}, "Conventional": {...}}, "B": {...}}``.

    Each simulated entry has the sampled seek time (``mean_ms``, ``mean_Ts``,
    ``std_Ts``: what the drive sees, comparable to the experiment), the continuous one
    (``fine_*``), the settled fraction and the paper's values (``paper_ms``,
    ``paper_Ts``). "Conventional" is this project's approximation of the paper's mode
    switching with initial value compensation (:mod:`multirate.settling`), marked
    ``"approximation": true``.
    """
    out: dict[str, Any] = {}
    for cond in ("A", "B"):
        out[cond] = {}
        for method in ("PTC", "ZPETC", "Conventional"):
            d = rep.table3[cond][method].as_dict()
            ms, ts = hdd.PAPER_TABLE3[cond][method]
            d.update({"paper_ms": ms, "paper_Ts": ts})
            if method == "Conventional":
                d["approximation"] = True
            out[cond][method] = d
        d = rep.table3[cond][RESONANT].as_dict()
        d["beyond_the_paper"] = "PTC designed on the resonant 4th-order model (N = 4, M = 1)"
        out[cond][RESONANT] = d
    return out


def _rows(rep: Reproduction) -> list[list[str]]:
    t3 = table3_dict(rep)
    rows = []
    for cond in ("A", "B"):
        for method in ("PTC", "ZPETC", "Conventional", RESONANT):
            d = t3[cond][method]
            rows.append(
                [
                    cond,
                    method,
                    f"{d['mean_ms']:.4f}",
                    f"{d['mean_Ts']:.2f}",
                    f"{d['std_Ts']:.2f}",
                    f"{d['fine_mean_ms']:.4f}",
                    f"{d['fine_mean_Ts']:.2f}",
                    f"{d['paper_ms']:.4g}" if "paper_ms" in d else "-",
                    f"{d['paper_Ts']:.3g}" if "paper_Ts" in d else "-",
                ]
            )
    return rows


_HEADER = [
    "condition",
    "method",
    "mean [ms]",
    "mean [T_s]",
    "std [T_s]",
    "continuous mean [ms]",
    "continuous mean [T_s]",
    "paper [ms]",
    "paper [T_s]",
]


def _markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _html_table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def _results(rep: Reproduction) -> dict[str, Any]:
    cfg = rep.config
    return _jsonable(
        {
            "version": __version__,
            "config": {
                "seeks": cfg.seeks,
                "seed": cfg.seed,
                "noise_trk": cfg.noise,
                "variation": vars(cfg.variation),
                "feedback_crossover_hz": cfg.feedback_crossover_hz,
                "feedback_phase_margin_deg": cfg.feedback_phase_margin_deg,
                "seek_frames": cfg.seek_frames,
                "points_per_frame": cfg.points_per_frame,
                "resonance": cfg.resonance,
                "delay_s": hdd.TOTAL_DELAY,
                "sampling_period_s": hdd.SAMPLING_PERIOD,
                "seek_tolerance_trk": hdd.SEEK_TOLERANCE,
            },
            "feedback": {
                "crossover_hz": rep.feedback.crossover_hz,
                "phase_margin_deg": rep.feedback.phase_margin_deg,
                "gain_margin_db": rep.feedback.gain_margin_db,
            },
            "table3": table3_dict(rep),
            "noise_free_seek_Ts": rep.nominal_seek_Ts,
            "ptc_max_error_at_evaluation_instants_trk": rep.ptc_tracking_error,
            "command_response": {
                name: {
                    "max_gain_deviation_from_1": float(np.max(np.abs(np.abs(g) - 1))),
                    "max_abs_phase_deg": float(np.max(np.abs(np.degrees(np.angle(g))))),
                    "gain_at_nyquist": float(np.abs(g[-1])),
                }
                for name, g in rep.command.items()
            },
            "following": rep.following["checks"],
            "sensitivity": rep.sensitivity,
        }
    )


def _fmt(x: float, digits: int = 3) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.{digits}g}"


RING_FROM_TS = 6.0  # "after the seek": later than this many T_s from its start


def _ringing(rep: Reproduction) -> dict[str, float]:
    """Peak |error| of the noise-free condition-A seek after ``RING_FROM_TS``."""
    out = {}
    for method, sim in rep.example.items():
        late = sim.t_fine > RING_FROM_TS * hdd.SAMPLING_PERIOD
        out[method] = float(np.max(np.abs(sim.e_fine[late])))
    return out


def _trajectory_settling() -> dict[str, float]:
    """When y* itself enters the seek band for good, in T_s (the floor of exact tracking)."""
    from ..simulation.metrics import settling_time

    T = hdd.SAMPLING_PERIOD
    out = {}
    for name, cond in hdd.CONDITIONS.items():
        t = np.linspace(0, 40 * T, 8001)
        rem = cond.amplitude - cond.trajectory()(t)
        out[name] = float(settling_time(t, rem, hdd.SEEK_TOLERANCE)) / T
    return out


def _faster(p: float, z: float, unit: str = "T_s") -> str:
    if abs(p - z) < 0.005:
        return f"the two tie ({p:.2f} {unit})"
    who = "PTC" if p < z else "ZPETC"
    return f"{who} is faster ({p:.2f} vs {z:.2f} {unit}, PTC vs ZPETC)"


def _no_resonance_sentence(rep: Reproduction) -> str:
    rows = [r for r in rep.sensitivity if r["change"] == {"kappa": 0.0}]
    if not rows:
        return ""
    r = rows[0]
    a = _faster(r["A"]["PTC"]["fine_mean_Ts"], r["A"]["ZPETC"]["fine_mean_Ts"])
    b = _faster(r["B"]["PTC"]["fine_mean_Ts"], r["B"]["ZPETC"]["fine_mean_Ts"])
    return (
        "Without the resonance (kappa = 0, sensitivity table), on the continuous response "
        f"{a} in condition A and {b} in condition B."
    )


def _quantization_sentence(rep: Reproduction) -> str:
    parts = []
    for method in ("PTC", "ZPETC"):
        st = rep.table3["A"][method].samples_Ts
        st = st[np.isfinite(st)]
        if not st.size:
            continue
        k = np.round(st)
        mode = float(np.bincount(k.astype(int)).argmax())
        parts.append(f"{np.mean(k == mode):.1%} of the {method} seeks take {mode:.0f} samples")
    p, z = rep.table3["A"]["PTC"], rep.table3["A"]["ZPETC"]
    return (
        "for condition A "
        + " and ".join(parts)
        + "; on the samples "
        + _faster(p.mean_Ts, z.mean_Ts)
        + ", on the continuous response "
        + _faster(p.fine_mean_Ts, z.fine_mean_Ts)
        + "."
    )


def _report_html(rep: Reproduction, res: dict[str, Any]) -> str:
    cfg = rep.config
    t3 = res["table3"]
    A, B = t3["A"], t3["B"]
    cmd = res["command_response"]
    fol = res["following"]
    sens_rows = []
    for row in rep.sensitivity:
        change = ", ".join(f"{k} = {v:g}" for k, v in row["change"].items()) or "as assumed"
        r = [change]
        for cond in ("A", "B"):
            for m in ("PTC", "ZPETC"):
                r.append(f"{row[cond][m]['mean_Ts']:.2f} / {row[cond][m]['fine_mean_Ts']:.2f}")
        sens_rows.append(r)
    sens_header = ["resonance", "A: PTC", "A: ZPETC", "B: PTC", "B: ZPETC"]
    fol_rows = [
        [
            key,
            _fmt(v["evaluation_instants"]),
            _fmt(v["samples"]),
            _fmt(v["between"]),
            f"{v['crossover_hz']:.0f}",
            f"{v['phase_margin_deg']:.1f}",
            f"{v['gain_margin_db']:.1f}",
            "yes" if v["actual_stable"] else "NO",
        ]
        for key, v in fol.items()
    ]
    fol_header = [
        "controller",
        "at evaluation instants [trk]",
        "at samples [trk]",
        "max over the frame [trk]",
        "crossover [Hz]",
        "PM [deg]",
        "GM [dB]",
        "stable with resonance",
    ]

    def verdict(cond: str, key: str) -> str:
        p, z = t3[cond]["PTC"][key], t3[cond]["ZPETC"][key]
        if abs(p - z) < 0.005:
            return "the same"
        return "PTC faster" if p < z else "ZPETC faster"

    nf = rep.nominal_seek_Ts
    ring = _ringing(rep)
    traj_settle = _trajectory_settling()
    early = {
        m: float(np.interp(0.0, sim.t_fine, sim.pe_fine)) / hdd.CONDITIONS["A"].amplitude
        for m, sim in rep.example.items()
    }
    seek_err = {m: float(np.max(np.abs(sim.e_fine))) for m, sim in rep.example.items()}
    no_res_sentence = _no_resonance_sentence(rep)
    quant_sentence = _quantization_sentence(rep)
    cancelled = ", ".join(f"{abs(p):.3f}" for p in rep.settling.cancelled_poles)
    zeros_kept = ", ".join(f"{z.real:.2f}" for z in rep.zpetc.zeros_kept) or "none"
    css = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;"
        "text-align:right}th{background:#eee}td:first-child,td:nth-child(2){text-align:left}"
        "img{max-width:100%;border:1px solid #ddd}.note{background:#fff8e0;padding:.6em 1em}"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>multirate: reproduction of Fujimoto &amp; Hori (2002), section 3</title>
<style>{css}</style></head><body>
<h1>Reproduction of the HDD study (Fujimoto &amp; Hori, 2002, section 3)</h1>
<p>multirate {html.escape(__version__)}, Python {html.escape(platform.python_version())}.
{cfg.seeks} Monte Carlo seeks per method and condition, seed {cfg.seed}. All numbers on this
page are computed by this run; the paper's are quoted beside them.</p>

<h2>Summary</h2>
<ul>
<li><b>Perfect tracking holds.</b> On the nominal model the PTC state equals the desired state at
every evaluation instant to {_fmt(rep.ptc_tracking_error)} trk, and its command response
y/y* is 1 at all frequencies at the evaluation instants (max deviation
{_fmt(cmd["PTC (evaluation instants)"]["max_gain_deviation_from_1"])}); at the drive's samples,
which the 76.7 us delay places between evaluation instants, the gain stays within
{_fmt(cmd["PTC (samples)"]["max_gain_deviation_from_1"])} of 1. ZPETC's gain falls to
{cmd["ZPETC"]["gain_at_nyquist"]:.3f} at the Nyquist frequency, with zero phase
(Fig. 9 of the paper).</li>
<li><b>Seek time, condition A (1 trk):</b> PTC {A["PTC"]["mean_Ts"]:.2f} T_s, ZPETC
{A["ZPETC"]["mean_Ts"]:.2f} T_s at the samples ({verdict("A", "mean_Ts")}); on the continuous
response {A["PTC"]["fine_mean_Ts"]:.2f} vs {A["ZPETC"]["fine_mean_Ts"]:.2f} T_s
({verdict("A", "fine_mean_Ts")}). Paper (experiment): 3.17 vs 3.77 T_s.</li>
<li><b>Seek time, condition B (6 trk):</b> PTC {B["PTC"]["mean_Ts"]:.2f} T_s, ZPETC
{B["ZPETC"]["mean_Ts"]:.2f} T_s at the samples ({verdict("B", "mean_Ts")}); continuous
{B["PTC"]["fine_mean_Ts"]:.2f} vs {B["ZPETC"]["fine_mean_Ts"]:.2f} T_s
({verdict("B", "fine_mean_Ts")}). Paper: 8.66 vs 9.57 T_s.</li>
<li><b>Beyond the paper: PTC on the resonant model.</b> Designed on the 4th-order plant with the
assumed mode (exact stable inversion; N = 4 as the drive allows, so M = 1), PTC takes
{A[RESONANT]["mean_Ts"]:.2f} /
{B[RESONANT]["mean_Ts"]:.2f} T_s at the samples for A / B (continuous
{A[RESONANT]["fine_mean_Ts"]:.2f} / {B[RESONANT]["fine_mean_Ts"]:.2f}): the ringing that decides
condition B is gone, and the seek time is essentially that of the trajectory itself
(y* enters the band after {traj_settle["A"]:.2f} / {traj_settle["B"]:.2f} T_s).</li>
<li><b>Conventional settling control</b> (approximation): {A["Conventional"]["mean_Ts"]:.2f} T_s
for A and {B["Conventional"]["mean_Ts"]:.2f} T_s for B at the samples; paper 4.14 and 14.0 T_s.</li>
<li><b>Following mode:</b> with model (A) the multirate controllers leave
{_fmt(fol["A, N=2"]["evaluation_instants"])} (N = 2) and
{_fmt(fol["A, N=4"]["evaluation_instants"])} (N = 4) trk of steady-state error at their
evaluation instants for 1 trk of 120 Hz runout, and at most
{_fmt(fol["A, N=2"]["between"])} / {_fmt(fol["A, N=4"]["between"])} trk anywhere in the frame; the
single-rate DOB is exact at the samples ({_fmt(fol["A, single-rate"]["samples"])} trk) but reaches
{_fmt(fol["A, single-rate"]["between"])} trk between them (Fig. 11 of the paper).</li>
</ul>

<h2>Table 3: average seek time</h2>
<p>Seek time (NOTES.md): from the start of the seek until the remaining distance is below 0.4 um
({hdd.SEEK_TOLERANCE:.4f} trk) and stays there. "Mean" is measured on the sampled output (what the
drive sees, as in the experiment); "continuous" on the exact fine-grid response
({cfg.points_per_frame} points per sample period).</p>
{_html_table(_HEADER, _rows(rep))}
<p>Noise-free seek on the nominal-parameter actual plant, sampled / continuous [T_s]:
A: PTC {nf["A"]["PTC"]["sampled_Ts"]:.0f} / {nf["A"]["PTC"]["fine_Ts"]:.2f}, ZPETC
{nf["A"]["ZPETC"]["sampled_Ts"]:.0f} / {nf["A"]["ZPETC"]["fine_Ts"]:.2f};
B: PTC {nf["B"]["PTC"]["sampled_Ts"]:.0f} / {nf["B"]["PTC"]["fine_Ts"]:.2f}, ZPETC
{nf["B"]["ZPETC"]["sampled_Ts"]:.0f} / {nf["B"]["ZPETC"]["fine_Ts"]:.2f}.
"Conventional" is an approximation of the paper's mode-switching settling control
(Yamaguchi, Numasato &amp; Hirai, 1998): the same feedback from the start of the seek, with no
feedforward, and initial value compensation that cancels its {len(rep.settling.cancelled_poles)}
slowest closed-loop modes (poles {cancelled});
the original also has a seeking-mode controller and an optimized switching point, which matter
most for short seeks (see <code>multirate.settling</code>).</p>

<h2>Fig. 8: 1-track seek</h2>
<img src="fig8.png" alt="Fig. 8">
<p>Paper: ZPETC shows a large tracking error from the unstable zero, PTC almost none, and PTC's
multirate input is smooth. Here: on the nominal model PTC's error is
{_fmt(rep.ptc_tracking_error)} trk at the evaluation instants; on the actual plant (panel b)
the peak error during the seek is
{seek_err["PTC"]:.3f} trk with PTC and {seek_err["ZPETC"]:.3f} trk with ZPETC, and both ring at
the assumed resonance afterwards. Panel (d) replaces the experiment with the simulated
distribution of the continuous seek time.</p>

<h2>Fig. 9: command response</h2>
<img src="fig9.png" alt="Fig. 9">
<p>Paper: PTC's gain is 1 at all frequencies, ZPETC's decreases at high frequency. Here: PTC's
gain stays within {_fmt(cmd["PTC (samples)"]["max_gain_deviation_from_1"])} of 1 at the samples
(phase below {cmd["PTC (samples)"]["max_abs_phase_deg"]:.2f} deg) and is 1 to
{_fmt(cmd["PTC (evaluation instants)"]["max_gain_deviation_from_1"])} at the evaluation instants;
ZPETC's falls to {cmd["ZPETC"]["gain_at_nyquist"]:.3f} at the Nyquist frequency with
{cmd["ZPETC"]["max_abs_phase_deg"]:.1e} deg of phase.</p>

<h2>Fig. 11: following mode</h2>
<img src="fig11.png" alt="Fig. 11">
<p>Paper: the controllers contain the internal model of (37); the errors of the (A) controllers
vanish at the sampling points in steady state, the multirate ones at every 2 T_s / N, and their
inter-sample errors are much smaller than the single-rate one's. Here, for 1 trk of 120 Hz runout
on the nominal plant (steady state, exact phasor solution):</p>
{_html_table(fol_header, fol_rows)}
<p class="note">With the drive's 76.7 us delay the multirate controllers' zeros of the error sit at
the evaluation instants t_i + tau + nu_k T_s, not at the samples t_i (NOTES.md convention), so
their error at the samples is small but not zero; without delay it is zero there as well (tested).
All controllers use the default poles of <code>design_pdr</code>, chosen for an open-loop crossover
near the paper's 500 Hz.</p>

<h2>Sensitivity to the assumed resonance</h2>
<p>The paper gives only "first mechanical resonance around 2.7 kHz". Mean seek time [T_s],
sampled / continuous, {rep.sensitivity[0]["seeks"] if rep.sensitivity else 0} seeks per entry,
changing one parameter at a time from f = {cfg.resonance["resonance_hz"]:g} Hz,
zeta = {cfg.resonance["zeta"]:g}, kappa = {cfg.resonance["kappa"]:g}:</p>
{_html_table(sens_header, sens_rows)}

<h2>Where and why the simulation differs from the paper</h2>
<ul>
<li><b>Simulation, not experiment.</b> The paper's Table 3 averages 2000 seeks on a real drive; here
a Monte Carlo over drives varies the gain ({cfg.variation.gain:.0%}), the resonance frequency
({cfg.variation.resonance_hz:.0%}) and damping ({cfg.variation.zeta:.0%}) with
{cfg.noise:g} trk of measurement noise. Unmodelled effects of the real drive (higher modes, the
notch filter's exact phase, current-loop dynamics, quantization, the seek controller's details)
are absent.</li>
<li><b>The assumed resonance shapes the end of the seek.</b> Both feedforwards are designed on the
rigid-body model and excite the assumed {cfg.resonance["resonance_hz"]:g} Hz mode; after the
1-trk seek (t &gt; {RING_FROM_TS:g} T_s) the error still rings with a peak of
{ring["PTC"]:.3f} trk with PTC and {ring["ZPETC"]:.3f} trk with ZPETC, against a band of
{hdd.SEEK_TOLERANCE:.3f} trk, so whether a seek counts as settled at a given sample is close to
a threshold. {no_res_sentence}</li>
<li><b>Seek time on the samples is quantized to T_s.</b> Averages such as the paper's 3.17 T_s mix
3- and 4-sample seeks. Here {quant_sentence}</li>
<li><b>Seek start.</b> The seek time counts from t = 0, the start of y* (NOTES.md). ZPETC's
zero-phase output moves before that: in the noise-free condition-A seek it has covered
{early["ZPETC"]:.1%} of the distance at t = 0 (PTC {early["PTC"]:.1%}), which is part of why it
can enter the band as early as y* or earlier.</li>
<li><b>ZPETC.</b> It is designed on the exact delayed model (the delay's zero at
{zeros_kept} is kept uncancelled), which the simulated plant matches apart from the resonance:
{A["ZPETC"]["mean_Ts"]:.2f} T_s for condition A against 3.77 T_s in the experiment.</li>
<li><b>Feedback.</b> The paper does not give its PI-lead; here it is tuned on the delayed model to a
{rep.feedback.crossover_hz:.0f} Hz crossover with {rep.feedback.phase_margin_deg:.1f} deg phase
margin and {rep.feedback.gain_margin_db:.1f} dB gain margin, the same for both methods.</li>
</ul>

<h2>Settings</h2>
<p>Plant (Table 1): K = {hdd.GAIN:.5g} trk/(V s^2), T_s = {hdd.SAMPLING_PERIOD * 1e6:.2f} us,
T_d = {hdd.TOTAL_DELAY * 1e6:.1f} us. PTC: N = 4, M = 2, uniform timing, evaluation instants
t_i + T_d + nu_k T_s. ZPETC: single-rate at T_s on the exact delayed ZOH model.
Trajectory: eq. (36), Table 2. The full numbers of this run are in <code>results.json</code>.</p>
</body></html>
"""


def write_outputs(rep: Reproduction, folder: str | Path) -> list[Path]:
    """Write every output file of the reproduction into ``folder`` (which must exist)."""
    from .plotting import figure8, figure9, figure11

    out = Path(folder)
    t3 = table3_dict(rep)
    (out / "table3.json").write_text(json.dumps(_jsonable(t3), indent=2) + "\n")
    with open(out / "table3.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(_HEADER)
        w.writerows(_rows(rep))
    (out / "table3.md").write_text(
        "# Table 3: average seek time (simulation vs the paper's experiment)\n\n"
        + _markdown_table(_HEADER, _rows(rep))
    )
    import matplotlib.pyplot as plt

    for name, fn in (("fig8.png", figure8), ("fig9.png", figure9), ("fig11.png", figure11)):
        fig = fn(rep)
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
    res = _results(rep)
    (out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    (out / "report.html").write_text(_report_html(rep, res))
    return [out / f for f in OUTPUT_FILES]
