"""Servo goal positions: joint angle to Dynamixel goal position and back, per side and joint.

Dynamixel MX-64 / MX-28 goal positions are integers, 4096 a turn, centre 2048 (0.088 deg a
tick).  The float IK, the bit-true IK (whose last stage must equal :func:`angle_to_goal`),
the hardware and the simulated servos all map through this one :class:`ServoMap`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import JOINTS, SIDES

__all__ = ["SERVO_TICKS_PER_TURN", "SERVO_CENTRE", "SERVO_RAD_PER_TICK", "ServoMap",
           "DEFAULT_SERVO_MAP", "angle_to_goal", "goal_to_angle"]

SERVO_TICKS_PER_TURN = 4096
SERVO_CENTRE = 2048
SERVO_RAD_PER_TICK = 2.0 * math.pi / SERVO_TICKS_PER_TURN


def _check_side(side) -> str:
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return side


@dataclass(frozen=True)
class ServoMap:
    """Joint angle to Dynamixel goal position, per side and joint.

    ``goal = round_half_up(centre + offset + sign * angle * ticks_per_turn / (2 pi))``,
    clipped to ``0 .. ticks_per_turn - 1``.

    Parameters
    ----------
    signs : dict
        ``{"L": 6 signs, "R": 6 signs}`` in :data:`~.geometry.JOINTS` order, each +1 or -1.
        The default mirrors yaw and roll on the right leg, as mirrored servo mounting does: a
        motion and its mirror image across the sagittal plane then command the same goal
        positions on both legs.
    offsets : dict
        ``{"L": 6 ints, "R": 6 ints}``: calibration offsets in ticks added to the centre.
    """

    signs: dict
    offsets: dict

    def __post_init__(self):
        for what, table in (("signs", self.signs), ("offsets", self.offsets)):
            if set(table) != set(SIDES):
                raise ValueError(f"ServoMap.{what} must have exactly the sides {SIDES}, "
                                 f"got {sorted(table)}")
            for side in SIDES:
                vals = tuple(table[side])
                if len(vals) != len(JOINTS):
                    raise ValueError(f"ServoMap.{what}[{side!r}] needs {len(JOINTS)} "
                                     f"entries ({', '.join(JOINTS)}), got {len(vals)}")
                for j, v in zip(JOINTS, vals):
                    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                        raise ValueError(f"ServoMap.{what}[{side!r}] {j} must be an int, "
                                         f"got {v!r}")
                    if what == "signs" and v not in (1, -1):
                        raise ValueError(f"ServoMap.signs[{side!r}] {j} must be +1 or -1, "
                                         f"got {v}")
                    if what == "offsets" and not -SERVO_CENTRE <= v < SERVO_CENTRE:
                        raise ValueError(f"ServoMap.offsets[{side!r}] {j} must be in "
                                         f"[{-SERVO_CENTRE}, {SERVO_CENTRE - 1}] ticks, "
                                         f"got {v}")

    def __hash__(self):
        return hash(tuple((s, tuple(self.signs[s]), tuple(self.offsets[s])) for s in SIDES))

    def sign(self, side: str) -> np.ndarray:
        return np.array(self.signs[_check_side(side)], dtype=np.int64)

    def offset(self, side: str) -> np.ndarray:
        return np.array(self.offsets[_check_side(side)], dtype=np.int64)


DEFAULT_SERVO_MAP = ServoMap(
    signs={"L": (1, 1, 1, 1, 1, 1), "R": (-1, -1, 1, 1, 1, -1)},
    offsets={"L": (0,) * 6, "R": (0,) * 6},
)


def angle_to_goal(angles, side: str, servo_map: ServoMap = DEFAULT_SERVO_MAP) -> np.ndarray:
    """Dynamixel goal positions (int64, 0..4095) from joint angles (rad), shape (..., 6)."""
    a = np.asarray(angles, dtype=np.float64)
    if a.ndim < 1 or a.shape[-1] != len(JOINTS):
        raise ValueError(f"angles must have shape (..., {len(JOINTS)}) in JOINTS order "
                         f"{JOINTS}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("angles must be finite")
    ticks = (servo_map.sign(side) * a) * (SERVO_TICKS_PER_TURN / (2.0 * math.pi))
    goal = np.floor(SERVO_CENTRE + servo_map.offset(side) + ticks + 0.5)
    return np.clip(goal, 0, SERVO_TICKS_PER_TURN - 1).astype(np.int64)


def goal_to_angle(goals, side: str, servo_map: ServoMap = DEFAULT_SERVO_MAP) -> np.ndarray:
    """Joint angles (rad) commanded by goal positions, shape (..., 6); inverse of
    :func:`angle_to_goal` up to its rounding and clipping."""
    g = np.asarray(goals)
    if g.ndim < 1 or g.shape[-1] != len(JOINTS):
        raise ValueError(f"goals must have shape (..., {len(JOINTS)}), got {g.shape}")
    if not np.issubdtype(g.dtype, np.integer):
        gf = np.asarray(g, dtype=np.float64)
        if not np.all(np.isfinite(gf)) or np.any(gf != np.round(gf)):
            raise ValueError("goals must be integer servo positions")
        g = gf.astype(np.int64)
    if np.any((g < 0) | (g > SERVO_TICKS_PER_TURN - 1)):
        raise ValueError(f"goals must be in [0, {SERVO_TICKS_PER_TURN - 1}], got "
                         f"min {int(g.min())}, max {int(g.max())}")
    ticks = g.astype(np.int64) - SERVO_CENTRE - servo_map.offset(side)
    return servo_map.sign(side) * ticks * (2.0 * math.pi / SERVO_TICKS_PER_TURN)
