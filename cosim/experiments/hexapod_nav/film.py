"""A film of the hexapod navigating Table 9's poses on MuJoCo, with its joint angles:
``gaitcore hexapod film``.

The run is the experiment's (:func:`.navigate.prepare_agents`, :func:`.navigate.navigate_pose`):
fresh bit-true leg agents of one algorithm, parameter set and seed learn to walk on the
kinematic body (``pretrain`` iterations, seconds), then walk the chosen poses on the MuJoCo
hexapod (:class:`~gaitcore.sim.hexapod.steered.SteeredLegPlant`), learning on, the
navigation level steering.  Every control tick is recorded: the 18 joint goals and the
joints' measured angles, the centre of gravity and the heading; frames are taken from the
``track`` camera at ``fps``.

Files under ``out``: ``film.mp4``, ``joints.csv`` (one row per tick), ``joint_angles.png``
(goal against measured, every joint, the first ``window_s`` seconds of the first pose),
``cog.png`` (the paths), ``film.json`` (the poses' figures and the film's).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitcore.files import atomic_output, atomic_write_json, atomic_write_text
from gaitcore.golden.checks import check_int, check_range
from gaitcore.golden.hexapod.geometry import LEG_JOINT_KINDS, LEGS
from gaitcore.golden.hexapod.navigation import START_POSES, check_pose
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.hexapod.joints import JOINTS
from gaitcore.sim.hexapod.steered import SteeredLegPlant
from gaitcore.sim.offscreen import make_renderer

from .navigate import ALGORITHMS, NavSettings, Navigator, navigate_pose, prepare_agents
from .report import POSE_COLOURS

__all__ = ["film_navigation", "joint_figure"]


class _FilmedPlant(SteeredLegPlant):
    """The MuJoCo plant calling ``on_tick(plant, goals)`` after every control tick."""

    on_tick = None

    def apply_angles(self, angles) -> bool:
        fell = super().apply_angles(angles)
        if self.on_tick is not None:
            self.on_tick(self, np.asarray(angles, float).reshape(-1))
        return fell


def film_navigation(out, *, algorithm: str = "watkins", experiment: int = 4, seed: int = 0,
                    poses=(2,), pretrain: int = 2000, fps: int = 25, size=(240, 320),
                    window_s: float = 3.0, settings: NavSettings | None = None,
                    progress=None) -> dict:
    """Film ``poses`` (Table 9's numbers) walked on MuJoCo after learning to walk on the
    kinematic body; write the module's files under ``out``; return ``film.json``'s
    content.  ``progress(pose, result)`` is called after each pose."""
    import imageio.v2 as imageio  # the optional plots extra, needed only to film

    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {tuple(ALGORITHMS)}, got {algorithm!r}")
    check_int("experiment", experiment, 1, 5)
    check_int("seed", seed, 0, 2**31 - 1)
    check_int("fps", fps, 1, 100)
    check_range("window_s", window_s, 0.1, 600.0)
    poses = [check_pose(p) for p in poses]
    if not poses:
        raise ValueError(f"poses must name at least one of {sorted(START_POSES)}")
    height, width = size
    check_int("height", height, 16, 1080)
    check_int("width", width, 16, 1920)
    base = NavSettings() if settings is None else settings
    learn = replace(base, pretrain_iterations=pretrain, plant="kinematic")
    agents, _, pretrain_reward = prepare_agents(algorithm, experiment, seed, learn)
    plant = _FilmedPlant(gait=base.gait)
    navigator = Navigator(base.gait, base.nav, base.bit_true)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dt = plant.config.ctrl_dt
    rows: list[list[float]] = []
    state = {"pose": 0, "t": 0.0, "next": 0.0, "frames": 0, "renderer": None}

    def on_tick(p, goals):
        state["t"] += dt
        x, y, yaw = p.xy_yaw()
        rows.append([state["pose"], round(state["t"], 6), x, y, yaw, *goals,
                     *p.view.joint_angles(p.data)])
        if state["t"] + 1e-9 < state["next"]:
            return
        state["next"] += 1.0 / fps
        if state["renderer"] is None:
            state["renderer"] = make_renderer(p.model, height, width)
        r = state["renderer"]
        r.update_scene(p.data, camera="track")
        writer.append_data(r.render())
        state["frames"] += 1

    plant.on_tick = on_tick
    results = []
    with atomic_output(out / "film.mp4", ".mp4") as tmp:
        writer = imageio.get_writer(tmp, fps=fps, codec="libx264", quality=5,
                                    macro_block_size=16)
        try:
            for pose in poses:
                state["pose"] = pose
                r = navigate_pose(plant, agents, pose, navigator, base.nav)
                results.append(r)
                if progress is not None:
                    progress(pose, r)
        finally:
            writer.close()
            if state["renderer"] is not None:
                state["renderer"].close()
    header = (["pose", "t_s", "cog_x_m", "cog_y_m", "yaw_rad"]
              + [f"goal_{j}" for j in JOINTS] + [f"q_{j}" for j in JOINTS])
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows([int(r[0]), *(f"{v:.7g}" for v in r[1:])] for r in rows)
    atomic_write_text(out / "joints.csv", buf.getvalue())
    table = np.array(rows, dtype=float)
    joint_figure(table, poses[0], window_s, out / "joint_angles.png")
    _cog_figure(results, out / "cog.png")
    summary = {
        "algorithm": algorithm, "experiment": experiment, "seed": seed,
        "pretrain_iterations": pretrain, "pretrain_plant": "kinematic",
        "pretrain_reward_last_tenth": pretrain_reward, "plant": "mujoco",
        "film": {"file": "film.mp4", "frames": state["frames"], "fps": fps,
                 "size": [height, width], "camera": "track"},
        "ticks": len(rows), "simulated_s": round(state["t"], 6),
        "poses": [{k: v for k, v in r.items() if k != "track"} for r in results]}
    atomic_write_json(out / "film.json", summary)
    return summary


def joint_figure(table: np.ndarray, pose: int, window_s: float, path) -> Path:
    """Goal (dashed) and measured (solid) angle of every joint over the first
    ``window_s`` seconds of ``pose`` in ``table`` (the rows of ``joints.csv``): one panel
    per joint kind, the six legs in each."""
    rows = table[table[:, 0] == pose]
    if not len(rows):
        raise ValueError(f"pose {pose} has no ticks in the table")
    t = rows[:, 1] - rows[0, 1] + (rows[1, 1] - rows[0, 1] if len(rows) > 1 else 0.0)
    keep = t <= window_s + 1e-9
    n = len(JOINTS)
    goals, q = rows[keep, 5:5 + n], rows[keep, 5 + n:5 + 2 * n]
    plt = pyplot()
    fig, ax = plt.subplots(len(LEG_JOINT_KINDS), 1, figsize=(9, 8), sharex=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, kind in enumerate(LEG_JOINT_KINDS):
        for i, leg in enumerate(LEGS):
            j = i * len(LEG_JOINT_KINDS) + k
            c = colours[i % len(colours)]
            ax[k].plot(t[keep], np.degrees(q[:, j]), color=c, label=f"L{leg}")
            ax[k].plot(t[keep], np.degrees(goals[:, j]), "--", color=c, lw=0.8)
        ax[k].set_ylabel(f"{kind} (deg)")
    ax[0].legend(ncol=6, fontsize=8)
    ax[0].set_title(f"Joint angles, pose {pose} on MuJoCo: measured (solid) and goal "
                    f"(dashed), first {window_s:g} s")
    ax[-1].set_xlabel("t since the pose's start (s)")
    fig.tight_layout()
    return save_png(fig, path)


def _cog_figure(results: list[dict], path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for r in results:
        tr = r["track"]
        ax.plot(tr[:, 0], tr[:, 1], color=POSE_COLOURS[r["pose"] - 1],
                label=f"pose {r['pose']}: {r['iterations']} iterations, E_y "
                      f"{r['ey'] * 100:.1f} cm, E_theta {math.degrees(r['etheta']):.1f} deg")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax.set_title("Centre of gravity on MuJoCo, one point per iteration")
    fig.tight_layout()
    return save_png(fig, path)
