"""A learned policy walks the robot, with the hardware in the loop (``gaitcore walk``).

The backend — the controller core in the Amaranth simulator, its Verilog on Icarus or
Verilator under cocotb, or a model — loads the Q-table, runs greedily (or with
``--epsilon``) and drives the MuJoCo humanoid on the training platform, one control tick per
transaction.  Writes ``walk.json`` and ``walk.csv`` (per-episode figures, the backend and
its wall-clock time), ``walk_paths.png`` and, with ``--video``, a film of the walk.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.jobs import walk_on
from gaitcore.cosim.experiments.straight_walk.report import draw_field
from gaitcore.cosim.experiments.straight_walk.settings import (
    LEGACY_TARGET_BAND_CM, field_of, read_qtable, robot_instance)
from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.platform.field import DEFAULT_FIELD

__all__ = ["walk", "plot_walks"]


def walk(backend: str, qtable, out: Path, *, robot: str = "default", episodes: int = 1,
         seed: int = 1, epsilon: float = 0.0, max_seconds: float = 60.0,
         video: str | None = None, record_goals: bool = False,
         target_band=None) -> dict:
    """Walk ``qtable`` (a CSV path or codes) on ``backend``; write the walk's figures and
    plot into ``out``; return the job's result."""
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
    res = walk_on(backend, job)
    summary = {"backend": backend, "robot": robot, "seed": seed, "epsilon": epsilon,
               "wall_s": res["wall_s"], "episodes": res["rows"],
               "actions": [a.tolist() for a in res["actions"]]}
    atomic_write_json(out / "walk.json", summary)
    keys = [k for k in res["rows"][0] if not isinstance(res["rows"][0][k], (list, dict))]
    runfolder.write_csv(out / "walk.csv", res["rows"], keys)
    plot_walks(res["rows"], res["paths"], out / "walk_paths.png", backend, field)
    return res


def plot_walks(rows, paths, path: Path, backend: str, field=None) -> None:
    fig, ax = pyplot().subplots(figsize=(8, 4.4))
    draw_field(ax, DEFAULT_FIELD if field is None else field)
    for r, p in zip(rows, paths):
        ax.plot(p[:, 0] * 100, p[:, 1] * 100, lw=1.0,
                label=f"ep {r['episode']}: {r['outcome']}, {r['walking_distance_m'] * 100:.0f} cm,"
                      f" offset {r['lateral_offset_m'] * 100:.1f} cm")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"learned policy, {backend} backend in the loop", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)
