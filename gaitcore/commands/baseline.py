"""``gaitcore baseline``: a deep-RL baseline (Stable-Baselines3 PPO or DQN) on the
Gymnasium environment, beside the tabular learner.

The run folder and its report: :mod:`gaitcore.cosim.experiments.sb3_baseline.train`.
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.cosim.experiments.sb3_baseline.settings import ALGOS, make_settings
from gaitcore.cosim.experiments.sb3_baseline.train import train
from gaitcore.sim.humanoid.env import REWARDS

__all__ = ["configure", "run"]


def configure(parser):
    parser.add_argument("--algo", choices=ALGOS, default="ppo",
                        help="SB3 algorithm (default ppo)")
    parser.add_argument("--strides", type=int, required=True,
                        help="training budget in strides (environment steps); with --resume "
                             "a larger one goes on, a smaller one only reports")
    parser.add_argument("--out", required=True, help="run folder, e.g. runs/ppo")
    parser.add_argument("--reward", choices=REWARDS, default="eq21",
                        help="training reward: eq21 (default, paper 000's) or shaped (eq. 21 "
                             "plus progress along the line minus growth of the lateral "
                             "offset, docs/results.md)")
    parser.add_argument("--seed", type=int, default=1, help="run seed (default 1)")
    parser.add_argument("--eval-every", type=int, default=2048, metavar="N",
                        help="evaluate the greedy policy every N strides (default 2048)")
    parser.add_argument("--eval-episodes", type=int, default=10, metavar="N",
                        help="evaluation episodes (default 10); also the tabular learner's "
                             "window of training episodes")
    parser.add_argument("--max-seconds", type=float, default=60.0,
                        help="longest walk of an episode (s of simulated time; default 60, "
                             "the protocol's)")
    parser.add_argument("--robot", default="default",
                        help="robot instance: a name in sim/humanoid/robots or a TOML path "
                             "(default: default)")
    parser.add_argument("--tabular", default="docs/results/default/episodes.csv",
                        metavar="CSV", help="episodes.csv of the tabular run to compare with "
                                            "(default: the documented protocol's)")
    parser.add_argument("--resume", action="store_true", help="go on with an interrupted run")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    settings = make_settings(algo=args.algo, seed=args.seed,
                             reward=args.reward, eval_every=args.eval_every,
                             eval_episodes=args.eval_episodes, robot=args.robot,
                             max_seconds=args.max_seconds,
                             tabular=args.tabular)
    s = train(settings, args.strides, Path(args.out), resume=args.resume,
              progress=not args.no_progress)
    f, t = s["final"], s["tabular"]
    tab, best = t["success_at_baseline_strides"], t["strides_to_best_success"]
    tab = (f"its run ended at {t['strides']:,} strides" if tab is None
           else f"{tab:.0%} of its last {t['window']} episodes after as many strides")
    print(f"{args.algo} ({args.reward}) after {s['strides_trained']:,} strides: greedy policy "
          f"reached the target in {f['success_rate']:.0%} of {f['episodes']} episodes "
          f"(best {s['best']['success_rate']:.0%}); tabular learner: {tab}, and the "
          f"baseline's best after {'n/a' if best is None else f'{best:,}'} strides; report: "
          f"{Path(args.out) / 'report.md'}")
    return 0
