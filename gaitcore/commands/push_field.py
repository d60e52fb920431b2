"""``gaitcore push-field``: paper 002's balance learner (and the lateral reflex) walking paper
000's field under its turning learner (:mod:`gaitcore.cosim.experiments.push_recovery.
field`; issue 15's third goal)."""

from __future__ import annotations

import json
from pathlib import Path

from gaitcore.cosim.experiments.push_recovery.field import DEFAULTS, field_run
from gaitcore.cosim.loop.ports import BACKENDS
from gaitcore.files import atomic_write_json

__all__ = ["configure", "run"]

D = DEFAULTS


def configure(parser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="run folder (required)")
    parser.add_argument("--episodes", type=int, default=20,
                        help="episodes of the run, 1..2000 (default 20)")
    parser.add_argument("--robot", default=D["robot"],
                        help="robot instance: a name under sim/humanoid/robots, or a TOML "
                             f"file (default {D['robot']}, a 2.6-degree knee error)")
    parser.add_argument("--backend", choices=BACKENDS, default=D["backend"],
                        help="the controller: the float models, the bit-true ones (the "
                             "hardware's codes), or the field core (the turning learner "
                             "over the push controller) on the Amaranth simulator, Icarus "
                             "or Verilator, every cmd, the Q-table and the map checked "
                             f"against the bit-true model (default {D['backend']})")
    parser.add_argument("--seed", type=int, default=D["seed"],
                        help=f"run seed (episode seeds, the LFSR) (default {D['seed']})")
    parser.add_argument("--qtable", default=D["qtable"],
                        help="the turning learner's start: 'shipped' (paper 000's learnt "
                             "table, the demo's), 'zero', or a Q-table CSV (default "
                             f"{D['qtable']})")
    parser.add_argument("--epsilon", type=float, default=D["epsilon"],
                        help=f"first exploration rate, [0, 1] (default {D['epsilon']})")
    parser.add_argument("--epsilon-final", type=float, default=D["epsilon_final"],
                        help=f"final exploration rate, [0, 1] (default {D['epsilon_final']})")
    parser.add_argument("--epsilon-decay", type=int, default=D["epsilon_decay"],
                        help="episodes of the linear decay, >= 1 (default "
                             f"{D['epsilon_decay']})")
    parser.add_argument("--max-seconds", type=float, default=D["max_seconds"],
                        help=f"episode time limit, s, [1, 600] (default {D['max_seconds']})")
    parser.add_argument("--eta", type=float, default=D["eta"],
                        help="eq. 5's learning rate, m/rad, > 0 (default "
                             f"{D['eta']}: the push runs' 0.3 makes forward walks fall)")
    parser.add_argument("--lateral-gain", type=float, default=D["lateral_gain"],
                        help="the lateral reflex's gain, m/rad, [0, 0.5]; 0: off (default "
                             f"{D['lateral_gain']})")
    parser.add_argument("--s-cmd", type=float, default=D["s_cmd"],
                        help="the commanded step size S_x, m, [-0.1, 0.1] (default "
                             f"{D['s_cmd']}: the straight walk's stride)")
    parser.add_argument("--init-d", type=float, default=D["init_d"],
                        help=f"LWPR kernel metric, > 0 (default {D['init_d']})")
    parser.add_argument("--actions", type=int, nargs="+", default=D["actions_deg"],
                        help="phi (whole degrees) of each of the turning learner's actions, "
                             "as the shipped table's nine indices (default "
                             f"{' '.join(map(str, D['actions_deg']))}: paper 000's)")
    parser.add_argument("--no-turning", action="store_true",
                        help="phi stays 0: the turning learner's decisions do not reach the "
                             "gait (default off)")
    parser.add_argument("--no-balance", action="store_true",
                        help="B_p stays 0: the stride is S_x every step (default off)")
    parser.add_argument("--json", metavar="FILE",
                        help="also write the summary to FILE (default none)")
    parser.add_argument("--resume", action="store_true",
                        help="go on with a stopped run in --out (default off)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (default off)")


def run(args) -> int:
    settings = {"robot": args.robot, "backend": args.backend, "seed": args.seed,
                "qtable": args.qtable, "epsilon": args.epsilon,
                "epsilon_final": args.epsilon_final, "epsilon_decay": args.epsilon_decay,
                "max_seconds": args.max_seconds, "eta": args.eta,
                "lateral_gain": args.lateral_gain, "s_cmd": args.s_cmd,
                "init_d": args.init_d, "learn": not args.no_balance,
                "actions_deg": args.actions, "turning": not args.no_turning}
    out = Path(args.out)
    rows, summary = field_run(settings, args.episodes, out, resume=args.resume,
                              progress=not args.quiet)
    if args.json:
        atomic_write_json(args.json, summary)
    print(json.dumps(summary, indent=2))
    print(f"wrote {out}/field.json, episodes.csv, paths.png, distance.png, report.md")
    return 0
