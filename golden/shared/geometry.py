"""Leg geometry and joint conventions shared by the inverse kinematics and the MuJoCo model.

One set of numbers: the humanoid's MJCF (:mod:`gaitcore.sim.humanoid.robot`) is generated
from these, and the IK models and cores are parametrised by the same objects.  SI units
(metres, radians).  Robot frame: +x forward, +y left, +z up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["LegGeometry", "DEFAULT_LEG", "JOINTS", "JOINT_AXES", "SIDES"]

#: The six joints of one leg, in the order of the kinematic chain from the pelvis to the foot.
JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")

#: Joint axis in the robot frame at the zero pose (positive angle right-handed about it).
JOINT_AXES = {
    "hip_yaw": (0.0, 0.0, 1.0),
    "hip_roll": (1.0, 0.0, 0.0),
    "hip_pitch": (0.0, -1.0, 0.0),
    "knee": (0.0, 1.0, 0.0),
    "ankle_pitch": (0.0, -1.0, 0.0),
    "ankle_roll": (-1.0, 0.0, 0.0),
}

#: The two legs: left, right.
SIDES = ("L", "R")


@dataclass(frozen=True)
class LegGeometry:
    """Leg dimensions of the kid-size humanoid.

    Parameters
    ----------
    thigh : float
        Hip-pitch axis to knee axis, l_t (m).
    calf : float
        Knee axis to ankle-pitch axis, l_c (m).
    hip_spacing : float
        Distance between the two hip-yaw axes (m); the hips sit at y = +-hip_spacing/2.
    ankle_to_sole : float
        Ankle-pitch axis to the sole (m).
    sole_length, sole_width : float
        Foot sole size (m).
    """

    thigh: float = 0.11
    calf: float = 0.11
    hip_spacing: float = 0.07
    ankle_to_sole: float = 0.03
    sole_length: float = 0.13
    sole_width: float = 0.08

    def __post_init__(self):
        for name in ("thigh", "calf", "hip_spacing", "ankle_to_sole", "sole_length",
                     "sole_width"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"LegGeometry.{name} must be a finite length > 0 m, got {v!r}")
        if self.thigh + self.calf > 1.0:
            raise ValueError(f"LegGeometry: thigh + calf must be <= 1.0 m for a kid-size "
                             f"robot, got {self.thigh + self.calf}")

    @property
    def reach(self) -> float:
        """Longest hip-to-ankle distance (leg straight), l_t + l_c."""
        return self.thigh + self.calf

    @property
    def min_reach(self) -> float:
        """Shortest hip-to-ankle distance (knee fully folded), |l_t - l_c|."""
        return abs(self.thigh - self.calf)


DEFAULT_LEG = LegGeometry()
