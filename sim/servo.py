"""Dynamixel servos: their limits, and goal positions mapped to joint angles.

A servo is a MuJoCo position actuator on its joint plus the joint's passive terms.  The
torque limit is the actuator's force range; the speed limit comes from the joint damping,
chosen as stall torque / no-load speed, so that a joint driven at full torque with no load
settles at the no-load speed (the linear torque-speed line of a DC motor behind a gearbox).

Goal positions are integers, 4096 a turn, centre 2048.  Leg goals are mapped to joint angles
by :func:`gaitcore.golden.shared.servo.goal_to_angle` and back by
:func:`~gaitcore.golden.shared.servo.angle_to_goal`, exactly as the inverse kinematics maps its
angles, so an IK solution sent as goals reaches the joints it was computed for (up to one
tick of quantisation and the mechanism error).  The robot names its joints, their ranges and
which of them are legs; nothing here knows a particular robot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.shared.geometry import JOINTS, SIDES
from gaitcore.golden.shared.servo import (SERVO_CENTRE, SERVO_RAD_PER_TICK, SERVO_TICKS_PER_TURN,
                                          angle_to_goal, goal_to_angle)

__all__ = ["ServoModel", "MX64", "MX28", "ServoBank"]


@dataclass(frozen=True)
class ServoModel:
    """Limits and passive terms of one servo type (SI units, at the output shaft).

    Parameters
    ----------
    name : str
        Servo type, e.g. ``"MX-64"``.
    stall_torque : float
        Largest torque the actuator can apply (N m): the actuator's force range.
    no_load_speed_rpm : float
        Speed with no load at the rated voltage (rpm).
    kp : float
        Position gain of the servo's controller (N m / rad).
    armature : float
        Reflected rotor inertia (kg m^2).
    frictionloss : float
        Dry friction of the gearbox (N m).
    """

    name: str
    stall_torque: float
    no_load_speed_rpm: float
    kp: float
    armature: float
    frictionloss: float

    def __post_init__(self):
        for pname in ("stall_torque", "no_load_speed_rpm", "kp", "armature"):
            v = getattr(self, pname)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"ServoModel.{pname} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.frictionloss) and self.frictionloss >= 0):
            raise ValueError(f"ServoModel.frictionloss must be finite and >= 0, "
                             f"got {self.frictionloss!r}")

    @property
    def no_load_speed(self) -> float:
        """No-load speed (rad/s)."""
        return self.no_load_speed_rpm * 2.0 * math.pi / 60.0

    @property
    def damping(self) -> float:
        """Joint damping (N m s / rad) that makes full torque reach exactly the no-load speed."""
        return self.stall_torque / self.no_load_speed


#: Legs: 6.0 N m stall, 63 rpm.  Armature and friction loss as in the feasibility probe
#: (SPEC section 6).  kp = 45 N m/rad is a position P gain raised above the factory default
#: (about 30 N m/rad: full torque at 0.2 rad of error); at 30 the knees sag 0.045 rad under
#: the robot's weight and the swing foot scuffs the floor.
MX64 = ServoModel("MX-64", stall_torque=6.0, no_load_speed_rpm=63.0, kp=45.0,
                  armature=0.012, frictionloss=0.05)
#: Arms, head and waist: 2.5 N m stall, 55 rpm; a smaller motor and gearbox.
MX28 = ServoModel("MX-28", stall_torque=2.5, no_load_speed_rpm=55.0, kp=12.0,
                  armature=0.005, frictionloss=0.03)


class ServoBank:
    """Goal positions of a robot's servos to actuator controls, and angles to goals.

    Leg goals are mapped by :func:`gaitcore.golden.shared.servo.angle_to_goal` and
    :func:`~gaitcore.golden.shared.servo.goal_to_angle` (with their per-side mirror of yaw and
    roll); every other servo is mounted unmirrored: ``goal = centre + angle / tick``.

    A calibration offset is where the horn sits when the servo believes it is at the angle
    it was sent: the link settles at ``goal_to_angle(goal) + offset``.  The offset is the
    servo's error, not the model's, so it is applied here and the MJCF stays nominal.

    Parameters
    ----------
    instance : RobotInstance
        Gives the calibration offset of every joint.
    joints : sequence of str
        The robot's servo joints, in the order of its goal and control vectors.
    ranges : sequence of (float, float)
        Range (rad) of each joint, in ``joints`` order; commanded angles are clipped to it.
    legs : mapping of str to sequence of str
        For each side of :data:`~gaitcore.golden.shared.geometry.SIDES`, the six joints of
        that leg in :data:`~gaitcore.golden.shared.geometry.JOINTS` order.
    """

    def __init__(self, instance, joints: Sequence[str], ranges,
                 legs: Mapping[str, Sequence[str]]):
        self.joints = tuple(joints)
        rng = np.asarray(ranges, dtype=np.float64)
        if rng.shape != (len(self.joints), 2):
            raise ValueError(f"ranges: need one (low, high) per joint ({len(self.joints)}), "
                             f"got shape {rng.shape}")
        if set(legs) != set(SIDES):
            raise ValueError(f"legs must name the sides {SIDES}, got {sorted(legs)}")
        for side in SIDES:
            unknown = [j for j in legs[side] if j not in self.joints]
            if len(legs[side]) != len(JOINTS) or unknown:
                raise ValueError(f"legs[{side!r}] must be {len(JOINTS)} of the joints "
                                 f"({', '.join(JOINTS)} order), got {tuple(legs[side])}")
        self.offsets = np.array([instance.offsets[j] for j in self.joints], dtype=np.float64)
        self.lo, self.hi = rng[:, 0], rng[:, 1]
        self.left = np.array([self.joints.index(j) for j in legs["L"]])
        self.right = np.array([self.joints.index(j) for j in legs["R"]])
        leg = set(legs["L"]) | set(legs["R"])
        self.other = np.array([i for i, j in enumerate(self.joints) if j not in leg], dtype=int)

    def _check_goals(self, goals) -> np.ndarray:
        g = np.asarray(goals)
        if g.ndim < 1 or g.shape[-1] != len(self.joints) \
                or not np.issubdtype(g.dtype, np.integer):
            raise ValueError(f"goals: need {len(self.joints)} integer goal positions per row, "
                             f"got shape {g.shape}, dtype {g.dtype}")
        if np.any((g < 0) | (g >= SERVO_TICKS_PER_TURN)):
            raise ValueError(f"goals must lie in [0, {SERVO_TICKS_PER_TURN - 1}], got "
                             f"{g.min()}..{g.max()}")
        return g

    def goals(self, angles) -> np.ndarray:
        """Goal positions (int64) for joint angles (rad), shape (..., n) in :attr:`joints`
        order."""
        a = np.asarray(angles, dtype=np.float64)
        if a.ndim < 1 or a.shape[-1] != len(self.joints):
            raise ValueError(f"angles: need {len(self.joints)} joint angles per row, "
                             f"got shape {a.shape}")
        g = np.empty(a.shape, dtype=np.int64)
        g[..., self.left] = angle_to_goal(a[..., self.left], "L")
        g[..., self.right] = angle_to_goal(a[..., self.right], "R")
        other = np.floor(SERVO_CENTRE + a[..., self.other] / SERVO_RAD_PER_TICK + 0.5)
        g[..., self.other] = np.clip(other, 0, SERVO_TICKS_PER_TURN - 1)
        return g

    def _goal_angles(self, g: np.ndarray) -> np.ndarray:
        a = np.empty(g.shape, dtype=np.float64)
        a[..., self.left] = goal_to_angle(g[..., self.left], "L")
        a[..., self.right] = goal_to_angle(g[..., self.right], "R")
        a[..., self.other] = (g[..., self.other] - SERVO_CENTRE) * SERVO_RAD_PER_TICK
        return a

    @property
    def servo_ranges(self) -> np.ndarray:
        """The angle (rad) each servo can be sent, shape (n, 2) in :attr:`joints` order:
        ``(low, high)`` of its goals 0 and 4095 (mirrored where the mounting mirrors), before
        the joint range clips it and without the calibration offset."""
        ends = self._goal_angles(np.array([[0] * len(self.joints),
                                           [SERVO_TICKS_PER_TURN - 1] * len(self.joints)]))
        return np.stack([ends.min(axis=0), ends.max(axis=0)], axis=1)

    def commanded_angles(self, goals) -> np.ndarray:
        """Joint angles (rad) the goals ask for, clipped to the joint ranges."""
        return np.clip(self._goal_angles(self._check_goals(goals)), self.lo, self.hi)

    def ctrl(self, goals) -> np.ndarray:
        """Actuator controls (rad): where this instance's servos put the links for ``goals``."""
        return self.commanded_angles(goals) + self.offsets
