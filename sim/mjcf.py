"""MJCF building blocks any robot of ours shares: a servo joint with its backlash, and the
default classes of its servo types.

A robot's generator (``sim/<robot>/robot.py``) builds its tree with
:mod:`xml.etree.ElementTree`; these helpers add what the mechanism error
(:mod:`gaitcore.sim.mechanism`) and the servo models (:mod:`gaitcore.sim.servo`) ask of every
joint: the servo joint with its (instance-scaled) dry friction and, when the instance has
play there, a series *play joint* on the same axis and anchor with range ``[-b/2, b/2]`` and
no actuator.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from gaitcore.sim.servo import ServoModel

__all__ = ["fmt", "sub", "servo_defaults", "servo_joint", "play_joint_name"]


def fmt(*v: float, digits: int = 6) -> str:
    """Numbers as an MJCF attribute (space separated, ``digits`` significant digits)."""
    return " ".join(f"{x:.{digits}g}" for x in v)


def sub(parent, tag: str, **attrs):
    """``ET.SubElement`` with attributes as keywords (a trailing ``_`` is dropped:
    ``class_=``)."""
    return ET.SubElement(parent, tag, {k.rstrip("_"): str(v) for k, v in attrs.items()})


def play_joint_name(joint: str) -> str:
    """Name of the backlash joint in series with ``joint``."""
    return f"{joint}_play"


def servo_defaults(parent, cls: str, servo: ServoModel):
    """Default class ``cls`` for the joints and position actuators of one servo type, with a
    child class ``play`` for its play joints.  Returns the class element."""
    d = sub(parent, "default", class_=cls)
    sub(d, "joint", damping=fmt(servo.damping), armature=fmt(servo.armature),
        frictionloss=fmt(servo.frictionloss))
    sub(d, "position", kp=fmt(servo.kp),
        forcerange=fmt(-servo.stall_torque, servo.stall_torque))
    play = sub(d, "default", class_=f"{cls}_play")
    # A stiff limit (5 ms) and a little damping: the link is free inside the play only.
    sub(play, "joint", damping="0.002", armature="0.0001", frictionloss="0",
        solreflimit="0.005 1")
    return d


def servo_joint(body, joint: str, cls: str, servo: ServoModel, instance, axis,
                joint_range, pos=(0.0, 0.0, 0.0)) -> None:
    """Add servo joint ``joint`` (class ``cls``) to ``body``, and its play joint if the
    instance has backlash there."""
    lo, hi = joint_range
    sub(body, "joint", name=joint, class_=cls, pos=fmt(*pos), axis=fmt(*axis),
        range=fmt(lo, hi),
        frictionloss=fmt(servo.frictionloss * instance.friction_scale[joint]))
    play = instance.backlash[joint]
    if play > 0.0:
        sub(body, "joint", name=play_joint_name(joint), class_=f"{cls}_play", pos=fmt(*pos),
            axis=fmt(*axis), range=fmt(-play / 2, play / 2))
