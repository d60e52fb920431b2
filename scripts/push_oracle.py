"""The feasibility search of docs/push-recovery.md (cosim/experiments/push_recovery/
oracle.py) into a JSON file: ``python scripts/push_oracle.py OUT.json``."""

import dataclasses
import sys

from gaitcore.cosim.experiments.push_recovery import oracle as O
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.files import atomic_write_json

rows = []
for period in (None, 0.3):
    for ms in (0.25, 0.35, 0.5, 0.75):
        for ph in (0.3, 0.7):
            c = LoopConfig(mass_scale=ms, period=period)
            hit = O.hit_time(c, ph)
            trials = O.search(c, hit, (0.0, 0.1, 0.2, 0.3), depth=2, hold_s=2.5)
            rows.append({"period": period, "mass_scale": ms, "phase": ph, "hit_s": hit,
                         "trials": [dataclasses.asdict(t) for t in trials]})
            print(period, ms, ph, [t.strides for t in trials if t.survived], flush=True)
atomic_write_json(sys.argv[1], rows)
