"""The humanoid's 23 servo joints: names, servo types and ranges.

Head 2 (yaw, pitch), arms 4 x 2 (shoulder pitch, shoulder roll, upper-arm yaw, elbow), waist
1 (yaw), legs 6 x 2 (hip yaw, roll, pitch, knee, ankle pitch, roll).  :func:`servo_bank`
hands them to the robot-generic :class:`~gaitcore.sim.servo.ServoBank`.
"""

from __future__ import annotations

from gaitcore.golden.shared.geometry import JOINTS as IK_JOINTS
from gaitcore.golden.shared.geometry import SIDES as IK_SIDES
from gaitcore.sim.servo import MX28, MX64, ServoBank, ServoModel

__all__ = ["JOINTS", "LEG_JOINTS", "ARM_JOINTS", "SIDES", "LEG_JOINT_KINDS", "ARM_JOINT_KINDS",
           "servo_of", "joint_range", "joint_kind", "servo_bank"]

SIDES = ("left", "right")
#: Leg joints of one side, hip to ankle, in the order the IK returns its angles.
LEG_JOINT_KINDS = IK_JOINTS
ARM_JOINT_KINDS = ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow")
LEG_JOINTS = tuple(f"{s}_{k}" for s in SIDES for k in LEG_JOINT_KINDS)
ARM_JOINTS = tuple(f"{s}_{k}" for s in SIDES for k in ARM_JOINT_KINDS)
JOINTS = ("head_yaw", "head_pitch") + ARM_JOINTS + ("waist_yaw",) + LEG_JOINTS

# Joint ranges (rad), for the left side; right-side roll and yaw ranges are mirrored.
_RANGES = {
    "hip_yaw": (-0.8, 0.8), "hip_roll": (-0.6, 0.6), "hip_pitch": (-1.2, 1.8),
    "knee": (-0.05, 2.6), "ankle_pitch": (-1.2, 1.2), "ankle_roll": (-0.6, 0.6),
    "shoulder_pitch": (-3.0, 3.0), "shoulder_roll": (-0.3, 2.8),
    "upper_arm_yaw": (-1.6, 1.6), "elbow": (-2.4, 0.1),
    "head_yaw": (-1.6, 1.6), "head_pitch": (-0.8, 1.2), "waist_yaw": (-1.2, 1.2),
}
# Both legs use the same axes (the IK's convention) and symmetric ranges; the arms mirror.
_MIRRORED = {"shoulder_roll", "upper_arm_yaw"}

def servo_of(joint: str) -> ServoModel:
    """The servo type of a joint: MX-64 in the legs, MX-28 elsewhere."""
    if joint not in JOINTS:
        raise ValueError(f"unknown joint {joint!r}; joints are {', '.join(JOINTS)}")
    return MX64 if joint in LEG_JOINTS else MX28


def joint_kind(joint: str) -> str:
    """The joint's kind: its name without the side (``left_knee`` -> ``knee``)."""
    for s in SIDES:
        if joint.startswith(s + "_"):
            return joint[len(s) + 1:]
    return joint


def joint_range(joint: str) -> tuple[float, float]:
    """Range (rad) of a joint."""
    if joint not in JOINTS:
        raise ValueError(f"unknown joint {joint!r}; joints are {', '.join(JOINTS)}")
    kind = joint_kind(joint)
    lo, hi = _RANGES[kind]
    if joint.startswith("right_") and kind in _MIRRORED:
        lo, hi = -hi, -lo
    return lo, hi


def servo_bank(instance) -> ServoBank:
    """The servos of a robot instance: goal positions to actuator controls."""
    return ServoBank(instance, JOINTS, [joint_range(j) for j in JOINTS],
                     {ik: LEG_JOINTS[k * len(LEG_JOINT_KINDS):(k + 1) * len(LEG_JOINT_KINDS)]
                      for k, ik in enumerate(IK_SIDES)})
