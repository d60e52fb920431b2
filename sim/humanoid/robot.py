"""The kid-size humanoid as MJCF: the nominal robot from the shared geometry, and a robot
instance's mechanism error applied to it.

23 servo joints (:mod:`gaitcore.sim.humanoid.joints`).  About 56 cm tall with straight legs
and 5 kg.  Primitive geoms only.  The two legs collide with each other (thighs and calves
with the other leg's thigh, calf and sole; the soles not with each other), every robot geom
with the floor; nothing else of the robot collides with itself.
The model's own pose (``qpos0``) stands on the floor with straight legs; the ``home``
keyframe stands with the knees bent.

Frames: +x forward, +y left, +z up.  The root body ``torso`` has its origin midway between
the two hip joints; every leg's hip yaw, roll and pitch axes meet at the hip joint centre
``(0, +-hip_spacing/2, 0)`` and its ankle pitch and roll axes meet at the ankle, so the leg
is exactly the chain the inverse kinematics solves (:mod:`gaitcore.golden.ik`).  Joint
axes are oriented so that a positive joint angle is a positive IK angle: the IK's angles go
to the actuators unchanged.

Leg lengths come from :data:`gaitcore.golden.shared.geometry.DEFAULT_LEG`.  The shipped
``assets/robot.xml`` is the nominal robot (:func:`nominal_robot_mjcf`): both sides alike, no
backlash.  :func:`apply_instance` builds a :class:`~gaitcore.sim.mechanism.RobotInstance`'s
error into it at load (play joints, gain and friction asymmetry).  Calibration offsets are a
servo error and are applied by :class:`~gaitcore.sim.servo.ServoBank`; in the model they
only shift the actuators' control ranges and the ``home`` keyframe, which shows where the
instance's servos hold the links.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from gaitcore.files import atomic_write_text
from gaitcore.golden.ik import leg_ik
from gaitcore.golden.shared.geometry import DEFAULT_LEG, JOINT_AXES, LegGeometry
from gaitcore.sim.humanoid.instances import default_instance, perfect_instance
from gaitcore.sim.humanoid.joints import (ARM_JOINT_KINDS, JOINTS, LEG_JOINT_KINDS, SIDES,
                                          joint_kind, joint_range, servo_bank, servo_of)
from gaitcore.sim.servo import MX28, MX64

__all__ = ["SIM_DT", "STAND_HEIGHT", "ASSET_PATH", "nominal_robot_mjcf", "apply_instance",
           "build_robot_mjcf", "add_floor", "home_joint_angles", "RobotView"]

#: Physics time step (s).
SIM_DT = 0.002
#: Hip-to-ankle height of the home pose (m): the gait's d^z, knees bent.
STAND_HEIGHT = 0.19
#: The committed MJCF of the nominal robot (``python -m gaitcore.sim.humanoid.robot``
#: writes it).
ASSET_PATH = Path(__file__).resolve().parent / "assets" / "robot.xml"

# Axis of each joint kind: the legs take the IK's axes, so its angles drive them unchanged.
_AXES = {
    **JOINT_AXES,
    "shoulder_pitch": (0, 1, 0), "shoulder_roll": (1, 0, 0), "upper_arm_yaw": (0, 0, 1),
    "elbow": (0, 1, 0), "head_yaw": (0, 0, 1), "head_pitch": (0, 1, 0), "waist_yaw": (0, 0, 1),
}
# Masses (kg); they add up to 5.0.
_MASS = {
    "pelvis": 0.9, "chest": 1.0, "neck": 0.05, "head": 0.25,
    "shoulder": 0.05, "arm_roll": 0.03, "upper_arm": 0.12, "forearm": 0.10,
    "hip_yaw": 0.10, "hip_roll": 0.10, "thigh": 0.35, "calf": 0.25, "ankle": 0.10,
    "foot": 0.20,
}
# Upper body layout (m, in the torso frame unless said otherwise).
_PELVIS_HALF = (0.045, 0.065, 0.035)
_WAIST_Z = 0.08                    # waist yaw axis above the hip joints
_CHEST_HALF = (0.045, 0.07, 0.06)  # chest box, centred 0.07 above the waist axis
_SHOULDER = (0.0, 0.085, 0.11)     # in the chest frame
_NECK_Z = 0.13                     # in the chest frame
_HEAD_R = 0.04
_MARKER_R = 0.012
_UPPER_ARM, _FOREARM = 0.09, 0.09
_SOLE_THICKNESS = 0.01
_GAP_BETWEEN_SOLES = 0.002

# Collision bits (contype / conaffinity).  The floor is a scene's default geom (1 / 1), so
# it meets every robot geom; the torso, arms and head meet nothing else; each leg meets the
# other leg and not itself.  No left link is next to a right one, so adjacency needs no
# <exclude>; the soles get one (nominal_robot_mjcf says why).
_WORLD, _BODY, _LEFT_LEG, _RIGHT_LEG = 1, 2, 4, 8
_COLLISION = {"robot": (_BODY, _WORLD), "left_leg": (_LEFT_LEG, _WORLD | _RIGHT_LEG),
              "right_leg": (_RIGHT_LEG, _WORLD | _LEFT_LEG)}

_COLOURS = {"body": "0.25 0.27 0.30 1", "servo": "0.1 0.1 0.1 1", "limb": "0.85 0.85 0.82 1",
            "sole": "0.2 0.2 0.2 1", "marker": "0.05 0.2 0.95 1"}


def home_joint_angles(stand_height: float = STAND_HEIGHT,
                      geometry: LegGeometry = DEFAULT_LEG) -> dict[str, float]:
    """Nominal joint angles of the home pose: feet under the hips, ``stand_height`` below them.

    The leg angles come from the float inverse kinematics; arms hang down, head level.
    """
    if not (geometry.min_reach < stand_height < geometry.reach):
        raise ValueError(f"stand_height must lie in ({geometry.min_reach}, {geometry.reach}) "
                         f"m, got {stand_height!r}")
    angles = {j: 0.0 for j in JOINTS}
    leg, _ = leg_ik([0.0, 0.0, stand_height], 0.0, geometry)  # in reach: checked above
    for side in SIDES:
        for kind, a in zip(LEG_JOINT_KINDS, leg):
            angles[f"{side}_{kind}"] = float(a)
    return angles


def _fmt(*v: float) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _sub(parent, tag, **attrs):
    return ET.SubElement(parent, tag, {k.rstrip("_"): str(v) for k, v in attrs.items()})


def _fmt_outward(lo: float, hi: float) -> str:
    """A range written to 10 microradians, rounded outward so that it holds ``[lo, hi]``."""
    return _fmt(math.floor(lo * 1e5) / 1e5, math.ceil(hi * 1e5) / 1e5)


def _servo_class(joint: str) -> str:
    return "mx64" if servo_of(joint) is MX64 else "mx28"


def _servo_joint(body, joint: str):
    lo, hi = joint_range(joint)
    _sub(body, "joint", name=joint, class_=_servo_class(joint), pos="0 0 0",
         axis=_fmt(*_AXES[joint_kind(joint)]), range=_fmt(lo, hi))


def _defaults(root):
    default = _sub(root, "default")
    robot = _sub(default, "default", class_="robot")
    contype, conaffinity = _COLLISION["robot"]
    _sub(robot, "geom", contype=contype, conaffinity=conaffinity, condim=3,
         friction="0.9 0.005 0.0001", group=1, rgba=_COLOURS["limb"])
    for side in SIDES:
        contype, conaffinity = _COLLISION[f"{side}_leg"]
        _sub(_sub(robot, "default", class_=f"{side}_leg"), "geom", contype=contype,
             conaffinity=conaffinity)
    _sub(robot, "site", group=4, size="0.008", rgba="1 0.3 0.1 1")
    for cls, servo in (("mx64", MX64), ("mx28", MX28)):
        d = _sub(robot, "default", class_=cls)
        _sub(d, "joint", damping=_fmt(servo.damping), armature=_fmt(servo.armature),
             frictionloss=_fmt(servo.frictionloss))
        _sub(d, "position", kp=_fmt(servo.kp),
             forcerange=_fmt(-servo.stall_torque, servo.stall_torque))
    play = _sub(robot, "default", class_="play")
    # A stiff limit (5 ms) and a little damping: the link is free inside the play only.
    _sub(play, "joint", damping="0.002", armature="0.0001", frictionloss="0",
         solreflimit="0.005 1")
    visual = _sub(robot, "default", class_="visual")
    _sub(visual, "geom", contype=0, conaffinity=0, group=2, rgba=_COLOURS["servo"])
    marker = _sub(robot, "default", class_="marker")
    _sub(marker, "geom", contype=0, conaffinity=0, group=2, rgba=_COLOURS["marker"])


def _leg(torso, side: str, geometry: LegGeometry):
    s = 1.0 if side == "left" else -1.0
    leg = f"{side}_leg"
    j = {k: f"{side}_{k}" for k in LEG_JOINT_KINDS}
    hip_yaw = _sub(torso, "body", name=f"{side}_hip_yaw_link",
                   pos=_fmt(0, s * geometry.hip_spacing / 2, 0))
    _servo_joint(hip_yaw, j["hip_yaw"])
    _sub(hip_yaw, "geom", class_="visual", type="box", size="0.012 0.016 0.012",
         pos="0 0 0.018", mass=_MASS["hip_yaw"])
    hip_roll = _sub(hip_yaw, "body", name=f"{side}_hip_roll_link")
    _servo_joint(hip_roll, j["hip_roll"])
    _sub(hip_roll, "geom", class_="visual", type="box", size="0.02 0.012 0.012",
         mass=_MASS["hip_roll"])
    thigh = _sub(hip_roll, "body", name=f"{side}_thigh")
    _servo_joint(thigh, j["hip_pitch"])
    _sub(thigh, "geom", name=f"{side}_thigh", class_=leg, type="capsule", size="0.02",
         fromto=_fmt(0, 0, -0.02, 0, 0, -geometry.thigh + 0.02), mass=_MASS["thigh"])
    calf = _sub(thigh, "body", name=f"{side}_calf", pos=_fmt(0, 0, -geometry.thigh))
    _servo_joint(calf, j["knee"])
    _sub(calf, "geom", name=f"{side}_calf", class_=leg, type="capsule", size="0.018",
         fromto=_fmt(0, 0, -0.01, 0, 0, -geometry.calf + 0.02), mass=_MASS["calf"])
    ankle = _sub(calf, "body", name=f"{side}_ankle_link", pos=_fmt(0, 0, -geometry.calf))
    _servo_joint(ankle, j["ankle_pitch"])
    _sub(ankle, "geom", class_="visual", type="box", size="0.014 0.02 0.012",
         mass=_MASS["ankle"])
    foot = _sub(ankle, "body", name=f"{side}_foot")
    _servo_joint(foot, j["ankle_roll"])
    _sub(foot, "site", name=f"{side}_ankle")
    # Soles sit a little outboard so that the two never overlap when the feet stand together.
    out = max(0.0, geometry.sole_width / 2 - geometry.hip_spacing / 2 + _GAP_BETWEEN_SOLES / 2)
    zs = -geometry.ankle_to_sole + _SOLE_THICKNESS / 2
    _sub(foot, "geom", name=f"{side}_sole", class_=leg, type="box", rgba=_COLOURS["sole"],
         size=_fmt(geometry.sole_length / 2, geometry.sole_width / 2, _SOLE_THICKNESS / 2),
         pos=_fmt(0, s * out, zs), mass=_MASS["foot"], friction="1.0 0.005 0.0001")
    _sub(foot, "geom", class_="visual", type="box", size="0.02 0.02 0.01",
         pos=_fmt(0, 0, zs + 0.015), mass=0.0)
    _sub(foot, "site", name=f"{side}_sole", pos=_fmt(0, s * out, -geometry.ankle_to_sole))


def _arm(chest, side: str):
    s = 1.0 if side == "left" else -1.0
    j = {k: f"{side}_{k}" for k in ARM_JOINT_KINDS}
    x, y, z = _SHOULDER
    shoulder = _sub(chest, "body", name=f"{side}_shoulder_link", pos=_fmt(x, s * y, z))
    _servo_joint(shoulder, j["shoulder_pitch"])
    _sub(shoulder, "geom", class_="visual", type="box", size="0.012 0.012 0.012",
         mass=_MASS["shoulder"])
    roll = _sub(shoulder, "body", name=f"{side}_arm_roll_link")
    _servo_joint(roll, j["shoulder_roll"])
    _sub(roll, "geom", class_="visual", type="sphere", size="0.012", mass=_MASS["arm_roll"])
    upper = _sub(roll, "body", name=f"{side}_upper_arm")
    _servo_joint(upper, j["upper_arm_yaw"])
    _sub(upper, "geom", name=f"{side}_upper_arm", type="capsule", size="0.015",
         fromto=_fmt(0, 0, -0.015, 0, 0, -_UPPER_ARM + 0.01), mass=_MASS["upper_arm"])
    fore = _sub(upper, "body", name=f"{side}_forearm", pos=_fmt(0, 0, -_UPPER_ARM))
    _servo_joint(fore, j["elbow"])
    _sub(fore, "geom", name=f"{side}_forearm", type="capsule", size="0.014",
         fromto=_fmt(0, 0, -0.01, 0, 0, -_FOREARM), mass=_MASS["forearm"])


def nominal_robot_mjcf(*, geometry: LegGeometry = DEFAULT_LEG,
                       stand_height: float = STAND_HEIGHT) -> str:
    """The nominal robot as an MJCF document: both sides alike, no backlash, no offsets.

    ``sim/humanoid/assets/robot.xml`` is this document for the default arguments.

    Parameters
    ----------
    geometry : LegGeometry
        Leg dimensions, shared with the IK.
    stand_height : float
        Hip-to-ankle height of the ``home`` keyframe (m).

    Returns
    -------
    str
        A ``<mujoco>`` document whose worldbody holds one free body, ``torso``, standing
        on the floor with straight legs at ``qpos0``, with the default classes, actuators
        (one per joint, same name, control range the servo's), sensors and keyframe
        ``home``; angles in radians.
    """
    home = home_joint_angles(stand_height, geometry)

    root = ET.Element("mujoco", model="gaitcore_humanoid")
    _sub(root, "compiler", angle="radian", autolimits="true")
    _sub(root, "option", timestep=_fmt(SIM_DT), integrator="implicitfast")
    _defaults(root)
    world = _sub(root, "worldbody")
    # Straight legs, soles on the floor: the pose of mj_resetData.
    torso = _sub(world, "body", name="torso", childclass="robot",
                 pos=_fmt(0, 0, geometry.reach + geometry.ankle_to_sole))
    _sub(torso, "freejoint", name="root")
    _sub(torso, "geom", name="pelvis", type="box", size=_fmt(*_PELVIS_HALF),
         pos=_fmt(0, 0, _PELVIS_HALF[2] + 0.005), mass=_MASS["pelvis"], rgba=_COLOURS["body"])
    _sub(torso, "site", name="imu", pos=_fmt(0, 0, _PELVIS_HALF[2]))
    for side in SIDES:
        _leg(torso, side, geometry)
    chest = _sub(torso, "body", name="chest", pos=_fmt(0, 0, _WAIST_Z))
    _servo_joint(chest, "waist_yaw")
    _sub(chest, "geom", name="chest", type="box", size=_fmt(*_CHEST_HALF),
         pos=_fmt(0, 0, _CHEST_HALF[2] + 0.01), mass=_MASS["chest"], rgba=_COLOURS["body"])
    for side in SIDES:
        _arm(chest, side)
    neck = _sub(chest, "body", name="neck", pos=_fmt(0, 0, _NECK_Z))
    _servo_joint(neck, "head_yaw")
    _sub(neck, "geom", class_="visual", type="cylinder", size="0.012 0.01", mass=_MASS["neck"])
    head = _sub(neck, "body", name="head", pos="0 0 0.015")
    _servo_joint(head, "head_pitch")
    _sub(head, "geom", name="head", type="sphere", size=_fmt(_HEAD_R), pos=_fmt(0, 0, _HEAD_R),
         mass=_MASS["head"], rgba=_COLOURS["body"])
    top = 2 * _HEAD_R + _MARKER_R / 2
    _sub(head, "geom", name="head_marker", class_="marker", type="sphere",
         size=_fmt(_MARKER_R), pos=_fmt(0, 0, top), mass=0.0)
    _sub(head, "site", name="head_marker", pos=_fmt(0, 0, top))

    # The gait swings one foot past the other with the soles overlapping by up to 13 mm
    # (docs/robot.md): colliding soles would change the walk that every documented result was
    # measured on, so they pass through each other.
    _sub(_sub(root, "contact"), "exclude", body1="left_foot", body2="right_foot")

    act = _sub(root, "actuator")
    servo_ranges = servo_bank(perfect_instance()).servo_ranges
    for j, (lo, hi) in zip(JOINTS, servo_ranges):
        _sub(act, "position", name=j, joint=j, class_=_servo_class(j),
             ctrlrange=_fmt_outward(lo, hi))

    sensor = _sub(root, "sensor")
    _sub(sensor, "framequat", name="imu_quat", objtype="site", objname="imu")
    _sub(sensor, "gyro", name="imu_gyro", site="imu")
    _sub(sensor, "accelerometer", name="imu_acc", site="imu")
    _sub(sensor, "framepos", name="head_marker_pos", objtype="site", objname="head_marker")

    # qpos order is the order joints appear in the body tree.
    qpos = [0.0, 0.0, stand_height + geometry.ankle_to_sole, 1.0, 0.0, 0.0, 0.0]
    qpos += [home[el.get("name")] for el in torso.iter("joint")]
    kf = _sub(root, "keyframe")
    _sub(kf, "key", name="home", qpos=_fmt(*qpos), ctrl=_fmt(*(home[j] for j in JOINTS)))

    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def apply_instance(robot_xml: str, instance) -> str:
    """A nominal robot MJCF with one robot instance's mechanism error built in.

    Parameters
    ----------
    robot_xml : str
        A nominal robot (``sim/humanoid/assets/robot.xml``, or :func:`nominal_robot_mjcf`'s):
        each joint the instance names is a hinge driven by a position actuator of the same
        name, none has a play joint yet, and the defaults hold a class ``play``.
    instance : RobotInstance
        The mechanism error.

    Returns
    -------
    str
        The document with, per joint: a play joint ``<joint>_play`` of class ``play`` right
        after it (same body, axis and anchor, range ``[-b/2, b/2]``) where it has backlash
        ``b``; its dry friction and its actuator's kp scaled by the instance's factors; its
        actuator's control range and every keyframe's qpos and ctrl shifted by its
        calibration offset (a play joint's keyframe qpos is 0).  A factor of 1, a zero
        offset or no backlash leaves the joint as it was.
    """
    try:
        root = ET.fromstring(robot_xml)
    except ET.ParseError as exc:
        raise ValueError(f"robot_xml is not valid XML: {exc}") from None
    model = mujoco.MjModel.from_xml_string(robot_xml)
    if root.find(".//default[@class='play']") is None:
        raise ValueError("robot_xml has no default class 'play' for the play joints")
    body_of = {child: body for body in root.iter("body") for child in body}
    joints = {el.get("name"): el for el in root.iter("joint")}
    actuators = {el.get("name"): el for el in root.iter("position")}
    for j in instance.offsets:
        if j not in joints or j not in actuators or f"{j}_play" in joints:
            raise ValueError(f"robot_xml must have joint {j!r} with a position actuator of the "
                             f"same name and no play joint {j + '_play'!r} (a nominal robot)")
    key_qpos, key_ctrl = model.key_qpos.copy(), model.key_ctrl.copy()
    width = {int(mujoco.mjtJoint.mjJNT_FREE): 7, int(mujoco.mjtJoint.mjJNT_BALL): 4}

    for j, off in instance.offsets.items():
        el, act = joints[j], actuators[j]
        jid, aid = model.joint(j).id, model.actuator(j).id
        if instance.friction_scale[j] != 1.0:
            el.set("frictionloss", _fmt(model.dof_frictionloss[model.jnt_dofadr[jid]]
                                        * instance.friction_scale[j]))
        if instance.kp_scale[j] != 1.0:
            act.set("kp", _fmt(model.actuator_gainprm[aid, 0] * instance.kp_scale[j]))
        if off != 0.0 and model.actuator_ctrllimited[aid]:
            lo, hi = model.actuator_ctrlrange[aid]
            act.set("ctrlrange", _fmt_outward(lo + off, hi + off))
        b = instance.backlash[j]
        if b > 0.0:
            body = body_of[el]
            play = ET.Element("joint", {"name": f"{j}_play", "class": "play",
                                        "pos": _fmt(*model.jnt_pos[jid]),
                                        "axis": _fmt(*model.jnt_axis[jid]),
                                        "range": _fmt(-b / 2, b / 2)})
            body.insert(list(body).index(el) + 1, play)

    for k, key in enumerate(root.iter("key")):
        if key.get("qpos") is not None:
            qpos = []
            for i in range(model.njnt):
                adr, name = model.jnt_qposadr[i], model.joint(i).name
                q = list(key_qpos[k, adr:adr + width.get(int(model.jnt_type[i]), 1)])
                if name in instance.offsets:
                    q[0] += instance.offsets[name]
                    if instance.backlash[name] > 0.0:
                        q.append(0.0)       # the play joint follows its servo joint
                qpos += q
            key.set("qpos", _fmt(*qpos))
        if key.get("ctrl") is not None:
            ctrl = key_ctrl[k].copy()
            for j, off in instance.offsets.items():
                ctrl[model.actuator(j).id] += off
            key.set("ctrl", _fmt(*ctrl))

    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def build_robot_mjcf(instance=None, *, geometry: LegGeometry = DEFAULT_LEG,
                     stand_height: float = STAND_HEIGHT) -> str:
    """The robot of one instance as an MJCF document: :func:`apply_instance` on
    :func:`nominal_robot_mjcf`.

    Parameters
    ----------
    instance : RobotInstance, optional
        Mechanism error (default: :func:`gaitcore.sim.humanoid.instances.default_instance`).
    geometry : LegGeometry
        Leg dimensions, shared with the IK.
    stand_height : float
        Hip-to-ankle height of the ``home`` keyframe (m).
    """
    if instance is None:
        instance = default_instance()
    return apply_instance(nominal_robot_mjcf(geometry=geometry, stand_height=stand_height),
                          instance)


@dataclass
class _Adr:
    qpos: int
    dof: int
    play_qpos: int | None
    play_dof: int | None
    actuator: int


class RobotView:
    """Named access to the robot inside any model (alone, or attached with a prefix).

    Parameters
    ----------
    model : mujoco.MjModel
        A model holding the robot.
    prefix : str
        Prefix the scene gave the robot's names when attaching it ("" if none).
    """

    def __init__(self, model, prefix: str = ""):
        self.model, self.prefix = model, prefix

        def jid(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + name)

        self._adr: dict[str, _Adr] = {}
        for j in JOINTS:
            i = jid(j)
            if i < 0:
                raise ValueError(f"model has no joint {prefix + j!r}: is the robot in it, "
                                 f"with prefix {prefix!r}?")
            p = jid(j + "_play")
            self._adr[j] = _Adr(
                qpos=int(model.jnt_qposadr[i]), dof=int(model.jnt_dofadr[i]),
                play_qpos=int(model.jnt_qposadr[p]) if p >= 0 else None,
                play_dof=int(model.jnt_dofadr[p]) if p >= 0 else None,
                actuator=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + j))
        root = jid("root")
        # A robot bolted to the world (no free joint) is allowed: poses then skip the root.
        self._root_qpos = int(model.jnt_qposadr[root]) if root >= 0 else None
        self._root_dof = int(model.jnt_dofadr[root]) if root >= 0 else None
        self.torso_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + "torso")
        self.head_marker_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE,
                                                prefix + "head_marker")
        self.imu_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, prefix + "imu")
        self.actuators = np.array([self._adr[j].actuator for j in JOINTS])
        self._motor_qpos = np.array([self._adr[j].qpos for j in JOINTS])
        self._play_mask = np.array([self._adr[j].play_qpos is not None for j in JOINTS])
        self._play_qpos = np.array([self._adr[j].play_qpos or 0 for j in JOINTS])
        self._sensor = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, prefix + n)
                        for n in ("imu_quat", "imu_gyro", "imu_acc", "head_marker_pos")}

    # --- joints --------------------------------------------------------------------------
    def joint_angles(self, data) -> np.ndarray:
        """Link angle of every joint (servo joint plus its play), in :data:`JOINTS` order."""
        q = data.qpos[self._motor_qpos].copy()
        q[self._play_mask] += data.qpos[self._play_qpos[self._play_mask]]
        return q

    def motor_angles(self, data) -> np.ndarray:
        """Servo-side angle of every joint (what the servo's encoder reads, less its offset)."""
        return data.qpos[self._motor_qpos].copy()

    def joint_angle(self, data, joint: str) -> float:
        """Link angle of one joint."""
        a = self._adr[joint]
        return float(data.qpos[a.qpos] + (data.qpos[a.play_qpos] if a.play_qpos is not None
                                          else 0.0))

    def set_ctrl(self, data, ctrl) -> None:
        """Actuator controls (rad) in :data:`JOINTS` order."""
        data.ctrl[self.actuators] = ctrl

    # --- torso, marker, IMU --------------------------------------------------------------
    def torso_pos(self, data) -> np.ndarray:
        return data.xpos[self.torso_id].copy()

    def torso_xmat(self, data) -> np.ndarray:
        return data.xmat[self.torso_id].reshape(3, 3).copy()

    def torso_yaw(self, data) -> float:
        """Heading of the torso's +x axis in the floor plane (rad)."""
        m = data.xmat[self.torso_id]
        return math.atan2(m[3], m[0])

    def torso_up(self, data) -> float:
        """Cosine of the torso's tilt: its +z axis dotted with the world's."""
        return float(data.xmat[self.torso_id][8])

    def head_marker_pos(self, data) -> np.ndarray:
        return data.site_xpos[self.head_marker_id].copy()

    def sensor(self, data, name: str) -> np.ndarray:
        """Reading of ``imu_quat``, ``imu_gyro``, ``imu_acc`` or ``head_marker_pos``."""
        if name not in self._sensor:
            raise ValueError(f"sensor must be one of {', '.join(self._sensor)}, got {name!r}")
        i = self._sensor[name]
        adr, dim = self.model.sensor_adr[i], self.model.sensor_dim[i]
        return data.sensordata[adr:adr + dim].copy()

    # --- poses ---------------------------------------------------------------------------
    def set_pose(self, data, angles, *, x: float = 0.0, y: float = 0.0, yaw: float = 0.0,
                 z: float | None = None, stand_height: float = STAND_HEIGHT,
                 geometry: LegGeometry = DEFAULT_LEG) -> None:
        """Put the robot at rest with link angles ``angles`` ({joint: rad}, all joints).

        The torso stands at ``(x, y)`` facing ``yaw``, its origin ``z`` above the floor
        (default: the home pose's, soles on the floor).  Play joints are centred and every
        velocity is zeroed; call ``mujoco.mj_forward`` afterwards.
        """
        missing = set(JOINTS) - set(angles)
        if missing:
            raise ValueError(f"angles must name every joint; missing {sorted(missing)}")
        z = stand_height + geometry.ankle_to_sole if z is None else z
        r = self._root_qpos
        if r is not None:
            data.qpos[r:r + 3] = (x, y, z)
            data.qpos[r + 3:r + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
            data.qvel[self._root_dof:self._root_dof + 6] = 0.0
        for j in JOINTS:
            a = self._adr[j]
            data.qpos[a.qpos] = angles[j]
            if a.play_qpos is not None:
                data.qpos[a.play_qpos] = 0.0
        for j in JOINTS:
            a = self._adr[j]
            data.qvel[a.dof] = 0.0
            if a.play_dof is not None:
                data.qvel[a.play_dof] = 0.0


def add_floor(robot_xml: str) -> str:
    """The robot MJCF with a flat floor and a light: the robot alone, ready to walk.

    The same world as ``sim/humanoid/assets/scene.xml`` (which includes ``robot.xml``); the
    training field, gantry and rope are :mod:`gaitcore.sim.platform.scene`'s.
    """
    root = ET.fromstring(robot_xml)
    world = root.find("worldbody")
    light = ET.Element("light", name="sun", pos="0 0 3", dir="0 0 -1", directional="true")
    floor = ET.Element("geom", name="floor", type="plane", size="0 0 0.05",
                       rgba="0.8 0.8 0.78 1", friction="1.0 0.005 0.0001")
    world.insert(0, floor)
    world.insert(0, light)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def write_asset(path: Path = ASSET_PATH) -> Path:
    """Write the nominal robot's MJCF to ``sim/humanoid/assets/robot.xml``."""
    return atomic_write_text(path, nominal_robot_mjcf())


if __name__ == "__main__":
    print(write_asset())
