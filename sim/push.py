"""Paper 002's push: a mass on a rope, released behind the robot, swings into its back.

The paper's pendulum is 3 kg on a 1.6 m rope released 0.75 m behind the robot (Copedo,
8 kg): it falls ``L (1 - cos theta0)`` = 0.186 m and meets the robot at about 1.91 m/s,
some 5.7 N s, about 0.5 m/s of velocity change for 8 kg (../shared/SPEC.md).  For another
robot the same geometry is kept and the mass scaled by the robot's mass
(:meth:`Pendulum.scaled_to`), so that the push changes its velocity as much.

The pendulum here is a sphere on a massless rod, hinged at an anchor above the point it
hits: at the bottom of its swing the sphere touches the target point, moving along
``direction`` (+x: from behind a robot facing +x).  Before its release it is held at its
release angle (:meth:`PendulumPush.hold`, called before every control tick);
:meth:`PendulumPush.release_time` gives the release that makes it arrive at a given time
(the swing's quarter period, integrated from the pendulum's own equation, not the
small-angle one).  The sphere collides with robot geoms (contype 1, conaffinity 2; a
robot's geoms have contype 2, conaffinity 1) and with nothing else of a scene that uses
MuJoCo's default bits only for the floor, which it never reaches.  Its contacts are
frictionless (``condim`` 1, with ``priority`` 1 so that its setting, not the robot's,
holds): the rigid rod keeps the sphere pressed on the back for some 70 ms, and with the
robot's friction (0.9) it dragged the back sideways and down as the robot swayed and
pitched, 1.2-1.4 N s across and down beside 2.6 N s forward at the mass-scaled paper
push; the paper's mass hangs on a rope and pushes along its swing.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from gaitcore.golden.checks import check_range

__all__ = ["Pendulum", "add_pendulum", "PendulumPush", "PAPER_PENDULUM", "PAPER_ROBOT_MASS"]

GRAVITY = 9.81
#: Paper 002's robot (Copedo), kg.
PAPER_ROBOT_MASS = 8.0


@dataclass(frozen=True)
class Pendulum:
    """A pendulum push.

    Parameters
    ----------
    length : float
        Anchor to the sphere's centre, m (> radius).
    mass : float
        The sphere's mass, kg (> 0).
    release_behind : float
        How far behind the target the sphere is released (horizontally), m, in (0, length).
    radius : float
        The sphere's radius, m (> 0).
    """
    length: float = 1.6
    mass: float = 3.0
    release_behind: float = 0.75
    radius: float = 0.06

    def __post_init__(self):
        for name, unit in (("length", "m"), ("mass", "kg"), ("radius", "m")):
            check_range(name, getattr(self, name), 0.0, math.inf, lo_open=True, unit=unit)
        if not self.radius < self.length:
            raise ValueError(f"radius must be below length ({self.length} m), got {self.radius}")
        if not 0 < float(self.release_behind) < self.length:
            raise ValueError(f"release_behind must be in (0, length = {self.length} m), got "
                             f"{self.release_behind}")

    @property
    def release_angle(self) -> float:
        """The rope's angle from the vertical at release, rad."""
        return math.asin(self.release_behind / self.length)

    @property
    def drop(self) -> float:
        """Height the sphere falls to the bottom of its swing, m."""
        return self.length * (1 - math.cos(self.release_angle))

    @property
    def inertia(self) -> float:
        """About the anchor: the sphere's own (2/5 m r^2) plus m L^2."""
        return self.mass * (self.length ** 2 + 0.4 * self.radius ** 2)

    @property
    def bottom_speed(self) -> float:
        """The sphere's speed at the bottom (energy: m g drop = I w^2 / 2), m/s."""
        w = math.sqrt(2 * self.mass * GRAVITY * self.drop / self.inertia)
        return w * self.length

    @property
    def momentum(self) -> float:
        """The sphere's momentum at the bottom, N s."""
        return self.mass * self.bottom_speed

    def quarter_swing(self, dt: float = 1e-5) -> float:
        """Seconds from release to the bottom, from the pendulum's equation
        ``I theta'' = -m g L sin(theta)`` (RK4 with step ``dt``)."""
        k = self.mass * GRAVITY * self.length / self.inertia
        th, om, t = self.release_angle, 0.0, 0.0

        def f(th, om):
            return om, -k * math.sin(th)

        while th > 0:
            a1, b1 = f(th, om)
            a2, b2 = f(th + dt / 2 * a1, om + dt / 2 * b1)
            a3, b3 = f(th + dt / 2 * a2, om + dt / 2 * b2)
            a4, b4 = f(th + dt * a3, om + dt * b3)
            th_n = th + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            om_n = om + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            if th_n <= 0:
                return t + dt * th / (th - th_n)
            th, om, t = th_n, om_n, t + dt
        return t

    def scaled_to(self, robot_mass: float,
                  paper_robot_mass: float = PAPER_ROBOT_MASS) -> Pendulum:
        """The same geometry with the mass scaled by ``robot_mass / paper_robot_mass``."""
        m = check_range("robot_mass", robot_mass, 0.0, math.inf, lo_open=True, unit="kg")
        return Pendulum(self.length, self.mass * m / paper_robot_mass, self.release_behind,
                        self.radius)


PAPER_PENDULUM = Pendulum()


def add_pendulum(scene_xml: str, pendulum: Pendulum, target, *, name: str = "push") -> str:
    """``scene_xml`` with the pendulum added: it hits ``target`` (world x, y, z), swinging
    along +x.  Bodies ``NAME_anchor``/``NAME_ball``, hinge ``NAME_hinge``."""
    tx, ty, tz = (float(v) for v in target)
    root = ET.fromstring(scene_xml)
    world = root.find("worldbody")
    if world is None:
        raise ValueError("scene_xml has no <worldbody>")
    cx = tx - pendulum.radius     # the sphere's centre at the bottom touches the target
    anchor = ET.SubElement(world, "body", name=f"{name}_anchor",
                           pos=f"{cx:.6g} {ty:.6g} {tz + pendulum.length:.6g}")
    ball = ET.SubElement(anchor, "body", name=f"{name}_ball")
    # A hinge about +y: a positive angle swings the sphere towards -x (behind the target).
    ET.SubElement(ball, "joint", name=f"{name}_hinge", type="hinge", axis="0 1 0",
                  damping="0", armature="0")
    ET.SubElement(ball, "geom", name=f"{name}_rod", type="capsule", size="0.004",
                  fromto=f"0 0 0 0 0 {-pendulum.length + pendulum.radius:.6g}", mass="0",
                  contype="0", conaffinity="0", rgba="0.4 0.3 0.2 1")
    ET.SubElement(ball, "geom", name=f"{name}_sphere", type="sphere",
                  size=f"{pendulum.radius:.6g}", pos=f"0 0 {-pendulum.length:.6g}",
                  mass=f"{pendulum.mass:.6g}", contype="1", conaffinity="2",
                  condim="1", priority="1", rgba="0.8 0.2 0.1 1")
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


class PendulumPush:
    """Holds the pendulum of :func:`add_pendulum` until its release time."""

    def __init__(self, model, pendulum: Pendulum, *, release_at: float, name: str = "push"):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}_hinge")
        if jid < 0:
            raise ValueError(f"the model has no joint {name}_hinge (add_pendulum)")
        self.pendulum = pendulum
        self.release_at = float(release_at)
        self._qpos = model.jnt_qposadr[jid]
        self._dof = model.jnt_dofadr[jid]
        self._sphere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_sphere")

    @classmethod
    def hitting_at(cls, model, pendulum: Pendulum, hit_at: float, *, name: str = "push"):
        """A push released so that the sphere reaches the bottom at ``hit_at`` s."""
        return cls(model, pendulum, release_at=hit_at - pendulum.quarter_swing(), name=name)

    def hold(self, data) -> None:
        """Before the release: put the pendulum at its release angle, at rest."""
        if data.time < self.release_at:
            data.qpos[self._qpos] = self.pendulum.release_angle
            data.qvel[self._dof] = 0.0

    def angle(self, data) -> float:
        return float(data.qpos[self._qpos])

    def ball_velocity(self, model, data) -> np.ndarray:
        """The sphere's centre's linear velocity in the world, m/s."""
        v = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, self._sphere, v, 0)
        return v[3:].copy()
