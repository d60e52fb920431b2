"""``gaitcore synth``: area and fmax of the cores on an open ECP5 flow
(:mod:`gaitcore.cosim.rtl.synth`)."""

from __future__ import annotations

from pathlib import Path

from gaitcore.cosim.rtl.synth import Target, synthesise
from gaitcore.hdl.registry import CORES, check_names

__all__ = ["configure", "run"]


def configure(parser):
    parser.add_argument("cores", nargs="*", metavar="CORE",
                        help=f"cores to synthesise (default: all of {', '.join(sorted(CORES))})")
    parser.add_argument("--json", metavar="FILE", help="write the figures to FILE")
    parser.add_argument("--plot", metavar="FILE.png", help="draw area and fmax per core")
    parser.add_argument("--out", default="build/synth", help="work folder (default build/synth)")
    parser.add_argument("--part", default="LFE5U-25F", help="ECP5 part (default LFE5U-25F)")
    parser.add_argument("--package", default="CABGA256", help="package (default CABGA256)")
    parser.add_argument("--speed", type=int, default=6, help="speed grade (default 6)")
    parser.add_argument("--freq", type=float, default=100.0, help="target clock, MHz (default 100)")


def run(args) -> int:
    target = Target(args.part, args.package, args.speed, args.freq)
    names = check_names(args.cores) if args.cores else sorted(CORES)
    synthesise(names, Path(args.out), target, json_path=args.json, plot_path=args.plot)
    return 0
