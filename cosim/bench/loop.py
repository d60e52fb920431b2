"""``gaitcore bench loop``: real-time factor of every closed-loop backend, side by side.

Each backend walks the same job (the default robot from the start cell, a fixed random
Q-table, exploration on) for the same simulated time; ``realtime_factor`` is simulated
seconds per wall-clock second of the walk itself (configuration, table load and the walk;
not the Verilog build or simulator start-up).  Physics (MuJoCo) and the platform are part of
every figure, so ``float``/``fixed`` show the ceiling the plant sets.

It is also the long equivalence check: every hardware backend's servo commands
(``servo_commands_equal_fixed``, over the ticks both walked), and where it walked as long as
``fixed`` its decisions and final Q-table (``actions_equal_fixed``, ``qtable_equal_fixed``),
are compared with the bit-true model's; ``--seconds 40`` walks a whole episode.
"""

from __future__ import annotations

import shutil

import numpy as np

from gaitcore.cosim.experiments.straight_walk.jobs import walk_on
from gaitcore.cosim.loop.ports import BACKENDS
from gaitcore.golden.learner import Q_FMT


def configure(parser):
    parser.add_argument("--seconds", type=float, default=3.0,
                        help="simulated seconds per backend (default 3)")
    parser.add_argument("--amaranth-seconds", type=float, default=1.0,
                        help="simulated seconds for the (slow) Amaranth simulator (default 1)")
    parser.add_argument("--backends", default=",".join(BACKENDS),
                        help="comma-separated backends (default all)")


def job(seconds: float, seed: int = 7) -> dict:
    rng = np.random.default_rng(seed)
    q = Q_FMT.to_int(rng.uniform(-0.5, 0.5, (60, 9)))
    return {"kind": "walk",
            "settings": {"robot": "default", "seed": seed, "alpha": 0.3, "gamma": 0.9,
                         "lam": 0.0, "epsilon": 0.2, "algorithm": "q"},
            "episodes": 1, "epsilon": 0.2, "qtable": q.tolist(),
            "max_ticks": int(round(seconds * 100)), "record_goals": True}


def run(args) -> dict:
    seconds = 1.0 if args.quick else args.seconds
    am_seconds = min(seconds, 0.5 if args.quick else args.amaranth_seconds)
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    for b in backends:
        if b not in BACKENDS:
            raise ValueError(f"--backends: unknown backend {b!r}; valid: {', '.join(BACKENDS)}")
    rtf, sim_s, wall, same, same_act, same_q = {}, {}, {}, {}, {}, {}
    ref = None
    for b in backends:
        if b == "verilator" and shutil.which("verilator") is None:
            print("bench loop: verilator not on PATH (. scripts/env.sh); skipped")
            rtf[b] = None
            continue
        s = am_seconds if b == "amaranth" else seconds
        res = walk_on(b, job(s))
        ticks = res["rows"][0]["ticks"]
        sim_s[b] = ticks / 100
        wall[b] = res["wall_s"]
        rtf[b] = sim_s[b] / wall[b]
        if b == "fixed":
            ref = res
        if ref is not None and b not in ("float", "fixed"):
            n = min(len(ref["goals"][0]), len(res["goals"][0]))
            same[b] = bool(np.array_equal(ref["goals"][0][:n], res["goals"][0][:n]))
            if n == len(ref["goals"][0]) == len(res["goals"][0]):
                # The same walk: the decisions taken and the table learnt must match too.
                same_act[b] = bool(np.array_equal(ref["actions"][0], res["actions"][0]))
                same_q[b] = bool(np.array_equal(ref["q"], res["q"]))
        print(f"{b:10s} {sim_s[b]:5.2f} s simulated in {wall[b]:7.2f} s: "
              f"real-time factor {rtf[b]:.3g}")
    return {"realtime_factor": rtf, "simulated_s": sim_s, "wall_s": wall,
            "servo_commands_equal_fixed": same, "actions_equal_fixed": same_act,
            "qtable_equal_fixed": same_q}
