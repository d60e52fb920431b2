"""A sweep's results: the table (``results.csv``, ``results.json``), the summary
(``summary.json``) and the plots (``plots/<parameter>.png``).

One row per point: its grid values, run seed, status, the experiment's final-stage figures,
whether it meets each goal, its wall time and, if it failed, its error.  The summary
counts the points, gives the share of all points that meet every goal
(``share_meeting_goals``) and names the worst point: among the finished ones, the one that
misses the most goals, ties broken by the largest sum of relative shortfalls
(``|figure - bound| / |bound|`` over the goals it misses); a failed point is worse still.
Each plot shows every figure against one swept parameter: one line per combination of the
other swept parameters (the replicates pooled), the mean over replicates, bars from the
lowest to the highest, the points as dots, the goal dashed.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.sweep import registry
from gaitcore.cosim.experiments.sweep.spec import REPLICATE
from gaitcore.files import atomic_write_json
from gaitcore.plots import pyplot, save_png

__all__ = ["write_results", "goal_flags", "worst", "RESULTS_FILE", "SUMMARY_FILE"]

RESULTS_FILE = "results"
SUMMARY_FILE = "summary.json"


def goal_flags(figures: dict, goals: dict) -> dict:
    """``{"<figure>_goal_met": bool}`` for each goal."""
    out = {}
    for key, (op, bound) in goals.items():
        v = figures[key]
        out[f"{key}_goal_met"] = bool(v >= bound if op == ">=" else v <= bound)
    return out


def _shortfall(figures: dict, goals: dict) -> tuple[int, float]:
    missed, total = 0, 0.0
    for key, (op, bound) in goals.items():
        gap = (bound - figures[key]) if op == ">=" else (figures[key] - bound)
        if gap > 0:
            missed += 1
            total += gap / max(abs(bound), 1e-12)
    return missed, total


def worst(rows: list[dict], goals: dict) -> dict | None:
    """The worst row (see the module's docstring), or None if there is none."""
    if not rows:
        return None

    def badness(r):
        if r["status"] != "done":
            return (len(goals) + 1, 0.0)
        return _shortfall(r["figures"], goals)
    return max(rows, key=badness)


def _row(r: dict, grid_keys, adapter) -> dict:
    row = {"name": r["name"], "status": r["status"], **{k: r["values"][k] for k in grid_keys},
           "run_seed": r["run_seed"]}
    figures = r.get("figures") or {}
    for k in adapter.FIGURES:
        row[k] = figures.get(k)
    flags = goal_flags(figures, adapter.GOALS) if r["status"] == "done" else \
        {f"{k}_goal_met": None for k in adapter.GOALS}
    row.update(flags)
    row["goals_met"] = all(flags.values()) if r["status"] == "done" else None
    row["wall_s"] = r.get("wall_s")
    row["error"] = r.get("error", "")
    return row


def write_results(out: Path, sweep, results: list[dict]) -> dict:
    """Write the table, the summary and the plots of ``results`` (one per point, in grid
    order); return the summary."""
    out = Path(out)
    adapter = registry.get(sweep.experiment)
    grid_keys = list(sweep.grid)
    rows = [_row(r, grid_keys, adapter) for r in results]
    runfolder.write_rows(out, rows, list(rows[0]), stem=RESULTS_FILE)
    done = [r for r in results if r["status"] == "done"]
    meeting = [r for r in rows if r["goals_met"]]
    bad = worst(results, adapter.GOALS)
    summary = {
        "experiment": sweep.experiment, "points": len(rows), "done": len(done),
        "failed": len(rows) - len(done),
        "share_meeting_goals": len(meeting) / len(rows),
        "goals": {k: f"{op} {bound:g}" for k, (op, bound) in adapter.GOALS.items()},
        "worst_point": None if bad is None else {
            "name": bad["name"], "values": bad["values"], "status": bad["status"],
            "figures": bad.get("figures"), "error": bad.get("error")},
        "failed_points": [{"name": r["name"], "error": r["error"]} for r in rows
                          if r["status"] == "failed"],
        "point_wall_s": [r["wall_s"] for r in rows],
    }
    atomic_write_json(out / SUMMARY_FILE, summary)
    plot_results(out / "plots", sweep, results, adapter)
    return summary


def plot_results(folder: Path, sweep, results: list[dict], adapter) -> None:
    """``folder/<parameter>.png`` for each swept parameter (the replicates' own plot when
    they are all that is swept)."""
    swept = [k for k in sweep.grid if k != REPLICATE] or [REPLICATE]
    done = [r for r in results if r["status"] == "done"]
    if not done:
        return
    plt = pyplot()
    for param in swept:
        others = [k for k in swept if k != param]
        xs = sweep.grid[param]
        # A line between values only where they are numbers: robots are categories.
        numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs) \
            and param != "robot"
        fig, axes = plt.subplots(1, len(adapter.FIGURES),
                                 figsize=(3.2 * len(adapter.FIGURES), 3.4), squeeze=False)
        combos = list(itertools.product(*(sweep.grid[k] for k in others)))
        for (key, label), ax in zip(adapter.FIGURES.items(), axes[0]):
            for ci, combo in enumerate(combos):
                fixed = dict(zip(others, combo))
                means, lows, highs, pos = [], [], [], []
                for i, x in enumerate(xs):
                    vs = [r["figures"][key] for r in done if r["values"][param] == x
                          and all(r["values"][k] == v for k, v in fixed.items())]
                    if not vs:
                        continue
                    shift = 0.08 * (ci - (len(combos) - 1) / 2)
                    ax.plot([i + shift] * len(vs), vs, ".", color=f"C{ci % 10}", alpha=0.4)
                    pos.append(i + shift)
                    means.append(np.mean(vs))
                    lows.append(np.mean(vs) - min(vs))
                    highs.append(max(vs) - np.mean(vs))
                name = ", ".join(f"{k} {v}" for k, v in fixed.items()) or None
                if pos:
                    ax.errorbar(pos, means, yerr=[lows, highs], fmt="o-" if numeric else "o", color=f"C{ci % 10}",
                                capsize=3, ms=4, lw=1, label=name)
            if key in adapter.GOALS:
                ax.axhline(adapter.GOALS[key][1], color="0.4", ls="--", lw=0.8)
            ax.set_xticks(range(len(xs)), [_tick(x) for x in xs], rotation=45, fontsize=7)
            ax.set_xlabel(param)
            ax.set_title(label, fontsize=9)
            ax.grid(alpha=0.3)
        if len(combos) > 1:
            axes[0][0].legend(fontsize=6)
        fig.suptitle(f"final stage against {param} (mean over replicates, bars: lowest to "
                     f"highest; dashed: goal)", fontsize=9)
        fig.tight_layout()
        save_png(fig, folder / f"{param}.png")


def _tick(x) -> str:
    s = Path(x).stem if isinstance(x, str) and x.endswith(".toml") else str(x)
    return s if len(s) <= 14 else s[:13] + "…"
