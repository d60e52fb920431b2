"""Mechanism error: a robot instance built from a config and a seed.

The paper's robot did not walk straight because of mechanism error and motor backlash
(paper 000, section 5); without that there is nothing to learn.  A :class:`RobotInstance`
holds the concrete error of one robot:

* **calibration offsets** per joint: the horn sits ``offset`` rad away from where the servo
  believes it is (applied by :class:`gaitcore.sim.servo.ServoBank`);
* **backlash**: total play per joint (rad), modelled as a series *play joint* on the same
  axis and anchor as the servo joint, in the same body, with range ``[-b/2, +b/2]`` and no
  actuator.  The servo drives the motor-side joint; the link moves freely within the play
  until the play joint reaches a limit.  The link angle is the sum of the two;
* **left/right asymmetry**: a gain factor on the servo position gain (kp) and a factor on
  the dry friction of every joint of one side (``left_*`` / ``right_*`` joints).

A :class:`MechanismConfig` states the error as distributions and fixed terms over the joints
the robot names (its leg joints drawn with the leg spread; a joint whose name starts with
``left_`` or ``right_`` is on that side); the seed draws the random part, so the same config
and seed always give the same robot.  Configs are TOML files (the humanoid's are
``sim/humanoid/robots/*.toml``, :mod:`gaitcore.sim.humanoid.instances`), read by
:func:`read_config`; an unknown key is refused with an error naming it.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

__all__ = ["MechanismConfig", "RobotInstance", "read_config", "load_robot_config"]


def _nonneg(section: str, key: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise ValueError(f"robot config [{section}] {key} must be a finite number >= 0, "
                         f"got {v!r}")
    return float(v)


def _positive(section: str, key: str, v, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (lo <= v <= hi):
        raise ValueError(f"robot config [{section}] {key} must be a number in [{lo}, {hi}], "
                         f"got {v!r}")
    return float(v)


@dataclass(frozen=True)
class MechanismConfig:
    """How a robot instance's mechanism error is drawn.

    Parameters
    ----------
    name : str
        Instance name.
    seed : int
        Default seed of the random part.
    leg_offset_std, arm_offset_std : float
        Standard deviation (rad) of the random calibration offset of each leg joint, and of
        each arm, head and waist joint; draws are clipped to 3 standard deviations.
    offsets : dict of str to float
        Fixed calibration offsets (rad) added to the random ones, by joint name.
    leg_backlash, arm_backlash : float
        Total play (rad) of each leg joint, and of each other joint.
    backlash_spread : float
        Relative spread of the play per joint: each is scaled by a uniform draw in
        ``[1 - spread, 1 + spread]``; in [0, 1].
    gain_left, gain_right : float
        Factor on the servo position gain of every joint of that side; in [0.5, 1.5].
    friction_left, friction_right : float
        Factor on the dry friction of every joint of that side; in [0, 5].
    joints : tuple of str
        The robot's servo joints (it passes them in; the draw follows this order).
    leg_joints : tuple of str
        Those of them that are legs.
    """

    name: str = "unnamed"
    seed: int = 0
    leg_offset_std: float = 0.0
    arm_offset_std: float = 0.0
    offsets: dict = field(default_factory=dict)
    leg_backlash: float = 0.0
    arm_backlash: float = 0.0
    backlash_spread: float = 0.0
    gain_left: float = 1.0
    gain_right: float = 1.0
    friction_left: float = 1.0
    friction_right: float = 1.0
    joints: tuple = ()
    leg_joints: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "leg_joints", tuple(self.leg_joints))
        if not self.joints or not all(isinstance(j, str) and j for j in self.joints):
            raise ValueError(f"robot config joints must be the robot's joint names, "
                             f"got {self.joints!r}")
        stray = sorted(set(self.leg_joints) - set(self.joints))
        if stray:
            raise ValueError(f"robot config leg_joints must be among its joints; "
                             f"unknown {stray}")
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"robot config name must be a non-empty string, got {self.name!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"robot config seed must be an integer >= 0, got {self.seed!r}")
        _nonneg("calibration", "leg_std", self.leg_offset_std)
        _nonneg("calibration", "arm_std", self.arm_offset_std)
        _nonneg("backlash", "legs", self.leg_backlash)
        _nonneg("backlash", "arms", self.arm_backlash)
        for key, v in (("legs", self.leg_backlash), ("arms", self.arm_backlash)):
            if v > 0.2:
                raise ValueError(f"robot config [backlash] {key} must be in [0, 0.2] rad, "
                                 f"got {v!r}")
        _positive("backlash", "spread", self.backlash_spread, 0.0, 1.0)
        _positive("asymmetry", "gain_left", self.gain_left, 0.5, 1.5)
        _positive("asymmetry", "gain_right", self.gain_right, 0.5, 1.5)
        _positive("asymmetry", "friction_left", self.friction_left, 0.0, 5.0)
        _positive("asymmetry", "friction_right", self.friction_right, 0.0, 5.0)
        joints = self.joints
        for j, v in self.offsets.items():
            if j not in joints:
                raise ValueError(f"robot config [calibration.offsets]: unknown joint {j!r}; "
                                 f"joints are {', '.join(joints)}")
            _positive("calibration.offsets", j, v, -0.5, 0.5)
        object.__setattr__(self, "offsets", MappingProxyType(dict(self.offsets)))

    @classmethod
    def from_dict(cls, d: dict, *, joints, leg_joints,
                  source: str = "robot config") -> "MechanismConfig":
        """Build from the TOML layout (see ``sim/humanoid/robots/default.toml``) for a robot's
        ``joints`` and ``leg_joints``; unknown keys refused."""
        layout = {
            None: {"name", "seed", "calibration", "backlash", "asymmetry"},
            "calibration": {"leg_std", "arm_std", "offsets"},
            "backlash": {"legs", "arms", "spread"},
            "asymmetry": {"gain_left", "gain_right", "friction_left", "friction_right"},
        }

        def check(section, table):
            if not isinstance(table, dict):
                raise ValueError(f"{source}: [{section}] must be a table, got {table!r}")
            unknown = sorted(set(table) - layout[section])
            if unknown:
                where = f"[{section}]" if section else "top level"
                raise ValueError(f"{source}: unknown key(s) {', '.join(unknown)} at {where}; "
                                 f"allowed: {', '.join(sorted(layout[section]))}")

        check(None, d)
        cal, bl, asym = d.get("calibration", {}), d.get("backlash", {}), d.get("asymmetry", {})
        check("calibration", cal)
        check("backlash", bl)
        check("asymmetry", asym)
        offsets = cal.get("offsets", {})
        if not isinstance(offsets, dict):
            raise ValueError(f"{source}: [calibration.offsets] must be a table of joint = rad")
        return cls(
            name=d.get("name", "unnamed"), seed=d.get("seed", 0),
            leg_offset_std=cal.get("leg_std", 0.0), arm_offset_std=cal.get("arm_std", 0.0),
            offsets=dict(offsets),
            leg_backlash=bl.get("legs", 0.0), arm_backlash=bl.get("arms", 0.0),
            backlash_spread=bl.get("spread", 0.0),
            gain_left=asym.get("gain_left", 1.0), gain_right=asym.get("gain_right", 1.0),
            friction_left=asym.get("friction_left", 1.0),
            friction_right=asym.get("friction_right", 1.0),
            joints=joints, leg_joints=leg_joints,
        )

    def instance(self, seed: int | None = None) -> "RobotInstance":
        """Draw the robot instance for ``seed`` (the config's own seed if None)."""
        seed = self.seed if seed is None else seed
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        rng = np.random.default_rng(seed)
        joints = self.joints
        # Draw every quantity for every joint in a fixed order, so that a zero spread in
        # one term never shifts the draws of another.
        z = np.clip(rng.standard_normal(len(joints)), -3.0, 3.0)
        u = rng.uniform(-1.0, 1.0, len(joints))
        offsets, backlash, kp, fric = {}, {}, {}, {}
        for i, j in enumerate(joints):
            leg = j in self.leg_joints
            std = self.leg_offset_std if leg else self.arm_offset_std
            offsets[j] = float(std * z[i] + self.offsets.get(j, 0.0))
            play = self.leg_backlash if leg else self.arm_backlash
            backlash[j] = float(play * (1.0 + self.backlash_spread * u[i]))
            left = j.startswith("left_")
            right = j.startswith("right_")
            kp[j] = self.gain_left if left else self.gain_right if right else 1.0
            fric[j] = self.friction_left if left else self.friction_right if right else 1.0
        return RobotInstance(name=self.name, seed=seed, offsets=offsets, backlash=backlash,
                             kp_scale=kp, friction_scale=fric)


@dataclass(frozen=True)
class RobotInstance:
    """The mechanism error of one robot (every joint named).

    Parameters
    ----------
    name : str
        Config name it was drawn from.
    seed : int
        Seed it was drawn with.
    offsets : dict of str to float
        Calibration offset (rad) per joint.
    backlash : dict of str to float
        Total play (rad) per joint; 0 means no play joint.
    kp_scale, friction_scale : dict of str to float
        Factors on the servo position gain and on the joint's dry friction.
    """

    name: str
    seed: int
    offsets: dict
    backlash: dict
    kp_scale: dict
    friction_scale: dict

    def __post_init__(self):
        joints = set(self.offsets)
        for pname in ("offsets", "backlash", "kp_scale", "friction_scale"):
            d = getattr(self, pname)
            if set(d) != joints:
                missing = sorted(joints - set(d))
                extra = sorted(set(d) - joints)
                raise ValueError(f"RobotInstance.{pname} must name every joint once "
                                 f"(missing {missing}, unknown {extra})")
            object.__setattr__(self, pname, MappingProxyType(dict(d)))

    def summary(self) -> dict:
        """Plain-data view, for JSON reports."""
        return {"name": self.name, "seed": self.seed, "offsets": dict(self.offsets),
                "backlash": dict(self.backlash), "kp_scale": dict(self.kp_scale),
                "friction_scale": dict(self.friction_scale)}


def read_config(path: str | Path, joints, leg_joints) -> MechanismConfig:
    """Read a robot's mechanism config from a TOML file."""
    p = Path(path)
    with open(p, "rb") as f:
        try:
            d = tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"robot config {p}: not valid TOML: {exc}") from None
    return MechanismConfig.from_dict(d, joints=joints, leg_joints=leg_joints,
                                     source=f"robot config {p}")


def load_robot_config(path_or_name: str | Path, robots_dir: Path, joints, leg_joints, *,
                      robot: str = "robot") -> MechanismConfig:
    """A robot's config from a TOML file, or a shipped one by name (``robots_dir/NAME.toml``).

    Errors name the value, what it is not, and the shipped names; ``robot`` names the kind
    of robot in them ("robot", "hexapod robot").
    """
    p = Path(path_or_name)
    top = sorted(f.stem for f in Path(robots_dir).glob("*.toml"))
    families = sorted(d.name for d in Path(robots_dir).iterdir()
                      if d.is_dir() and any(d.glob("*.toml")))
    names = ", ".join(top + [f"{d}/..." for d in families])
    hint = f"(a .toml file, or a shipped config; shipped: {names})"
    if p.suffix != ".toml":
        shipped = Path(robots_dir) / f"{path_or_name}.toml"
        if not shipped.is_file():
            what = ("is not a TOML robot config" if p.is_file()
                    else "is no file and no shipped config")
            raise ValueError(f"{robot} config {str(path_or_name)!r} {what} {hint}")
        p = shipped
    elif not p.is_file():
        raise ValueError(f"{robot} config {str(path_or_name)!r}: no such file {hint}")
    return read_config(p, joints, leg_joints)
