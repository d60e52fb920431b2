"""``gaitcore hexapod``: paper 003's hexapod, its tripod gait and its open-loop walk.

``gaitcore hexapod gait --out DIR``: the gait figure (phase diagram, foot offsets, foot
loop).  ``gaitcore hexapod walk --out DIR``: walks of robot instances, their metrics (JSON)
and body paths (PNG).  ``gaitcore hexapod learn --out DIR``: the six leg agents trained
over seeds, their greedy walks and the baselines (DIR/learn.json).  ``gaitcore hexapod
navigate --out DIR``: the navigation experiment (Table 9's poses, Tables 12-13's parameter
sets, seeds; DIR/navigate.json, report.md, poses.csv, runs.json, CoG plots).
``gaitcore hexapod agree --out DIR``: the kinematic body against MuJoCo on Table 9's poses
(DIR/agreement.json, agreement.png).  ``gaitcore hexapod hil --out DIR --backend ...``: the
navigation with the controller core in the loop on each backend, every cmd word checked
against the bit-true model (DIR/hil.json).  ``gaitcore hexapod film --out DIR``: a film of
the navigation on MuJoCo and its joint angles (DIR/film.mp4, joints.csv, joint_angles.png).
"""

from __future__ import annotations

import json
import shlex
import sys

from tqdm import tqdm

from gaitcore.cosim.experiments.hexapod_legs.learn import LearnRun, learning_sweep
from gaitcore.cosim.experiments.hexapod_hil.jobs import JOB_BACKENDS
from gaitcore.cosim.experiments.hexapod_hil.run import hil_runs
from gaitcore.cosim.experiments.hexapod_nav.agreement import plant_agreement
from gaitcore.cosim.experiments.hexapod_nav.film import film_navigation
from gaitcore.cosim.experiments.hexapod_nav.navigate import (PLANTS, NavSettings,
                                                            compare_algorithms, summarise,
                                                            sweep)
from gaitcore.cosim.experiments.hexapod_nav.report import agreement_figure, write_report
from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.learning import LEG_PARAMS
from gaitcore.golden.hexapod.navigation import (DEFAULT_NAVIGATION, NavigationParams,
                                                check_pose)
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
    v = sub.add_parser("navigate", help="the navigation experiment: Table 9's poses, "
                       "Tables 12-13's parameter sets, over seeds",
                       description="Per algorithm, experiment (Tables 12-13) and seed: fresh "
                                   "leg agents learn to walk, then steer from Table 9's eight "
                                   "poses in turn to the target; write DIR/navigate.json, "
                                   "report.md, poses.csv, runs.json and the CoG plots.")
    v.add_argument("--out", required=True, metavar="DIR",
                   help="run folder (required)")
    v.add_argument("--json", metavar="FILE",
                   help="also write the summary (navigate.json's content) here (default none)")
    v.add_argument("--algorithm", nargs="+", choices=ALGORITHMS, default=list(ALGORITHMS),
                   help="watkins (Algorithm 1, Q(lambda)), sarsa-lambda (Algorithm 2) "
                        "(default both)")
    v.add_argument("--experiments", nargs="+", type=int, default=[1, 2, 3, 4, 5],
                   help="parameter sets of Tables 12-13, 1..5 (default 1 2 3 4 5)")
    v.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per algorithm and "
                   "experiment (default 10)")
    v.add_argument("--first-seed", type=int, default=0,
                   help="first seed, to run the rest of a grid (default 0)")
    v.add_argument("--pretrain", type=int, default=2000,
                   help="iterations of learning to walk before pose 1 (default 2000)")
    v.add_argument("--epsilon", type=float, default=LEG_PARAMS.epsilon,
                   help=f"exploration while learning to walk (default {LEG_PARAMS.epsilon})")
    v.add_argument("--nav-epsilon", type=float, default=0.0,
                   help="exploration during the poses, learning on (default 0.0)")
    v.add_argument("--plant", choices=PLANTS, default="kinematic",
                   help="kinematic body or MuJoCo (default kinematic)")
    v.add_argument("--target", type=float, default=DEFAULT_NAVIGATION.target_distance,
                   help=f"target's x ahead of the start (m, default "
                        f"{DEFAULT_NAVIGATION.target_distance})")
    v.add_argument("--max-iterations", type=int, default=DEFAULT_NAVIGATION.max_iterations,
                   help=f"iterations after which a pose has failed (default "
                        f"{DEFAULT_NAVIGATION.max_iterations})")
    v.add_argument("--float", action="store_true",
                   help="float leg agents and navigation level (default bit-true)")
    v.add_argument("--jobs", type=int, default=1, help="worker processes, 1..8 (default 1)")
    v.add_argument("--report-only", action="store_true",
                   help="rebuild navigate.json, report.md and the plots from DIR/runs.json "
                        "and DIR/navigate.json's settings, without running (default: run)")
    c = sub.add_parser("agree", help="the kinematic body against MuJoCo on Table 9's poses",
                       description="Walk Table 9's poses with Table 5's tripod and the "
                                   "navigation level on the kinematic body and on MuJoCo; "
                                   "write DIR/agreement.json and DIR/agreement.png.")
    c.add_argument("--out", required=True, metavar="DIR",
                   help="folder for agreement.json and agreement.png (required)")
    c.add_argument("--poses", nargs="+", type=int, default=[1, 2, 3, 4, 5, 6, 7, 8],
                   help="Table 9's poses (default 1 2 3 4 5 6 7 8)")
    _configure_hil(sub)
    f = _configure_film(sub)
    for p in (g, w, n, v, c, f):
        p.add_argument("--clearance", type=float, default=DEFAULT_GAIT.clearance,
                       help=f"foot clearance F_C (m, default {DEFAULT_GAIT.clearance})")


def _run_arguments(p, experiment: int, note: str) -> None:
    """The options naming one run: its algorithm, parameter set and seed."""
    p.add_argument("--algorithm", choices=ALGORITHMS, default="watkins",
                   help="watkins or sarsa-lambda (default watkins)")
    p.add_argument("--experiment", type=int, default=experiment,
                   help=f"parameter set of Tables 12-13, 1..5 (default {experiment}{note})")
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")


def _configure_hil(sub) -> None:
    h = sub.add_parser("hil", help="the navigation with the controller core in the loop",
                       description="Learn to walk on the host (bit-true agents), load the "
                                   "six Q-tables into the hexapod controller, walk Table 9's "
                                   "poses with the controller on each backend, its 18 goal "
                                   "codes driving the plant, every cmd word checked against "
                                   "the bit-true model; write DIR/hil.json.")
    h.add_argument("--out", required=True, metavar="DIR", help="folder for hil.json (required)")
    h.add_argument("--backend", nargs="+", choices=JOB_BACKENDS, default=["fixed"],
                   help="the bit-true model, or the controller core on the Amaranth "
                        "simulator, Icarus or Verilator, checked against the model at every "
                        "tick (default fixed)")
    h.add_argument("--plant", choices=PLANTS, default="kinematic",
                   help="kinematic body or MuJoCo (default kinematic)")
    h.add_argument("--poses", nargs="+", type=int, default=[1],
                   help="Table 9's poses, 1..8 (default 1)")
    h.add_argument("--max-iterations", type=int, default=4,
                   help="iterations after which a pose has failed, 1..100000 (default 4)")
    h.add_argument("--target", type=float, default=DEFAULT_NAVIGATION.target_distance,
                   help=f"target's x (m, default {DEFAULT_NAVIGATION.target_distance})")
    h.add_argument("--pretrain", type=int, default=200,
                   help="iterations of learning to walk on the host first, 0..100000 "
                        "(default 200)")
    _run_arguments(h, experiment=1, note="")
    h.add_argument("--quiet", action="store_true", help="no progress bars (default off)")


def _configure_film(sub):
    f = sub.add_parser("film", help="a film of the navigation on MuJoCo, with joint angles",
                       description="Learn to walk on the kinematic body (bit-true agents), "
                                   "then walk Table 9's poses on the MuJoCo hexapod, learning "
                                   "on, filming from a camera that follows it; write "
                                   "DIR/film.mp4, joints.csv (every tick's 18 goals and "
                                   "measured angles), joint_angles.png, cog.png, film.json.")
    f.add_argument("--out", required=True, metavar="DIR", help="folder for the film (required)")
    f.add_argument("--poses", nargs="+", type=int, default=[2],
                   help="Table 9's poses, 1..8, filmed in turn (default 2)")
    _run_arguments(f, experiment=4, note=", the best of both")
    f.add_argument("--pretrain", type=int, default=2000,
                   help="iterations of learning to walk first, 0..100000 (default 2000)")
    f.add_argument("--fps", type=int, default=25, help="frames a second, 1..100 (default 25)")
    f.add_argument("--window", type=float, default=3.0,
                   help="seconds of the first pose in joint_angles.png (default 3)")
    f.add_argument("--max-iterations", type=int, default=DEFAULT_NAVIGATION.max_iterations,
                   help="iterations after which a pose has failed (default "
                        f"{DEFAULT_NAVIGATION.max_iterations})")
    return f


def _film(args, gait: TripodGait, out) -> int:
    settings = NavSettings(gait=gait, nav=NavigationParams(max_iterations=args.max_iterations))
    bar = tqdm(total=len(args.poses), desc="film", unit="pose")

    def progress(pose, r):
        bar.update(1)
        bar.set_postfix(pose=pose, iterations=r["iterations"], success=r["success"])

    try:
        res = film_navigation(out, algorithm=args.algorithm, experiment=args.experiment,
                              seed=args.seed, poses=args.poses, pretrain=args.pretrain,
                              fps=args.fps, window_s=args.window, settings=settings,
                              progress=progress)
    finally:
        bar.close()
    for r in res["poses"]:
        print(f"pose {r['pose']}: {r['iterations']} iterations, success {r['success']}, "
              f"E_y {r['ey']:+.4f} m, E_theta {r['etheta']:+.4f} rad, falls {r['falls']}")
    print(f"{out / 'film.mp4'}: {res['film']['frames']} frames; {out / 'film.json'}")
    return 0


def _hil(args, out) -> int:
    command = "gaitcore hexapod hil " + shlex.join(sys.argv[3:])
    res = hil_runs(args.backend, plant=args.plant, poses=args.poses,
                   max_iterations=args.max_iterations, target=args.target,
                   pretrain=args.pretrain, algorithm=args.algorithm,
                   experiment=args.experiment, seed=args.seed, show_progress=not args.quiet)
    res["command"] = command
    atomic_write_json(out / "hil.json", res)
    print(json.dumps(res["summary"], indent=2))
    print(f"wrote {out / 'hil.json'}")
    return 0 if all(res["equal_bittrue"].values()) else 1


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


def _finish(args, out, runs: list, sdict: dict, command: str) -> int:
    summary = summarise(runs)
    comparison = compare_algorithms(runs, summary)
    write_report(out, runs, summary, sdict, command, comparison)
    result = {alg: {exp: {k: s[k] for k in ("success_rate", "ey_abs_mean_m",
                                             "etheta_abs_mean_rad", "iterations_median")}
                    for exp, s in exps.items()} for alg, exps in summary.items()}
    if args.json:
        atomic_write_json(args.json, {"command": command, "settings": sdict,
                                      "summary": summary, "comparison": comparison})
    print(json.dumps({"summary": result, "comparison": comparison}, indent=2))
    return 0


def _report_only(args, out) -> int:
    runs_file, nav_file = out / "runs.json", out / "navigate.json"
    if not runs_file.exists() or not nav_file.exists():
        raise ValueError(f"--report-only needs {runs_file} and {nav_file} from a run")
    saved = json.loads(nav_file.read_text())
    command = saved.get("command")
    if command is None:        # a run folder from before navigate.json held its command
        line = next(ln for ln in (out / "report.md").read_text().splitlines()
                    if ln.startswith("Command: `"))
        command = line[len("Command: `"):-1]
    return _finish(args, out, json.loads(runs_file.read_text()), saved["settings"], command)


def _navigate(args, gait: TripodGait, out) -> int:
    if args.report_only:
        return _report_only(args, out)
    if not 1 <= args.seeds <= 1000:
        raise ValueError(f"--seeds must be in [1, 1000], got {args.seeds}")
    if not 0 <= args.first_seed <= 100_000:
        raise ValueError(f"--first-seed must be in [0, 100000], got {args.first_seed}")
    if not 1 <= args.jobs <= 8:
        raise ValueError(f"--jobs must be in [1, 8], got {args.jobs}")
    nav = NavigationParams(target_distance=args.target, max_iterations=args.max_iterations)
    settings = NavSettings(pretrain_iterations=args.pretrain, epsilon=args.epsilon,
                           nav_epsilon=args.nav_epsilon, bit_true=not args.float,
                           plant=args.plant, nav=nav, gait=gait)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    total = len(args.algorithm) * len(args.experiments) * len(seeds)
    with tqdm(total=total, desc="navigation runs", unit="run", file=sys.stderr) as bar:
        def progress(r):
            ok = sum(p["success"] for p in r["poses"])
            bar.set_postfix_str(f"{r['algorithm']} exp {r['experiment']} seed {r['seed']}: "
                                f"{ok}/8 ({r['seconds']} s)")
            bar.update()
        runs = sweep(settings, args.algorithm, args.experiments, seeds, args.jobs, progress)
    sdict = {"pretrain_iterations": settings.pretrain_iterations, "epsilon": settings.epsilon,
             "nav_epsilon": settings.nav_epsilon, "bit_true": settings.bit_true,
             "plant": settings.plant, "seeds": list(seeds), "nav": repr(nav),
             "gait": repr(gait)}
    command = ("gaitcore hexapod navigate " + shlex.join(sys.argv[3:])
               if sys.argv[1:3] == ["hexapod", "navigate"]
               else "gaitcore hexapod navigate (from Python)")
    return _finish(args, out, runs, sdict, command)


def _agree(args, gait: TripodGait, out) -> int:
    settings = NavSettings(gait=gait)
    for p in args.poses:
        check_pose(p)
    res = plant_agreement(settings, args.poses, lambda pose, r: print(
        f"pose {pose}: iterations {r['kinematic_iterations']} (kinematic) "
        f"{r['mujoco_iterations']} (MuJoCo), paths within {r['path_distance_max_m']:.3f} m, "
        f"tracks at equal iterations within {r['track_distance_max_m']:.3f} m and "
        f"{r['heading_difference_max_rad']:.3f} rad", flush=True))
    atomic_write_json(out / "agreement.json", res)
    print(agreement_figure(res, out / "agreement.png"))
    return 0


def run(args) -> int:
    out = ensure_out_dir(args.out)
    if args.what == "hil":
        return _hil(args, out)
    gait = TripodGait(clearance=args.clearance)
    if args.what == "learn":
        return _learn(args, gait, out)
    if args.what == "navigate":
        return _navigate(args, gait, out)
    if args.what == "agree":
        return _agree(args, gait, out)
    if args.what == "film":
        return _film(args, gait, out)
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
