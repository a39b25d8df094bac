"""Command-line interface: a thin layer over the library.

``multirate demo`` lifts the paper's HDD plant and prints the matrices.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from . import __version__, hdd
from .lifting import lift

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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="multirate",
        description="Multirate digital servo control (Fujimoto & Hori, 2002).",
    )
    parser.add_argument("--version", action="version", version=f"multirate {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = sub.add_parser("demo", help="lift the paper's HDD plant and print the matrices")
    demo.add_argument("--inputs", type=int, default=4, help="input multiplicity N (default 4)")
    demo.set_defaults(func=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``multirate`` console command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 0
    if getattr(args, "inputs", 1) < 1:
        parser.error(f"--inputs must be an integer >= 1; got {args.inputs}")
    return int(args.func(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
