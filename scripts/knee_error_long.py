"""The long learning run of docs/push-recovery.md's knee-error section: one robot walking
forward (s_cmd 0.07 m) with the balance learner on, ``--blocks`` runs of the push loop of
120 s each on one controller (its map carried from run to run), seeds 0, 100, 200, ...::

    nice -n 10 .venv/bin/python scripts/knee_error_long.py OUT.json \\
        [--robot right_knee_0045] [--blocks 4] [--backend float]

Writes every run's figures (``LoopProbe.row``) to OUT.json; prints each run's falls and
how far each of its walks got along x.
"""

import argparse

from tqdm import tqdm

from gaitcore.cosim.experiments.push_recovery.knee_error import FORWARD_S_CMD, loop_falls
from gaitcore.files import atomic_write_json
from gaitcore.golden.checks import check_int
from gaitcore.sim.humanoid.instances import ROBOTS_DIR, load_instance

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("out")
ap.add_argument("--robot", default="right_knee_0045", help="a name in knee_error/")
ap.add_argument("--blocks", type=int, default=4, help="120 s runs, 1..20")
ap.add_argument("--backend", default="float", choices=("float", "fixed"))
args = ap.parse_args()
blocks = check_int("--blocks", args.blocks, 1, 20)
names = sorted(p.stem for p in (ROBOTS_DIR / "knee_error").glob("*.toml"))
if args.robot not in names:
    ap.error(f"--robot: {args.robot!r} is not one of {', '.join(names)}")

inst = load_instance(f"knee_error/{args.robot}")
rows, controller = [], None
for k in tqdm(range(blocks), desc="120 s runs", unit="run"):
    p = loop_falls(inst, s_cmd=FORWARD_S_CMD, learn=True, backend=args.backend,
                   duration=120.0, seed=100 * k, controller=controller)
    controller = p.controller
    rows.append({"robot": args.robot, "block": k, **p.row()})
    walks = [round(f.x, 2) for f in p.falls] + [round(p.end_x, 2)]
    tqdm.write(f"run {k} (seed {100 * k}): {len(p.falls)} falls, x per walk (m) {walks}")
atomic_write_json(args.out, {"robot": args.robot, "backend": args.backend,
                             "s_cmd": FORWARD_S_CMD, "duration_s": 120.0, "runs": rows})
