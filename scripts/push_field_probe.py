"""The field walk with the balance learner on (issue 15's third goal) on the knee-error
robots, against the same walk without it (docs/push-recovery.md, "The field walk"):
``gaitcore push-field``'s runs, one run folder per robot and case under OUT, and OUT/probe.json
with every run's summary; a table on stdout::

    nice -n 10 .venv/bin/python scripts/push_field_probe.py OUT [--episodes 10]
        [--robots NAME ...] [--cases NAME ...] [--backend float|fixed]

The cases (:data:`CASES`): ``open`` (the balance learner and the reflex off: the stride is
the straight walk's, every step), ``learner`` (paper 002's balance learner at eta 0.05, no
reflex), ``reflex`` (the lateral reflex at 0.05 m/rad, the learner off) and ``both`` (the
learner and the reflex); each under paper 000's turning learner from its learnt table.
A run folder that exists is resumed (finished runs are read back).
"""

import argparse
import json
from pathlib import Path

from gaitcore.cosim.experiments.push_recovery.field import field_run, summarise
from gaitcore.files import atomic_write_json

#: The nine knee-error robots whose open-loop straight walk falls (docs/push-recovery.md).
FALLERS = ("left_knee_0052", "left_knee_m0035", "left_knee_m0045", "left_knee_m0052",
           "right_knee_0035", "right_knee_0045", "right_knee_0052", "right_knee_m0045",
           "right_knee_m0052")
CASES = {
    "open": {"learn": False, "lateral_gain": 0.0},
    "learner": {"learn": True, "lateral_gain": 0.0},
    "reflex": {"learn": False, "lateral_gain": 0.05},
    "both": {"learn": True, "lateral_gain": 0.05},
}

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("out")
ap.add_argument("--episodes", type=int, default=10, help="episodes a run (default 10)")
ap.add_argument("--robots", nargs="+", default=list(FALLERS),
                help="knee_error robots (default: the nine fallers)")
ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES),
                help="cases (default all)")
ap.add_argument("--backend", default="float", choices=("float", "fixed"))
args = ap.parse_args()

out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)
probe_file = out / "probe.json"
results = json.loads(probe_file.read_text()) if probe_file.is_file() else {}
for robot in args.robots:
    for case in args.cases:
        key = f"{robot}/{case}"
        folder = out / robot / case
        done = folder / "field.json"
        if done.is_file() and json.loads(done.read_text())["summary"]["episodes"] \
                >= args.episodes:
            results[key] = json.loads(done.read_text())["summary"]
            continue
        settings = {"robot": f"knee_error/{robot}", "backend": args.backend, **CASES[case]}
        rows, summary = field_run(settings, args.episodes, folder,
                                  resume=(folder / "settings.json").is_file(),
                                  progress=True, log=lambda *a: None)
        results[key] = summarise(rows, {**settings, "robot": settings["robot"]})
        atomic_write_json(probe_file, results)

print(f"{'robot':18s} " + " ".join(f"{c:>22s}" for c in args.cases))
for robot in args.robots:
    cells = []
    for case in args.cases:
        s = results.get(f"{robot}/{case}")
        cells.append("-" if s is None else
                     f"{s['falls']}f {s['reached_target']}t {s['walks_at_least_150cm']}>=150 "
                     f"{s['best_walking_distance_cm']:.0f}")
    print(f"{robot:18s} " + " ".join(f"{c:>22s}" for c in cells))
atomic_write_json(probe_file, results)
