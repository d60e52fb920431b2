"""Issue 19's heading trial on a strongly drifting robot, now on the feature, with an
optional path reward that is not one.

The state that sees the heading is ``gaitcore train --state cell-heading``
(docs/learner.md); the trial of docs/results.md ran before it was built, with the torso's
true heading, which is the feature with ``--heading-noise 0`` (it re-runs the trial's
episodes bit for bit: tests/test_strong_drift.py).  This script runs that protocol
(``gaitcore train``'s ``results`` preset on the fixed backend, in an ordinary run folder;
``--episodes`` more than the folder holds goes on from its checkpoint) and writes the
final-stage figures of episodes ``[--stage-from, --episodes)`` to ``--json``.  What only
this script does, by patching its own process: ``--path-reward C``, a reward of ``-C`` per
row of cells off the start row at every decision, in place of eq. 21's 0 between the ends.

    .venv/bin/python scripts/strong_drift_heading_trial.py --robot strong_drift/s13 \\
        --out runs/heading/s13 --episodes 450 --json runs/heading/s13.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gaitcore.cosim.experiments.straight_walk import settings as settings_module
from gaitcore.cosim.experiments.straight_walk import train as train_module
from gaitcore.cosim.experiments.straight_walk.report import stage_figures
from gaitcore.files import atomic_write_json
from gaitcore.golden import learner_bittrue
from gaitcore.golden.learner import Kind

CELLS = 60          # the paper's field: 12 x 5 state cells
CELLS_X = 12
START_ROW = 2       # the start cell (25.5, 59.5) cm lies in the middle row


def patch_path_reward(path_reward: float) -> None:
    """Patch this process's bit-true learner with the path reward."""
    base_reward = learner_bittrue.LearnerBitTrue.reward

    def reward(self, x):
        if x.kind == Kind.NORMAL:
            row = (int(x.s_next) % CELLS) // CELLS_X
            return learner_bittrue.REWARD_FMT.to_int(-path_reward * abs(row - START_ROW))
        return base_reward(self, x)
    learner_bittrue.LearnerBitTrue.reward = reward


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", required=True, help="robot config, e.g. strong_drift/s13")
    ap.add_argument("--out", type=Path, required=True, help="the run folder")
    ap.add_argument("--episodes", type=int, default=300, help="episodes in all (default 300)")
    ap.add_argument("--edges", default="-8,8",
                    help="heading bin edges, degrees, comma-separated (default -8,8); "
                         "none: the cell alone (with --path-reward)")
    ap.add_argument("--noise", type=float, default=0.0,
                    help="the camera heading's noise, degrees (default 0: the trial's true "
                         "heading)")
    ap.add_argument("--path-reward", type=float, default=0.0,
                    help="reward per row off the start row at each decision (default 0)")
    ap.add_argument("--stage-from", type=int, default=200,
                    help="first episode of the reported stage (default 200)")
    ap.add_argument("--json", type=Path, required=True, help="write the figures here")
    args = ap.parse_args(argv)
    edges = [] if args.edges == "none" else [float(v) for v in args.edges.split(",")]
    if not 0 <= args.path_reward <= 1:
        raise SystemExit(f"--path-reward must be in [0, 1], got {args.path_reward}")
    if not 0 <= args.stage_from < args.episodes:
        raise SystemExit("--stage-from must be in [0, --episodes)")
    if args.path_reward:
        patch_path_reward(args.path_reward)
    settings = dict(settings_module.PRESETS["results"], robot=args.robot)
    if edges:
        settings.update(state="cell-heading", heading_edges_deg=edges,
                        heading_noise_deg=args.noise)
    try:
        settings_module.check_settings(settings)
    except ValueError as exc:
        raise SystemExit(str(exc).replace("--heading-edges", "--edges")
                         .replace("--heading-noise", "--noise")) from None
    n_states = settings_module.n_states_of(settings)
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
