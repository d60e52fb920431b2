"""The hexapod's 18 servo joints: names, ranges and servo type.

Leg ``j`` (1-6, :mod:`gaitcore.golden.hexapod.geometry`) has the joints
``{side}_leg{j}_coxa``, ``_femur``, ``_tibia`` (side ``right`` for legs 1-3, ``left`` for
4-6: the mechanism error's left/right asymmetry keys on that prefix).  :data:`JOINTS` runs
leg by leg, coxa to tibia, so ``angles.reshape(6, 3)`` is the IK's layout.
"""

from __future__ import annotations

from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, LEG_JOINT_KINDS, LEGS, check_leg
from gaitcore.sim.servo import ServoModel

__all__ = ["JOINTS", "LEG_JOINTS", "joint_name", "joint_range", "JOINT_RANGES", "SERVO"]


def joint_name(leg: int, kind: str) -> str:
    """``right_leg1_coxa`` for leg 1's coxa."""
    if kind not in LEG_JOINT_KINDS:
        raise ValueError(f"kind must be one of {LEG_JOINT_KINDS}, got {kind!r}")
    return f"{DEFAULT_HEXAPOD.side(check_leg(leg))}_leg{leg}_{kind}"


JOINTS = tuple(joint_name(leg, k) for leg in LEGS for k in LEG_JOINT_KINDS)
#: Every joint is a leg joint (the mechanism error's leg spread applies to all 18).
LEG_JOINTS = JOINTS

#: Range (rad) of each joint kind: coxa +-60 degrees (adjacent legs' feet meet beyond that);
#: femur +-80 degrees; tibia from in line with the femur to 160 degrees folded (knee up
#: only: the IK's branch).
JOINT_RANGES = {"coxa": (-1.05, 1.05), "femur": (-1.4, 1.4), "tibia": (0.0, 2.8)}

#: The servo of every joint (our choice; the paper names none): 4 N m stall, 150 rpm
#: no-load.  The tripod gait of Table 11 asks up to 8.0 rad/s of the coxa and 6.4 rad/s of
#: the femur (docs/hexapod.md); at 150 rpm (15.7 rad/s) that costs half the stall torque
#: in the speed-torque line.  kp 30 N m/rad: full torque at 0.13 rad of error.
SERVO = ServoModel("hexapod servo", stall_torque=4.0, no_load_speed_rpm=150.0, kp=30.0,
                   armature=0.002, frictionloss=0.02)


def joint_range(joint: str) -> tuple[float, float]:
    """Range (rad) of a joint."""
    if joint not in JOINTS:
        raise ValueError(f"unknown joint {joint!r}; joints are {', '.join(JOINTS)}")
    return JOINT_RANGES[joint.rsplit("_", 1)[1]]
