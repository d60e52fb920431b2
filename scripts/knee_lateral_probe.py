"""The lateral reflex on the knee-error robots (docs/push-recovery.md, "The lateral
reflex"): straight walks from the field's start cell with the reflex at several gains, and
the two laws measured and rejected, into a JSON file; a summary on stdout::

    nice -n 10 .venv/bin/python scripts/knee_lateral_probe.py OUT.json [--seeds 4]
    nice -n 10 .venv/bin/python scripts/knee_lateral_probe.py OUT.json --loop [--seeds 2]

Every robot of ``sim/humanoid/robots/knee_error/`` and the default robot: ``sway`` (the
reflex, :mod:`gaitcore.golden.lateral`) at gains 0 (the open-loop walk), 0.03, 0.05,
0.07 m/rad over ``--seeds`` seeds; ``place`` (the swing foot's placement) at 0.1 m/rad on
the knee-error robots over two seeds; ``legs`` (a constant leg-length change of the right
leg) on ``right_knee_0045``.  About 10 minutes on a loaded 2-core machine.

``--loop``: the push loop's controller (:func:`gaitcore.cosim.experiments.push_recovery.
knee_error.loop_falls`, float, unpushed, 30 s) with the reflex at 0.05 m/rad against none,
forward (s_cmd 0.07 m) with the balance learner off and on, and in place with it on, on
every robot (about 16 minutes); ``--eta`` sets the learner's rate.  Its summary: a
line per robot, falls in all seeds' runs (best x, cm) for forward off, forward on and in
place on, each without and with the reflex.
"""

import argparse

from tqdm import tqdm

from gaitcore.cosim.experiments.push_recovery.knee_error import FORWARD_S_CMD, loop_falls
from gaitcore.cosim.experiments.push_recovery.lateral import lateral_walk, nominal_roll
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.files import atomic_write_json
from gaitcore.golden.checks import check_int, check_range
from gaitcore.sim.humanoid.instances import ROBOTS_DIR, load_instance

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("out")
ap.add_argument("--seeds", type=int, help="seeds per case, 1..10 (default 4; 2 with --loop)")
ap.add_argument("--loop", action="store_true", help="the push loop's runs instead")
ap.add_argument("--eta", type=float, default=LoopConfig().eta,
                help="with --loop: the balance learner's rate, m/rad, (0, 10] (default: the "
                     "push runs')")
args = ap.parse_args()
eta = check_range("--eta", args.eta, 0.0, 10.0, lo_open=True, unit="m/rad")
seeds = range(check_int("--seeds", args.seeds or (2 if args.loop else 4), 1, 10))

KNEE = sorted(p.stem for p in (ROBOTS_DIR / "knee_error").glob("*.toml"))
ROBOTS = ["default"] + [f"knee_error/{k}" for k in KNEE]
SWAY_GAINS = (0.0, 0.03, 0.05, 0.07)
LOOP_GAIN = 0.05

if args.loop:
    loop_cases = [(r, g, learn, s_cmd, seed) for r in ROBOTS for g in (0.0, LOOP_GAIN)
                  for learn, s_cmd in ((False, FORWARD_S_CMD), (True, FORWARD_S_CMD),
                                       (True, 0.0))
                  for seed in seeds]
    rows = []
    for robot, gain, learn, s_cmd, seed in tqdm(loop_cases, unit="run", desc="lateral loop"):
        p = loop_falls(load_instance(robot), s_cmd=s_cmd, learn=learn, seed=seed,
                       config=LoopConfig(lateral_gain=gain, eta=eta))
        rows.append({"robot": robot, "lateral_gain": gain, **p.row()})
    atomic_write_json(args.out, {"lateral_gain": LOOP_GAIN, "eta": eta, "seeds": len(seeds),
                                 "runs": rows})
    for robot in ROBOTS:
        cells = []
        for learn, s_cmd in ((False, FORWARD_S_CMD), (True, FORWARD_S_CMD), (True, 0.0)):
            for gain in (0.0, LOOP_GAIN):
                rs = [r for r in rows if r["robot"] == robot and r["lateral_gain"] == gain
                      and r["learn"] == learn and r["s_cmd"] == s_cmd]
                falls = sum(len(r["falls"]) for r in rs)
                best = max(r["best_x"] for r in rs)
                cells.append(f"{falls} ({100 * best:.0f})")
        print(f"{robot:28s} " + "  ".join(cells))
    raise SystemExit(0)

cases = [(r, "sway", g, s) for r in ROBOTS for g in SWAY_GAINS for s in seeds]
cases += [(r, "place", 0.1, s) for r in ROBOTS[1:] for s in range(2)]
cases += [("knee_error/right_knee_0045", "legs", d, s)
          for d in (0.001, 0.002, 0.0025, 0.003) for s in range(2)]

rows = []
for robot, law, gain, seed in tqdm(cases, unit="walk", desc="lateral"):
    inst = load_instance(robot)
    rows.append({"robot": robot, **lateral_walk(inst, gain, seed, law=law).row()})

atomic_write_json(args.out, {"nominal_roll_rad": list(nominal_roll()),
                             "sway_gains": list(SWAY_GAINS), "seeds": len(seeds),
                             "walks": rows})

for law in ("sway", "place", "legs"):
    keys = sorted({(r["robot"], r["gain"]) for r in rows if r["law"] == law},
                  key=lambda k: (ROBOTS.index(k[0]), k[1]))
    for robot, gain in keys:
        rs = [r for r in rows if r["law"] == law and r["robot"] == robot and r["gain"] == gain]
        fell = sum(r["fell"] for r in rs)
        xs = ", ".join(f"{100 * r['x_distance']:.0f}" for r in rs)
        yaws = ", ".join(f"{r['yaw_end_deg']:.0f}" for r in rs)
        line = sum(r["reached_line"] for r in rs)
        print(f"{law:5s} {robot:28s} {gain:7.4f}  fell {fell}/{len(rs)}  line {line}/{len(rs)}"
              f"  x cm [{xs}]  yaw deg [{yaws}]")
