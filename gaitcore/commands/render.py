"""``gaitcore render``: film one episode of the training platform offscreen
(:func:`gaitcore.sim.humanoid.render.film_episode`).

Beside ``FILE.mp4`` it writes ``FILE.json``: the episode's outcome and every platform event.
"""

from __future__ import annotations

import argparse

from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.render import POLICIES, film_episode

__all__ = ["configure", "run"]


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size must be WIDTHxHEIGHT, got {text!r}") from None
    return w, h


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="FILE.mp4", help="video to write")
    parser.add_argument("--still", metavar="FILE.png",
                        help="also save one frame of the walk (at --still-time) as a PNG")
    parser.add_argument("--still-time", type=float, default=5.0, metavar="S",
                        help="episode time of the still frame (s, default 5)")
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    parser.add_argument("--policy", choices=POLICIES, default="straight",
                        help="straight: phi = 0 every stride (the untrained gait); random: "
                             "a random action every stride (default straight)")
    parser.add_argument("--robot", default="default", metavar="NAME|FILE.toml",
                        help="robot config (shipped name or TOML file; default: default)")
    parser.add_argument("--tracking", choices=("ideal", "camera"), default="ideal",
                        help="marker tracking of the platform (default: ideal)")
    parser.add_argument("--size", type=_size, default=(640, 480), metavar="WxH",
                        help="frame size (default 640x480; both multiples of 16)")
    parser.add_argument("--fps", type=int, default=30, help="frames per second (default 30)")
    parser.add_argument("--max-strides", type=int, default=60,
                        help="longest episode in strides (default 60)")
    parser.add_argument("--no-return", action="store_true",
                        help="stop when the episode ends, without the lift/return/lower cycle")


def run(args) -> int:
    if not 1 <= args.max_strides <= 1000:
        raise ValueError(f"--max-strides must be in [1, 1000], got {args.max_strides}")
    instance = load_instance(args.robot)
    summary = film_episode(args.out, still=args.still, still_time=args.still_time,
                           seed=args.seed, policy=args.policy, instance=instance,
                           tracking=args.tracking, size=args.size, fps=args.fps,
                           max_strides=args.max_strides, carry_back=not args.no_return)
    ep = summary["episode"]
    print(f"wrote {summary['video']}: {summary['frames']} frames ({summary['seconds']:.1f} s); "
          f"episode ended by {ep['end_reason']} after {ep['strides']} strides, "
          f"t = {ep['t']:.1f} s, reward {ep['reward']:+.3f}")
    if summary["still"]:
        print(f"wrote {summary['still']}")
    return 0
