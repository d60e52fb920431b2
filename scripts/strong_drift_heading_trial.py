"""A trial of issue 19's extended state before it is built: the cell plus a heading bin.

Not the feature: this script patches, for its own process only, what the feature will
change in the code base, to measure whether a state that sees the heading learns a
strongly drifting robot at all before the hardware is changed for it.

* the plant's observation: the state becomes ``cell + 60 * bin``, ``bin`` the torso's true
  heading (degrees, no noise) placed among ``--edges`` (``-8,8``: three bins);
* the bit-true controller: a Q-table of ``60 * bins`` states (its 6-bit ``obs`` state field
  widened to 9 bits);
* optionally (``--path-reward C``) a reward of ``-C`` per row of cells off the start row at
  every decision, in place of eq. 21's 0 between the ends.

Everything else is the documented protocol (``gaitcore train``'s ``results`` preset) on the
fixed backend, in an ordinary run folder; ``--episodes`` more than the folder holds goes on
from its checkpoint.  The final-stage figures of episodes ``[--stage-from, --episodes)``
go to ``--json``.

    .venv/bin/python scripts/strong_drift_heading_trial.py --robot strong_drift/s13 \\
        --out runs/heading/s13 --episodes 450 --json runs/heading/s13.json
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import gaitcore.golden.controller as bit_true_controller
from gaitcore.cosim.experiments.straight_walk import plant as plant_module
from gaitcore.cosim.experiments.straight_walk import settings as settings_module
from gaitcore.cosim.experiments.straight_walk import train as train_module
from gaitcore.cosim.experiments.straight_walk.plant import Observation
from gaitcore.cosim.experiments.straight_walk.report import stage_figures
from gaitcore.files import atomic_write_json
from gaitcore.golden import learner_bittrue
from gaitcore.golden.controller import ControllerConfig
from gaitcore.golden.learner import Kind, LearnerConfig

CELLS = 60          # the paper's field: 12 x 5 state cells
CELLS_X = 12
START_ROW = 2       # the start cell (25.5, 59.5) cm lies in the middle row


def patch(edges: list[float], path_reward: float) -> int:
    """Patch this process for the trial; return the number of states."""
    n_states = CELLS * (len(edges) + 1)
    bit_true_controller.OBS_STATE_BITS = 9
    base_config = settings_module.controller_config

    def controller_config(settings, epsilon, lfsr=None):
        c = base_config(settings, epsilon, lfsr)
        return ControllerConfig(gait=c.gait, learner=c.learner, lfsr_seed=c.lfsr_seed,
                                learner_config=LearnerConfig(n_states=n_states))
    train_module.run_controller = controller_config

    base_observe = plant_module.Plant.observe

    def observe(self):
        o = base_observe(self)
        b = int(np.searchsorted(edges, math.degrees(self.walker.torso_yaw())))
        return Observation(o.state + CELLS * b, o.event, o.end_reason)
    plant_module.Plant.observe = observe

    if path_reward:
        base_reward = learner_bittrue.LearnerBitTrue.reward

        def reward(self, x):
            if x.kind == Kind.NORMAL:
                row = (int(x.s_next) % CELLS) // CELLS_X
                return learner_bittrue.REWARD_FMT.to_int(-path_reward * abs(row - START_ROW))
            return base_reward(self, x)
        learner_bittrue.LearnerBitTrue.reward = reward
    # The Q-table CSV and the report assume the paper's 60 states.
    train_module.write_qtable = lambda out, q: np.save(Path(out) / "qtable.npy", q)
    train_module.write_report = lambda *a, **k: None
    return n_states


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", required=True, help="robot config, e.g. strong_drift/s13")
    ap.add_argument("--out", type=Path, required=True, help="the run folder")
    ap.add_argument("--episodes", type=int, default=300, help="episodes in all (default 300)")
    ap.add_argument("--edges", default="-8,8",
                    help="heading bin edges, degrees, comma-separated (default -8,8); "
                         "none: the cell alone (with --path-reward)")
    ap.add_argument("--path-reward", type=float, default=0.0,
                    help="reward per row off the start row at each decision (default 0)")
    ap.add_argument("--stage-from", type=int, default=200,
                    help="first episode of the reported stage (default 200)")
    ap.add_argument("--json", type=Path, required=True, help="write the figures here")
    args = ap.parse_args(argv)
    edges = ([] if args.edges == "none"
             else sorted(float(v) for v in args.edges.split(",")))
    if len(edges) > 6 or any(abs(e) > 90 for e in edges):
        raise SystemExit("--edges: none or 1..6 edges within +-90 degrees")
    if not 0 <= args.path_reward <= 1:
        raise SystemExit(f"--path-reward must be in [0, 1], got {args.path_reward}")
    if not 0 <= args.stage_from < args.episodes:
        raise SystemExit("--stage-from must be in [0, --episodes)")
    n_states = patch(edges, args.path_reward)
    settings = dict(settings_module.PRESETS["results"], robot=args.robot)
    resume = (args.out / "checkpoint.npz").is_file()
    rows = train_module.train(settings, args.episodes, args.out, resume=resume, progress=True)
    atomic_write_json(args.json, {
        "robot": args.robot, "edges_deg": edges, "states": n_states,
        "path_reward": args.path_reward, "settings": settings, "episodes": len(rows),
        "stage": [args.stage_from, args.episodes],
        "figures": stage_figures(rows[args.stage_from:args.episodes])})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
