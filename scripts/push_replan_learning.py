"""A first learning run of paper 002's protocol with the float gait's mid-step re-plan
(docs/push-recovery.md, "Re-planning the stride mid-step"): the paper's rule, the map
queried every tick and each change of its answer re-planning the running step.

    python scripts/push_replan_learning.py OUT_DIR SEEDS [--cut TICKS] [--min M]

Writes the protocol's run folder (settings.json, runs.json, runs.csv) and prints the summary.
"""

import argparse
import json
from pathlib import Path

from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.cosim.experiments.push_recovery.protocol import protocol

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("out", type=Path)
ap.add_argument("seeds", type=int)
ap.add_argument("--cut", type=int, default=None, help="LoopConfig.replan_ticks")
ap.add_argument("--min", type=float, default=0.0, help="LoopConfig.replan_min (m)")
ap.add_argument("--resume", action="store_true")
a = ap.parse_args()
cfg = LoopConfig(replan="both", replan_ticks=a.cut, replan_min=a.min)
rows, summary, _ = protocol(a.out, a.seeds, cfg, resume=a.resume, progress=False,
                            keep_first=False)
(a.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
print(json.dumps(summary))
for r in rows:
    print(r["seed"], "falls", r["fall_times_s"], "impulses", r["impulse_first_ns"],
          r["impulse_second_ns"])
