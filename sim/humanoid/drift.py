"""Untrained walks of the humanoid from paper 000's start cell: how far it drifts.

The robot walks phi = 0 strides alone on a flat floor, from the field's start cell towards
its target line, open loop (:func:`gaitcore.sim.humanoid.walker.walk`); the drift figures
(``gaitcore drift``) are read from these walks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitcore.golden.gait import GaitParams
from gaitcore.sim.humanoid.walker import WALK_GAIT, WalkResult, walk
from gaitcore.sim.platform.field import DEFAULT_FIELD

__all__ = ["StraightWalk", "straight_walk"]


@dataclass(frozen=True)
class StraightWalk:
    """Figures of one untrained (phi = 0) walk from the start cell towards the target line.

    Attributes
    ----------
    fell : bool
    distance : float
        Path walked (m), stride by stride (:attr:`WalkResult.distance`).
    x_distance : float
        Progress along +x from the start (m), as paper 000 measures walking distance.
    max_lateral : float
        Largest ``|y - y_start|`` of the torso before it crossed the target line, on its
        path averaged over one gait cycle (m).
    lateral_at : float
        ``|y - y_start|`` on that path where it first reached ``distance_mark`` of length
        (m); NaN if it never did.
    reached_line : bool
        The torso crossed ``x = target_line_x``.
    """

    fell: bool
    distance: float
    x_distance: float
    max_lateral: float
    lateral_at: float
    reached_line: bool
    result: WalkResult


def straight_walk(instance, *, seed: int | None = None, gait_params: GaitParams = WALK_GAIT,
                  field=None, max_strides: int = 40, distance_mark: float = 1.5,
                  model_data=None) -> StraightWalk:
    """Walk with phi = 0 from the field's start cell until the target line, a fall, or
    ``max_strides`` gait cycles (the robot alone on a flat floor: no boundary stops it)."""
    field = DEFAULT_FIELD if field is None else field
    x0, y0 = field.start
    r = walk(instance, gait_params, [0.0] * max_strides, seed=seed, x=x0, y=y0,
             yaw=field.start_yaw, stop_x=field.target_line_x, model_data=model_data)
    # The torso sways about 3 cm to each side within a stride: offsets are read on its
    # path averaged over one gait cycle, so that only the drift counts.
    xy = r.smoothed_xy(2 * gait_params.ticks_gait)
    before = r.torso[:, 0] < field.target_line_x
    lateral = np.abs(xy[:, 1] - y0)
    path = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    hit = np.nonzero(path >= distance_mark)[0]
    return StraightWalk(
        fell=r.fell, distance=r.distance, x_distance=float(r.stride_xy[-1, 0] - x0),
        max_lateral=float(lateral[before].max()),
        lateral_at=float(lateral[hit[0]]) if len(hit) else float("nan"),
        reached_line=bool(r.torso[:, 0].max() >= field.target_line_x), result=r)
