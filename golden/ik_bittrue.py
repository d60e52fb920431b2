"""Leg inverse kinematics, bit-true model of the CORDIC core (:mod:`gaitcore.hdl.ik`).

The core solves the same geometry as :func:`gaitcore.golden.ik.leg_ik` (exact roll) in a
form with no divider and no acos.  With ``r^2 = Lx^2 + Ly^2 + Lz^2`` (yaw does not change
it), the hip angle ``alpha`` and the ankle angle ``beta`` of the thigh-calf-target triangle
share one square root, ``S = 4 * area = sqrt(A * B)`` with ``A = (l_t + l_c)^2 - r^2`` and
``B = r^2 - (l_t - l_c)^2``:

* ``alpha = atan2(S, r^2 + l_t^2 - l_c^2)`` (acos of eq. 1, as an arctangent),
* ``beta = atan2(S, r^2 + l_c^2 - l_t^2)``,
* ``(Lx', Ly') = rotate((Lx, Ly), -yaw)``; ``(Lz', roll) = vector(Lz, Ly')``;
  ``gamma = atan2(Lx', Lz')`` (the ``atan(Lx/Lz)`` of eq. 1),
* ``hip_pitch = alpha + gamma``, ``knee = alpha + beta`` (eq. 2 reduces to it),
  ``ankle_pitch = beta - gamma`` (eq. 3), ``hip_roll = ankle_roll = roll`` (eq. 7-10).

Five CORDIC operations (one ROTATE, four VECTOR) and one rounded integer square root per leg.
Every input word has a defined result, the float model's on the same codes:

* ``Lz`` below ``lz_min`` (the code of :data:`~gaitcore.golden.ik.MIN_LZ`, 15.6 mm; a foot
  at, above or just below the hip) is raised to ``lz_min`` before anything else and raises
  the ``unreachable`` flag.
* ``A < 0`` (too far) or ``B < 0`` (too near) raise the flag; ``A`` and ``B`` are clamped at
  zero, so ``S = 0`` and the leg is straight (or folded) and aimed at the target: the reach
  limit, as in the float model.
* The CORDIC sees the target halved (``>> 1``) when a coordinate lies beyond a quarter of the
  length format (``cfg.quarter``, 0.25 m, beyond reach): then no CORDIC vector leaves
  ``data_in``, so the direction, which is all that sets the roll and ``gamma``, is kept to an
  LSB (clipping ``Lz'`` at 0.5 m turned the hip pitch of (0.5, -0.5, 0.5) m from 35.26 to
  45 degrees).  ``r^2`` and so ``alpha``, ``beta`` and the flag use the unhalved codes.

Number formats (all from :class:`IKConfig`)
-------------------------------------------
* lengths ``Lx, Ly, Lz``: ``length`` = signed ``width`` bits, ``width`` fraction bits
  (+-0.5 m); the code is used unchanged (or halved, above) as a CORDIC ``data_in`` code.
* ``r^2``: exact, ``2 * width`` fraction bits (sum of three squares of input codes).  The
  reach comparison is done here, exactly, so it agrees with the float model on every input.
* ``A``, ``B``: ``sq_frac`` fraction bits (rounded half up); ``S`` from the square root of
  ``A * B`` has ``sq_frac`` fraction bits.  Near the reach limit ``alpha`` grows like
  ``sqrt(A)``, so ``A`` needs resolution far below the input LSB squared: 32 fraction bits
  (2.3e-10 m^2) keep the angle error at the limit below 0.003 degrees.
* The two triangle vectors ``(N, S)`` are scaled by a fixed shift to ``nq`` fraction bits, the
  most that keeps every reachable value within the CORDIC input.
* Angles: the CORDIC ``angle`` format (binary angle, wraps); goals: 12-bit unsigned.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .cordic import CordicConfig, Mode, cordic_bittrue
from .cordic import DEFAULT_CONFIG as DEFAULT_CORDIC
from .fixedpoint import Fixed, ceil_log2, register, round_shift
from .ik import MIN_LZ, leg_ik
from .isqrt import IsqrtConfig, isqrt_bittrue
from .shared.geometry import DEFAULT_LEG, SIDES, LegGeometry
from .shared.servo import (DEFAULT_SERVO_MAP, SERVO_CENTRE, SERVO_TICKS_PER_TURN, ServoMap,
                           angle_to_goal)

__all__ = ["IKConfig", "DEFAULT_IK", "ik_bittrue", "ik_float", "quantize_inputs",
           "angle_codes_to_rad", "CORDIC_OPS_PER_LEG", "GOAL"]

#: CORDIC operations per leg solution (ROTATE, then VECTOR for roll, gamma, alpha, beta).
CORDIC_OPS_PER_LEG = 5

GOAL = register(Fixed(False, 12, 0, name="servo_goal", unit="tick",
                      meaning="Dynamixel goal position, 4096 a turn, centre 2048"))


@dataclass(frozen=True)
class IKConfig:
    """Parameters of the IK core and every constant and width derived from them.

    Parameters
    ----------
    geom : LegGeometry
        Thigh and calf lengths; ``geom.reach`` must be below the length format's 0.5 m.
    cordic : CordicConfig
        The shared CORDIC engine; its ``width`` is also the width of the length inputs.
    servo_map : ServoMap
        Joint angle to goal position (signs and offsets per side).
    sq_frac : int
        Fraction bits of ``A``, ``B`` and ``S`` (m^2), 24 to 40.
    """

    geom: LegGeometry = DEFAULT_LEG
    cordic: CordicConfig = DEFAULT_CORDIC
    servo_map: ServoMap = DEFAULT_SERVO_MAP
    sq_frac: int = 32

    def __post_init__(self):
        if not isinstance(self.geom, LegGeometry):
            raise ValueError(f"IKConfig.geom must be a LegGeometry, got {self.geom!r}")
        if not isinstance(self.cordic, CordicConfig):
            raise ValueError(f"IKConfig.cordic must be a CordicConfig, got {self.cordic!r}")
        if not isinstance(self.servo_map, ServoMap):
            raise ValueError(f"IKConfig.servo_map must be a ServoMap, got {self.servo_map!r}")
        try:
            operator.index(self.sq_frac)
        except TypeError:
            raise ValueError(f"IKConfig.sq_frac must be an integer, got {self.sq_frac!r}") \
                from None
        if not 24 <= self.sq_frac <= 40:
            raise ValueError(f"IKConfig.sq_frac must be in [24, 40], got {self.sq_frac}")
        if self.cordic.angle_width < 13:
            raise ValueError(f"IKConfig: the CORDIC angle_width must be >= 13 to resolve a "
                             f"servo tick, got {self.cordic.angle_width}")
        if not self.geom.reach < self.length.max_value:
            raise ValueError(f"IKConfig: geom.reach = {self.geom.reach} m must be below the "
                             f"length format's {self.length.max_value:.4f} m")
        if self.nq > self.sq_frac:
            raise ValueError(f"IKConfig.sq_frac must be >= {self.nq} for this geometry "
                             f"and CORDIC width, got {self.sq_frac}")
        if not 1 <= self.lz_min < self.quarter:
            raise ValueError(f"IKConfig: the length format ({self.length.describe()}) must "
                             f"hold MIN_LZ = {MIN_LZ} m exactly, below a quarter of its range")
        if self.a_bits + self.b_bits > 62:
            raise ValueError(f"IKConfig.sq_frac = {self.sq_frac} makes A * B "
                             f"{self.a_bits + self.b_bits} bits wide (> 62); lower it")

    # --- formats -------------------------------------------------------------------------
    @cached_property
    def length(self) -> Fixed:
        w = self.cordic.width
        return Fixed(True, 0, w, name=f"ik_length{w}", unit="m",
                     meaning="ankle position relative to the hip (Lz downwards), +-0.5 m")

    @property
    def angle(self) -> Fixed:
        return self.cordic.angle

    @property
    def goal(self) -> Fixed:
        return GOAL

    # --- derived widths and constants ----------------------------------------------------
    @property
    def lz_min(self) -> int:
        """Code of :data:`~gaitcore.golden.ik.MIN_LZ`, a power of two (``Lz`` saturates at
        it from below)."""
        return int(np.ldexp(MIN_LZ, self.length.frac_bits))

    @property
    def quarter(self) -> int:
        """A quarter of the length format's range: the CORDIC sees the target halved when a
        coordinate lies outside ``[-quarter, quarter)`` (its top two bits differ)."""
        return 1 << (self.length.width - 2)

    @property
    def r2_frac(self) -> int:
        return 2 * self.length.frac_bits

    @property
    def r2_bits(self) -> int:
        """Unsigned width of ``r^2`` (three squares of the most negative input code)."""
        return (3 * (self.length.min_int ** 2)).bit_length()

    @cached_property
    def r2_max(self) -> int:
        """Largest reachable ``r^2`` code: the float comparison ``r^2 > reach^2`` exactly."""
        hi = (self.geom.thigh + self.geom.calf) ** 2
        return int(np.floor(np.ldexp(hi, self.r2_frac)))

    @cached_property
    def r2_min(self) -> int:
        """Smallest reachable ``r^2`` code (``r^2 < min_reach^2`` is out of reach)."""
        lo = (self.geom.thigh - self.geom.calf) ** 2
        return int(np.ceil(np.ldexp(lo, self.r2_frac)))

    @property
    def ab_shift(self) -> int:
        return self.r2_frac - self.sq_frac

    @property
    def a_max(self) -> int:
        return int(round_shift(self.r2_max - self.r2_min, self.ab_shift))

    @property
    def a_bits(self) -> int:
        return max(1, self.a_max.bit_length())

    @property
    def b_bits(self) -> int:
        """``A`` and ``B`` saturate at these widths: wherever both are positive, neither
        exceeds ``a_max``, so the product is unchanged."""
        return self.a_bits

    @cached_property
    def isqrt(self) -> IsqrtConfig:
        return IsqrtConfig(width=self.a_bits + self.b_bits)

    @cached_property
    def c1(self) -> int:
        """``l_t^2 - l_c^2`` with ``r2_frac`` fraction bits."""
        return int(np.floor(np.ldexp(self.geom.thigh ** 2 - self.geom.calf ** 2,
                                     self.r2_frac) + 0.5))

    @cached_property
    def nq(self) -> int:
        """Fraction bits of ``N`` and ``S`` at the CORDIC input: the largest that fits."""
        lt, lc = self.geom.thigh, self.geom.calf
        top = self.geom.reach ** 2 + abs(lt * lt - lc * lc)
        limit = self.cordic.data_in.max_int
        q = 0
        while top * 2.0 ** (q + 1) <= limit - 1:
            q += 1
        return q

    @property
    def goal_shift(self) -> int:
        """Angle code to ticks: ``2**goal_shift`` codes a tick."""
        return self.cordic.angle_width - ceil_log2(SERVO_TICKS_PER_TURN)

    def goal_bias(self, side: str) -> np.ndarray:
        """``(centre + offset)`` ticks in angle codes, plus the half tick of rounding."""
        off = self.servo_map.offset(side)
        return ((SERVO_CENTRE + off) << self.goal_shift) + (1 << (self.goal_shift - 1))

    @property
    def cordic_modes(self) -> tuple:
        return (Mode.VECTOR, Mode.ROTATE)


DEFAULT_IK = IKConfig()
register(DEFAULT_IK.length)


def quantize_inputs(cfg: IKConfig, L, yaw):
    """Float ``L`` (m, shape (..., 3)) and yaw (rad) to the core's input codes.

    Lengths saturate radially: a target with a coordinate beyond ``cfg.length`` is scaled
    toward the hip, its direction kept, until its largest coordinate is on the rail (then it
    is beyond reach and flagged); then they round half up.  The yaw wraps to the binary
    angle.  Returns ``(lx, ly, lz, yaw)`` int64 arrays.
    """
    L = np.asarray(L, dtype=np.float64)
    if L.shape[-1:] != (3,):
        raise ValueError(f"L must have shape (..., 3), got {L.shape}")
    if not np.all(np.isfinite(L)):
        raise ValueError("L must be finite")
    peak = np.max(np.abs(L), axis=-1, keepdims=True)
    rail = cfg.length.max_value
    over = peak > rail
    codes = cfg.length.to_int(np.where(over, L / np.where(over, peak, 1.0) * rail, L))
    yaw = np.asarray(yaw, dtype=np.float64)
    if not np.all(np.isfinite(yaw)):
        raise ValueError("yaw must be finite")
    ycode = cfg.angle.wrap(np.floor(np.broadcast_to(yaw, L.shape[:-1]) / np.pi
                                    * 2.0 ** cfg.angle.frac_bits + 0.5).astype(np.int64))
    return codes[..., 0], codes[..., 1], codes[..., 2], ycode


def _sides(side, n):
    s = np.broadcast_to(np.asarray(side, dtype=np.int64), (n,))
    if np.any((s < 0) | (s > 1)):
        raise ValueError("side must be 0 (left) or 1 (right)")
    return s


def ik_bittrue(cfg: IKConfig, lx, ly, lz, yaw, side=0) -> dict:
    """What the core computes, bit for bit, for input codes (vectorised, 1-D).

    Parameters
    ----------
    cfg : IKConfig
    lx, ly, lz : int arrays
        ``cfg.length`` codes.
    yaw : int array
        ``cfg.angle`` code.
    side : int array
        0 for the left leg, 1 for the right leg (selects the servo signs and offsets).

    Returns
    -------
    dict
        ``angles`` (n, 6) ``cfg.angle`` codes in :data:`~gaitcore.golden.ik.JOINTS` order,
        ``goals`` (n, 6) goal positions, ``unreachable`` (n,) bool, and the intermediate
        ``r2``, ``s``, ``alpha``, ``beta``, ``gamma``, ``roll`` codes.
    """
    lx, ly, lz, yaw = (np.atleast_1d(np.asarray(v, dtype=np.int64)) for v in (lx, ly, lz, yaw))
    n = np.broadcast_shapes(lx.shape, ly.shape, lz.shape, yaw.shape)[0]
    lx, ly, lz, yaw = (np.broadcast_to(v, (n,)) for v in (lx, ly, lz, yaw))
    for name, v in (("lx", lx), ("ly", ly), ("lz", lz)):
        cfg.length.check_code(v, name)
    cfg.angle.check_code(yaw, "yaw")
    side = _sides(side, n)
    cc = cfg.cordic
    din = cc.data_in
    ang = cfg.angle

    # Lz saturates at lz_min from below.
    lz_low = lz < cfg.lz_min
    lz = np.where(lz_low, cfg.lz_min, lz)
    # Triangle: exact r^2, then A, B, S and the two (N, S) vectors.
    r2 = lx * lx + ly * ly + lz * lz
    unreachable = (r2 > cfg.r2_max) | (r2 < cfg.r2_min) | lz_low
    a = np.minimum(np.maximum(round_shift(cfg.r2_max - r2, cfg.ab_shift), 0),
                   (1 << cfg.a_bits) - 1)
    b = np.minimum(np.maximum(round_shift(r2 - cfg.r2_min, cfg.ab_shift), 0),
                   (1 << cfg.b_bits) - 1)
    s = isqrt_bittrue(cfg.isqrt, a * b)
    s_n = din.saturate(round_shift(s, cfg.sq_frac - cfg.nq))
    n1 = din.saturate(round_shift(r2 + cfg.c1, cfg.r2_frac - cfg.nq))
    n2 = din.saturate(round_shift(r2 - cfg.c1, cfg.r2_frac - cfg.nq))

    modes = cfg.cordic_modes
    _, _, alpha = cordic_bittrue(cc, Mode.VECTOR, n1, s_n, 0, modes)
    _, _, beta = cordic_bittrue(cc, Mode.VECTOR, n2, s_n, 0, modes)
    # Leg frame after the hip yaw, then the roll plane, then the pitch plane, on the target
    # halved where a coordinate is beyond a quarter of the format (no vector then leaves
    # data_in, so the saturations below never act).
    q = cfg.quarter
    big = np.zeros(n, dtype=bool)
    for v in (lx, ly, lz):
        big |= (v >= q) | (v < -q)
    cx, cy, cz = (np.where(big, v >> 1, v) for v in (lx, ly, lz))
    lxp, lyp, _ = cordic_bittrue(cc, Mode.ROTATE, cx, cy, ang.wrap(-yaw), modes)
    lxp, lyp = din.saturate(lxp), din.saturate(lyp)
    lzp, _, roll = cordic_bittrue(cc, Mode.VECTOR, cz, lyp, 0, modes)
    _, _, gamma = cordic_bittrue(cc, Mode.VECTOR, din.saturate(lzp), lxp, 0, modes)

    angles = np.stack([yaw, roll, ang.wrap(alpha + gamma), ang.wrap(alpha + beta),
                       ang.wrap(beta - gamma), roll], axis=-1)
    goals = np.empty_like(angles)
    for k, name in enumerate(SIDES):
        sel = side == k
        signs = cfg.servo_map.sign(name)
        raw = (signs * angles[sel] + cfg.goal_bias(name)) >> cfg.goal_shift
        goals[sel] = np.clip(raw, 0, SERVO_TICKS_PER_TURN - 1)
    return {"angles": angles, "goals": goals, "unreachable": unreachable, "r2": r2, "s": s,
            "alpha": alpha, "beta": beta, "gamma": gamma, "roll": roll}


def ik_float(cfg: IKConfig, lx, ly, lz, yaw, side=0) -> dict:
    """The float golden model on the same input codes (dequantised exactly).

    Returns ``angles`` (rad), ``goals`` and ``unreachable`` as :func:`ik_bittrue` does; any
    codes (the float model saturates ``Lz`` at ``MIN_LZ`` as the bit-true model does).
    """
    lx, ly, lz, yaw = (np.atleast_1d(np.asarray(v, dtype=np.int64)) for v in (lx, ly, lz, yaw))
    n = np.broadcast_shapes(lx.shape, ly.shape, lz.shape, yaw.shape)[0]
    side = _sides(side, n)
    L = cfg.length.to_float(np.stack(np.broadcast_arrays(lx, ly, lz), axis=-1))
    yaw_rad = np.broadcast_to(yaw, (n,)) * (np.pi * cfg.angle.lsb)
    angles, unreachable = leg_ik(L, yaw_rad, cfg.geom)
    goals = np.empty(angles.shape, dtype=np.int64)
    for k, name in enumerate(SIDES):
        sel = side == k
        goals[sel] = angle_to_goal(angles[sel], name, cfg.servo_map)
    return {"angles": angles, "goals": goals, "unreachable": unreachable}


def angle_codes_to_rad(cfg: IKConfig, codes) -> np.ndarray:
    """Binary angle codes to radians."""
    return np.asarray(codes, dtype=np.float64) * (np.pi * cfg.angle.lsb)

