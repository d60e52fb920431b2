"""``gaitcore bench sim``: how much faster than real time the robot walks in simulation.

The figure of issue 6 item 7 is ``realtime_factor``: simulated seconds per CPU second of
this process (one core: MuJoCo and the Python loop are single-threaded) while the default
robot walks open loop in the training scene and the platform follows it with ideal
tracking.  CPU time rather than wall-clock time, so that other jobs on a shared machine do
not count against it; the wall-clock figure is reported beside it.
"""

from __future__ import annotations

import time

import mujoco

from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.robot import build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, robot_alone
from gaitcore.sim.platform.field import DEFAULT_FIELD
from gaitcore.sim.platform.gantry import Platform
from gaitcore.sim.platform.scene import build_scene_mjcf

__all__ = ["configure", "run"]


def configure(parser) -> None:
    parser.add_argument("--strides", type=int, default=25,
                        help="gait cycles to walk in each measurement (default 25; "
                             "--quick: 4)")
    parser.add_argument("--robot", default="default",
                        help="robot instance config: a shipped name or a TOML file "
                             "(default: default)")


def _measure(step) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of ``step()``."""
    cpu, wall = time.process_time(), time.perf_counter()
    step()
    return time.process_time() - cpu, time.perf_counter() - wall


def run(args) -> dict:
    strides = 4 if args.quick else args.strides
    if isinstance(strides, bool) or not 1 <= strides <= 1000:
        raise ValueError(f"--strides must be an integer in 1..1000, got {strides!r}")
    inst = load_instance(args.robot)
    gait = WALK_GAIT

    # Robot alone on a floor: the robot's share.
    model, data = robot_alone(inst, gait)
    w = Walker(model, data, inst, gait, seed=0)

    def walk_alone():
        for _ in range(strides):
            w.stride(0.0)

    cpu_a, wall_a = _measure(walk_alone)
    sim_a = w.time

    # Robot, field, gantry and platform with ideal tracking.
    scene = build_scene_mjcf(build_robot_mjcf(inst, stand_height=gait.height))
    model = mujoco.MjModel.from_xml_string(scene)
    data = mujoco.MjData(model)
    w = Walker(model, data, inst, gait, seed=0)
    platform = Platform(model, data, tracking="ideal")
    w.reset(*DEFAULT_FIELD.start, DEFAULT_FIELD.start_yaw)
    near, far = platform.config.follow_depth
    mk = platform.handles.marker_pos(data)
    platform.handles.set_gantry(data, mk[0], mk[1], mk[2] + 0.5 * (near + far))
    mujoco.mj_forward(model, data)
    platform.begin_operation("bench")
    fell = False

    def walk_scene():
        nonlocal fell
        n = strides * 2 * gait.ticks_gait + 2 * gait.ticks_half
        for _ in range(n):
            w.tick(0.0)
            fell = w.fallen()
            platform.update(fallen=fell)
            if fell:
                break

    cpu_s, wall_s = _measure(walk_scene)
    sim_s = w.time
    platform.close()
    return {
        "what": "default robot walking (phi = 0) in the training scene, platform following "
                "with ideal tracking",
        "robot": inst.name,
        "strides": strides,
        "sim_seconds": round(sim_s, 3),
        "realtime_factor": round(sim_s / cpu_s, 2),
        "realtime_factor_wall": round(sim_s / wall_s, 2),
        "robot_alone_realtime_factor": round(sim_a / cpu_a, 2),
        "robot_alone_realtime_factor_wall": round(sim_a / wall_a, 2),
        "platform_state_at_end": platform.state.value,
        "fell": fell,
        "ctrl_dt": w.config.ctrl_dt,
        "sim_dt": w.config.sim_dt,
        "n_substeps": w.config.n_substeps,
    }
