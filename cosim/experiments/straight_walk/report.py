"""Plots and the report of a training run (paper 000, Table 6 and Figs. 21-23, Table 7)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments.straight_walk.settings import (actions_of, field_of,
                                                               heading_camera)
from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.golden.learner import Q_FMT
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.platform.field import DEFAULT_FIELD

__all__ = ["stages", "stage_figures", "stage_table", "write_report", "plot_paths",
           "plot_curves", "plot_qtable", "bin_labels", "draw_field"]

STAGES = ("initial", "middle", "final")


def stages(n: int) -> list[tuple[str, int, int]]:
    """Thirds of a run of ``n`` episodes, as the paper's 0-200, 201-400, 401-594."""
    edges = [0, n // 3, (2 * n) // 3, n]
    return [(name, edges[k], edges[k + 1]) for k, name in enumerate(STAGES)]


def stage_figures(part: list[dict]) -> dict:
    """The figures of a stage's episodes (docs/results.md's tables)."""
    dist = np.array([r["walking_distance_m"] for r in part]) * 100
    off = np.array([r["lateral_offset_m"] for r in part]) * 100
    dev = np.array([r["mean_path_deviation_m"] for r in part]) * 100
    return {
        "walking_distance_cm": float(dist.mean()), "lateral_offset_cm": float(off.mean()),
        "mean_path_deviation_cm": float(dev.mean()),
        "target_fraction": float(np.mean([r["outcome"] == "target" for r in part])),
        "fall_fraction": float(np.mean([r["outcome"] == "fall" for r in part])),
        "mean_reward": float(np.mean([r["reward"] for r in part])),
    }


def stage_table(rows: list[dict]) -> list[dict]:
    out = []
    for name, lo, hi in stages(len(rows)):
        part = rows[lo:hi]
        if part:
            out.append({"stage": name, "episodes": f"{lo}-{hi - 1}", "count": len(part),
                        **stage_figures(part)})
    return out


def draw_field(ax, field) -> None:
    """The field on ``ax`` in cm: grid, boundary, target region, start cell and line."""
    from matplotlib.patches import Rectangle  # matplotlib: the optional plots extra

    w, h, c = field.length, field.width, field.cell
    for x in np.arange(0, w + 1e-9, c):
        ax.axvline(x * 100, color="0.88", lw=0.5, zorder=0)
    for y in np.arange(0, h + 1e-9, c):
        ax.axhline(y * 100, color="0.88", lw=0.5, zorder=0)
    ax.add_patch(Rectangle((0, 0), w * 100, h * 100, fill=False, color="0.3", lw=1))
    ax.add_patch(Rectangle((c * 100, c * 100), (w - 2 * c) * 100, (h - 2 * c) * 100,
                           fill=False, color="0.55", lw=0.8, ls="--"))
    y0, y1 = field.target_y
    ax.add_patch(Rectangle((field.target_line_x * 100, y0 * 100),
                           (w - field.target_line_x) * 100, (y1 - y0) * 100,
                           color="tab:green", alpha=0.25, lw=0))
    sx, sy = field.start
    ax.plot([sx * 100], [sy * 100], "k*", ms=9, zorder=5)
    ax.axhline(sy * 100, color="tab:green", lw=0.6, ls=":")
    ax.set_xlim(-5, w * 100 + 5)
    ax.set_ylim(-5, h * 100 + 5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")


def plot_paths(rows, paths, path: Path, field=None) -> None:
    plt = pyplot()
    colours = {"target": "tab:green", "danger": "tab:red", "fall": "tab:purple",
               "timeout": "tab:orange"}
    fig, axes = plt.subplots(3, 1, figsize=(8, 11))
    for ax, (name, lo, hi), st in zip(axes, stages(len(rows)), stage_table(rows) + [None] * 3):
        draw_field(ax, DEFAULT_FIELD if field is None else field)
        for r, p in zip(rows[lo:hi], paths[lo:hi]):
            p = np.asarray(p, dtype=float)
            ax.plot(p[:, 0] * 100, p[:, 1] * 100, color=colours.get(r["outcome"], "k"),
                    lw=0.7, alpha=0.6)
        if st:
            ax.set_title(f"{name} stage, episodes {st['episodes']}: distance "
                         f"{st['walking_distance_cm']:.1f} cm, lateral offset "
                         f"{st['lateral_offset_cm']:.1f} cm, target "
                         f"{100 * st['target_fraction']:.0f} %", fontsize=9)
    fig.suptitle("Walking paths by stage (green: target, red: danger, purple: fall)")
    fig.tight_layout()
    save_png(fig, path)


def plot_curves(rows, path: Path) -> None:
    plt = pyplot()
    ep = np.array([r["episode"] for r in rows])
    dist = np.array([r["walking_distance_m"] for r in rows]) * 100
    off = np.array([r["lateral_offset_m"] for r in rows]) * 100
    dev = np.array([r["mean_path_deviation_m"] for r in rows]) * 100
    hit = np.array([r["outcome"] == "target" for r in rows], dtype=float)
    k = max(1, min(20, len(rows) // 5))

    def smooth(v):
        return np.convolve(v, np.ones(k) / k, mode="valid") if len(v) >= k else v

    xs = ep[k - 1:] if len(ep) >= k else ep
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axes[0].plot(ep, dist, ".", color="0.6", ms=3)
    axes[0].plot(xs, smooth(dist), color="tab:blue")
    axes[0].set_ylabel("walking distance (cm)")
    axes[1].plot(ep, off, ".", color="0.6", ms=3, label="end lateral offset")
    axes[1].plot(xs, smooth(off), color="tab:red", label=f"offset, mean of {k}")
    axes[1].plot(xs, smooth(dev), color="tab:orange", label=f"mean path deviation, mean of {k}")
    axes[1].set_ylabel("cm")
    axes[1].legend(fontsize=8)
    axes[2].plot(xs, 100 * smooth(hit), color="tab:green")
    axes[2].set_ylabel(f"reached target (%), mean of {k}")
    axes[2].set_xlabel("episode")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("Learning curves")
    fig.tight_layout()
    save_png(fig, path)


def bin_labels(edges) -> list[str]:
    """What each heading bin holds, e.g. ``heading < -8``, ``-8 <= heading < 8``."""
    edges = list(edges)
    if not edges:
        return [""]
    return ([f"heading < {edges[0]:g}"]
            + [f"{a:g} <= heading < {b:g}" for a, b in zip(edges, edges[1:])]
            + [f"heading >= {edges[-1]:g}"])


def _greedy_grid(ax, fig, q, title: str, actions=ACTION_PHI, rows_only: bool = False) -> None:
    """The greedy phi of each of the 60 cells of ``q`` (60 rows) on ``ax``; ``rows_only``:
    of each of the field's 5 rows (5 rows of ``q``, one column)."""
    nx, ny = (1 if rows_only else DEFAULT_FIELD.n_states_x), DEFAULT_FIELD.n_states_y
    greedy = np.argmax(q, axis=1).reshape(ny, nx)
    best = q.max(axis=1).reshape(ny, nx)
    visited = np.any(q != 0, axis=1).reshape(ny, nx)
    im = ax.imshow(np.where(visited, best, np.nan), origin="lower", cmap="viridis",
                   extent=(0.5, nx + 0.5, 0.5, ny + 0.5))
    for dy in range(ny):
        for dx in range(nx):
            if visited[dy, dx]:
                ax.text(dx + 1, dy + 1, f"{actions[greedy[dy, dx]]:+d}", ha="center",
                        va="center", color="w", fontsize=9)
    ax.set_ylabel("row dy + 1")
    if rows_only:
        ax.set_xticks([])
    ax.set_title(title, fontsize=10)
    fig.colorbar(im, ax=ax, shrink=0.6)


def plot_qtable(q_codes, path: Path, edges=(), actions=ACTION_PHI,
                rows_only: bool = False) -> None:
    """Q(s, a) of every state (as Table 7) and the greedy phi per cell: one field of cells
    per heading bin (``edges``, degrees; none: paper 000's 60 states, one field), one
    column per action (``actions``, phi in degrees); ``rows_only``: per bin the field's
    rows (``--state row-heading``)."""
    plt = pyplot()
    q = Q_FMT.to_float(np.asarray(q_codes))
    cells = DEFAULT_FIELD.n_states_y if rows_only else DEFAULT_FIELD.n_states
    bins = len(edges) + 1
    if q.shape[0] != cells * bins:
        raise ValueError(f"a Q-table of {q.shape[0]} states is not {bins} heading bins of "
                         f"{cells} {'rows' if rows_only else 'cells'}")
    if q.shape[1] != len(actions):
        raise ValueError(f"a Q-table of {q.shape[1]} actions is not the {len(actions)} "
                         f"of {list(actions)}")
    fig = plt.figure(figsize=(12, 6.5 if bins == 1 else 1.5 + 3.2 * bins))
    grid = fig.add_gridspec(bins, 2, width_ratios=[1, 1.6])
    a0 = fig.add_subplot(grid[:, 0])
    lim = max(1e-6, float(np.abs(q).max()))
    im = a0.imshow(q, aspect="auto", cmap="RdBu", vmin=-lim, vmax=lim)
    a0.set_xticks(range(len(actions)), [f"{p:+d}" for p in actions])
    step = bins if rows_only else 5 * bins
    a0.set_yticks(range(0, q.shape[0], step), [str(s + 1) for s in range(0, q.shape[0], step)])
    a0.set_xlabel("action phi (deg)")
    a0.set_ylabel("state s (paper numbering, 1..60)" if bins == 1 else
                  f"state s + 1 (1..{q.shape[0]}: "
                  f"{'row + 5' if rows_only else 'cell + 60'} * heading bin)")
    a0.set_title("Q(s, a) (as Table 7)")
    for b in range(1, bins):
        a0.axhline(b * cells - 0.5, color="k", lw=0.8)
    fig.colorbar(im, ax=a0, shrink=0.8)
    title = "greedy phi per cell (colour: max Q; blank: never updated)"
    for b, label in enumerate(bin_labels(edges)):
        ax = fig.add_subplot(grid[b, 1])
        _greedy_grid(ax, fig, q[b * cells:(b + 1) * cells],
                     title if bins == 1 else f"heading bin {b}: {label} deg", actions,
                     rows_only)
        if b == bins - 1:
            ax.set_xlabel("every column (the row alone)" if rows_only else
                          "column dx + 1 (the start cell is column 1, row 3)")
    if bins > 1:
        fig.suptitle(title[0].upper() + title[1:] + ", one field per heading bin", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)


def write_report(out: Path, rows, paths, q_codes, settings: dict) -> None:
    out = Path(out)
    field = field_of(settings)
    plot_paths(rows, paths, out / "paths_by_stage.png", field)
    plot_curves(rows, out / "learning_curves.png")
    camera = heading_camera(settings)
    actions = actions_of(settings)
    rows_only = settings.get("state") == "row-heading"
    plot_qtable(q_codes, out / "qtable_heatmap.png",
                edges=() if camera is None else camera.edges_deg, actions=actions,
                rows_only=rows_only)
    table = stage_table(rows)
    state = [] if camera is None else [
        f"State: {'row dy + 5' if rows_only else 'cell + 60'} * heading bin, "
        f"{q_codes.shape[0]} states; the bins "
        f"({', '.join(f'{b} {lab}' for b, lab in enumerate(bin_labels(camera.edges_deg)))}"
        f", degrees) of the overhead camera's heading, noise {camera.noise_deg:g} degrees "
        f"(one standard deviation).", ""]
    if actions != ACTION_PHI:
        state += [f"Actions: phi = {', '.join(f'{p:+d}' for p in actions)} degrees "
                  f"({len(actions)}; paper 000's are {', '.join(f'{p:+d}' for p in ACTION_PHI)}).",
                  ""]
    lines = ["# Training report", "",
             f"Settings: `{settings}`", "", *state,
             f"{len(rows)} episodes. Walking distance: along x from the start to the end "
             "position. Lateral offset: the end position's distance from the straight line "
             "through the start cell along x. Mean path deviation: that distance averaged "
             "over the whole walk (docs/results.md). Target region: past x = "
             f"{100 * field.target_line_x:.0f} cm with {100 * field.target_y[0]:.0f} <= y < "
             f"{100 * field.target_y[1]:.0f} cm.", "",
             "| stage | episodes | walking distance (cm) | lateral offset (cm) | "
             "mean path deviation (cm) | reached target | fell | mean reward |",
             "|---|---|---|---|---|---|---|---|"]
    for st in table:
        lines.append(f"| {st['stage']} | {st['episodes']} | {st['walking_distance_cm']:.1f} | "
                     f"{st['lateral_offset_cm']:.1f} | {st['mean_path_deviation_cm']:.1f} | "
                     f"{100 * st['target_fraction']:.0f} % | {100 * st['fall_fraction']:.0f} % "
                     f"| {st['mean_reward']:.3f} |")
    lines += ["", "Paper 000, Table 6 (594 episodes): initial 95.4 / 22.8 cm, middle "
              "100.0 / 21.1 cm, final 148.8 / 14.8 cm (distance / lateral offset).", "",
              "![paths](paths_by_stage.png)", "", "![curves](learning_curves.png)", "",
              "![q-table](qtable_heatmap.png)", ""]
    atomic_write_text(out / "report.md", "\n".join(lines))
    atomic_write_json(out / "stages.json", table)
