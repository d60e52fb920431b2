"""``gaitcore walk``: a learned policy walks the robot, with the hardware in the loop.

The backend — the controller core in the Amaranth simulator, its Verilog on Icarus or
Verilator under cocotb, or a model — loads the Q-table, runs greedily (or with
``--epsilon``) and drives the MuJoCo humanoid on the training platform, one control tick per
transaction.  Writes ``walk.json`` and ``walk.csv`` (per-episode figures, the backend and
its wall-clock time), ``walk_paths.png`` and, with ``--video``, a film of the walk.
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.commands.train import Degrees
from gaitcore.cosim.experiments.straight_walk.settings import STATES
from gaitcore.cosim.experiments.straight_walk.walk import walk
from gaitcore.cosim.loop.ports import BACKENDS

__all__ = ["configure", "run"]


def configure(parser) -> None:
    parser.add_argument("--backend", default="icarus", choices=BACKENDS,
                        help="controller: amaranth, icarus or verilator (the hardware), "
                             "fixed or float (models); default icarus")
    parser.add_argument("--qtable", required=True, help="Q-table CSV (from gaitcore train)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--robot", default="default",
                        help="robot instance: a shipped name or a TOML path (default default)")
    parser.add_argument("--episodes", type=int, default=1, help="walks, 1..100 (default 1)")
    parser.add_argument("--seed", type=int, default=1,
                        help="seed of the set-down and noise (default 1)")
    parser.add_argument("--epsilon", type=float, default=0.0,
                        help="exploration rate while walking (default 0: greedy)")
    parser.add_argument("--max-seconds", type=float, default=60.0,
                        help="longest walk, s of simulated time, 1..600 (default 60)")
    parser.add_argument("--video", metavar="FILE.mp4", help="film the walk")
    parser.add_argument("--target-band", type=float, nargs=2, metavar=("LO", "HI"),
                        default=None,
                        help="target region LO <= y < HI in cm past the target line (default "
                             "34 85, the field's three cells; the shipped policy was learnt "
                             "on 51 68, gaitcore train's default)")
    parser.add_argument("--state", choices=STATES,
                        help="the table's state, as gaitcore train's (default: the one it was "
                             "learnt with, from settings.json in its run folder or the .json "
                             "beside a shipped policy; else cell)")
    parser.add_argument("--heading-edges", nargs="+", action=Degrees, metavar="DEG",
                        help="with --state cell-heading: the heading bins' edges in degrees "
                             "(default: the table's own, else -8 8)")
    parser.add_argument("--heading-noise", type=float, metavar="DEG",
                        help="with --state cell-heading: the camera heading's noise, degrees "
                             "(default: the table's own, else 2)")
    parser.add_argument("--actions", nargs="+", action=Degrees, metavar="DEG",
                        help="phi of each of the table's actions, degrees (default: the "
                             "table's own, else paper 000's nine)")


def run(args) -> int:
    res = walk(args.backend, args.qtable, Path(args.out), robot=args.robot,
               episodes=args.episodes, seed=args.seed, epsilon=args.epsilon,
               max_seconds=args.max_seconds, video=args.video, target_band=args.target_band,
               state=args.state, heading_edges=args.heading_edges,
               heading_noise=args.heading_noise, actions=args.actions)
    for r in res["rows"]:
        print(f"episode {r['episode']}: {r['outcome']} after {r['duration_s']:.1f} s, "
              f"walked {r['walking_distance_m'] * 100:.1f} cm, lateral offset "
              f"{r['lateral_offset_m'] * 100:.1f} cm ({args.backend}, "
              f"{res['wall_s']:.1f} s wall)")
    print(f"wrote {args.out}/walk.json, walk.csv, walk_paths.png"
          + (f", {args.video}" if args.video else ""))
    return 0
