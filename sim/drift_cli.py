"""``gaitcore drift``: the untrained walk (phi = 0) of robot instances, as figures and a plot.

Each run sets the robot down on the start cell facing +x and walks it open loop, alone on
a flat floor, until it crosses the target line, falls or has walked ``--max-strides`` gait
cycles.  Writes ``walk.json`` (per run and summary), ``walk.csv`` (per run) and
``drift.png`` (top view of every run's sway-averaged torso path over the field's grid).
"""

from __future__ import annotations

import csv
import dataclasses
import io

import numpy as np

from gaitcore.files import atomic_write_bytes, atomic_write_json, atomic_write_text, ensure_out_dir

__all__ = ["configure", "run"]


def configure(parser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--robot", action="append", metavar="CONFIG",
                        help="robot instance: a shipped name (default, perfect, seed1, ...) "
                             "or a TOML file; repeat for several (default: default and "
                             "perfect)")
    parser.add_argument("--runs", type=int, default=20,
                        help="seeded runs per robot (1..200, default 20)")
    parser.add_argument("--max-strides", type=int, default=40,
                        help="gait cycles at most per run (1..200, default 40)")


def _check_int(name: str, v, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ValueError(f"{name} must be an integer in {lo}..{hi}, got {v!r}")
    return v


def _finite_or_none(v: float) -> float | None:
    """JSON has no NaN: a figure that was never reached is null."""
    return round(float(v), 4) if np.isfinite(v) else None


def run(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from tqdm import tqdm

    from gaitcore.sim.humanoid.drift import straight_walk
    from gaitcore.sim.humanoid.instances import load_instance
    from gaitcore.sim.humanoid.walker import WALK_GAIT, robot_alone
    from gaitcore.sim.platform.field import DEFAULT_FIELD as F

    runs = _check_int("--runs", args.runs, 1, 200)
    max_strides = _check_int("--max-strides", args.max_strides, 1, 200)
    out = ensure_out_dir(args.out)
    robots = args.robot or ["default", "perfect"]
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
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "walk.csv", buf.getvalue())

    fig, ax = plt.subplots(figsize=(9, 5))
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
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(out / "drift.png", buf.getvalue())

    for name, s in summary.items():
        print(f"{name}: walked >= 150 cm without a fall in "
              f"{100 * s['walked_150cm_without_fall']:.0f} % of {s['runs']} runs; drifted "
              f"> {100 * F.cell:.0f} cm before the target line in "
              f"{100 * s['drifted_more_than_a_cell']:.0f} %; largest offset "
              f"{100 * s['max_lateral_m']['min']:.1f}..{100 * s['max_lateral_m']['max']:.1f} cm")
    print(f"wrote {out / 'walk.json'}, {out / 'walk.csv'}, {out / 'drift.png'}")
    return 0
