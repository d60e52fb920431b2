"""Leg inverse kinematics, float golden model (paper 000, eq. 1-10; SPEC section 2).

Frames and conventions
----------------------
Robot frame: +x forward, +y left, +z up.  Each leg hangs from its hip point, where the hip
yaw, roll and pitch axes meet; the ankle pitch and roll axes meet at the ankle point.

The IK input ``L = (Lx, Ly, Lz)`` is the **ankle point relative to the hip point** of that
leg, in the robot (pelvis) frame, except that ``Lz`` is counted **downwards**: ``Lz`` is the
positive vertical hip-to-ankle distance (``Lz = hip_z - ankle_z > 0``).  ``Lx`` and ``Ly``
are plain robot-frame offsets (ankle in front of the hip: ``Lx > 0``; ankle to the left of
the hip: ``Ly > 0``).  :func:`ankle_to_leg` builds ``L`` from the gait oscillator's outputs.

Joints, in the order of :data:`gaitcore.golden.shared.geometry.JOINTS` (the kinematic chain
from the pelvis to the foot).
Zero pose: leg straight down, foot flat, toes forward.  Each joint's axis is given in the
robot frame at the zero pose; a positive angle turns right-handed about that axis.

============  ======  ==========================================================
joint         axis    positive angle
============  ======  ==========================================================
hip_yaw       +z      leg and foot turn to the left (toes towards +y)
hip_roll      +x      foot swings out to the left (+y)
hip_pitch     -y      thigh swings forward (knee towards +x); paper's theta_H
knee          +y      knee bends (calf swings back); paper's theta_K
ankle_pitch   -y      toes up; paper's theta_A
ankle_roll    -x      undoes hip roll; paper's theta_A^rol = theta_H^rol (eq. 8)
============  ======  ==========================================================

The axes are chosen so that the paper's angles are the joint angles unchanged: the foot
stays flat because ``hip_pitch - knee + ankle_pitch = 0`` (eq. 2 gives
``theta_K = theta_H + theta_A``) and ``ankle_roll = hip_roll``.  Both legs use the same axes;
the mirror between the legs lives only in the servo mapping
(:data:`gaitcore.golden.shared.servo.DEFAULT_SERVO_MAP`).

Reading of the equations
------------------------
* Hip yaw comes from the gait's turning oscillator.  The leg is yawed first, so the target is
  rotated by ``-yaw`` into the yawed leg frame before roll and pitch are solved; the ankle
  then lands exactly on ``L`` and the foot is turned by ``yaw``.
* Roll (eq. 7-10), ``roll="exact"`` (default): ``theta^rol = atan2(Ly, Lz)`` and the pitch
  equations use the leg length in the rolled leg plane, ``Lz' = sqrt(Ly^2 + Lz^2)``.  This
  equals the paper's ``asin(Ly / Lz')`` when its ``L^z`` is read as the in-plane length; it is
  exact geometry and round-trips through :func:`forward_kinematics`.  ``roll="paper"`` takes
  eq. 7 literally with the vertical ``Lz`` (``asin(Ly / Lz)``, pitch on ``Lz``): docs/ik.md
  gives how far that lands from the target.
* Pitch, eq. 1-3, with two-argument arctangents so that the quadrants are right; they equal
  the paper's one-argument forms wherever those are defined with positive denominators.
* Out of reach (the acos argument of eq. 1 beyond +-1, i.e. the hip-to-ankle distance
  ``r = sqrt(Lx^2 + Ly^2 + Lz^2)`` outside ``[|l_t - l_c|, l_t + l_c]``; in ``roll="paper"``
  also ``|Ly| > Lz``): the target is saturated along its direction to the reach limit (leg
  straight, pointing at the target) and the ``unreachable`` flag is raised.  This holds for
  any finite target, however far (a huge one is first shrunk by an exact power of two).
* Foot at, above or just below the hip (``Lz < MIN_LZ``): ``Lz`` saturates at
  :data:`MIN_LZ` (the nearest point of the solved half-space, ``Lx`` and ``Ly`` kept) and
  the ``unreachable`` flag is raised.  This also keeps every target at least ``MIN_LZ``
  from the hip, where the roll and pitch planes are undefined.
"""

from __future__ import annotations

import numpy as np

from gaitcore.golden.shared.geometry import DEFAULT_LEG, JOINTS, JOINT_AXES, SIDES, LegGeometry

__all__ = [
    "leg_ik", "forward_kinematics", "foot_rotation", "ankle_to_leg", "legs_from_gait",
    "reach_squared_limits", "GAIT_WORKSPACE", "MIN_LZ",
]

_ROLL_MODES = ("exact", "paper")

#: Smallest ``Lz`` (m) the IK solves, 2**-6 m = 15.6 mm: a target with a smaller ``Lz`` (a
#: foot at or above the hip, or less than this below it) is solved with ``Lz = MIN_LZ`` and
#: flagged ``unreachable``.  Nearer the hip's horizontal plane the roll vector ``(Lz, Ly')``
#: gets too short for the core's CORDIC to resolve the roll to 0.01 degrees (docs/ik.md);
#: a power of two, so that the core's input format holds it exactly and tests it with bits.
MIN_LZ = 2.0 ** -6

# Targets with a coordinate beyond 2**_HUGE_EXP m are shrunk by a power of two to below it
# (exact, direction kept) before any square: far beyond reach, only the direction counts.
_HUGE_EXP = 500

#: The gait's workspace per leg, ``name: (low, high)``: the SPEC section 6 gaits (d^z = 0.19
#: m, strides up to 0.08 m, sway up to 0.025 m, lifts up to 0.03 m, hip yaw up to 0.7 * 7
#: degrees) with a margin.  Every point of this box is within reach of the default leg.
GAIT_WORKSPACE = {
    "Lx": (-0.06, 0.06),
    "Ly": (-0.04, 0.04),
    "Lz": (0.15, 0.20),
    "yaw": (-0.15, 0.15),
}


def _check_side(side) -> str:
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return side


def _check_geom(geom) -> LegGeometry:
    if not isinstance(geom, LegGeometry):
        raise ValueError(f"geom must be a LegGeometry (leg lengths > 0 m), got {geom!r}")
    return geom


def _finite(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name} must be finite, got {float(arr[idx])}{_where(idx)}")
    return arr


def _where(idx: tuple) -> str:
    return f" at index {idx if len(idx) > 1 else idx[0]}" if idx else ""


def reach_squared_limits(geom: LegGeometry = DEFAULT_LEG) -> tuple[float, float]:
    """``(min_reach**2, reach**2)``: the squared hip-to-ankle distances the leg can span."""
    _check_geom(geom)
    return (geom.thigh - geom.calf) ** 2, (geom.thigh + geom.calf) ** 2


def leg_ik(L, yaw=0.0, geom: LegGeometry = DEFAULT_LEG, *, roll: str = "exact"):
    """Joint angles of one leg from its ankle position relative to the hip.

    Parameters
    ----------
    L : array_like, shape (..., 3)
        ``(Lx, Ly, Lz)`` in metres, any finite values; ``Lz`` is the downward vertical
        hip-to-ankle distance (see the module docstring), solved as ``max(Lz, MIN_LZ)``.
    yaw : array_like, broadcastable to ``L[..., 0]``
        Hip yaw in radians (the gait's turning oscillator for this leg); the hip-yaw joint
        angle is this wrapped to ``[-pi, pi)``, as the core's binary angle wraps.
    geom : LegGeometry
        Leg dimensions (thigh ``l_t``, calf ``l_c``).
    roll : {"exact", "paper"}
        Roll equation: exact geometry (default) or eq. 7 read literally.

    Returns
    -------
    angles : ndarray, shape (..., 6)
        Joint angles in radians, :data:`JOINTS` order.
    unreachable : ndarray of bool, shape (...)
        True where the target was saturated: ``Lz < MIN_LZ`` (raised to ``MIN_LZ``), or out
        of reach (moved along its direction onto the reach limit).
    """
    geom = _check_geom(geom)
    if roll not in _ROLL_MODES:
        raise ValueError(f"roll must be one of {_ROLL_MODES}, got {roll!r}")
    L = _finite("L", L)
    if L.ndim < 1 or L.shape[-1] != 3:
        raise ValueError(f"L must have shape (..., 3) = (Lx, Ly, Lz), got {L.shape}")
    yaw = _finite("yaw", yaw)
    lx, ly, lz = L[..., 0], L[..., 1], L[..., 2]
    lz_low = lz < MIN_LZ
    lz = np.where(lz_low, MIN_LZ, lz)
    peak = np.maximum(np.maximum(np.abs(lx), np.abs(ly)), lz)
    exp = np.frexp(peak)[1]
    shrink = np.where(exp > _HUGE_EXP, _HUGE_EXP - exp, 0)
    lx, ly, lz = np.ldexp(lx, shrink), np.ldexp(ly, shrink), np.ldexp(lz, shrink)
    try:
        yaw = np.broadcast_to(yaw, lx.shape)
    except ValueError:
        raise ValueError(f"yaw must broadcast to L[..., 0] of shape {lx.shape}, got shape "
                         f"{yaw.shape}") from None
    lt, lc = geom.thigh, geom.calf

    # The hip yaws first: express the target in the yawed leg frame.
    cy, sy = np.cos(yaw), np.sin(yaw)
    lxp = cy * lx + sy * ly
    lyp = -sy * lx + cy * ly

    if roll == "exact":
        theta_roll = np.arctan2(lyp, lz)
        lzs = np.hypot(lyp, lz)
        roll_out = np.zeros(lx.shape, dtype=bool)
        # Yaw does not change the distance: decide reach on the unrotated input so that a
        # fixed-point model with the same input codes decides it identically.
        r2 = lx * lx + ly * ly + lz * lz
    else:
        u = lyp / lz
        roll_out = np.abs(u) > 1.0
        theta_roll = np.arcsin(np.clip(u, -1.0, 1.0))
        lzs = lz
        r2 = lxp * lxp + lz * lz
    min2, max2 = reach_squared_limits(geom)
    too_far = r2 > max2
    too_near = r2 < min2
    unreachable = too_far | too_near | roll_out | lz_low

    # Saturate to the reach limit along the target's direction in the leg plane.
    r = np.sqrt(lxp * lxp + lzs * lzs)
    r_sat = np.clip(r, geom.min_reach, geom.reach)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(r > 0, r_sat / np.where(r > 0, r, 1.0), 1.0)
    lxs, lzs = lxp * scale, lzs * scale
    rs = np.maximum(np.sqrt(lxs * lxs + lzs * lzs), np.finfo(float).tiny)

    # eq. 1 / 4
    acos_arg = np.clip((lxs * lxs + lzs * lzs + lt * lt - lc * lc) / (2.0 * lt * rs), -1.0, 1.0)
    theta_h = np.arccos(acos_arg) + np.arctan2(lxs, lzs)
    knee_x, knee_z = lt * np.sin(theta_h), lt * np.cos(theta_h)
    # eq. 2 / 5
    theta_k = (np.pi - np.arctan2(knee_z, knee_x)
               - np.arctan2(lzs - knee_z, knee_x - lxs))
    theta_k = np.mod(theta_k + np.pi, 2.0 * np.pi) - np.pi
    # eq. 3 / 6
    theta_a = np.arctan2(knee_x - lxs, lzs - knee_z)

    # A joint angle is an angle: the hip yaw wraps to [-pi, pi), as the core's binary angle.
    yaw_joint = np.mod(yaw.astype(np.float64) + np.pi, 2 * np.pi) - np.pi
    angles = np.stack([yaw_joint, theta_roll, theta_h, theta_k, theta_a,
                       theta_roll], axis=-1)
    return angles, unreachable


def _rot(axis: str, a):
    """Rotation matrices about +x / +y / +z, shape (..., 3, 3)."""
    a = np.asarray(a, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    if axis == "x":
        rows = [[o, z, z], [z, c, -s], [z, s, c]]
    elif axis == "y":
        rows = [[c, z, s], [z, o, z], [-s, z, c]]
    else:
        rows = [[c, -s, z], [s, c, z], [z, z, o]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _check_angles(angles) -> np.ndarray:
    a = _finite("angles", angles)
    if a.ndim < 1 or a.shape[-1] != len(JOINTS):
        raise ValueError(f"angles must have shape (..., {len(JOINTS)}) in JOINTS order "
                         f"{JOINTS}, got {a.shape}")
    return a


def forward_kinematics(angles, geom: LegGeometry = DEFAULT_LEG) -> np.ndarray:
    """Ankle position relative to the hip, ``(Lx, Ly, Lz)`` with ``Lz`` downwards.

    The chain of :data:`JOINT_AXES`, thigh ``l_t`` and calf ``l_c`` straight down at zero.
    """
    geom = _check_geom(geom)
    a = _check_angles(angles)
    yaw, hroll, hp, kn = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    calf = hp - kn     # calf's forward lean from vertical (both pitch axes add)
    sag_x = geom.thigh * np.sin(hp) + geom.calf * np.sin(calf)
    sag_z = -(geom.thigh * np.cos(hp) + geom.calf * np.cos(calf))
    p = np.stack([sag_x, np.zeros_like(sag_x), sag_z], axis=-1)
    p = np.einsum("...ij,...j->...i", _rot("x", hroll), p)
    p = np.einsum("...ij,...j->...i", _rot("z", yaw), p)
    return np.stack([p[..., 0], p[..., 1], -p[..., 2]], axis=-1)


def foot_rotation(angles) -> np.ndarray:
    """Orientation of the sole in the robot frame, shape (..., 3, 3).

    The identity is a flat foot pointing forward; the IK gives ``Rz(yaw)``.
    """
    a = _check_angles(angles)
    r = _rot("z", a[..., 0])
    for j in range(1, len(JOINTS)):
        axis = JOINT_AXES[JOINTS[j]]
        k = int(np.argmax(np.abs(axis)))
        sign = axis[k]
        r = r @ _rot("xyz"[k], sign * a[..., j])
    return r


def ankle_to_leg(waist_xyz, ankle_xyz, side: str, geom: LegGeometry = DEFAULT_LEG):
    """IK input ``L`` of one leg from the gait oscillator's outputs (SPEC section 1).

    The gait frame is the robot (pelvis) frame: +x forward, +y left, +z up, its origin the
    waist's starting point ``P_W^0``.  ``waist_xyz`` is ``P_W`` (the waist, i.e. the point
    midway between the two hip points, at hip height) and ``ankle_xyz`` the ankle ``P_LA`` or
    ``P_RA``, both in that frame (the ankle oscillator's starting point is ``(0, +-d^y, -d^z)``
    with ``d^y = hip_spacing / 2``).  The hip of leg ``side`` sits at
    ``P_W + (0, +-hip_spacing / 2, 0)`` (+ for "L"), so

    ``L = (a_x - w_x, a_y - w_y -+ hip_spacing / 2, w_z - a_z)``.

    Shapes broadcast; returns shape (..., 3).
    """
    geom = _check_geom(geom)
    w = _finite("waist_xyz", waist_xyz)
    a = _finite("ankle_xyz", ankle_xyz)
    for name, v in (("waist_xyz", w), ("ankle_xyz", a)):
        if v.ndim < 1 or v.shape[-1] != 3:
            raise ValueError(f"{name} must have shape (..., 3), got {v.shape}")
    hip_y = (0.5 if _check_side(side) == "L" else -0.5) * geom.hip_spacing
    return np.stack([a[..., 0] - w[..., 0], a[..., 1] - w[..., 1] - hip_y,
                     w[..., 2] - a[..., 2]], axis=-1)


def legs_from_gait(waist_xyz, left_ankle_xyz, right_ankle_xyz, yaw_left=0.0, yaw_right=0.0,
                   geom: LegGeometry = DEFAULT_LEG):
    """Both legs' joint angles from one gait sample.

    Returns ``(angles, unreachable)`` with ``angles[..., 0, :]`` the left leg and
    ``angles[..., 1, :]`` the right leg (:data:`JOINTS` order), ``unreachable[..., side]``.
    """
    out = [leg_ik(ankle_to_leg(waist_xyz, ankle, side, geom), yaw, geom)
           for side, ankle, yaw in (("L", left_ankle_xyz, yaw_left),
                                    ("R", right_ankle_xyz, yaw_right))]
    return (np.stack([out[0][0], out[1][0]], axis=-2),
            np.stack([out[0][1], out[1][1]], axis=-1))
