"""A robot's turning trim, measured as a platform would (``gaitcore trim``; issue 19).

A robot of the make that drifts turns at a steady rate with phi = 0; phi shifts that rate
about linearly (docs/results.md, "What the action set allows at all").  Three open-loop
walks with constant phi (-7, 0, +7 by default: the paper table's ends and middle), each
``cycles`` gait cycles from the start cell, give the turn rate at each; a straight line
through the walks that stand gives the phi at which the robot walks straight, rounded to a
whole degree: the trim.  The action table centred on it, ``trim + ACTION_PHI``, is paper
000's nine turning directions around the robot's own straight walk (its middle action, the
one an empty row of the Q-table walks, is the trim), for ``gaitcore train --actions``.

The turn rate is read from the torso's yaw, as the platform's overhead camera reads the
heading (sim/platform/heading.py; its 2-degree noise, averaged over a walk's hundreds of
readings, changes a rate by about 0.01 degrees a cycle, and is left out).  A walk costs
what an episode does; the three are the robot's calibration, counted beside a training
run's episodes where it is used.
"""

from __future__ import annotations

import math

import numpy as np
from tqdm import tqdm

from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.golden.checks import check_int
from gaitcore.golden.shared.actions import ACTION_PHI, MAX_ACTION_PHI, check_actions
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT, robot_alone, walk
from gaitcore.sim.platform.field import DEFAULT_FIELD

__all__ = ["turn_rate", "measure_trim", "trim_table", "write_trim", "TRIM_PHIS", "MAX_TRIM"]

#: The constant phi of the calibration walks, degrees.
TRIM_PHIS = (-7, 0, 7)
#: The largest |trim|: the table around it stays within the gait's +-30 degrees.
MAX_TRIM = MAX_ACTION_PHI - max(abs(p) for p in ACTION_PHI)


def turn_rate(yaw: np.ndarray, ticks_gait: int) -> float:
    """Mean heading change per gait cycle after the first cycle (degrees); NaN when the
    walk did not last two cycles."""
    cycles = (len(yaw) - ticks_gait) // ticks_gait
    if cycles < 1:
        return float("nan")
    unwrapped = np.unwrap(yaw)
    a, b = unwrapped[ticks_gait], unwrapped[ticks_gait * (cycles + 1) - 1]
    return math.degrees(b - a) / cycles


def trim_table(trim: int) -> tuple[int, ...]:
    """Paper 000's nine actions around ``trim`` (whole degrees, |trim| <= MAX_TRIM)."""
    trim = check_int("trim", trim, -MAX_TRIM, MAX_TRIM)
    return check_actions([trim + p for p in ACTION_PHI], "trim table")


def measure_trim(robot: str, *, phis=TRIM_PHIS, cycles: int = 20, seed: int = 0,
                 progress: bool = False) -> dict:
    """Walk ``robot`` with each constant phi of ``phis`` and fit its trim; the record
    (walks, fit, trim, the action table).  A robot that stands in fewer than two of the
    walks, or that phi does not turn left-wards (slope <= 0), has no trim: an error."""
    cycles = check_int("--cycles", cycles, 2, 200)
    seed = check_int("--seed", seed, 0, 2**31 - 1)
    phis = check_actions(phis, "--phis")
    inst = load_instance(robot)
    md = robot_alone(inst, WALK_GAIT)
    f = DEFAULT_FIELD
    walks = []
    for phi in tqdm(phis, unit="walk", desc=f"trim {robot}", disable=not progress):
        r = walk(inst, WALK_GAIT, [float(phi)] * cycles, seed=seed, x=f.start[0],
                 y=f.start[1], yaw=f.start_yaw, model_data=md)
        rate = turn_rate(r.yaw, WALK_GAIT.ticks_gait)
        walks.append({"phi": int(phi), "fell": bool(r.fell), "strides": int(r.strides),
                      "turn_deg_per_cycle": round(rate, 4) if math.isfinite(rate) else None})
    standing = [(w["phi"], w["turn_deg_per_cycle"]) for w in walks
                if not w["fell"] and w["turn_deg_per_cycle"] is not None]
    if len(standing) < 2:
        raise ValueError(f"--robot {robot}: stands in {len(standing)} of the walks at phi "
                         f"{list(phis)}; a trim needs two")
    x, y = np.array(standing, dtype=float).T
    slope, at_zero = (float(v) for v in np.polyfit(x, y, 1))
    if slope <= 0:
        raise ValueError(f"--robot {robot}: phi does not turn it left-wards (slope "
                         f"{slope:+.3f} degrees a cycle per degree); no trim")
    exact = -at_zero / slope
    trim = int(np.clip(round(exact), -MAX_TRIM, MAX_TRIM))
    return {"robot": robot, "cycles": cycles, "seed": seed, "walks": walks,
            "slope_deg_per_cycle_per_deg": round(slope, 5),
            "turn_at_phi0_deg_per_cycle": round(at_zero, 4),
            "straight_phi_deg": round(exact, 3), "trim_deg": trim,
            "clipped": trim != round(exact), "actions_deg": list(trim_table(trim))}


def write_trim(out, record: dict) -> None:
    """``trim.json`` and ``trim.png`` (turn rate against phi, the fit, the trim) in ``out``."""
    out = ensure_out_dir(out)
    atomic_write_json(out / "trim.json", record)
    fig, ax = pyplot().subplots(figsize=(6, 4))
    stand = [w for w in record["walks"] if not w["fell"] and w["turn_deg_per_cycle"] is not None]
    fell = [w for w in record["walks"] if w["fell"]]
    ax.plot([w["phi"] for w in stand], [w["turn_deg_per_cycle"] for w in stand], "o",
            label="walk (stands)")
    if fell:
        ax.plot([w["phi"] for w in fell], [0.0] * len(fell), "x", color="r", label="walk fell")
    lo, hi = min(ACTION_PHI) + record["trim_deg"] - 2, max(ACTION_PHI) + 2
    xs = np.linspace(min(lo, -9), max(hi, record["trim_deg"] + 9), 50)
    ax.plot(xs, record["turn_at_phi0_deg_per_cycle"] + record["slope_deg_per_cycle_per_deg"] * xs,
            "-", lw=1, label="fit")
    ax.axhline(0, color="k", lw=0.6)
    ax.axvline(record["trim_deg"], color="g", ls="--", lw=1, label=f"trim {record['trim_deg']:+d}")
    ax.set_xlabel("constant phi (deg)")
    ax.set_ylabel("turn rate (deg per gait cycle, + left)")
    ax.set_title(f"{record['robot']}: actions {record['actions_deg']}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_png(fig, out / "trim.png")
