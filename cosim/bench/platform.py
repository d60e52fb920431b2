"""``gaitcore bench platform``: how well and how cheaply the platform follows the walking robot.

The default robot walks the untrained gait (phi = 0) from the start cell under the platform,
once with ideal tracking and once with the rendered camera.  Figures:

* ``tracking_max_err_frac_x_<mode>``, ``..._y_<mode>``: largest marker pixel error over the
  walk as a fraction of the image width (x) and height (y); the issue asks for <= 0.10;
* ``tracking_p95_err_frac_<mode>``: 95th percentile of the larger of the two fractions;
* ``camera_minus_ideal_max_px``: largest difference between what the camera measured and
  the projection of the marker, over the camera walk;
* ``rope_max_tension_walking_n`` and ``rope_min_slack_m``: the rope must stay slack;
* ``platform_update_us_ideal`` and ``platform_update_us_camera``: CPU time of
  :meth:`Platform.update` per control tick (the camera's includes rendering);
* ``platform_share_of_tick_ideal``: that time as a share of a whole control tick (walker,
  physics and platform), the cost of following the robot in ideal mode.

``--plot FILE.png`` draws the errors over time against the 10 % band, and the marker area
against eq. 13's area band.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from gaitcore.plots import pyplot, save_png
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.robot import build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker
from gaitcore.sim.platform.field import DEFAULT_FIELD
from gaitcore.sim.platform.gantry import Platform, PlatformState
from gaitcore.sim.platform.scene import build_scene_mjcf
from gaitcore.sim.platform.tracking import IdealTracker

__all__ = ["configure", "run", "follow_walk"]


def configure(parser) -> None:
    parser.add_argument("--seconds", type=float, default=15.0,
                        help="walk length with ideal tracking (s, default 15; --quick: 3)")
    parser.add_argument("--camera-seconds", type=float, default=8.0,
                        help="walk length with camera tracking (s, default 8; --quick: 2)")
    parser.add_argument("--robot", default="default",
                        help="robot config: shipped name or TOML file (default: default)")
    parser.add_argument("--plot", metavar="FILE.png", help="also draw the tracking errors")


def follow_walk(instance, tracking: str, seconds: float, compare_ideal: bool = False) -> dict:
    """Walk ``seconds`` under the platform; per camera frame: time, errors, area."""

    gait = WALK_GAIT
    model = mujoco.MjModel.from_xml_string(build_scene_mjcf(
        build_robot_mjcf(instance, stand_height=gait.height)))
    data = mujoco.MjData(model)
    walker = Walker(model, data, instance, gait, seed=0)
    platform = Platform(model, data, tracking=tracking)
    h = platform.handles
    walker.reset(*DEFAULT_FIELD.start, DEFAULT_FIELD.start_yaw)
    near, far = platform.config.follow_depth
    mk = h.marker_pos(data)
    h.set_gantry(data, mk[0], mk[1], mk[2] + 0.5 * (near + far))
    mujoco.mj_forward(model, data)
    platform.begin_operation("bench")
    ideal = IdealTracker(model, handles=h) if compare_ideal else None
    rows, diffs = [], []
    tension, slack = 0.0, np.inf
    t_platform = t_total = 0.0
    last = None
    while walker.time < seconds and platform.state is PlatformState.OPERATION:
        c0 = time.process_time()
        walker.tick(0.0)
        c1 = time.process_time()
        platform.update(fallen=walker.fallen())
        c2 = time.process_time()
        t_platform += c2 - c1
        t_total += c2 - c0
        tension = max(tension, h.rope_tension(data))
        slack = min(slack, h.rope_slack(data))
        m = platform.measurement
        if m is not last and m.found:
            rows.append((walker.time, m.x_err, m.y_err, m.area))
            if ideal is not None:
                i = ideal.measure(data)
                diffs.append(max(abs(m.x_err - i.x_err), abs(m.y_err - i.y_err)))
        last = m
    cam = platform.tracker.camera
    out = {
        "rows": np.array(rows), "diffs": np.array(diffs), "tension": tension, "slack": slack,
        "ticks": walker.ticks, "t_platform": t_platform, "t_total": t_total,
        "width": cam.width, "height": cam.height, "area_min": platform.area_min,
        "area_max": platform.area_max, "walked": float(walker.torso_xy()[0] -
                                                       DEFAULT_FIELD.start[0]),
        "state": platform.state.value,
    }
    platform.close()
    return out


def _fractions(r: dict) -> tuple[np.ndarray, np.ndarray]:
    return np.abs(r["rows"][:, 1]) / r["width"], np.abs(r["rows"][:, 2]) / r["height"]


def _plot(path, runs: dict) -> None:
    plt = pyplot()

    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for mode, r in runs.items():
        t = r["rows"][:, 0]
        axes[0].plot(t, r["rows"][:, 1] / r["width"], label=f"{mode}", lw=1)
        axes[1].plot(t, r["rows"][:, 2] / r["height"], label=f"{mode}", lw=1)
        axes[2].plot(t, r["rows"][:, 3], label=f"{mode}", lw=1)
    for ax, what in ((axes[0], "x_err / width"), (axes[1], "y_err / height")):
        ax.axhspan(-0.1, 0.1, color="tab:green", alpha=0.12, label="10% of the image")
        ax.set_ylabel(what)
        ax.set_ylim(-0.15, 0.15)
        ax.legend(loc="upper right", fontsize=8)
    r = next(iter(runs.values()))
    axes[2].axhspan(r["area_min"], r["area_max"], color="tab:orange", alpha=0.15,
                    label="[area_min, area_max] (eq. 13)")
    axes[2].set_ylabel("marker area (px)")
    axes[2].set_xlabel("walking time (s)")
    axes[2].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Platform following the default robot (phi = 0): marker in the "
                      "gantry camera")
    fig.tight_layout()
    save_png(fig, path)


def run(args) -> dict:
    seconds = 3.0 if args.quick else args.seconds
    cam_seconds = 2.0 if args.quick else args.camera_seconds
    for name, v in (("--seconds", seconds), ("--camera-seconds", cam_seconds)):
        if not 0.5 <= v <= 600:
            raise ValueError(f"{name} must be in [0.5, 600] s, got {v}")
    inst = load_instance(args.robot)
    runs = {"ideal": follow_walk(inst, "ideal", seconds),
            "camera": follow_walk(inst, "camera", cam_seconds, compare_ideal=True)}
    figures = {"what": "default robot walking phi = 0 from the start cell under the platform",
               "robot": inst.name}
    for mode, r in runs.items():
        fx, fy = _fractions(r)
        figures[f"walk_seconds_{mode}"] = round(r["ticks"] * 0.01, 2)
        figures[f"walked_m_{mode}"] = round(r["walked"], 3)
        figures[f"tracking_max_err_frac_x_{mode}"] = round(float(fx.max()), 4)
        figures[f"tracking_max_err_frac_y_{mode}"] = round(float(fy.max()), 4)
        figures[f"tracking_p95_err_frac_{mode}"] = round(
            float(np.percentile(np.maximum(fx, fy), 95)), 4)
        figures[f"platform_update_us_{mode}"] = round(1e6 * r["t_platform"] / r["ticks"], 1)
    figures["camera_minus_ideal_max_px"] = round(float(runs["camera"]["diffs"].max()), 3)
    figures["rope_max_tension_walking_n"] = max(r["tension"] for r in runs.values())
    figures["rope_min_slack_m"] = round(min(r["slack"] for r in runs.values()), 4)
    figures["platform_share_of_tick_ideal"] = round(
        runs["ideal"]["t_platform"] / runs["ideal"]["t_total"], 4)
    figures["area_band_px"] = [round(runs["ideal"]["area_min"], 2),
                               round(runs["ideal"]["area_max"], 2)]
    if args.plot:
        _plot(args.plot, runs)
        figures["plot"] = args.plot
    return figures
