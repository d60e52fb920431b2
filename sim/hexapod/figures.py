"""Figures of the hexapod: its tripod gait, and the body paths of its walks (matplotlib)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from gaitcore.golden.hexapod.gait import TripodGait, foot_offsets, in_stance
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.hexapod.walker import HexapodWalk
from gaitcore.sim.path import in_start_frame

__all__ = ["gait_figure", "walk_figure"]


def gait_figure(gait: TripodGait, path, cycles: int = 2, dt: float = 0.001) -> Path:
    """Phase diagram (legs on the ground), foot offsets over time and the foot's loop,
    for a walk from rest, ``cycles`` gait cycles."""
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= 20:
        raise ValueError(f"cycles must be an integer in [1, 20], got {cycles!r}")
    plt = pyplot()
    t = np.arange(0.0, cycles * gait.period + dt / 2, dt)
    stance = in_stance(gait, t)
    off = foot_offsets(gait, t)
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), height_ratios=(1.0, 1.4, 1.4))
    for j, leg in enumerate(LEGS):
        on = stance[:, j]
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            ax[0].broken_barh([(t[a], t[b - 1] - t[a])], (leg - 0.4, 0.8),
                              color="0.2" if leg % 2 else "tab:orange")
    ax[0].set_yticks(LEGS, [f"L{leg}" for leg in LEGS])
    ax[0].invert_yaxis()
    ax[0].set_xlim(t[0], t[-1])
    ax[0].set_title(f"Tripod gait (Table 5): bars = foot on the ground; T = {gait.period} s, "
                    f"beta = {gait.duty}")
    for j, style in ((0, "-"), (1, "--")):
        ax[1].plot(t, off[:, j, 0] * 100, style, color="tab:blue", label=f"L{j + 1} dx")
        ax[1].plot(t, off[:, j, 2] * 100, style, color="tab:red", label=f"L{j + 1} dz")
    ax[1].set_xlabel("t since the walk began (s)")
    ax[1].set_ylabel("foot offset (cm)")
    ax[1].set_xlim(t[0], t[-1])
    ax[1].legend(ncol=4, fontsize=8)
    ax[1].set_title("Foot offsets from neutral, walking frame (legs 1, 3, 5 alike; 2, 4, 6 "
                    "alike)")
    steady = t >= gait.period / 2
    ax[2].plot(off[steady, 0, 0] * 100, off[steady, 0, 2] * 100, color="tab:purple")
    ax[2].plot(off[~steady, 0, 0] * 100, off[~steady, 0, 2] * 100, ":", color="tab:purple",
               label="L1, start from rest")
    ax[2].plot(off[~steady, 1, 0] * 100, off[~steady, 1, 2] * 100, ":", color="tab:green",
               label="L2, start from rest (half swing)")
    ax[2].set_aspect("equal")
    ax[2].set_xlabel("dx, forward relative to the body (cm)")
    ax[2].set_ylabel("dz, up (cm)")
    ax[2].legend(fontsize=8)
    ax[2].set_title(f"Foot loop seen from the body: stroke {gait.stroke * 100:.3g} cm, "
                    f"F_C = {gait.clearance * 100:.3g} cm")
    fig.tight_layout()
    return save_png(fig, path)


def walk_figure(walks: Mapping[str, HexapodWalk], path) -> Path:
    """Centre-of-gravity paths of walks in their start frames, and forward progress over
    time against ``V_R t``."""
    if not walks:
        raise ValueError("walks must name at least one walk")
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(8, 7))
    for name, w in walks.items():
        fl = in_start_frame(w.cog[:, :2], w.yaw)
        label = name if w.metrics is None else (
            f"{name}: {w.metrics.forward_speed:.3f} m/s, drift {w.metrics.lateral * 100:.1f} "
            f"cm, heading {np.degrees(w.metrics.heading_change):.1f} deg")
        ax[0].plot(fl[:, 0], fl[:, 1] * 100, label=label)
        ax[1].plot(w.t, fl[:, 0], label=name)
    w0 = next(iter(walks.values()))
    ax[1].plot(w0.t, w0.gait.speed * w0.t, "k:", label=f"V_R t (V_R = {w0.gait.speed} m/s)")
    ax[0].set_xlabel("forward (m)")
    ax[0].set_ylabel("lateral, left (cm)")
    ax[0].set_title("Centre of gravity, start frame; metrics over whole cycles after the "
                    "first")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("t since the walk began (s)")
    ax[1].set_ylabel("CoG forward (m)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    return save_png(fig, path)
