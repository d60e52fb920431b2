"""The hexapod of paper 003 as MJCF, generated from its geometry and a robot instance.

18 servo joints (:mod:`gaitcore.sim.hexapod.joints`), six legs of Table 11's coxa, femur and
tibia (0.05, 0.1, 0.2 m) on a flat box body, one free body ``torso`` whose origin is the
body centre in the plane of the coxa joints.  Frames, leg numbering and joint conventions
are :mod:`gaitcore.golden.hexapod.geometry`'s, so the float IK's angles go to the actuators
unchanged.  Masses (:class:`HexapodMasses`) are our choice: the paper gives none.

Self-collision: every robot geom collides with every other and with the floor, except
between a link and the one it hangs from (``<contact><exclude>``: body-coxa, coxa-femur,
femur-tibia of each leg), which touch at their joint by construction.

The mechanism error (:mod:`gaitcore.sim.mechanism`): backlash play joints and the gain and
friction asymmetry are built into the model; calibration offsets are a servo error, applied
to the controls by :class:`HexapodServos`, except in the ``home`` keyframe, which shows
where the instance's servos hold the links.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from gaitcore.golden.hexapod.geometry import (DEFAULT_HEXAPOD, LEG_JOINT_KINDS, LEGS,
                                              HexapodGeometry)
from gaitcore.golden.hexapod.ik import leg_ik
from gaitcore.sim.hexapod.instances import perfect_instance
from gaitcore.sim.hexapod.joints import JOINTS, SERVO, joint_name, joint_range
from gaitcore.sim.humanoid.robot import SIM_DT
from gaitcore.sim.mjcf import fmt, play_joint_name, servo_defaults, servo_joint, sub
from gaitcore.sim.servo import ServoModel

__all__ = ["HexapodMasses", "DEFAULT_MASSES", "link_name", "foot_geom_name",
           "build_hexapod_mjcf", "with_floor", "TRACK_CAMERA_OFFSET", "home_joint_angles", "HexapodView",
           "HexapodServos"]

# Joint axes in each link's frame at zero (the geometry module's table).
_AXES = {"coxa": (0.0, 0.0, 1.0), "femur": (0.0, -1.0, 0.0), "tibia": (0.0, 1.0, 0.0)}
# Capsule radii (m) of the links; the body box is this much thick (half) and reaches this
# far past the front and rear coxa joints.
_RADIUS = {"coxa": 0.018, "femur": 0.014, "tibia": 0.011}
_BODY_HALF_THICKNESS = 0.03
_BODY_OVERHANG = 0.05
_COLOURS = {"body": "0.25 0.27 0.30 1", "right": "0.85 0.45 0.2 1",
            "left": "0.2 0.5 0.85 1", "foot": "0.15 0.15 0.15 1"}


@dataclass(frozen=True)
class HexapodMasses:
    """Link masses (kg), our choice (the paper gives none): a 3 kg robot.

    Parameters
    ----------
    body : float
        Body with its electronics and battery.
    coxa, femur, tibia : float
        Each leg's links, servos included (the femur and tibia servos ride on the coxa and
        femur links); the tibia's includes the foot.
    """

    body: float = 1.5
    coxa: float = 0.08
    femur: float = 0.1
    tibia: float = 0.07

    def __post_init__(self):
        for name in ("body", "coxa", "femur", "tibia"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) \
                    or not (math.isfinite(v) and 0 < v <= 50):
                raise ValueError(f"HexapodMasses.{name} must be in (0, 50] kg, got {v!r}")

    @property
    def total(self) -> float:
        return self.body + len(LEGS) * (self.coxa + self.femur + self.tibia)


DEFAULT_MASSES = HexapodMasses()


def link_name(leg: int, kind: str) -> str:
    """Body name of a leg's link: ``right_leg1_coxa_link``."""
    return f"{joint_name(leg, kind)}_link"


def foot_geom_name(leg: int) -> str:
    return f"leg{leg}_foot"


def home_joint_angles(geom: HexapodGeometry = DEFAULT_HEXAPOD) -> dict[str, float]:
    """Joint angles of the standing pose: every foot at its neutral point (float IK)."""
    angles = {}
    for leg in LEGS:
        q, _ = leg_ik(geom.neutral_foot(leg), geom)   # in reach: the geometry checks it
        for kind, a in zip(LEG_JOINT_KINDS, q):
            angles[joint_name(leg, kind)] = float(a)
    return angles


def _leg(torso, leg: int, geom: HexapodGeometry, masses: HexapodMasses, instance,
         servo: ServoModel):
    x, y, yaw = geom.mount(leg)
    colour = _COLOURS[geom.side(leg)]
    lengths = {"coxa": geom.coxa, "femur": geom.femur, "tibia": geom.tibia}
    parent = torso
    pos, quat = (x, y, 0.0), (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    for kind in LEG_JOINT_KINDS:
        body = sub(parent, "body", name=link_name(leg, kind), pos=fmt(*pos))
        if quat is not None:
            body.set("quat", fmt(*quat))
        j = joint_name(leg, kind)
        servo_joint(body, j, "servo", servo, instance, _AXES[kind], joint_range(j))
        length = lengths[kind]
        end = length - geom.foot_radius if kind == "tibia" else length
        sub(body, "geom", name=f"leg{leg}_{kind}", type="capsule", size=fmt(_RADIUS[kind]),
            fromto=fmt(0, 0, 0, end, 0, 0), mass=fmt(getattr(masses, kind)), rgba=colour)
        if kind == "tibia":
            sub(body, "geom", name=foot_geom_name(leg), type="sphere",
                size=fmt(geom.foot_radius), pos=fmt(length, 0, 0), mass="0",
                rgba=_COLOURS["foot"], friction="1.0 0.005 0.0001")
            sub(body, "site", name=f"leg{leg}_foot", pos=fmt(length, 0, 0))
        parent, pos, quat = body, (length, 0.0, 0.0), None


def build_hexapod_mjcf(instance=None, *, geom: HexapodGeometry = DEFAULT_HEXAPOD,
                       masses: HexapodMasses = DEFAULT_MASSES,
                       servo: ServoModel = SERVO) -> str:
    """The hexapod as an MJCF document (no floor: :func:`with_floor`).

    Parameters
    ----------
    instance : RobotInstance, optional
        Mechanism error over :data:`~gaitcore.sim.hexapod.joints.JOINTS` (default: none).
    geom : HexapodGeometry
        Dimensions, shared with the IK and the gait.
    masses : HexapodMasses
    servo : ServoModel
        The servo of every joint (default :data:`~gaitcore.sim.hexapod.joints.SERVO`).

    Returns
    -------
    str
        A ``<mujoco>`` document: free body ``torso``, 18 position actuators (named as their
        joints), IMU sensors, keyframe ``home`` (standing, feet on the floor); radians.
    """
    if instance is None:
        instance = perfect_instance()
    if not isinstance(geom, HexapodGeometry):
        raise ValueError(f"geom must be a HexapodGeometry, got {geom!r}")
    if not isinstance(masses, HexapodMasses):
        raise ValueError(f"masses must be HexapodMasses, got {masses!r}")
    if not isinstance(servo, ServoModel):
        raise ValueError(f"servo must be a ServoModel, got {servo!r}")
    home = home_joint_angles(geom)

    root = ET.Element("mujoco", model="gaitcore_hexapod")
    sub(root, "compiler", angle="radian", autolimits="true")
    sub(root, "option", timestep=fmt(SIM_DT), integrator="implicitfast")
    default = sub(root, "default")
    robot = sub(default, "default", class_="hexapod")
    # contype 1 / conaffinity 1: robot geoms touch the floor and each other.
    sub(robot, "geom", contype=1, conaffinity=1, condim=3, friction="0.9 0.005 0.0001",
        group=1)
    sub(robot, "site", group=4, size="0.008", rgba="1 0.3 0.1 1")
    servo_defaults(robot, "servo", servo)

    world = sub(root, "worldbody")
    torso = sub(world, "body", name="torso", childclass="hexapod",
                pos=fmt(0, 0, geom.body_height))
    sub(torso, "freejoint", name="root")
    half_len = geom.leg_spacing + _BODY_OVERHANG
    sub(torso, "geom", name="body", type="box", rgba=_COLOURS["body"], mass=fmt(masses.body),
        size=fmt(half_len, geom.body_half_width - 0.01, _BODY_HALF_THICKNESS))
    sub(torso, "site", name="imu")
    for leg in LEGS:
        _leg(torso, leg, geom, masses, instance, servo)

    contact = sub(root, "contact")
    for leg in LEGS:
        names = ["torso"] + [link_name(leg, k) for k in LEG_JOINT_KINDS]
        for a, b in zip(names, names[1:]):
            sub(contact, "exclude", body1=a, body2=b)

    act = sub(root, "actuator")
    for j in JOINTS:
        sub(act, "position", name=j, joint=j, class_="servo", ctrlrange=fmt(*joint_range(j)),
            kp=fmt(servo.kp * instance.kp_scale[j]))

    sensor = sub(root, "sensor")
    sub(sensor, "framequat", name="imu_quat", objtype="site", objname="imu")
    sub(sensor, "gyro", name="imu_gyro", site="imu")

    qpos = [0.0, 0.0, geom.body_height, 1.0, 0.0, 0.0, 0.0]
    for el in torso.iter("joint"):
        name = el.get("name")
        qpos.append(0.0 if name.endswith("_play") else home[name] + instance.offsets[name])
    ctrl = [home[j] + instance.offsets[j] for j in JOINTS]
    # Full precision: the standing feet touch the floor to the nanometre.
    sub(sub(root, "keyframe"), "key", name="home", qpos=fmt(*qpos, digits=17),
        ctrl=fmt(*ctrl, digits=17))

    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


#: The film's camera (``track``): where it stands from the robot's centre of mass (m, world
#: frame; behind, to the right and above, as the robot walks along +x) and the point it
#: looks at from there.
TRACK_CAMERA_OFFSET = (-0.9, -1.2, 0.8)
TRACK_CAMERA_LOOK = (0.0, 0.0, 0.15)


def _track_camera() -> ET.Element:
    """A world camera that follows the centre of mass at a fixed offset (``trackcom``)."""
    pos, look = np.array(TRACK_CAMERA_OFFSET), np.array(TRACK_CAMERA_LOOK)
    back = (pos - look) / np.linalg.norm(pos - look)        # the camera's +z
    right = np.cross((0.0, 0.0, 1.0), back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return ET.Element("camera", name="track", mode="trackcom",
                      pos=" ".join(f"{v:.6g}" for v in pos),
                      xyaxes=" ".join(f"{v:.6g}" for v in (*right, *up)))


def with_floor(robot_xml: str, visuals: bool = True) -> str:
    """The robot MJCF with a flat floor and a light; with ``visuals``, also the film's
    camera (``track``) and a checked floor (0.5 m squares) to see the motion by, neither of
    which changes the physics (``tests/test_hexapod_film.py``)."""
    root = ET.fromstring(robot_xml)
    world = root.find("worldbody")
    floor = ET.Element("geom", name="floor", type="plane", size="0 0 0.05",
                       rgba="0.8 0.8 0.78 1", friction="1.0 0.005 0.0001")
    if visuals:
        world.append(_track_camera())
        asset = root.find("asset")
        if asset is None:
            asset = ET.Element("asset")
            root.insert(list(root).index(world), asset)
        ET.SubElement(asset, "texture", name="floor_checks", type="2d", builtin="checker",
                      rgb1="0.82 0.82 0.8", rgb2="0.68 0.68 0.66", width="64", height="64")
        ET.SubElement(asset, "material", name="floor_checks", texture="floor_checks",
                      texrepeat="1 1", texuniform="true")
        del floor.attrib["rgba"]
        floor.set("material", "floor_checks")
    world.insert(0, floor)
    world.insert(0, ET.Element("light", name="sun", pos="0 0 3", dir="0 0 -1",
                               directional="true"))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


class HexapodView:
    """Named access to the hexapod inside a model.

    Parameters
    ----------
    model : mujoco.MjModel
        A model holding the hexapod (names unprefixed).
    """

    def __init__(self, model):
        self.model = model

        def jid(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        if jid("root") < 0 or jid(JOINTS[0]) < 0:
            raise ValueError("model holds no hexapod (no joints 'root', "
                             f"{JOINTS[0]!r})")
        self._root_qpos = int(model.jnt_qposadr[jid("root")])
        self._root_dof = int(model.jnt_dofadr[jid("root")])
        self._qpos = np.array([model.jnt_qposadr[jid(j)] for j in JOINTS])
        self._dof = np.array([model.jnt_dofadr[jid(j)] for j in JOINTS])
        play = [jid(play_joint_name(j)) for j in JOINTS]
        self._play_mask = np.array([p >= 0 for p in play])
        self._play_qpos = np.array([model.jnt_qposadr[p] if p >= 0 else 0 for p in play])
        self._play_dof = np.array([model.jnt_dofadr[p] if p >= 0 else 0 for p in play])
        self.actuators = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, j)
                                   for j in JOINTS])
        self.torso_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.foot_sites = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE,
                                                      f"leg{leg}_foot") for leg in LEGS])

    def joint_angles(self, data) -> np.ndarray:
        """Link angle of every joint (servo joint plus play), :data:`JOINTS` order."""
        q = data.qpos[self._qpos].copy()
        q[self._play_mask] += data.qpos[self._play_qpos[self._play_mask]]
        return q

    def set_ctrl(self, data, ctrl) -> None:
        data.ctrl[self.actuators] = ctrl

    def torso_pos(self, data) -> np.ndarray:
        return data.xpos[self.torso_id].copy()

    def cog(self, data) -> np.ndarray:
        """Centre of gravity of the whole robot (m)."""
        return data.subtree_com[self.torso_id].copy()

    def torso_yaw(self, data) -> float:
        """Heading of the body's +x axis in the floor plane (rad)."""
        m = data.xmat[self.torso_id]
        return math.atan2(m[3], m[0])

    def torso_up(self, data) -> float:
        """Cosine of the body's tilt."""
        return float(data.xmat[self.torso_id][8])

    def foot_pos(self, data) -> np.ndarray:
        """Foot centres in the world, shape (6, 3), legs 1-6."""
        return data.site_xpos[self.foot_sites].copy()

    def set_pose(self, data, angles, *, x: float = 0.0, y: float = 0.0, yaw: float = 0.0,
                 z: float = DEFAULT_HEXAPOD.body_height) -> None:
        """At rest, body at ``(x, y, z)`` facing ``yaw``, link angles ``angles`` (18, in
        :data:`JOINTS` order); play joints centred.  Call ``mujoco.mj_forward`` after."""
        a = np.asarray(angles, dtype=np.float64)
        if a.shape != (len(JOINTS),):
            raise ValueError(f"angles must hold {len(JOINTS)} joint angles, got {a.shape}")
        r = self._root_qpos
        data.qpos[r:r + 3] = (x, y, z)
        data.qpos[r + 3:r + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        data.qpos[self._qpos] = a
        data.qpos[self._play_qpos[self._play_mask]] = 0.0
        data.qvel[self._root_dof:self._root_dof + 6] = 0.0
        data.qvel[self._dof] = 0.0
        data.qvel[self._play_dof[self._play_mask]] = 0.0


class HexapodServos:
    """Joint angles to actuator controls through one instance's servos.

    A commanded angle is clipped to its joint's range, then the calibration offset is added
    (where the horn really sits for that command).

    Parameters
    ----------
    instance : RobotInstance
    """

    def __init__(self, instance):
        self.offsets = np.array([instance.offsets[j] for j in JOINTS])
        rng = np.array([joint_range(j) for j in JOINTS])
        self.lo, self.hi = rng[:, 0], rng[:, 1]

    def ctrl(self, angles) -> np.ndarray:
        """Controls (rad) for commanded angles, shape (..., 18)."""
        a = np.asarray(angles, dtype=np.float64)
        if a.shape[-1:] != (len(JOINTS),) or not np.all(np.isfinite(a)):
            raise ValueError(f"angles must be finite, shape (..., {len(JOINTS)}), "
                             f"got shape {a.shape}")
        return np.clip(a, self.lo, self.hi) + self.offsets
