"""``gaitcore push``: paper 002's push-recovery experiment in closed loop
(:mod:`gaitcore.cosim.experiments.push_recovery`): the protocol over seeds, its figures
(Fig. 7 and 8), a film of a push, report.md and the JSON figures."""

from __future__ import annotations

import dataclasses
import json
import shlex
import sys
from pathlib import Path

from gaitcore.cosim.experiments.push_recovery.figures import fig7, fig8
from gaitcore.cosim.loop.ports import BACKENDS, HARDWARE_BACKENDS
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.cosim.experiments.push_recovery.protocol import protocol
from gaitcore.cosim.experiments.push_recovery.report import write_report
from gaitcore.cosim.experiments.push_recovery.sweep import sweep
from gaitcore.cosim.experiments.push_recovery.video import film_push
from gaitcore.files import atomic_write_json

__all__ = ["configure", "run"]

D = LoopConfig()


def configure(parser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="run folder (required)")
    parser.add_argument("--seeds", type=int, default=10,
                        help="runs of the protocol, seeds 0..N-1, 1..100 (default 10)")
    parser.add_argument("--json", metavar="FILE",
                        help="also write the figures to FILE (default none)")
    parser.add_argument("--duration", type=float, default=D.duration,
                        help=f"run length, s, pushes must fall inside (default {D.duration})")
    parser.add_argument("--push-times", type=float, nargs="+", default=list(D.push_times),
                        help=f"hit times, s (default {' '.join(map(str, D.push_times))})")
    parser.add_argument("--mass-scale", type=float, default=D.mass_scale,
                        help="pendulum mass over the robot-scaled paper pendulum's, (0, 5] "
                             f"(default {D.mass_scale})")
    parser.add_argument("--eta", type=float, default=D.eta,
                        help=f"eq. 5's learning rate, m/rad, > 0 (default {D.eta})")
    parser.add_argument("--init-d", type=float, default=D.init_d,
                        help=f"LWPR kernel metric, > 0 (default {D.init_d})")
    parser.add_argument("--g-floor", type=float, default=D.g_floor,
                        help="no learning from a step whose |G| is below this, rad, >= 0 "
                             f"(default {D.g_floor}: the paper's rule)")
    parser.add_argument("--recent-s", type=float, default=D.recent_s,
                        help="train only a step's last RECENT_S s of states, (0, 1] "
                             "(default: every state, the paper's)")
    parser.add_argument("--period", type=float, default=D.period,
                        help="the in-place gait's step period, s, [0.2, 0.6] (default "
                             "paper 000's 0.44)")
    parser.add_argument("--lateral-gain", type=float, default=D.lateral_gain,
                        help="the lateral reflex: waist offset per rad of the torso roll's "
                             "deviation from the make's nominal roll, m/rad, [0, 0.5]; every "
                             "backend (docs/push-recovery.md; default "
                             f"{D.lateral_gain}: off)")
    parser.add_argument("--backend", choices=BACKENDS, default=D.backend,
                        help="the controller: the float models, the bit-true one (the "
                             "hardware's codes; no --g-floor, --recent-s), or the push "
                             "controller's core on the Amaranth simulator, Icarus or "
                             "Verilator, every tick checked against the bit-true model "
                             f"(default {D.backend})")
    parser.add_argument("--untrained", action="store_true",
                        help="B_p stays 0 (no learning): how often each push fells the "
                             "robot (default off)")
    parser.add_argument("--sweep", action="store_true",
                        help="also sweep push sizes and phases, untrained against trained "
                             "(default off)")
    parser.add_argument("--sweep-sizes", type=float, nargs="+", default=[0.25, 0.5, 0.75],
                        help="mass scales of the sweep (default 0.25 0.5 0.75)")
    parser.add_argument("--sweep-phases", type=float, nargs="+", default=[0.2, 0.8],
                        help="push phases within the step, [0, 1) (default 0.2 0.8)")
    parser.add_argument("--no-video", action="store_true",
                        help="skip the film of the second push (default: film it)")
    parser.add_argument("--resume", action="store_true",
                        help="go on with a stopped run in --out (default off)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars (default off)")


def run(args) -> int:
    if not 1 <= args.seeds <= 100:
        raise ValueError(f"--seeds must be in 1..100, got {args.seeds}")
    for p in args.sweep_phases:
        if not 0 <= p < 1:
            raise ValueError(f"--sweep-phases must each be in [0, 1), got {p}")
    config = LoopConfig(duration=args.duration, push_times=tuple(args.push_times),
                        mass_scale=args.mass_scale, eta=args.eta, init_d=args.init_d,
                        g_floor=args.g_floor, recent_s=args.recent_s, period=args.period,
                        learn=not args.untrained, lateral_gain=args.lateral_gain,
                        backend=args.backend)
    out = Path(args.out)
    rows, summary, first = protocol(out, args.seeds, config, resume=args.resume,
                                    progress=not args.quiet)
    fig7(first, out / "fig7.png")
    fig8(first, out / "fig8.png")
    result = {"summary": summary, "runs": rows}
    if args.sweep:
        result["sweep"] = sweep(config, args.sweep_sizes, args.sweep_phases,
                                progress=not args.quiet)
        atomic_write_json(out / "sweep.json", result["sweep"])
        for k in ("max_impulse_untrained_ns", "max_impulse_trained_ns", "impulse_ratio",
                  "pushes_to_learn", "return_to_zero_s"):
            result[k] = result["sweep"][k]
    if not args.no_video:
        # The film's frames are drawn in this process: a hardware backend's run is filmed
        # on the bit-true model, which its every tick equals (``equal_bittrue``).
        film = (dataclasses.replace(config, backend="fixed")
                if config.backend in HARDWARE_BACKENDS else config)
        result["video"] = film_push(out / "push.mp4", film, 0,
                                    push=len(config.push_times) - 1)
        result["video_backend"] = film.backend
    result["equal_bittrue"] = summary["equal_bittrue"]
    atomic_write_json(out / "push.json", result)
    if args.json:
        atomic_write_json(args.json, result)
    write_report(out, config, rows, summary, result.get("sweep"),
                 "gaitcore push " + " ".join(shlex.quote(a) for a in sys.argv[2:]))
    print(json.dumps(summary, indent=2))
    print(f"wrote {out}/push.json, runs.csv, fig7.png, fig8.png, report.md")
    return 0
