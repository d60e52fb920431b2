"""``gaitcore drift``: the untrained walk (phi = 0) of robot instances, as figures and a plot.

Each run sets the robot down on the start cell facing +x and walks it open loop, alone on
a flat floor, until it crosses the target line, falls or has walked ``--max-strides`` gait
cycles (:mod:`gaitcore.cosim.experiments.straight_walk.drift`).
"""

from __future__ import annotations

from gaitcore.cosim.experiments.straight_walk.drift import drift
from gaitcore.sim.platform.field import DEFAULT_FIELD as F

__all__ = ["configure", "run"]


def configure(parser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--robot", action="append", metavar="CONFIG",
                        help="robot instance: a shipped name (default, perfect, seed1, ...) "
                             "or a TOML file; repeat for several (default: default and "
                             "perfect)")
    parser.add_argument("--runs", type=int, default=20,
                        help="seeded runs per robot (1..200, default 20)")
    parser.add_argument("--max-strides", type=int, default=40,
                        help="gait cycles at most per run (1..200, default 40)")


def run(args) -> int:
    summary = drift(args.out, args.robot, runs=args.runs, max_strides=args.max_strides)
    out = args.out
    for name, s in summary.items():
        print(f"{name}: walked >= 150 cm without a fall in "
              f"{100 * s['walked_150cm_without_fall']:.0f} % of {s['runs']} runs; drifted "
              f"> {100 * F.cell:.0f} cm before the target line in "
              f"{100 * s['drifted_more_than_a_cell']:.0f} %; largest offset "
              f"{100 * s['max_lateral_m']['min']:.1f}..{100 * s['max_lateral_m']['max']:.1f} cm")
    print(f"wrote {out}/walk.json, walk.csv, drift.png")
    return 0
