"""``gaitcore walk``: a learned policy walks the robot, with the hardware in the loop.

The backend — the controller core in the Amaranth simulator, its Verilog on Icarus or
Verilator under cocotb, or a model — loads the Q-table, runs greedily (or with
``--epsilon``) and drives the MuJoCo humanoid on the training platform, one control tick per
transaction.  Writes ``walk.json`` and ``walk.csv`` (per-episode figures, the backend and
its wall-clock time), ``walk_paths.png`` and, with ``--video``, a film of the walk.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from gaitcore.files import atomic_write_json, atomic_write_text, ensure_out_dir

__all__ = ["configure", "run"]


def configure(parser) -> None:
    from gaitcore.cosim.hil import BACKENDS
    parser.add_argument("--backend", default="icarus", choices=BACKENDS,
                        help="controller: amaranth, icarus or verilator (the hardware), "
                             "fixed or float (models); default icarus")
    parser.add_argument("--qtable", required=True, help="Q-table CSV (from gaitcore train)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--robot", default="default", help="robot instance (default)")
    parser.add_argument("--episodes", type=int, default=1, help="walks (1..100, default 1)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the set-down and noise")
    parser.add_argument("--epsilon", type=float, default=0.0,
                        help="exploration rate while walking (default 0: greedy)")
    parser.add_argument("--max-seconds", type=float, default=60.0,
                        help="longest walk (s of simulated time)")
    parser.add_argument("--video", metavar="FILE.mp4", help="film the walk")
    parser.add_argument("--target-band", type=float, nargs=2, metavar=("LO", "HI"),
                        default=None, help="target region LO <= y < HI in cm past the "
                                           "target line (default 34 85, as gaitcore train)")


def walk(backend: str, qtable, out: Path, *, robot: str = "default", episodes: int = 1,
         seed: int = 1, epsilon: float = 0.0, max_seconds: float = 60.0,
         video: str | None = None, record_goals: bool = False,
         target_band=None) -> dict:
    from gaitcore.cosim.hil import run_backend
    from gaitcore.cosim.train import LEGACY_TARGET_BAND_CM, field_of, read_qtable, robot_instance

    if not 1 <= episodes <= 100:
        raise ValueError(f"--episodes must be in [1, 100], got {episodes}")
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"--epsilon must be in [0, 1], got {epsilon}")
    if not 1.0 <= max_seconds <= 600.0:
        raise ValueError(f"--max-seconds must be in [1, 600], got {max_seconds}")
    if video is not None and not str(video).lower().endswith(".mp4"):
        raise ValueError(f"--video must name an .mp4 file, got {video}")
    robot_instance(robot)
    q = read_qtable(qtable) if not isinstance(qtable, np.ndarray) else qtable
    out = ensure_out_dir(out, "--out")
    settings = {"robot": robot, "seed": int(seed), "alpha": 0.3, "gamma": 0.9, "lam": 0.0,
                "epsilon": float(epsilon), "algorithm": "q",
                "target_band_cm": [float(v) for v in (target_band or LEGACY_TARGET_BAND_CM)]}
    field = field_of(settings)
    job = {"kind": "walk", "settings": settings, "episodes": episodes,
           "epsilon": float(epsilon), "qtable": q.tolist(),
           "max_ticks": int(round(max_seconds * 100)), "record_goals": record_goals,
           "video": str(Path(video).resolve()) if video else None,
           "label": f"{backend}"}
    res = run_backend(backend, job)
    summary = {"backend": backend, "robot": robot, "seed": seed, "epsilon": epsilon,
               "wall_s": res["wall_s"], "episodes": res["rows"],
               "actions": [a.tolist() for a in res["actions"]]}
    atomic_write_json(out / "walk.json", summary)
    buf = io.StringIO()
    keys = [k for k in res["rows"][0] if not isinstance(res["rows"][0][k], (list, dict))]
    w = csv.DictWriter(buf, fieldnames=keys, extrasaction="ignore")
    w.writeheader()
    w.writerows(res["rows"])
    atomic_write_text(out / "walk.csv", buf.getvalue())
    plot_walks(res["rows"], res["paths"], out / "walk_paths.png", backend, field)
    return res


def plot_walks(rows, paths, path: Path, backend: str, field=None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gaitcore.cosim.report import _field, _save
    from gaitcore.sim.platform.field import DEFAULT_FIELD

    fig, ax = plt.subplots(figsize=(8, 4.4))
    _field(ax, DEFAULT_FIELD if field is None else field)
    for r, p in zip(rows, paths):
        ax.plot(p[:, 0] * 100, p[:, 1] * 100, lw=1.0,
                label=f"ep {r['episode']}: {r['outcome']}, {r['walking_distance_m'] * 100:.0f} cm,"
                      f" offset {r['lateral_offset_m'] * 100:.1f} cm")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"learned policy, {backend} backend in the loop", fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def run(args) -> int:
    res = walk(args.backend, args.qtable, Path(args.out), robot=args.robot,
               episodes=args.episodes, seed=args.seed, epsilon=args.epsilon,
               max_seconds=args.max_seconds, video=args.video, target_band=args.target_band)
    for r in res["rows"]:
        print(f"episode {r['episode']}: {r['outcome']} after {r['duration_s']:.1f} s, "
              f"walked {r['walking_distance_m'] * 100:.1f} cm, lateral offset "
              f"{r['lateral_offset_m'] * 100:.1f} cm ({args.backend}, "
              f"{res['wall_s']:.1f} s wall)")
    print(f"wrote {args.out}/walk.json, walk.csv, walk_paths.png"
          + (f", {args.video}" if args.video else ""))
    return 0
