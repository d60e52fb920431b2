"""The navigation experiment's run folder: runs, tables beside the paper's, CoG plots.

Written into ``--out``: ``runs.json`` (every run's per-pose figures; the CoG tracks of the
first seed only), ``poses.csv`` (one row per run and pose), ``navigate.json`` (the summary:
per algorithm and experiment ``success_rate``, ``ey_abs_mean_m``, ``etheta_abs_mean_rad``,
``iterations_median`` and per-pose statistics beside the paper's numbers), ``report.md``
(Tables 14-19 as mean +- sd over seeds with success rates, beside the paper's) and
``cog_{algorithm}_exp{n}.png`` (the paper's Figs. 12-21 and 30-39: the CoG's path, y and
heading against iterations, per pose; the track numbers are in ``runs.json``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments.hexapod_nav.paper import TABLES
from gaitcore.cosim.experiments.runfolder import write_csv
from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.golden.hexapod.navigation import START_POSES
from gaitcore.plots import pyplot, save_png

__all__ = ["POSE_COLOURS", "compact_runs", "write_report", "agreement_figure"]

#: The paper's pose colours (Sect. 5.1.1.1): red, blue, yellow, green, olive green, black,
#: pink, light blue.
POSE_COLOURS = ("red", "blue", "gold", "green", "olive", "black", "hotpink", "lightskyblue")
NAMES = {"sarsa-lambda": "SARSA(λ)", "watkins": "Q(λ) (Watkins)"}


def compact_runs(runs: list[dict]) -> list[dict]:
    """Runs for ``runs.json``: tracks (rounded to 0.1 mm and 0.1 mrad) kept for each
    setting's lowest seed only."""
    first = {}
    for r in runs:
        key = (r["algorithm"], r["experiment"])
        first[key] = min(first.get(key, r["seed"]), r["seed"])
    out = []
    for r in runs:
        keep = r["seed"] == first[(r["algorithm"], r["experiment"])]
        poses = []
        for p in r["poses"]:
            q = {k: v for k, v in p.items() if k != "track"}
            if keep:
                q["track"] = np.round(np.asarray(p["track"]), 4).tolist()
            poses.append(q)
        out.append({**r, "poses": poses})
    return out


def _pm(s: dict, digits: int) -> str:
    return f"{s['mean']:.{digits}f} ± {s['sd']:.{digits}f}"


def _table(summary: dict, alg: str, key: str, digits: int, title: str) -> list[str]:
    lines = [f"**{title}**", "",
             "| experiment (α, γ, λ) | " + " | ".join(f"pose {p}" for p in START_POSES) + " |",
             "|---|" + "---|" * len(START_POSES)]
    for exp, s in summary[alg].items():
        cells = []
        for p in START_POSES:
            ps = s["poses"][str(p)]
            paper = ps["paper"][key]
            ours = _pm(ps[key], digits) if key != "iterations" else (
                f"{ps['iterations']['median']:.0f} ({_pm(ps['iterations'], 1)})")
            cells.append(f"{ours} [{paper:g}] {ps['success_rate'] * 100:.0f} %")
        lines.append(f"| {exp} ({s['alpha']:g}, {s['gamma']:g}, {s['lambda']:g}) | "
                     + " | ".join(cells) + " |")
    return lines + [""]


def _cog_figure(runs: list[dict], alg: str, exp: int, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    seeds = sorted(r["seed"] for r in runs)
    for r in runs:
        bold = r["seed"] == seeds[0]
        for p in r["poses"]:
            if "track" not in p:
                continue
            tr = np.asarray(p["track"])
            c = POSE_COLOURS[p["pose"] - 1]
            k = np.arange(len(tr))
            ax[0].plot(tr[:, 0], tr[:, 1], color=c, lw=1.4 if bold else 0.5,
                       label=f"pose {p['pose']}" if bold else None)
            ax[1].plot(k, tr[:, 1], color=c, lw=1.2)
            ax[2].plot(k, np.unwrap(tr[:, 2]), color=c, lw=1.2)
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    ax[0].set_title("CoG path")
    ax[0].legend(fontsize=7, ncol=2)
    ax[1].set_xlabel("iteration")
    ax[1].set_ylabel("y (m)")
    ax[1].axhspan(-0.1, 0.1, color="0.85")
    ax[1].set_title("position (cf. Figs. 12, 14, ... / 30, 32, ...)")
    ax[2].set_xlabel("iteration")
    ax[2].set_ylabel("heading θ (rad)")
    ax[2].axhspan(-0.1, 0.1, color="0.85")
    ax[2].set_title("orientation (cf. Figs. 13, 15, ... / 31, 33, ...)")
    fig.suptitle(f"{NAMES[alg]}, experiment {exp}: seed {seeds[0]}")
    fig.tight_layout()
    return save_png(fig, path)


def write_report(out: Path, runs: list[dict], summary: dict, settings: dict,
                 command: str, comparison: dict | None = None) -> list[Path]:
    """Write the run folder's files (module docstring); returns the figures."""
    out = Path(out)
    compact = compact_runs(runs)
    atomic_write_json(out / "runs.json", compact)
    rows = [{"algorithm": r["algorithm"], "experiment": r["experiment"], "seed": r["seed"],
             **{k: p[k] for k in ("pose", "iterations", "reached", "success", "ey",
                                  "etheta", "falls")}}
            for r in runs for p in r["poses"]]
    write_csv(out / "poses.csv", rows, list(rows[0]))
    atomic_write_json(out / "navigate.json", {"command": command, "settings": settings,
                                              "summary": summary,
                                              "comparison": comparison or {}})
    figs = []
    for alg in summary:
        for exp in summary[alg]:
            rs = [r for r in compact if r["algorithm"] == alg and str(r["experiment"]) == exp]
            figs.append(_cog_figure(rs, alg, int(exp), out / f"cog_{alg}_exp{exp}.png"))
    lines = ["# Paper 003's navigation experiment", "", f"Command: `{command}`", "",
             "Settings: " + ", ".join(f"{k} {v}" for k, v in settings.items()
                                      if k not in ("nav", "gait")), "",
             f"Navigation: {settings['nav']}", "", f"Gait: {settings['gait']}", ""]
    lines += ["## Summary per algorithm and experiment", "",
              "| algorithm | experiment (α, γ, λ) | seeds | success | mean abs E_y (m) | "
              "mean abs E_θ (rad) | median iterations |", "|---|---|---|---|---|---|---|"]
    for alg, exps in summary.items():
        for exp, s in exps.items():
            lines.append(f"| {NAMES[alg]} | {exp} ({s['alpha']:g}, {s['gamma']:g}, "
                         f"{s['lambda']:g}) | {len(s['seeds'])} | {s['success_rate'] * 100:.1f} % "
                         f"| {s['ey_abs_mean_m']:.4f} | {s['etheta_abs_mean_rad']:.4f} | "
                         f"{s['iterations_median']:.0f} |")
    if comparison:
        lines += ["", "## Q(λ) against SARSA(λ) across seeds", "",
                  f"Best sets: Q(λ) experiment {comparison['best_experiment']['watkins']}, "
                  f"SARSA(λ) experiment {comparison['best_experiment']['sarsa-lambda']}. "
                  "Per run (one seed, its eight poses averaged): mean ± sd over runs; "
                  "p: two-sided permutation test of the difference in means over runs "
                  "(10,000 relabellings).", "",
                  "| runs | figure | Q(λ) | SARSA(λ) | p |", "|---|---|---|---|---|"]
        for name in ("best", "pooled"):
            c = comparison[name]
            lines.append(f"| {name} | success | {c['success_rate']['watkins'] * 100:.1f} % | "
                         f"{c['success_rate']['sarsa-lambda'] * 100:.1f} % | |")
            for key, label, d in (("iterations", "mean iterations", 1),
                                  ("ey_abs", "mean abs E_y (m)", 4),
                                  ("etheta_abs", "mean abs E_θ (rad)", 4)):
                lines.append(f"| {name} ({c['runs']['watkins']} and "
                             f"{c['runs']['sarsa-lambda']} runs) | {label} | "
                             f"{c[key]['watkins_mean']:.{d}f} ± {c[key]['watkins_sd']:.{d}f} | "
                             f"{c[key]['sarsa_mean']:.{d}f} ± {c[key]['sarsa_sd']:.{d}f} | "
                             f"{c[key]['p_value']:.4f} |")
    lines += ["", "## Per pose, beside the paper", "",
              "Each cell: ours as mean ± sd over seeds (iterations: median, then mean ± sd), "
              "[the paper's single number], our success rate.", ""]
    for alg in summary:
        t_ey, t_th, t_it = TABLES[alg]
        lines += _table(summary, alg, "ey", 4, f"{NAMES[alg]}: E_y (m), paper's Table {t_ey}")
        lines += _table(summary, alg, "etheta", 4,
                        f"{NAMES[alg]}: E_θ (rad), paper's Table {t_th}")
        lines += _table(summary, alg, "iterations", 0,
                        f"{NAMES[alg]}: iterations, paper's Table {t_it}")
    lines += ["## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figs] + [""]
    atomic_write_text(out / "report.md", "\n".join(lines))
    return figs


def agreement_figure(agreement: dict, path: Path) -> Path:
    """The CoG paths of :func:`plant_agreement`: kinematic solid, MuJoCo dashed."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 5))
    for pose, r in agreement.items():
        c = POSE_COLOURS[int(pose) - 1]
        for name, style in (("kinematic", "-"), ("mujoco", "--")):
            tr = np.asarray(r["tracks"][name])
            ax.plot(tr[:, 0], tr[:, 1], style, color=c, lw=1.2,
                    label=f"pose {pose} {name}")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Tripod + navigation level: kinematic body (solid) against MuJoCo (dashed)")
    ax.legend(fontsize=6, ncol=4)
    fig.tight_layout()
    return save_png(fig, path)
