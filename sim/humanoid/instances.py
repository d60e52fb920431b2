"""The humanoid's robot instances: mechanism configs over its joints, and the shipped ones.

Shipped configs live in ``sim/humanoid/robots/*.toml`` (``default``, ``perfect``, ``seed1``,
``seed2``, ``seed8``); the layout is :meth:`gaitcore.sim.mechanism.MechanismConfig.from_dict`'s.
:func:`gaitcore.sim.humanoid.robot.apply_instance` builds an instance's error into the
nominal MJCF (``sim/humanoid/assets/robot.xml``) when the robot is loaded.
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.sim.humanoid.joints import JOINTS, LEG_JOINTS
from gaitcore.sim.mechanism import MechanismConfig, RobotInstance, load_robot_config

__all__ = ["ROBOTS_DIR", "mechanism", "load_config", "load_instance", "default_instance",
           "perfect_instance"]

#: Folder of the shipped robot instance configs.
ROBOTS_DIR = Path(__file__).resolve().parent / "robots"


def mechanism(**params) -> MechanismConfig:
    """A mechanism config over the humanoid's joints (``params`` as
    :class:`~gaitcore.sim.mechanism.MechanismConfig`'s)."""
    return MechanismConfig(**params, joints=JOINTS, leg_joints=LEG_JOINTS)


def load_config(path_or_name: str | Path) -> MechanismConfig:
    """Read a config from a TOML file, or a shipped one by name (``"default"``, ``"seed1"``)."""
    return load_robot_config(path_or_name, ROBOTS_DIR, JOINTS, LEG_JOINTS)


def load_instance(path_or_name: str | Path, seed: int | None = None) -> RobotInstance:
    """Config file (or shipped name) and seed to a robot instance."""
    return load_config(path_or_name).instance(seed)


def default_instance() -> RobotInstance:
    """The default robot: ``sim/humanoid/robots/default.toml`` with its own seed."""
    return load_instance("default")


def perfect_instance() -> RobotInstance:
    """A robot with no mechanism error at all."""
    return mechanism(name="perfect").instance(0)
