"""Command-line interface: a thin layer over the library.

``multirate reproduce --out DIR`` regenerates the paper's tables and figures
(:func:`multirate.hdd.study.reproduce`, then :func:`multirate.hdd.report.write_outputs`);
``multirate demo`` lifts the paper's HDD plant and prints the matrices.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._version import __version__
from .hdd import drive as hdd
from .models.lifting import lift

if TYPE_CHECKING:
    from .hdd.study import ReproduceConfig

__all__ = ["main"]


def _demo(args: argparse.Namespace) -> int:
    plant = hdd.nominal_plant()
    timing = hdd.timing(inputs=args.inputs)
    L = lift(plant, timing)
    np.set_printoptions(precision=6, linewidth=110)
    out = sys.stdout
    print(
        "HDD nominal plant K e^{-s T_d}/s^2 (tracks, volts), state [position, velocity]",
        file=out,
    )
    print(f"  K = {hdd.GAIN:.6g} trk/(V s^2), T_d = {plant.delay * 1e6:.1f} us", file=out)
    print(
        f"  frame T_f = T_s = {timing.period * 1e6:.2f} us, N = {timing.N}, M = {timing.M}, "
        f"mu = {timing.mu.tolist()}, nu = {timing.nu.tolist()}",
        file=out,
    )
    for name in ("A", "B", "A_tilde", "B_tilde"):
        print(f"\n{name} =\n{getattr(L, name)}", file=out)
    in_flight = list(L.past_inputs)
    print(f"\ninputs still in flight at each frame instant (lag, j): {in_flight}", file=out)
    print(f"frame-rate system with delay: {L.n_z} states, dt = {L.period:.6g} s", file=out)
    if L.B_tilde.shape[0] == L.B_tilde.shape[1]:
        print(f"cond(B_tilde) = {np.linalg.cond(L.B_tilde):.4g}", file=out)
    return 0


def _check_out(parser: argparse.ArgumentParser, out: Path, force: bool) -> None:
    if out.exists() and not out.is_dir():
        parser.error(f"--out {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        parser.error(
            f"--out {out} is not empty; refusing to overwrite it (use --force to replace it)"
        )
    parent = out.resolve().parent
    if not parent.is_dir():
        parser.error(f"--out {out}: the parent folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        parser.error(f"--out {out}: the parent folder {parent} is not writable")


def _config(args: argparse.Namespace) -> ReproduceConfig:
    from .hdd.study import ReproduceConfig

    given = (("resonance_hz", args.resonance_hz), ("zeta", args.zeta), ("kappa", args.kappa))
    resonance = {k: v for k, v in given if v is not None}
    return ReproduceConfig(seeks=args.seeks, seed=args.seed, resonance=resonance)


def _move_into_place(tmp: Path, out: Path) -> None:
    """Give ``tmp`` the usual mode and make it ``out`` (replacing an old ``out``)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; give it the usual mode
    if out.exists():  # --force: swap the finished folder in, then drop the old one
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.resolve().parent))
        os.replace(out, old / out.name)
        os.replace(tmp, out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out)


def _reproduce(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from tqdm import tqdm

    from .hdd.report import OUTPUT_FILES, write_outputs
    from .hdd.study import progress_total, reproduce

    out = Path(args.out)
    _check_out(parser, out, args.force)
    cfg = _config(args)
    parent = out.resolve().parent
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=parent))
    except OSError as exc:
        parser.error(f"--out {out}: cannot create a folder in {parent}: {exc.strerror}")
    start = time.perf_counter()
    try:  # the study and every file go to tmp; out appears only when all is written
        bar = tqdm(
            total=progress_total(cfg),
            desc="reproducing",
            unit="seek",
            file=sys.stderr,
            disable=args.quiet,
        )
        with bar:
            rep = reproduce(cfg, progress=bar.update)
        write_outputs(rep, tmp)
        _move_into_place(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"wrote {out}/ ({', '.join(OUTPUT_FILES)}) in {time.perf_counter() - start:.1f} s")
    for cond, row in rep.table3.items():
        p, z, c = row["PTC"], row["ZPETC"], row["Conventional"]
        print(
            f"  condition {cond}: PTC {p.mean_Ts:.2f} T_s (continuous {p.fine_mean_Ts:.2f}), "
            f"ZPETC {z.mean_Ts:.2f} T_s (continuous {z.fine_mean_Ts:.2f}), "
            f"conventional {c.mean_Ts:.2f} T_s"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``multirate`` argument parser (commands ``reproduce`` and ``demo``).

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(
        prog="multirate",
        description="Multirate digital servo control (Fujimoto & Hori, 2002).",
    )
    parser.add_argument("--version", action="version", version=f"multirate {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    rep = sub.add_parser(
        "reproduce",
        help="regenerate the paper's Table 3 and Figs. 8, 9, 11 with an HTML report",
        description="Regenerate the HDD study of section 3: Monte Carlo seeks (Table 3), "
        "Figs. 8, 9 and 11, and report.html comparing them with the paper.",
    )
    rep.add_argument("--out", required=True, help="output folder (created; must be new or empty)")
    rep.add_argument(
        "--seeks",
        type=int,
        default=hdd.PAPER_SEEKS,
        help=f"Monte Carlo seeks per method and condition (default {hdd.PAPER_SEEKS}, "
        "as in the paper's experiment)",
    )
    rep.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    rep.add_argument("--force", action="store_true", help="replace a non-empty --out folder")
    res = hdd.RESONANCE
    rep.add_argument(
        "--resonance-hz",
        type=float,
        default=None,
        help=f"actual plant's first resonance in Hz (default {res['resonance_hz']:g})",
    )
    rep.add_argument(
        "--zeta", type=float, default=None, help=f"its damping (default {res['zeta']:g})"
    )
    rep.add_argument(
        "--kappa", type=float, default=None, help=f"its residue (default {res['kappa']:g})"
    )
    rep.add_argument("--quiet", action="store_true", help="no progress bar")
    rep.set_defaults(func=_reproduce)
    demo = sub.add_parser("demo", help="lift the paper's HDD plant and print the matrices")
    demo.add_argument("--inputs", type=int, default=4, help="input multiplicity N (default 4)")
    demo.set_defaults(func=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``multirate`` console command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (0); invalid arguments exit with status 2 (``SystemExit``).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 0
    if getattr(args, "inputs", 1) < 1:
        parser.error(f"--inputs must be an integer >= 1; got {args.inputs}")
    if getattr(args, "seeks", 1) < 1:
        parser.error(f"--seeks must be an integer >= 1; got {args.seeks}")
    if getattr(args, "seed", 0) < 0:
        parser.error(f"--seed must be an integer >= 0; got {args.seed}")
    if getattr(args, "resonance_hz", None) is not None and not args.resonance_hz > 0:
        parser.error(f"--resonance-hz must be > 0; got {args.resonance_hz}")
    if getattr(args, "zeta", None) is not None and not args.zeta > 0:
        parser.error(f"--zeta must be > 0; got {args.zeta}")
    if args.func is _reproduce:
        return _reproduce(args, parser)
    return int(args.func(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
