"""Draw issue 19's family of strongly drifting robots and write their configs.

Usage (from the repository root; about 5 minutes on one core)::

    .venv/bin/python scripts/strong_drift_family.py --out sim/humanoid/robots/strong_drift \
        --json docs/results/strong_drift/untrained.json

Each candidate ``k`` (0, 1, 2, ...) is the default make's wear (random leg offsets of std
0.01 rad, arm offsets of 0.02, 0.012 rad of backlash per leg joint, as
``sim/humanoid/robots/default.toml``) plus fixed calibration errors drawn from
``numpy.random.default_rng(1000 + k)``: uniform in +-0.05 rad on the hip yaw, hip pitch,
knee and ankle roll of each leg, and one side (drawn) weaker, its servo gain x U(0.85, 1).
The candidate walks untrained (phi = 0) from the start cell towards the target line, alone
on a flat floor (``gaitcore drift``'s walk), with the walk seeds 0-3.  It joins the family
when it falls in none of them and drifts strongly in every one: a turn of more than 45
degrees, or a largest sideways offset of more than 0.8 m, before the target line or 40
gait cycles.  The first ``--count`` candidates in the order of ``k`` that qualify are the
family (no other choice is made), written as ``s<k>.toml``; the JSON records every
candidate's walks, the kept ones and why the others were not.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.sim.humanoid.drift import straight_walk
from gaitcore.sim.humanoid.instances import mechanism
from gaitcore.sim.humanoid.walker import WALK_GAIT, robot_alone

KINDS = ("hip_yaw", "hip_pitch", "knee", "ankle_roll")
SIDES = ("left", "right")
MAX_OFFSET = 0.05        # rad, the bound on the fixed calibration errors
WEAK_RANGE = (0.85, 1.0)  # the weak side's gain factor
WALK_SEEDS = (0, 1, 2, 3)
MAX_STRIDES = 40
TURN_DEG = 45.0
LATERAL_M = 0.8


def candidate(k: int) -> dict:
    """The config (TOML layout's values) of candidate ``k``."""
    rng = np.random.default_rng(1000 + k)
    offsets = {f"{s}_{kind}": round(float(rng.uniform(-MAX_OFFSET, MAX_OFFSET)), 4)
               for s in SIDES for kind in KINDS}
    weak = str(rng.choice(SIDES))
    factor = round(float(rng.uniform(*WEAK_RANGE)), 3)
    return {"name": f"strong{k}", "seed": k, "offsets": offsets, "weak": weak,
            "factor": factor}


def _mechanism(c: dict):
    return mechanism(name=c["name"], seed=c["seed"], leg_offset_std=0.01, arm_offset_std=0.02,
                     offsets=c["offsets"], leg_backlash=0.012, backlash_spread=0.3,
                     **{f"gain_{c['weak']}": c["factor"]})


def untrained_walks(c: dict) -> list[dict]:
    """The candidate's untrained walks, one per walk seed."""
    inst = _mechanism(c).instance()
    md = robot_alone(inst, WALK_GAIT)
    rows = []
    for seed in WALK_SEEDS:
        w = straight_walk(inst, seed=seed, max_strides=MAX_STRIDES, model_data=md)
        yaw = np.unwrap(w.result.yaw)
        rows.append({"walk_seed": seed, "fell": bool(w.fell),
                     "turn_deg": round(float(np.degrees(yaw[-1] - yaw[0])), 1),
                     "max_lateral_m": round(float(w.max_lateral), 3),
                     "x_distance_m": round(float(w.x_distance), 3),
                     "reached_line": bool(w.reached_line), "strides": int(w.result.strides)})
    return rows


def verdict(walks: list[dict]) -> str | None:
    """None if the walks qualify, else why not."""
    if any(w["fell"] for w in walks):
        return "fell"
    weak = [w for w in walks
            if abs(w["turn_deg"]) <= TURN_DEG and w["max_lateral_m"] <= LATERAL_M]
    if weak:
        return "drift not strong in every walk"
    return None


def to_toml(c: dict) -> str:
    lines = [
        "# A strongly drifting robot of the default make (issue 19), drawn by",
        "# scripts/strong_drift_family.py: the make's wear plus fixed calibration errors",
        f"# (uniform in +-{MAX_OFFSET} rad on hip yaw, hip pitch, knee, ankle roll) and a weaker "
        f"{c['weak']} side.",
        "# gaitcore.sim.mechanism.MechanismConfig documents each key and its range.  Angles in rad.",
        f'name = "{c["name"]}"',
        f"seed = {c['seed']}",
        "",
        "[calibration]",
        "leg_std = 0.01",
        "arm_std = 0.02",
        "",
        "[calibration.offsets]",
        *(f"{j} = {v}" for j, v in c["offsets"].items()),
        "",
        "[backlash]",
        "legs = 0.012",
        "arms = 0.0",
        "spread = 0.3",
        "",
        "[asymmetry]",
        f"gain_{c['weak']} = {c['factor']}",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for the configs")
    ap.add_argument("--json", type=Path, required=True, help="the candidates' walks (JSON)")
    ap.add_argument("--count", type=int, default=10, help="family size (default 10)")
    ap.add_argument("--max-candidates", type=int, default=200,
                    help="candidates to try at most (default 200)")
    args = ap.parse_args(argv)
    if not 1 <= args.count <= args.max_candidates:
        ap.error(f"--count must be in 1..--max-candidates ({args.max_candidates}), "
                 f"got {args.count}")
    args.out.mkdir(parents=True, exist_ok=True)
    tried, kept = [], []
    with tqdm(total=args.count, desc="family", unit="robot") as bar:
        for k in range(args.max_candidates):
            c = candidate(k)
            walks = untrained_walks(c)
            why = verdict(walks)
            tried.append({**c, "walks": walks, "rejected": why})
            if why is None:
                kept.append(c["name"])
                atomic_write_text(args.out / f"s{k}.toml", to_toml(c))
                bar.update()
                if len(kept) == args.count:
                    break
    atomic_write_json(args.json, {
        "criteria": {"turn_deg_over": TURN_DEG, "max_lateral_m_over": LATERAL_M,
                     "walk_seeds": list(WALK_SEEDS), "max_strides": MAX_STRIDES,
                     "offsets_within_rad": MAX_OFFSET, "weak_side_gain": list(WEAK_RANGE)},
        "family": kept, "candidates": tried})
    if len(kept) < args.count:
        print(f"only {len(kept)} of {args.count} robots found in {args.max_candidates} "
              f"candidates", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
