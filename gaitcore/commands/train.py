"""``gaitcore train``: Q-learning to walk straight, in closed loop with the MuJoCo humanoid.

The run folder, its checkpoints and its report:
:mod:`gaitcore.cosim.experiments.straight_walk.train`.
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.cosim.experiments.straight_walk.settings import (
    ALGORITHMS, LEGACY_TARGET_BAND_CM, START_CM, TARGET_LINE_CM, settings_from_args)
from gaitcore.cosim.experiments.straight_walk.train import train
from gaitcore.cosim.loop.ports import BACKENDS

__all__ = ["configure", "run"]


def configure(parser):
    parser.add_argument("--episodes", type=int, required=True, help="episodes to run in all")
    parser.add_argument("--backend", default="fixed", choices=BACKENDS,
                        help="controller: fixed (bit-true model, default), float, or the "
                             "core itself, learning in the loop: amaranth (its simulator), "
                             "icarus or verilator (its Verilog), checked at every tick "
                             "against the bit-true model")
    parser.add_argument("--robot", default="default",
                        help="robot instance: a name in sim/humanoid/robots or a TOML path")
    parser.add_argument("--seed", type=int, default=1, help="run seed (default 1)")
    parser.add_argument("--out", required=True, help="run folder, e.g. runs/NAME")
    parser.add_argument("--resume", action="store_true", help="go on with an interrupted run")
    parser.add_argument("--alpha", type=float, default=0.3,
                        help="learning rate, in [0, 1] (default 0.3)")
    parser.add_argument("--gamma", type=float, default=0.9,
                        help="discount factor, in [0, 1] (default 0.9; the results' protocol "
                             "uses 0.95, docs/results.md)")
    parser.add_argument("--epsilon", type=float, default=0.2,
                        help="initial exploration rate (decays to --epsilon-final)")
    parser.add_argument("--epsilon-final", type=float, default=0.0,
                        help="exploration rate after --epsilon-decay episodes (default 0)")
    parser.add_argument("--epsilon-decay", type=int, default=200,
                        help="episodes over which epsilon falls to --epsilon-final (200)")
    parser.add_argument("--algorithm", default="q", choices=ALGORITHMS,
                        help="update rule (default q; the results' protocol uses watkins)")
    parser.add_argument("--lam", type=float, default=0.0,
                        help="lambda of the trace variants, in [0, 1] (default 0)")
    parser.add_argument("--max-seconds", type=float, default=60.0,
                        help="longest walk of an episode (s of simulated time)")
    parser.add_argument("--no-carry-back", action="store_true",
                        help="place the robot on the start cell instead of having the "
                             "platform carry it back")
    parser.add_argument("--tracking", default="ideal", choices=("ideal", "camera"),
                        help="how the platform senses the robot (default ideal)")
    parser.add_argument("--target-band", type=float, nargs=2, metavar=("LO", "HI"),
                        default=LEGACY_TARGET_BAND_CM,
                        help="target region across the field past the target line, "
                             "LO <= y < HI in cm (default 34 85: three cells; 51 68 is "
                             "the one cell centred on the start row)")
    parser.add_argument("--target-line", type=float, default=TARGET_LINE_CM, metavar="CM",
                        help=f"target line x in cm (default {TARGET_LINE_CM:g}, the paper's; "
                             f"nearer the start, episodes are shorter)")
    parser.add_argument("--start", type=float, nargs=2, default=START_CM, metavar=("X", "Y"),
                        help=f"start position in cm (default {START_CM[0]:g} {START_CM[1]:g}, "
                             f"the paper's start cell)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    settings = settings_from_args(args)
    rows = train(settings, args.episodes, Path(args.out), resume=args.resume,
                 progress=not args.no_progress)
    print(f"{len(rows)} episodes; report: {Path(args.out) / 'report.md'}")
    return 0
