"""The push sweep alone (cosim/experiments/push_recovery/sweep.py) into a JSON file:
``python scripts/push_sweep.py OUT.json --sizes 0.35 0.5 0.65 --phases 0.7``."""

import argparse

from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.cosim.experiments.push_recovery.sweep import sweep
from gaitcore.files import atomic_write_json

p = argparse.ArgumentParser()
p.add_argument("out")
p.add_argument("--sizes", type=float, nargs="+", default=[0.35, 0.5, 0.65])
p.add_argument("--phases", type=float, nargs="+", default=[0.7])
a = p.parse_args()
res = sweep(LoopConfig(), a.sizes, a.phases, progress=False)
atomic_write_json(a.out, res)
print({k: v for k, v in res.items() if k != "rows"})
