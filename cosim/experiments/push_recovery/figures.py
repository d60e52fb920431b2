"""Paper 002's Fig. 7 (pitch, pitch rate, activation, gradient, step size over a run, the
pushes marked) and Fig. 8 (the learnt map B_p over pitch x pitch rate at S_x = 0, with the
states each shown step trained), with their numbers as CSV/JSON."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments.runfolder import write_csv
from gaitcore.files import atomic_write_json
from gaitcore.plots import pyplot, save_png

from .loop import BalanceRun

__all__ = ["fig7", "fig8", "fig8_steps"]


def fig7(run: BalanceRun, path: Path) -> Path:
    """Fig. 7 to ``path`` (PNG) and its numbers to ``fig7_ticks.csv``, ``fig7_steps.csv``."""
    plt = pyplot()
    fig, ax = plt.subplots(5, 1, figsize=(9, 10), sharex=True)
    t = run.t
    ax[0].plot(t, run.theta, lw=0.8, label="estimated")
    ax[0].plot(t, run.theta_true, lw=0.6, alpha=0.6, label="MuJoCo")
    ax[0].set_ylabel("trunk pitch (rad)")
    ax[0].legend(loc="upper left", fontsize=8)
    ax[1].plot(t, run.rate, lw=0.6)
    ax[1].set_ylabel("pitch rate (rad/s)")
    ax[2].plot(t, run.activation, lw=0.9, label="A_p latched")
    ax[2].plot(t, run.query, lw=0.5, alpha=0.6, label="S_x + B_p(x) each tick")
    ax[2].set_ylabel("activation A_p (m)")
    ax[2].legend(loc="upper left", fontsize=8)
    st = run.steps
    te = [s.t_end for s in st]
    ax[3].stem(te, [s.gradient for s in st], basefmt=" ", markerfmt=".")
    ax[3].set_ylabel("gradient G (rad)")
    ax[4].plot(te, [s.step_size for s in st], ".-", lw=0.8)
    ax[4].set_ylabel("step size S_Ex (m)")
    ax[4].set_xlabel("time (s)")
    for a in ax:
        for h in run.config.push_times:
            a.axvline(h, color="r", lw=0.8)
        for f in run.falls:
            a.axvline(f, color="k", ls=":", lw=0.8)
    ax[0].set_title(f"push recovery, seed {run.seed} (red: pushes, dotted: falls)")
    out = save_png(fig, path)
    write_csv(path.parent / "fig7_ticks.csv",
              [dict(t=a, theta=b, theta_true=c, rate=d, activation=e, query=f)
               for a, b, c, d, e, f in zip(t, run.theta, run.theta_true, run.rate,
                                           run.activation, run.query)],
              ("t", "theta", "theta_true", "rate", "activation", "query"))
    write_csv(path.parent / "fig7_steps.csv",
              [dict(index=s.index, t_start=s.t_start, t_end=s.t_end, stride=s.stride,
                    theta_end=s.theta_end, step_size=s.step_size, gradient=s.gradient,
                    fallen=s.fallen, learnt=s.learnt) for s in st],
              ("index", "t_start", "t_end", "stride", "theta_end", "step_size", "gradient",
               "fallen", "learnt"))
    return out


def fig8_steps(run: BalanceRun) -> list[int]:
    """The steps Fig. 8 shows: the last before each push and the two after it (or those
    up to the fall)."""
    chosen = []
    for h in run.config.push_times:
        before = [s.index for s in run.steps if s.t_end <= h]
        after = [s.index for s in run.steps if s.t_end > h][:2]
        chosen += before[-1:] + after
    return sorted(set(chosen))


def fig8(run: BalanceRun, path: Path, n: int = 41) -> Path:
    """Fig. 8 to ``path`` (PNG) and the maps on their grid to ``fig8.json``."""
    plt = pyplot()
    maps = dict(run.maps)
    steps = [k for k in fig8_steps(run) if k in maps]
    th = np.linspace(-0.6, 0.8, n)
    rt = np.linspace(-3.0, 4.0, n)
    cols = 3
    rows = max(1, -(-len(steps) // cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.4 * rows), squeeze=False)
    data = {"theta": th.tolist(), "rate": rt.tolist(), "maps": []}
    vmax = 1e-3
    grids = []
    for k in steps:
        g = np.array([[maps[k].predict((a, b, 0.0)) for a in th] for b in rt])
        grids.append(g)
        vmax = max(vmax, float(np.abs(g).max()))
    for ax, k, g in zip(axes.flat, steps, grids):
        im = ax.pcolormesh(th, rt, g, cmap="RdBu_r", vmin=-vmax, vmax=vmax, shading="auto")
        s = run.steps[k]
        ax.plot(s.states[:, 0], s.states[:, 1], "k.", ms=2)
        ax.set_title(f"step {k} (ends {s.t_end:.2f} s, G {s.gradient:+.2f})", fontsize=9)
        ax.set_xlabel("pitch (rad)")
        ax.set_ylabel("pitch rate (rad/s)")
        data["maps"].append({"step": k, "t_end": s.t_end, "gradient": s.gradient,
                             "b_p": g.tolist(), "states": s.states[:, :2].tolist()})
    for ax in list(axes.flat)[len(steps):]:
        ax.axis("off")
    if grids:
        fig.colorbar(im, ax=axes, label="B_p (m of stride)")
    out = save_png(fig, path)
    atomic_write_json(path.parent / "fig8.json", data)
    return out
