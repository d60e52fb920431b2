"""Open-loop tripod walk of the hexapod: the float gait and IK driving its servos in MuJoCo.

Every control tick (``ctrl_dt``) the gait (:func:`gaitcore.golden.hexapod.gait.leg_targets`)
gives each foot's target in its leg frame, the float IK
(:func:`gaitcore.golden.hexapod.ik.leg_ik`) the 18 joint angles, the instance's servos
(:class:`~gaitcore.sim.hexapod.robot.HexapodServos`) the controls; MuJoCo runs
``n_substeps = round(ctrl_dt / sim_dt)`` physics steps.  The robot is set down in its
``home`` pose and stands ``settle`` seconds before the walk begins (from rest, with the
gait's half step).

Speed, drift and heading change are those of the robot's centre of gravity (the paper's
measure) and the body's heading, over whole gait cycles, from the end of the first cycle
(the start is done) to the last cycle boundary, sampled at cycle boundaries, where the
in-cycle sway is at the same point of its cycle (:mod:`gaitcore.sim.path`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait, leg_targets
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, HexapodGeometry
from gaitcore.golden.hexapod.ik import leg_ik
from gaitcore.sim.hexapod.instances import perfect_instance
from gaitcore.sim.hexapod.joints import SERVO
from gaitcore.sim.hexapod.robot import (DEFAULT_MASSES, HexapodMasses, HexapodServos,
                                        HexapodView, build_hexapod_mjcf, with_floor)
from gaitcore.sim.humanoid.robot import SIM_DT
from gaitcore.sim.path import PathMetrics, path_metrics
from gaitcore.sim.servo import ServoModel

__all__ = ["HexapodWalkConfig", "HexapodWalk", "hexapod_model", "walk"]


@dataclass(frozen=True)
class HexapodWalkConfig:
    """Timing and fall detection of a walk.

    Parameters
    ----------
    ctrl_dt : float
        Control tick (s), a whole multiple of ``sim_dt``.
    sim_dt : float
        Physics step (s); the model's timestep.
    settle : float
        Standing time before the walk (s).
    duration : float
        Walking time (s), at least two gait cycles.
    fall_height : float
        Fallen when the body origin is lower than this above the floor (m).
    fall_tilt : float
        Fallen when the body tilts more than this from upright (rad).
    """

    ctrl_dt: float = 0.01
    sim_dt: float = SIM_DT
    settle: float = 0.5
    duration: float = 10.0
    fall_height: float = 0.06
    fall_tilt: float = 0.8

    def __post_init__(self):
        for name, lo, hi in (("ctrl_dt", 1e-4, 0.1), ("sim_dt", 1e-5, 0.01),
                             ("settle", 0.0, 10.0), ("duration", 0.0, 600.0),
                             ("fall_height", 0.0, 0.5), ("fall_tilt", 0.0, math.pi)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) \
                    or not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"HexapodWalkConfig.{name} must be in [{lo}, {hi}], "
                                 f"got {v!r}")
        if abs(self.n_substeps * self.sim_dt - self.ctrl_dt) > 1e-9 or self.n_substeps < 1:
            raise ValueError(f"HexapodWalkConfig: ctrl_dt ({self.ctrl_dt}) must be a whole "
                             f"multiple of sim_dt ({self.sim_dt})")

    @property
    def n_substeps(self) -> int:
        return round(self.ctrl_dt / self.sim_dt)


@dataclass(frozen=True)
class HexapodWalk:
    """A walk's record and what it measured.

    Attributes
    ----------
    t : ndarray (N,)
        Time of each control tick since the walk began (s); sample 0 is the start.
    torso : ndarray (N, 3)
        Body origin (m).
    cog : ndarray (N, 3)
        The whole robot's centre of gravity (m).
    yaw : ndarray (N,)
        Body heading (rad).
    feet : ndarray (N, 6, 3)
        Foot centres (m), legs 1-6.
    fell : bool
    metrics : PathMetrics or None
        Over whole cycles after the first (None if the walk fell before two cycles).
    gait : TripodGait
    """

    t: np.ndarray
    torso: np.ndarray
    cog: np.ndarray
    yaw: np.ndarray
    feet: np.ndarray
    fell: bool
    metrics: PathMetrics | None
    gait: TripodGait

    def summary(self) -> dict:
        return {"fell": self.fell, "walk_s": float(self.t[-1]),
                "target_speed_m_s": self.gait.speed,
                "metrics": None if self.metrics is None else self.metrics.summary()}


def hexapod_model(instance=None, geom: HexapodGeometry = DEFAULT_HEXAPOD,
                  masses: HexapodMasses = DEFAULT_MASSES,
                  servo: ServoModel = SERVO) -> mujoco.MjModel:
    """The hexapod on a floor, compiled."""
    return mujoco.MjModel.from_xml_string(
        with_floor(build_hexapod_mjcf(instance, geom=geom, masses=masses, servo=servo)))


def walk(instance=None, gait: TripodGait = DEFAULT_GAIT,
         config: HexapodWalkConfig = HexapodWalkConfig(),
         geom: HexapodGeometry = DEFAULT_HEXAPOD,
         masses: HexapodMasses = DEFAULT_MASSES, servo: ServoModel = SERVO) -> HexapodWalk:
    """Walk the hexapod open loop for ``config.duration`` seconds.

    Parameters
    ----------
    instance : RobotInstance, optional
        Mechanism error (default: none).
    gait : TripodGait
    config : HexapodWalkConfig
    geom, masses, servo : the robot's dimensions, masses and servo type.
    """
    if instance is None:
        instance = perfect_instance()
    if not isinstance(gait, TripodGait):
        raise ValueError(f"gait must be a TripodGait, got {gait!r}")
    if not isinstance(config, HexapodWalkConfig):
        raise ValueError(f"config must be a HexapodWalkConfig, got {config!r}")
    if config.duration < 2 * gait.period:
        raise ValueError(f"config.duration must be at least two gait cycles "
                         f"({2 * gait.period} s), got {config.duration}")
    model = hexapod_model(instance, geom, masses, servo)
    if abs(model.opt.timestep - config.sim_dt) > 1e-12:
        raise ValueError(f"config.sim_dt ({config.sim_dt}) must equal the model's timestep "
                         f"({model.opt.timestep})")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    view = HexapodView(model)
    servos = HexapodServos(instance)
    for _ in range(round(config.settle / config.sim_dt)):
        mujoco.mj_step(model, data)

    n = round(config.duration / config.ctrl_dt)
    t = np.arange(n + 1) * config.ctrl_dt
    targets = leg_targets(gait, t, geom)
    angles, _ = leg_ik(targets, geom)          # the gait stays in reach (tests say so)
    ctrl = servos.ctrl(angles.reshape(n + 1, -1))
    torso, cog, yaw = np.empty((n + 1, 3)), np.empty((n + 1, 3)), np.empty(n + 1)
    feet = np.empty((n + 1, 6, 3))
    fell = False
    k = 0
    for k in range(n + 1):
        torso[k], cog[k], yaw[k] = view.torso_pos(data), view.cog(data), view.torso_yaw(data)
        feet[k] = view.foot_pos(data)
        if torso[k, 2] < config.fall_height or view.torso_up(data) < math.cos(config.fall_tilt):
            fell = True
            break
        if k == n:
            break
        view.set_ctrl(data, ctrl[k])
        for _ in range(config.n_substeps):
            mujoco.mj_step(model, data)
    t, torso, cog, yaw, feet = t[:k + 1], torso[:k + 1], cog[:k + 1], yaw[:k + 1], feet[:k + 1]

    per_cycle = gait.period / config.ctrl_dt
    bounds = [round(c * per_cycle) for c in range(1, int(t[-1] / gait.period + 1e-9) + 1)]
    metrics = None
    if len(bounds) >= 2:
        idx = np.array(bounds)
        metrics = path_metrics(t[idx], cog[idx, :2], yaw[idx])
    return HexapodWalk(t=t, torso=torso, cog=cog, yaw=yaw, feet=feet, fell=fell,
                       metrics=metrics, gait=gait)
