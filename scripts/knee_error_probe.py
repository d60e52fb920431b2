"""The knee-error probe of docs/push-recovery.md (cosim/experiments/push_recovery/
knee_error.py) into a JSON file, a summary on stdout::

    nice -n 10 .venv/bin/python scripts/knee_error_probe.py OUT.json [--seeds 2] [--duration 30]

Every robot of ``sim/humanoid/robots/knee_error/`` (or those of ``--robots``; ``default``
there is the reference, the same robot without the knee offset): the untrained straight walk (seeds
0-3) with the torso's lean at its end; the push loop's controller walking unpushed in place
(s_cmd 0) and forward (s_cmd 0.07 m), the balance learner off and on, float (every robot)
and bit-true (the right knee's positive offsets and -0.035); constant strides with the
learner off on right_knee_0045 (what the learner's one output could do if it were
constant); ``--eta`` sets the learner's rate.  About 20 minutes on a loaded 2-core machine.
"""

import argparse
import dataclasses
import math

from tqdm import tqdm

from gaitcore.cosim.experiments.push_recovery.knee_error import (FORWARD_S_CMD, loop_falls,
                                                                 open_loop_fall)
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.files import atomic_write_json
from gaitcore.golden.checks import check_int, check_range
from gaitcore.sim.humanoid.instances import ROBOTS_DIR, load_instance

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("out")
ap.add_argument("--seeds", type=int, default=2, help="loop seeds per case, 1..10")
ap.add_argument("--duration", type=float, default=30.0, help="loop run length, s, (0, 120]")
ap.add_argument("--robots", nargs="+", help="names in knee_error/ (default: all)")
ap.add_argument("--eta", type=float, default=LoopConfig().eta,
                help="the learner's rate, m/rad, (0, 10] (default: the push runs')")
args = ap.parse_args()
seeds = range(check_int("--seeds", args.seeds, 1, 10))
duration = check_range("--duration", args.duration, 0.0, 120.0, lo_open=True, unit="s")
config = LoopConfig(eta=check_range("--eta", args.eta, 0.0, 10.0, lo_open=True, unit="m/rad"))

ALL = sorted(p.stem for p in (ROBOTS_DIR / "knee_error").glob("*.toml"))
for r in args.robots or ():
    if r not in ALL and r != "default":
        ap.error(f"--robots: {r!r} is not one of {', '.join(ALL)} or default (the reference)")
ROBOTS = args.robots or ALL
FIXED = ("right_knee_0035", "right_knee_0045", "right_knee_0052", "right_knee_m0035")
CONSTANT = (-0.05, 0.03, 0.05, 0.1, 0.13, 0.16, 0.2, 0.25)

jobs = [("open", r, None, None, None, s) for r in ROBOTS for s in range(4)]
jobs += [("loop", r, b, learn, s_cmd, s) for b in ("float", "fixed") for r in ROBOTS
         if b == "float" or r in FIXED for learn in (False, True)
         for s_cmd in (0.0, FORWARD_S_CMD) for s in seeds]
if "right_knee_0045" in ROBOTS:
    jobs += [("loop", "right_knee_0045", "float", False, c, s) for c in CONSTANT
             for s in seeds]

open_rows, loop_rows = [], []
for kind, robot, backend, learn, s_cmd, seed in tqdm(jobs, desc="knee probe", unit="run"):
    inst = load_instance(robot if robot == "default" else f"knee_error/{robot}")
    if kind == "open":
        open_rows.append({"robot": robot, **dataclasses.asdict(open_loop_fall(inst, seed))})
    else:
        p = loop_falls(inst, s_cmd=s_cmd, learn=learn, backend=backend, duration=duration,
                       seed=seed, config=config)
        loop_rows.append({"robot": robot, **p.row()})


def deg(v):
    return round(math.degrees(v)) if math.isfinite(v) else None


summary = {}
for r in ROBOTS:
    ol = [o for o in open_rows if o["robot"] == r]
    fallen = [o for o in ol if o["fell"]]
    s = {"open_loop": {
        "fell": len(fallen), "walks": len(ol),
        "lateral": sum(abs(o["roll"]) > abs(o["pitch"]) for o in fallen),
        "x_distance_m": [round(o["x_distance"], 2) for o in ol],
        "lean_deg": [(deg(o["pitch"]), deg(o["roll"])) for o in fallen]}}
    for b in ("float", "fixed"):
        for learn in (False, True):
            for s_cmd in (0.0, FORWARD_S_CMD):
                rows = [x for x in loop_rows if x["robot"] == r and x["backend"] == b
                        and x["learn"] == learn and x["s_cmd"] == s_cmd]
                if rows:
                    s[f"{b} learn={int(learn)} s_cmd={s_cmd:g}"] = {
                        "runs": len(rows), "falls": sum(len(x["falls"]) for x in rows),
                        "lateral": sum(x["lateral_falls"] for x in rows),
                        "best_x_m": round(max(x["best_x"] for x in rows), 2)}
    summary[r] = s
constant = {f"{c:g}": {"falls": sum(len(x["falls"]) for x in loop_rows
                                    if x["s_cmd"] == c and x["robot"] == "right_knee_0045"
                                    and not x["learn"] and x["backend"] == "float")}
            for c in CONSTANT} if "right_knee_0045" in ROBOTS else {}
atomic_write_json(args.out, {"duration_s": duration, "seeds": list(seeds), "eta": config.eta,
                             "forward_s_cmd": FORWARD_S_CMD, "summary": summary,
                             "constant_strides_right_knee_0045": constant,
                             "open_loop": open_rows, "loop": loop_rows})

for r, s in summary.items():
    o = s["open_loop"]
    print(f"{r}: open loop fell {o['fell']}/{o['walks']} (lateral {o['lateral']}), "
          f"x {o['x_distance_m']}, lean (pitch, roll) deg {o['lean_deg']}")
    for k, v in s.items():
        if k != "open_loop":
            print(f"    {k}: {v['falls']} falls in {v['runs']} runs (lateral {v['lateral']}), "
                  f"best x {v['best_x_m']} m")
print("constant strides, right_knee_0045, learner off, falls:", constant)
