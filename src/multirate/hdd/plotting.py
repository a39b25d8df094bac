"""Figures of the reproduction (Figs. 8, 9 and 11), drawn from a :class:`Reproduction`.

Plotting is kept apart from computation: every function takes the typed results of
:func:`multirate.hdd.study.reproduce` and returns a matplotlib ``Figure``; nothing here
simulates or designs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import drive as hdd
from .study import RESONANT, Reproduction

__all__ = ["figure8", "figure9", "figure11"]

_COLORS = {"PTC": "C0", "ZPETC": "C3", RESONANT: "C2"}
_KIND_COLORS = {"N=2": "C0", "N=4": "C2", "single-rate": "C3"}
_COMMAND_STYLES = {
    "PTC (samples)": ("C0", "-"),
    "PTC (evaluation instants)": ("C0", ":"),
    "ZPETC": ("C3", "-"),
}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def figure8(rep: Reproduction) -> Any:
    """Fig. 8: the condition-A seek (1 trk) on the actual plant, PTC vs ZPETC.

    (a) position, (b) tracking error (continuous, with the samples marked), (c) control
    input, (d) distribution of the continuous seek time over the Monte Carlo (in place of
    the paper's experiment; on the samples the seek times are whole numbers of ``T_s``).

    Parameters
    ----------
    rep : Reproduction
        The computed study.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    T = hdd.SAMPLING_PERIOD
    cond = hdd.CONDITIONS["A"]
    traj = cond.trajectory()
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    tmax = 12 * T
    for method, sim in rep.example.items():
        c = _COLORS[method]
        keep = sim.t_fine <= tmax
        ax[0, 0].plot(sim.t_fine[keep] * 1e3, sim.y_fine[keep], color=c, label=method)
        ax[0, 1].plot(sim.t_fine[keep] * 1e3, sim.e_fine[keep], color=c, label=method)
        ks = sim.t <= tmax
        ax[0, 1].plot(sim.t[ks] * 1e3, sim.e[ks], "o", color=c, ms=4)
        tu = np.append(sim.t_u.reshape(-1), sim.t[-1] + T)
        u = np.append(sim.u.reshape(-1), sim.u.reshape(-1)[-1])
        k = tu <= tmax
        ax[1, 0].step(tu[k] * 1e3, u[k], where="post", color=c, label=method)
    tt = np.linspace(-T, tmax, 400)
    ax[0, 0].plot(tt * 1e3, traj(tt), "k--", lw=1, label="y* (eq. 36)")
    tol = hdd.SEEK_TOLERANCE
    ax[0, 0].axhspan(cond.amplitude - tol, cond.amplitude + tol, color="0.9", zorder=0)
    ax[0, 0].set(title="(a) position (simulation)", xlabel="time [ms]", ylabel="position [trk]")
    ax[0, 1].set(
        title="(b) error y* - y (line: continuous, dots: samples)",
        xlabel="time [ms]",
        ylabel="error [trk]",
    )
    ax[1, 0].set(title="(c) control input", xlabel="time [ms]", ylabel="input [V]")
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    methods = [m for m in ("PTC", "ZPETC", RESONANT) if m in rep.table3["A"]]
    every = np.concatenate([rep.table3["A"][m].fine_samples_Ts for m in methods])
    every = every[np.isfinite(every)]
    bins = np.linspace(every.min() - 0.05, every.max() + 0.05, 40) if every.size else 10
    for method in methods:
        st = rep.table3["A"][method]
        v = st.fine_samples_Ts[np.isfinite(st.fine_samples_Ts)]
        ax[1, 1].hist(
            v,
            bins=bins,
            alpha=0.55,
            color=_COLORS[method],
            label=f"{method}: mean {st.fine_mean_Ts:.2f} T_s (samples {st.mean_Ts:.2f})",
        )
    ax[1, 1].set(
        title=f"(d) continuous seek time, {rep.config.seeks} seeks (Monte Carlo)",
        xlabel="seek time [T_s]",
        ylabel="seeks",
    )
    ax[1, 1].legend(fontsize=7)
    fig.suptitle(
        f"Fig. 8: {cond.amplitude:g}-track seek, condition A (actual plant with "
        f"{rep.config.resonance['resonance_hz'] / 1e3:g} kHz resonance)"
    )
    fig.tight_layout()
    return fig


def figure9(rep: Reproduction) -> Any:
    """Fig. 9: command response ``y[z] / y*[z]`` of PTC and ZPETC (nominal plant).

    Parameters
    ----------
    rep : Reproduction
        The computed study.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    f = rep.command.freq_hz
    fig, ax = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for curve in rep.command.curves:
        c, ls = _COMMAND_STYLES[curve.name]
        g = curve.response
        ax[0].plot(f, 20 * np.log10(np.abs(g)), color=c, ls=ls, label=curve.name)
        ax[1].plot(f, np.degrees(np.angle(g)), color=c, ls=ls, label=curve.name)
    ax[0].set(ylabel="gain [dB]", title="Fig. 9: frequency responses y[z]/y*[z] (with preview)")
    ax[1].set(ylabel="phase [deg]", xlabel="frequency [Hz]")
    ax[0].set_ylim(-6, 1)
    ax[1].set_ylim(-10, 10)
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    return fig


def figure11(rep: Reproduction) -> Any:
    """Fig. 11: following mode. (a) S and T; (b) error transient; (c) steady state in detail.

    Parameters
    ----------
    rep : Reproduction
        The computed study.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    T = hdd.SAMPLING_PERIOD
    tau = hdd.TOTAL_DELAY
    fig = plt.figure(figsize=(12, 9))
    gs = fig.add_gridspec(3, 2)
    aS, aT = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])
    for case in rep.following:
        lr = case.loop
        ls = "-" if case.model == "A" else "--"
        lab = f"model ({case.model}) {case.kind}"
        for axis, values in ((aS, lr.sensitivity), (aT, lr.complementary)):
            axis.semilogx(
                lr.freq_hz,
                20 * np.log10(np.maximum(np.abs(values), 1e-12)),
                color=_KIND_COLORS[case.kind],
                ls=ls,
                label=lab,
            )
    aS.set(
        title="(a) sensitivity S[z] at the plant output",
        xlabel="frequency [Hz]",
        ylabel="gain [dB]",
        ylim=(-100, 15),
    )
    aT.set(
        title="(a) complementary sensitivity T[z]",
        xlabel="frequency [Hz]",
        ylabel="gain [dB]",
        ylim=(-40, 15),
    )
    for a in (aS, aT):
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    transients = [(c, c.transient) for c in rep.following if c.transient is not None]
    aB = fig.add_subplot(gs[1, :])
    for case, sim in transients:
        aB.plot(
            sim.t_fine * 1e3,
            -sim.pe_fine,
            color=_KIND_COLORS[case.kind],
            lw=0.8,
            label=f"model ({case.model}) {case.kind}",
        )
    aB.set(
        title=f"(b) position error, {hdd.RRO_HZ:g} Hz runout of {hdd.RRO_AMPLITUDE:g} trk "
        "from t = 0 (nominal plant)",
        xlabel="time [ms]",
        ylabel="error [trk]",
    )
    aB.grid(alpha=0.3)
    aB.legend(fontsize=8)
    aC = fig.add_subplot(gs[2, :])
    nm = hdd.TRACK_PITCH * 1e9
    for case, sim in transients:
        t0 = sim.t[-6]
        keep = sim.t_fine >= t0
        color = _KIND_COLORS[case.kind]
        aC.plot(
            (sim.t_fine[keep] - t0) / T,
            -sim.pe_fine[keep] * nm,
            color=color,
            label=f"model ({case.model}) {case.kind}",
        )
        ks = sim.t >= t0
        aC.plot((sim.t[ks] - t0) / T, -sim.pe[ks] * nm, "o", color=color, ms=4)
    # the evaluation instants of every multirate controller (N = 4: M = 2; N = 2: M = 1)
    nus = sorted({float(nu) for c in rep.following if c.inputs > 1 for nu in c.timing.nu})
    for k in range(6):
        for nu in nus:
            aC.axvline(k + (tau / T + nu) % 1.0, color="0.85", lw=0.6, zorder=0)
    aC.set(
        title="(c) steady state: dots = samples, grey lines = evaluation instants "
        "t_i + tau + nu_k T_s (N = 4: all; N = 2: every other)",
        xlabel="time [T_s]",
        ylabel="error [nm]",
    )
    aC.grid(alpha=0.3)
    aC.legend(fontsize=8)
    fig.suptitle("Fig. 11: following mode, perfect disturbance rejection vs single-rate DOB")
    fig.tight_layout()
    return fig
