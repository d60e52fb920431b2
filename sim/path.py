"""How straight a walk went: a floor-plane path measured in its start frame (any robot).

The start frame is the robot's position and heading at the first sample: forward is its
heading then, lateral is 90 degrees to the left of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PathMetrics", "path_metrics", "in_start_frame"]


@dataclass(frozen=True)
class PathMetrics:
    """Attributes
    ----------
    duration : float
        Time between the first and last sample (s).
    forward : float
        Displacement along the start heading (m).
    lateral : float
        Displacement to the left of it (m): the drift.
    heading_change : float
        Heading at the end less heading at the start (rad, unwrapped).
    """

    duration: float
    forward: float
    lateral: float
    heading_change: float

    @property
    def forward_speed(self) -> float:
        """Mean speed along the start heading (m/s)."""
        return self.forward / self.duration

    def summary(self) -> dict:
        return {"duration_s": self.duration, "forward_m": self.forward,
                "lateral_m": self.lateral, "heading_change_rad": self.heading_change,
                "forward_speed_m_s": self.forward_speed}


def _check(t, xy, yaw):
    t = np.asarray(t, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64)
    yaw = np.asarray(yaw, dtype=np.float64)
    if t.ndim != 1 or len(t) < 2 or xy.shape != (len(t), 2) or yaw.shape != t.shape:
        raise ValueError(f"need t (N,), xy (N, 2), yaw (N,) with N >= 2, got shapes "
                         f"{t.shape}, {xy.shape}, {yaw.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy)) and np.all(np.isfinite(yaw))):
        raise ValueError("t, xy and yaw must be finite")
    if not np.all(np.diff(t) > 0):
        raise ValueError("t must increase")
    return t, xy, yaw


def in_start_frame(xy, yaw) -> np.ndarray:
    """Path ``xy`` (N, 2) as (forward, lateral) of the first sample's frame."""
    xy = np.asarray(xy, dtype=np.float64)
    c, s = math.cos(float(yaw[0])), math.sin(float(yaw[0]))
    d = xy - xy[0]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=-1)


def path_metrics(t, xy, yaw) -> PathMetrics:
    """Forward progress, lateral drift and heading change of a sampled path."""
    t, xy, yaw = _check(t, xy, yaw)
    fl = in_start_frame(xy, yaw)
    return PathMetrics(duration=float(t[-1] - t[0]), forward=float(fl[-1, 0]),
                       lateral=float(fl[-1, 1]),
                       heading_change=float(np.unwrap(yaw)[-1] - yaw[0]))
