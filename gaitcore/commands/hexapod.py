"""``gaitcore hexapod``: paper 003's hexapod, its tripod gait and its open-loop walk.

``gaitcore hexapod gait --out DIR``: the gait figure (phase diagram, foot offsets, foot
loop).  ``gaitcore hexapod walk --out DIR``: walks of robot instances, their metrics (JSON)
and body paths (PNG).  ``gaitcore hexapod learn --out DIR``: the six leg agents trained
over seeds, their greedy walks and the baselines (DIR/learn.json).
"""

from __future__ import annotations

import json

from gaitcore.cosim.experiments.hexapod_legs.learn import LearnRun, learning_sweep
from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.learning import LEG_PARAMS
from gaitcore.golden.learner import Algorithm, LearnerParams
from gaitcore.sim.hexapod.legs import LegPlant
from gaitcore.sim.hexapod.figures import gait_figure, walk_figure
from gaitcore.sim.hexapod.instances import load_instance
from gaitcore.sim.hexapod.walker import HexapodWalkConfig, walk

#: ``--algorithm`` choices: the paper's two (Algorithms 1 and 2 with eq. 6-8's traces).
ALGORITHMS = {"watkins": Algorithm.WATKINS, "sarsa-lambda": Algorithm.SARSA_LAMBDA}


def configure(parser) -> None:
    sub = parser.add_subparsers(dest="what", metavar="WHAT")
    sub.required = True
    g = sub.add_parser("gait", help="the tripod gait's figure",
                       description="Draw the tripod gait: phase diagram, foot offsets over "
                                   "time, foot loop (DIR/hexapod_gait.png).")
    g.add_argument("--out", required=True, metavar="DIR",
                   help="folder for hexapod_gait.png (required)")
    g.add_argument("--cycles", type=int, default=2, help="gait cycles drawn (default 2)")
    w = sub.add_parser("walk", help="open-loop tripod walks in MuJoCo",
                       description="Walk hexapod instances open loop; write DIR/walk.json "
                                   "(speed, drift, heading change) and DIR/hexapod_walk.png.")
    w.add_argument("--out", required=True, metavar="DIR",
                   help="folder for walk.json and hexapod_walk.png (required)")
    w.add_argument("--robot", nargs="+", default=["perfect", "default"],
                   help="shipped config names or .toml files (default: perfect default)")
    w.add_argument("--seconds", type=float, default=10.0, help="walking time (default 10)")
    n = sub.add_parser("learn", help="the six leg agents learning to walk, over seeds",
                       description="Train the distributed learner (one agent per leg) on "
                                   "the MuJoCo hexapod for each algorithm and seed, walk "
                                   "each greedily, and write DIR/learn.json with the "
                                   "baselines (tripod, random legs, untrained agents).")
    n.add_argument("--out", required=True, metavar="DIR",
                   help="folder for learn.json (required)")
    n.add_argument("--algorithm", nargs="+", choices=ALGORITHMS, default=list(ALGORITHMS),
                   help="watkins (Algorithm 1, Q(lambda)), sarsa-lambda (Algorithm 2) "
                        "(default both)")
    n.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per algorithm "
                   "(default 10)")
    n.add_argument("--iterations", type=int, default=2000,
                   help="training iterations per run, a multiple of 10 (default 2000)")
    n.add_argument("--eval-iterations", type=int, default=40,
                   help="greedy walk after training (default 40)")
    for name, what, default in (("alpha", "learning rate", LEG_PARAMS.alpha),
                                ("gamma", "discount factor", LEG_PARAMS.gamma),
                                ("lam", "trace decay lambda", LEG_PARAMS.lam),
                                ("epsilon", "exploration rate", LEG_PARAMS.epsilon)):
        n.add_argument(f"--{name}", type=float, default=default,
                       help=f"{what}, in [0, 1] (default {default})")
    n.add_argument("--float", action="store_true",
                   help="the float learner instead of the bit-true one (default bit-true)")
    for p in (g, w, n):
        p.add_argument("--clearance", type=float, default=DEFAULT_GAIT.clearance,
                       help=f"foot clearance F_C (m, default {DEFAULT_GAIT.clearance})")


def _learn(args, gait: TripodGait, out) -> int:
    if not 1 <= args.seeds <= 1000:
        raise ValueError(f"--seeds must be in [1, 1000], got {args.seeds}")
    runs = {name: LearnRun(LearnerParams(alpha=args.alpha, gamma=args.gamma, lam=args.lam,
                                         epsilon=args.epsilon, algorithm=ALGORITHMS[name],
                                         trace_mode=LEG_PARAMS.trace_mode),
                           iterations=args.iterations, eval_iterations=args.eval_iterations,
                           bit_true=not args.float)
            for name in args.algorithm}

    def progress(name, r):
        g = r["greedy"]
        print(f"{name} seed {r['seed']}: greedy reward {g['reward_per_leg_iteration']:.2f}, "
              f"falls {g['falls']}, {g['distance_m']:.2f} m, tripod {g['tripod']} "
              f"({r['seconds']} s)", flush=True)

    result = learning_sweep(runs, range(args.seeds), LegPlant(gait=gait), progress)
    atomic_write_json(out / "learn.json", result)
    print(json.dumps({"baselines": result["baselines"],
                      **{k: v["summary"] for k, v in result["settings"].items()}}, indent=2))
    return 0


def run(args) -> int:
    out = ensure_out_dir(args.out)
    gait = TripodGait(clearance=args.clearance)
    if args.what == "learn":
        return _learn(args, gait, out)
    if args.what == "gait":
        print(gait_figure(gait, out / "hexapod_gait.png", cycles=args.cycles))
        return 0
    walks = {name: walk(load_instance(name), gait, HexapodWalkConfig(duration=args.seconds))
             for name in args.robot}
    summary = {name: w.summary() for name, w in walks.items()}
    atomic_write_json(out / "walk.json", summary)
    print(json.dumps(summary, indent=2))
    print(walk_figure(walks, out / "hexapod_walk.png"))
    return 0
