"""``gaitcore hexapod``: paper 003's hexapod, its tripod gait and its open-loop walk.

``gaitcore hexapod gait --out DIR``: the gait figure (phase diagram, foot offsets, foot
loop).  ``gaitcore hexapod walk --out DIR``: walks of robot instances, their metrics (JSON)
and body paths (PNG).
"""

from __future__ import annotations

import json

from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.sim.hexapod.figures import gait_figure, walk_figure
from gaitcore.sim.hexapod.instances import load_instance
from gaitcore.sim.hexapod.walker import HexapodWalkConfig, walk


def configure(parser) -> None:
    sub = parser.add_subparsers(dest="what", metavar="WHAT")
    sub.required = True
    g = sub.add_parser("gait", help="the tripod gait's figure",
                       description="Draw the tripod gait: phase diagram, foot offsets over "
                                   "time, foot loop (DIR/hexapod_gait.png).")
    g.add_argument("--out", required=True, metavar="DIR",
                   help="folder for hexapod_gait.png (required)")
    g.add_argument("--cycles", type=int, default=2, help="gait cycles drawn (default 2)")
    w = sub.add_parser("walk", help="open-loop tripod walks in MuJoCo",
                       description="Walk hexapod instances open loop; write DIR/walk.json "
                                   "(speed, drift, heading change) and DIR/hexapod_walk.png.")
    w.add_argument("--out", required=True, metavar="DIR",
                   help="folder for walk.json and hexapod_walk.png (required)")
    w.add_argument("--robot", nargs="+", default=["perfect", "default"],
                   help="shipped config names or .toml files (default: perfect default)")
    w.add_argument("--seconds", type=float, default=10.0, help="walking time (default 10)")
    for p in (g, w):
        p.add_argument("--clearance", type=float, default=DEFAULT_GAIT.clearance,
                       help=f"foot clearance F_C (m, default {DEFAULT_GAIT.clearance})")


def run(args) -> int:
    out = ensure_out_dir(args.out)
    gait = TripodGait(clearance=args.clearance)
    if args.what == "gait":
        print(gait_figure(gait, out / "hexapod_gait.png", cycles=args.cycles))
        return 0
    walks = {name: walk(load_instance(name), gait, HexapodWalkConfig(duration=args.seconds))
             for name in args.robot}
    summary = {name: w.summary() for name, w in walks.items()}
    atomic_write_json(out / "walk.json", summary)
    print(json.dumps(summary, indent=2))
    print(walk_figure(walks, out / "hexapod_walk.png"))
    return 0
