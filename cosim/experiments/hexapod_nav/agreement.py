"""The kinematic body against MuJoCo: the same navigation from Table 9's poses on both
plants (``gaitcore hexapod agree``).

The sweep of :mod:`.navigate` runs on :class:`KinematicLegPlant`; this measures what that
costs.  Each pose is walked on both plants with the same leg actions (Table 5's tripod, or
the greedy actions of agents trained on the kinematic plant) and the same navigation level;
compared are the iterations to the target, the final errors and the CoG tracks: the
largest distance of MuJoCo's path from the kinematic one (the paths as curves), and the
largest distance and heading difference at equal iteration counts (MuJoCo walks a few per
cent faster than V_R, docs/hexapod.md, so those grow along the walk).
"""

from __future__ import annotations

import numpy as np

from gaitcore.cosim.experiments.hexapod_nav.navigate import (NavSettings, Navigator,
                                                            navigate_pose)
from gaitcore.golden.hexapod.navigation import START_POSES
from gaitcore.sim.hexapod.legs import tripod_policy
from gaitcore.sim.hexapod.steered import KinematicLegPlant, SteeredLegPlant

__all__ = ["plant_agreement", "path_distance"]


def path_distance(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Each of ``points`` (n, 2)'s distance (m) from the polyline ``path`` (m, 2)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    L2 = np.maximum((ab ** 2).sum(axis=1), 1e-30)
    t = np.clip(((points[:, None, :] - a) * ab).sum(axis=2) / L2, 0.0, 1.0)
    near = a + t[..., None] * ab
    return np.hypot(*(points[:, None, :] - near).transpose(2, 0, 1)).min(axis=1)


def plant_agreement(settings: NavSettings, poses=tuple(START_POSES), progress=None) -> dict:
    """Per pose: both plants' iterations, errors and success, and the tracks' largest
    distance (m) and heading difference (rad) at equal iteration counts."""
    navigator = Navigator(settings.gait, settings.nav, settings.bit_true)
    plants = {"kinematic": KinematicLegPlant(gait=settings.gait),
              "mujoco": SteeredLegPlant(gait=settings.gait)}
    out = {}
    for pose in poses:
        res = {name: navigate_pose(pl, None, pose, navigator, settings.nav,
                                   policy=tripod_policy) for name, pl in plants.items()}
        a, b = res["kinematic"]["track"], res["mujoco"]["track"]
        n = min(len(a), len(b))
        dist = np.hypot(*(a[:n, :2] - b[:n, :2]).T)
        dth = np.abs(np.angle(np.exp(1j * (a[:n, 2] - b[:n, 2]))))
        out[str(pose)] = {
            **{f"{name}_{k}": r[k] for name, r in res.items()
               for k in ("iterations", "success", "ey", "etheta")},
            "path_distance_max_m": float(path_distance(b[:, :2], a[:, :2]).max()),
            "track_distance_max_m": float(dist.max()),
            "heading_difference_max_rad": float(dth.max()),
            "tracks": {name: np.round(r["track"], 4).tolist() for name, r in res.items()}}
        if progress is not None:
            progress(pose, out[str(pose)])
    return out
