"""``gaitcore trim``: a robot's turning trim and the action table centred on it.

Three open-loop walks with constant phi (-7, 0, +7), the turn rate of each, a line through
them, the phi of a straight walk rounded to whole degrees; prints the ``--actions`` of
``gaitcore train`` for the table ``trim + ACTION_PHI``
(:mod:`gaitcore.cosim.experiments.straight_walk.trim`).
"""

from __future__ import annotations

from gaitcore.cosim.experiments.straight_walk.trim import measure_trim, write_trim

__all__ = ["configure", "run"]


def configure(parser) -> None:
    parser.add_argument("--robot", default="default",
                        help="robot instance: a shipped name or a TOML path (default default)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--cycles", type=int, default=20,
                        help="gait cycles per walk, 2..200 (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="walk seed (default 0)")


def run(args) -> int:
    record = measure_trim(args.robot, cycles=args.cycles, seed=args.seed, progress=True)
    write_trim(args.out, record)
    for w in record["walks"]:
        rate = w["turn_deg_per_cycle"]
        print(f"phi {w['phi']:+d}: " + ("fell" if w["fell"] else f"turns {rate:+.2f} deg a cycle"))
    print(f"straight at phi {record['straight_phi_deg']:+.2f}; trim {record['trim_deg']:+d}"
          + (" (clipped)" if record["clipped"] else ""))
    print("gaitcore train --actions=" + ",".join(str(p) for p in record["actions_deg"]))
    print(f"wrote {args.out}/trim.json, trim.png")
    return 0
