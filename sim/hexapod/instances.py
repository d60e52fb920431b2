"""The hexapod's robot instances: mechanism configs over its 18 joints, and the shipped ones.

Shipped configs live in ``sim/hexapod/robots/*.toml`` (``default``: a worn robot;
``perfect``: no error); the layout is
:meth:`gaitcore.sim.mechanism.MechanismConfig.from_dict`'s (every joint is a leg joint, so
only the ``leg_std`` and ``legs`` keys act).
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.sim.hexapod.joints import JOINTS, LEG_JOINTS
from gaitcore.sim.mechanism import MechanismConfig, RobotInstance, load_robot_config

__all__ = ["ROBOTS_DIR", "mechanism", "load_config", "load_instance", "perfect_instance"]

#: Folder of the shipped hexapod instance configs.
ROBOTS_DIR = Path(__file__).resolve().parent / "robots"


def mechanism(**params) -> MechanismConfig:
    """A mechanism config over the hexapod's joints."""
    return MechanismConfig(**params, joints=JOINTS, leg_joints=LEG_JOINTS)


def load_config(path_or_name: str | Path) -> MechanismConfig:
    """Read a config from a TOML file, or a shipped one by name (``"default"``)."""
    return load_robot_config(path_or_name, ROBOTS_DIR, JOINTS, LEG_JOINTS, robot="hexapod robot")


def load_instance(path_or_name: str | Path, seed: int | None = None) -> RobotInstance:
    """Config file (or shipped name) and seed to a robot instance."""
    return load_config(path_or_name).instance(seed)


def perfect_instance() -> RobotInstance:
    """A hexapod with no mechanism error."""
    return mechanism(name="perfect").instance(0)
