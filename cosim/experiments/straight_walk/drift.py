"""The untrained walk (phi = 0) of robot instances, as figures and a plot (``gaitcore drift``).

Each run sets the robot down on the start cell facing +x and walks it open loop, alone on
a flat floor, until it crosses the target line, falls or has walked ``--max-strides`` gait
cycles.  Writes ``walk.json`` (per run and summary), ``walk.csv`` (per run) and
``drift.png`` (top view of every run's sway-averaged torso path over the field's grid).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from tqdm import tqdm

from gaitcore.cosim.experiments.runfolder import write_csv
from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.golden.checks import check_int
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.humanoid.drift import straight_walk
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT, robot_alone
from gaitcore.sim.platform.field import DEFAULT_FIELD as F

__all__ = ["drift"]


def _finite_or_none(v: float) -> float | None:
    """JSON has no NaN: a figure that was never reached is null."""
    return round(float(v), 4) if np.isfinite(v) else None


def drift(out, robots=None, runs: int = 20, max_strides: int = 40) -> dict:
    """Seeded untrained walks of each robot into the folder ``out``; return the summary per
    robot (also in ``walk.json``, with every run; ``walk.csv``; ``drift.png``)."""
    runs = check_int("--runs", runs, 1, 200)
    max_strides = check_int("--max-strides", max_strides, 1, 200)
    out = ensure_out_dir(out)
    robots = robots or ["default", "perfect"]
    instances = [load_instance(r) for r in robots]

    rows, summary, paths = [], {}, {}
    window = 2 * WALK_GAIT.ticks_gait
    with tqdm(total=runs * len(instances), desc="walks", unit="run") as bar:
        for inst in instances:
            md = robot_alone(inst, WALK_GAIT)
            res = []
            for seed in range(runs):
                w = straight_walk(inst, seed=seed, max_strides=max_strides, model_data=md)
                res.append(w)
                rows.append({"robot": inst.name, "seed": seed, "fell": w.fell,
                             "distance_m": round(w.distance, 4),
                             "x_distance_m": round(w.x_distance, 4),
                             "max_lateral_m": round(w.max_lateral, 4),
                             "lateral_at_150cm_m": _finite_or_none(w.lateral_at),
                             "reached_line": w.reached_line,
                             "strides": w.result.strides})
                paths.setdefault(inst.name, []).append(w.result.smoothed_xy(window))
                bar.update()
            walked = [not w.fell and w.distance >= 1.5 for w in res]
            drifted = [w.max_lateral > F.cell for w in res]
            lat = np.array([w.max_lateral for w in res])
            summary[inst.name] = {
                "runs": runs,
                "walked_150cm_without_fall": float(np.mean(walked)),
                "drifted_more_than_a_cell": float(np.mean(drifted)),
                "max_lateral_m": {"min": float(lat.min()), "median": float(np.median(lat)),
                                  "max": float(lat.max())},
                "lateral_at_150cm_m_max": _finite_or_none(
                    max((w.lateral_at for w in res if np.isfinite(w.lateral_at)),
                        default=float("nan"))),
                "distance_m_min": float(min(w.distance for w in res)),
                "instance": inst.summary(),
            }

    atomic_write_json(out / "walk.json", {"gait": dataclasses.asdict(WALK_GAIT), "start": F.start,
                                          "target_line_x": F.target_line_x,
                                          "summary": summary, "runs": rows})
    write_csv(out / "walk.csv", rows, list(rows[0]))
    plot_drift(paths, out / "drift.png")
    return summary


def plot_drift(paths: dict, path) -> None:
    """Top view of every run's path over the field's grid."""
    fig, ax = pyplot().subplots(figsize=(9, 5))
    for k in range(F.n_cells_x + 1):
        ax.axvline(100 * k * F.cell, color="0.88", lw=0.6, zorder=0)
    for k in range(F.n_cells_y + 1):
        ax.axhline(100 * k * F.cell, color="0.88", lw=0.6, zorder=0)
    ax.axvline(100 * F.target_line_x, color="tab:blue", lw=1.2, label="target line")
    ax.axhspan(100 * (F.start[1] - F.cell), 100 * (F.start[1] + F.cell), color="tab:green",
               alpha=0.08, label="one cell either side")
    colours = ["tab:red", "tab:gray", "tab:purple", "tab:orange", "tab:olive"]
    for (name, ps), c in zip(paths.items(), colours):
        for i, p in enumerate(ps):
            ax.plot(100 * p[:, 0], 100 * p[:, 1], color=c, lw=0.8, alpha=0.7,
                    label=f"{name} ({len(ps)} runs)" if i == 0 else None)
    ax.plot(100 * F.start[0], 100 * F.start[1], "ko", ms=4, label="start")
    ax.set(xlim=(0, 100 * F.length), ylim=(0, 100 * F.width), aspect="equal",
           xlabel="x (cm)", ylabel="y (cm)",
           title="Untrained walk (phi = 0), torso path averaged over a gait cycle")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    save_png(fig, path, bbox_inches="tight")
