"""Can the paper's action set hold each strong-drift robot at all? (issue 19)

Walks every robot of the family (``sim/humanoid/robots/strong_drift/``) with each constant
phi of the action set (``ACTION_PHI``) from the start cell, 20 gait cycles, seeded as
``gaitcore drift`` does, and measures the heading's mean change per gait cycle (the turn
rate, degrees per cycle, from the torso yaw after the first cycle) and whether the walk fell.
A policy mixes the actions cycle by cycle, so it can hold a straight heading only if some
action that does not fall turns the robot left (rate >= -tol) and some turns it right
(rate <= +tol): ``bracketed``, with ``--tol`` 0.1 degrees a cycle by default (4 degrees
over the 40 cycles of a walk to the target line, about 7 cm of offset).  A robot whose non-falling actions all turn it one way drifts
off whatever the learner sees; it needs a wider action set, not a richer state.

    .venv/bin/python scripts/strong_drift_constant_phi.py \\
        --json docs/results/strong_drift/constant_phi.json
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from tqdm import tqdm

from gaitcore.cosim.experiments.straight_walk.trim import turn_rate
from gaitcore.files import atomic_write_json
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT, walk
from gaitcore.sim.platform.field import DEFAULT_FIELD

ROBOTS = ("s0", "s5", "s10", "s11", "s13", "s16", "s28", "s36", "s49", "s52")


def measure(robot: str, cycles: int, seed: int, tol: float) -> dict:
    inst = load_instance(f"strong_drift/{robot}")
    f = DEFAULT_FIELD
    rows = []
    for phi in ACTION_PHI:
        r = walk(inst, WALK_GAIT, [float(phi)] * cycles, seed=seed, x=f.start[0], y=f.start[1],
                 yaw=f.start_yaw)
        rows.append({"phi": phi, "fell": bool(r.fell), "strides": int(r.strides),
                     "turn_deg_per_cycle": round(turn_rate(r.yaw, WALK_GAIT.ticks_gait), 3)})
    standing = [r["turn_deg_per_cycle"] for r in rows
                if not r["fell"] and math.isfinite(r["turn_deg_per_cycle"])]
    return {"robot": robot, "by_phi": rows,
            "turn_range_deg_per_cycle": [min(standing), max(standing)] if standing else None,
            "bracketed": bool(standing) and min(standing) <= tol and max(standing) >= -tol}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, required=True, help="write the figures here")
    ap.add_argument("--cycles", type=int, default=20, help="gait cycles per walk (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="walk seed (default 0)")
    ap.add_argument("--tol", type=float, default=0.1,
                    help="turn rate counted as straight, degrees a cycle (default 0.1)")
    args = ap.parse_args(argv)
    if not 2 <= args.cycles <= 200:
        raise SystemExit(f"--cycles must be in [2, 200], got {args.cycles}")
    if not 0 <= args.tol <= 5:
        raise SystemExit(f"--tol must be in [0, 5] degrees a cycle, got {args.tol}")
    out = [measure(r, args.cycles, args.seed, args.tol) for r in tqdm(ROBOTS, unit="robot")]
    atomic_write_json(args.json, {"action_phi_deg": list(ACTION_PHI), "cycles": args.cycles,
                                  "seed": args.seed, "tol_deg_per_cycle": args.tol,
                                  "robots": out,
                                  "bracketed": sum(r["bracketed"] for r in out)})
    for r in out:
        lo, hi = r["turn_range_deg_per_cycle"] or (float("nan"), float("nan"))
        print(f"{r['robot']:>4}: turn {lo:+6.2f} .. {hi:+6.2f} deg/cycle over the actions "
              f"that stand; {'bracketed' if r['bracketed'] else 'NOT bracketed'}; falls at "
              f"phi {[x['phi'] for x in r['by_phi'] if x['fell']]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
