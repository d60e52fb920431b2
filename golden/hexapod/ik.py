"""Coxa-femur-tibia leg inverse and forward kinematics, float model (paper 003, Sect. 2.2).

Frames and joint conventions: :mod:`gaitcore.golden.hexapod.geometry` (leg frame: origin at
the coxa joint, +x out along the mount, +z up; all angles 0 with the leg straight out).

The paper takes its kinematics from Benyoucef and Zennir (2023) without restating them; this
is the closed form for the chain of the geometry module, written in the operations the
project's CORDIC core already has (:mod:`gaitcore.golden.ik_bittrue` does the same for the
humanoid's leg): circular vectoring (atan2 and magnitude), one square root, no acos and no
divider.  With the foot target ``(x, y, z)`` in the leg frame:

* ``(rho, coxa) = vector(x, y)``: ``coxa = atan2(y, x)``, ``rho = hypot(x, y)``;
* in the femur-tibia plane, the target is ``r = rho - L_c`` out and ``h = -z`` down from
  the femur joint, ``D2 = r^2 + h^2``;
* triangle femur-tibia-target: ``A = (L_f + L_t)^2 - D2``, ``B = D2 - (L_t - L_f)^2``,
  ``S = sqrt(A * B)`` (four times its area);
* ``alpha = atan2(S, D2 + L_f^2 - L_t^2)`` (angle at the femur joint between the femur and
  the target line), ``beta = atan2(S, D2 + L_t^2 - L_f^2)`` (angle at the foot),
  ``gamma = atan2(h, r)`` (the target line below the horizontal);
* ``femur = alpha - gamma`` (knee up), ``tibia = alpha + beta``.

Out of reach (``D2`` outside ``[(L_t - L_f)^2, (L_f + L_t)^2]``, i.e. ``A < 0`` or
``B < 0``): ``A`` and ``B`` are clamped at 0, so ``S = 0`` and the leg is straight (or
folded) and aimed at the target, its nearest reachable point in the leg plane, and the
``unreachable`` flag is raised.  A target on the coxa axis (``x = y = 0``) takes
``coxa = 0``.  The knee-down branch and joint ranges are not the IK's business: the servo
clips to its range (:mod:`gaitcore.sim.hexapod.joints`).
"""

from __future__ import annotations

import numpy as np

from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, HexapodGeometry

__all__ = ["leg_ik", "leg_fk", "body_to_leg", "leg_to_body"]


def _check_geom(geom) -> HexapodGeometry:
    if not isinstance(geom, HexapodGeometry):
        raise ValueError(f"geom must be a HexapodGeometry, got {geom!r}")
    return geom


def _vectors(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.ndim < 1 or a.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a[~np.isfinite(a)].ravel()[0]}")
    return a


def leg_ik(foot, geom: HexapodGeometry = DEFAULT_HEXAPOD):
    """Joint angles ``(coxa, femur, tibia)`` of one leg for a foot target in its leg frame.

    Parameters
    ----------
    foot : array_like, shape (..., 3)
        Foot centre ``(x, y, z)`` in the leg frame (m), any finite values.
    geom : HexapodGeometry
        Link lengths.

    Returns
    -------
    angles : ndarray, shape (..., 3)
        Radians, coxa in ``(-pi, pi]``.
    unreachable : ndarray of bool, shape (...)
        True where the target was out of the femur and tibia's reach (then the leg points
        at it, straight or folded).
    """
    geom = _check_geom(geom)
    p = _vectors("foot", foot)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    lf, lt = geom.femur, geom.tibia
    coxa = np.arctan2(y, x)
    r = np.hypot(x, y) - geom.coxa
    h = -z
    d2 = r * r + h * h
    a = (lf + lt) ** 2 - d2
    b = d2 - (lt - lf) ** 2
    unreachable = (a < 0) | (b < 0)
    s = np.sqrt(np.maximum(a, 0.0) * np.maximum(b, 0.0))
    alpha = np.arctan2(s, d2 + lf * lf - lt * lt)
    beta = np.arctan2(s, d2 + lt * lt - lf * lf)
    gamma = np.arctan2(h, r)
    return np.stack([coxa, alpha - gamma, alpha + beta], axis=-1), unreachable


def leg_fk(angles, geom: HexapodGeometry = DEFAULT_HEXAPOD) -> np.ndarray:
    """Foot centre ``(x, y, z)`` in the leg frame for joint angles ``(coxa, femur, tibia)``."""
    geom = _check_geom(geom)
    q = _vectors("angles", angles)
    c, f, t = q[..., 0], q[..., 1], q[..., 2]
    r = geom.coxa + geom.femur * np.cos(f) + geom.tibia * np.cos(f - t)
    z = geom.femur * np.sin(f) + geom.tibia * np.sin(f - t)
    return np.stack([r * np.cos(c), r * np.sin(c), z], axis=-1)


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def body_to_leg(p_body, leg: int, geom: HexapodGeometry = DEFAULT_HEXAPOD) -> np.ndarray:
    """A body-frame point (..., 3) in leg ``leg``'s frame."""
    geom = _check_geom(geom)
    x, y, yaw = geom.mount(leg)
    p = _vectors("p_body", p_body) - np.array([x, y, 0.0])
    return p @ _rz(yaw)          # row vectors: p @ R = (R^T p^T)^T


def leg_to_body(p_leg, leg: int, geom: HexapodGeometry = DEFAULT_HEXAPOD) -> np.ndarray:
    """A point (..., 3) of leg ``leg``'s frame in the body frame."""
    geom = _check_geom(geom)
    x, y, yaw = geom.mount(leg)
    return _vectors("p_leg", p_leg) @ _rz(yaw).T + np.array([x, y, 0.0])
