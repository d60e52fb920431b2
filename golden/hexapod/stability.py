"""Static stability of the hexapod (paper 003, Sect. 4.2, Fig. 8): is the centre of gravity
over the support polygon of the feet on the ground?

:func:`support_margin` is the signed distance of a point from the boundary of the convex
hull of the supporting feet in the floor plane: positive inside, negative outside (with
fewer than three feet, or feet in a line, the polygon has no inside and the margin is minus
the distance to the hull).  :func:`stable_configurations` lists the air/ground
configurations (:mod:`.learning`'s state words) whose standing feet hold the body centre:
with our geometry 18 of the 64, the number the paper gives (Sect. 3.2.2).
"""

from __future__ import annotations

import numpy as np

from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, LEGS, HexapodGeometry
from gaitcore.golden.hexapod.ik import leg_to_body

__all__ = ["support_margin", "neutral_feet_xy", "stable_configurations"]


def _hull(points: np.ndarray) -> list[np.ndarray]:
    """Convex hull, counterclockwise, collinear points dropped (monotone chain)."""
    pts = sorted(map(tuple, points))
    if len(pts) <= 1:
        return [np.array(p) for p in pts]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return [np.array(p) for p in lower[:-1] + upper[:-1]]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - p))


def support_margin(feet_xy, point_xy) -> float:
    """Signed distance (m) of ``point_xy`` from the edge of the feet's support polygon.

    Parameters
    ----------
    feet_xy : array_like, shape (n, 2)
        Floor-plane positions of the feet on the ground (n may be 0).
    point_xy : array_like, shape (2,)
        The centre of gravity's projection.
    """
    feet = np.asarray(feet_xy, dtype=np.float64).reshape(-1, 2)
    p = np.asarray(point_xy, dtype=np.float64)
    if p.shape != (2,) or not np.all(np.isfinite(p)) or not np.all(np.isfinite(feet)):
        raise ValueError("feet_xy must be finite (n, 2) and point_xy a finite (2,) point (m)")
    if len(feet) == 0:
        return -np.inf
    hull = _hull(feet)
    if len(hull) < 3:
        return -(_segment_distance(p, hull[0], hull[-1]))
    edges = [(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
    inside = min(float(np.dot(p - a, np.array([a[1] - b[1], b[0] - a[0]])))
                 / float(np.linalg.norm(b - a)) for a, b in edges)
    if inside >= 0:
        return inside
    return -min(_segment_distance(p, a, b) for a, b in edges)


def neutral_feet_xy(geom: HexapodGeometry = DEFAULT_HEXAPOD) -> np.ndarray:
    """Standing feet in the body frame's floor plane, shape (6, 2), legs 1-6."""
    return np.array([leg_to_body(np.array(geom.neutral_foot(leg)), leg, geom)[:2]
                     for leg in LEGS])


def stable_configurations(geom: HexapodGeometry = DEFAULT_HEXAPOD,
                          min_margin: float = 1e-9) -> tuple[int, ...]:
    """Configuration words (bit ``j - 1`` set: leg ``j`` on the ground) whose neutral feet
    hold the body centre by more than ``min_margin`` (m)."""
    feet = neutral_feet_xy(geom)
    return tuple(s for s in range(1 << len(LEGS))
                 if support_margin(feet[[j for j in range(len(LEGS)) if s >> j & 1]],
                                   np.zeros(2)) > min_margin)
