"""Coxa-femur-tibia leg IK, bit-true model of the core :mod:`gaitcore.hdl.hexapod.leg_ik`.

The same closed form as the float model :func:`gaitcore.golden.hexapod.ik.leg_ik`, in
integer codes, on the project's CORDIC (:func:`~gaitcore.golden.cordic.cordic_bittrue`,
VECTOR mode) and rounded square root (:func:`~gaitcore.golden.isqrt.isqrt_bittrue`).
With the foot target ``(x, y, z)`` in the leg frame as ``cfg.length`` codes:

1. ``(rho, coxa) = VECTOR(x, y)``; the vector ``(0, 0)`` takes ``coxa = 0`` (the float
   model's rule; the CORDIC alone would turn it by the sum of its arctangent table).
2. ``r = rho - L_c``, ``h = -z`` (exact, in length codes); ``D2 = r^2 + h^2`` exact with
   ``r2_frac = 2 * width`` fraction bits.
3. ``unreachable = D2 > r2_max or D2 < r2_min`` (the reach limits ``(L_f + L_t)^2`` and
   ``(L_t - L_f)^2`` rounded inwards, compared exactly); ``A = r2_max - D2`` and
   ``B = D2 - r2_min`` rounded half up to ``sq_frac`` fraction bits, clamped to
   ``[0, 2**a_bits - 1]`` (at 0 out of reach: then ``S = 0`` and the leg is straight or
   folded and aimed at the target, the float model's clamp-and-flag rule; the upper rail
   never acts where both are positive); ``S = isqrt(A * B)``.
4. ``N1 = D2 + L_f^2 - L_t^2``, ``N2 = D2 + L_t^2 - L_f^2`` and ``S`` rounded to ``nq``
   fraction bits (the most that keeps every reachable value inside the CORDIC input) and
   saturated to it (beyond reach ``S = 0``, so a saturated ``N`` keeps its sign and the
   angle, 0 or pi, is unchanged); ``alpha = VECTOR(N1, S)``, ``beta = VECTOR(N2, S)``.
5. ``gamma = VECTOR(r, h)``: ``r`` and ``h`` halved (floor) when either lies beyond the
   CORDIC input (a target beyond 0.5 m from the femur joint, far out of reach; the
   direction is kept to an LSB); ``(0, 0)`` takes ``gamma = 0`` as in the float model.
6. ``femur = alpha - gamma``, ``tibia = alpha + beta``, binary angles (wrapping: the same
   angle modulo 2 pi as the float model's ``alpha - gamma``, which may exceed pi when the
   target is above and behind the femur joint).

Every input word has a defined result, and four CORDIC operations and one square root a
leg.  Outputs: the CORDIC's binary angle (``angle24`` by default: pi rad = 2**23 codes,
3.7e-7 rad an LSB) in the hexapod's joint convention (:mod:`.geometry`: all 0 with the leg
straight out, femur up, tibia bent down from the femur's line), the convention of the
humanoid core's angle outputs.  The hexapod's servos are MuJoCo position actuators in
radians (``angle_codes_to_rad``); the paper names no servo, so no tick conversion here.

Error against the float model (on the same input codes; docs/hexapod.md has the measured
figures and their derivation): the target enters exactly, ``rho`` carries the CORDIC's
magnitude error (under an input LSB) and every atan2 its angle error (a few 1e-7 rad).
``femur`` and ``tibia`` inherit the IK's own sensitivity to the distance ``D``: near the
reach limits ``alpha ~ sqrt(A)`` and ``d alpha / d D`` grows without bound, so the
joint-angle bound is stated away from the limits, and the foot position (forward
kinematics of the bit-true angles against the target) everywhere.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from gaitcore.golden.cordic import DEFAULT_CONFIG as DEFAULT_CORDIC
from gaitcore.golden.cordic import CordicConfig, Mode, cordic_bittrue
from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.isqrt import IsqrtConfig, isqrt_bittrue

from .geometry import DEFAULT_HEXAPOD, HexapodGeometry
from .ik import leg_ik

__all__ = ["LegIKConfig", "DEFAULT_LEG_IK", "CORDIC_OPS_PER_LEG", "leg_ik_bittrue",
           "leg_ik_float", "quantize_foot", "angle_codes_to_rad"]

#: CORDIC operations per leg (VECTOR for coxa, alpha, beta, gamma).
CORDIC_OPS_PER_LEG = 4


@dataclass(frozen=True)
class LegIKConfig:
    """Parameters of the hexapod leg IK core and every width and constant derived from them.

    Parameters
    ----------
    geom : HexapodGeometry
        Link lengths; ``coxa + femur + tibia`` must lie below the length format's 0.5 m.
    cordic : CordicConfig
        The CORDIC engine; its ``width`` is the width of the target coordinates.
    sq_frac : int
        Fraction bits of ``A``, ``B`` and ``S`` (m^2), 24 to 40.
    """

    geom: HexapodGeometry = DEFAULT_HEXAPOD
    cordic: CordicConfig = DEFAULT_CORDIC
    sq_frac: int = 32

    def __post_init__(self):
        if not isinstance(self.geom, HexapodGeometry):
            raise ValueError(f"LegIKConfig.geom must be a HexapodGeometry, got {self.geom!r}")
        if not isinstance(self.cordic, CordicConfig):
            raise ValueError(f"LegIKConfig.cordic must be a CordicConfig, got {self.cordic!r}")
        if isinstance(self.sq_frac, bool):
            raise ValueError(f"LegIKConfig.sq_frac must be an integer, got {self.sq_frac!r}")
        try:
            operator.index(self.sq_frac)
        except TypeError:
            raise ValueError(f"LegIKConfig.sq_frac must be an integer, got "
                             f"{self.sq_frac!r}") from None
        if not 24 <= self.sq_frac <= 40:
            raise ValueError(f"LegIKConfig.sq_frac must be in [24, 40], got {self.sq_frac}")
        if not 16 <= self.cordic.width:
            raise ValueError(f"LegIKConfig.cordic.width must be >= 16 (length LSB "
                             f"<= 7.6 um), got {self.cordic.width}")
        span = self.geom.coxa + self.geom.reach
        if not span < self.length.max_value:
            raise ValueError(f"LegIKConfig.geom: coxa + femur + tibia = {span} m must lie "
                             f"below the length format's {self.length.max_value:.4f} m")
        if self.nq > self.sq_frac:
            raise ValueError(f"LegIKConfig.sq_frac must be >= {self.nq} for this geometry "
                             f"and CORDIC width, got {self.sq_frac}")
        if self.ab_shift < 1:
            raise ValueError(f"LegIKConfig.sq_frac must be below {self.r2_frac} (twice the "
                             f"CORDIC width), got {self.sq_frac}")
        if self.a_bits + self.b_bits > 62:
            raise ValueError(f"LegIKConfig.sq_frac = {self.sq_frac} makes A * B "
                             f"{self.a_bits + self.b_bits} bits wide (> 62); lower it")

    # --- formats -------------------------------------------------------------------------
    @cached_property
    def length(self) -> Fixed:
        w = self.cordic.width
        return Fixed(True, 0, w, name=f"hexik_length{w}", unit="m",
                     meaning="hexapod foot target in its leg frame (x out, z up), +-0.5 m")

    @property
    def angle(self) -> Fixed:
        return self.cordic.angle

    # --- derived widths and constants ----------------------------------------------------
    @property
    def r2_frac(self) -> int:
        """Fraction bits of ``D2`` (m^2): exact squares of length codes."""
        return 2 * self.length.frac_bits

    @cached_property
    def coxa_code(self) -> int:
        """``L_c`` in length codes (CORDIC magnitudes have the same LSB)."""
        return self.length.to_int(self.geom.coxa)

    @property
    def r_bits(self) -> int:
        """Signed width of ``r = rho - L_c`` (``rho`` a ``data_out`` code)."""
        return self.cordic.data_out.width + 1

    @property
    def mag_bits(self) -> int:
        """Unsigned width of ``|r|`` and ``|h|``: ``rho`` is non-negative, so ``|r|`` fits
        ``data_out``'s magnitude bits, and ``|h| <= 2**(width-1)``."""
        return self.cordic.data_out.width - 1

    @property
    def d2_bits(self) -> int:
        """Unsigned width of ``D2`` (two squares of ``mag_bits``-bit magnitudes)."""
        return 2 * self.mag_bits + 1

    @cached_property
    def r2_max(self) -> int:
        """Largest reachable ``D2`` code (``D2 > r2_max`` is too far)."""
        return int(np.floor(np.ldexp(self.geom.reach ** 2, self.r2_frac)))

    @cached_property
    def r2_min(self) -> int:
        """Smallest reachable ``D2`` code (``D2 < r2_min`` is too near)."""
        return int(np.ceil(np.ldexp(self.geom.min_reach ** 2, self.r2_frac)))

    @property
    def ab_shift(self) -> int:
        return self.r2_frac - self.sq_frac

    @property
    def a_bits(self) -> int:
        """``A`` and ``B`` saturate at this width: where both are positive neither exceeds
        ``r2_max - r2_min`` rounded, so the product is unchanged."""
        return max(1, int(round_shift(self.r2_max - self.r2_min, self.ab_shift)).bit_length())

    @property
    def b_bits(self) -> int:
        return self.a_bits

    @cached_property
    def isqrt(self) -> IsqrtConfig:
        return IsqrtConfig(width=self.a_bits + self.b_bits)

    @cached_property
    def c_alpha(self) -> int:
        """``L_f^2 - L_t^2`` with ``r2_frac`` fraction bits, rounded half up."""
        lf, lt = self.geom.femur, self.geom.tibia
        return int(np.floor(np.ldexp(lf * lf - lt * lt, self.r2_frac) + 0.5))

    @cached_property
    def nq(self) -> int:
        """Fraction bits of ``N1``, ``N2`` and ``S`` at the CORDIC input: the largest that
        keeps ``reach^2 + |L_t^2 - L_f^2|`` inside it."""
        lf, lt = self.geom.femur, self.geom.tibia
        top = self.geom.reach ** 2 + abs(lt * lt - lf * lf)
        limit = self.cordic.data_in.max_int
        q = 0
        while top * 2.0 ** (q + 1) <= limit - 1:
            q += 1
        return q

    @property
    def cordic_modes(self) -> tuple:
        """The engine's modes: only VECTOR is used, ROTATE is built beside it because a
        one-mode engine drives its mode register from a constant, which Icarus and
        Verilator's lint reject (``always @*`` with no sensitivity)."""
        return (Mode.VECTOR, Mode.ROTATE)


DEFAULT_LEG_IK = LegIKConfig()
register(DEFAULT_LEG_IK.length)


def quantize_foot(cfg: LegIKConfig, foot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Float foot targets (m, shape (..., 3)) to the core's input codes ``(x, y, z)``.

    A target with a coordinate beyond the length format is scaled toward the coxa joint,
    its direction kept, until its largest coordinate is on the rail (it is then far out of
    reach and flagged); then the coordinates round half up.
    """
    p = np.asarray(foot, dtype=np.float64)
    if p.ndim < 1 or p.shape[-1] != 3:
        raise ValueError(f"foot must have shape (..., 3), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("foot must be finite")
    peak = np.max(np.abs(p), axis=-1, keepdims=True)
    rail = cfg.length.max_value
    over = peak > rail
    codes = cfg.length.to_int(np.where(over, p / np.where(over, peak, 1.0) * rail, p))
    codes = np.asarray(codes, dtype=np.int64)
    return codes[..., 0], codes[..., 1], codes[..., 2]


def _codes(cfg: LegIKConfig, x, y, z):
    x, y, z = (np.atleast_1d(np.asarray(v, dtype=np.int64)) for v in (x, y, z))
    shape = np.broadcast_shapes(x.shape, y.shape, z.shape)
    if len(shape) != 1:
        raise ValueError(f"x, y, z must be scalars or 1-D arrays, got shape {shape}")
    x, y, z = (np.broadcast_to(v, shape) for v in (x, y, z))
    for name, v in (("x", x), ("y", y), ("z", z)):
        cfg.length.check_code(v, name)
    return x, y, z


def _vector_angle(cfg: LegIKConfig, vx, vy):
    """``(magnitude, atan2(vy, vx))`` of the CORDIC, the vector ``(0, 0)`` at angle 0."""
    mag, _, ang = cordic_bittrue(cfg.cordic, Mode.VECTOR, vx, vy, 0, cfg.cordic_modes)
    return mag, np.where((vx == 0) & (vy == 0), 0, ang)


def leg_ik_bittrue(cfg: LegIKConfig, x, y, z) -> dict:
    """What the core computes, bit for bit, for foot target codes (vectorised, 1-D).

    Parameters
    ----------
    cfg : LegIKConfig
    x, y, z : int arrays
        ``cfg.length`` codes of the foot target in the leg frame.

    Returns
    -------
    dict
        ``angles`` (n, 3) ``cfg.angle`` codes ``(coxa, femur, tibia)``, ``unreachable`` (n,)
        bool, and the intermediate ``rho``, ``r``, ``h``, ``d2``, ``a``, ``b``, ``s``,
        ``alpha``, ``beta``, ``gamma`` codes.
    """
    x, y, z = _codes(cfg, x, y, z)
    din = cfg.cordic.data_in
    ang = cfg.angle

    rho, coxa = _vector_angle(cfg, x, y)
    r = rho - cfg.coxa_code
    h = -z
    d2 = r * r + h * h
    unreachable = (d2 > cfg.r2_max) | (d2 < cfg.r2_min)
    top = (1 << cfg.a_bits) - 1
    a = np.clip(round_shift(cfg.r2_max - d2, cfg.ab_shift), 0, top)
    b = np.clip(round_shift(d2 - cfg.r2_min, cfg.ab_shift), 0, top)
    s = isqrt_bittrue(cfg.isqrt, a * b)
    nshift = cfg.r2_frac - cfg.nq
    s_n = din.saturate(round_shift(s, cfg.sq_frac - cfg.nq))
    n1 = din.saturate(round_shift(d2 + cfg.c_alpha, nshift))
    n2 = din.saturate(round_shift(d2 - cfg.c_alpha, nshift))
    _, alpha = _vector_angle(cfg, n1, s_n)
    _, beta = _vector_angle(cfg, n2, s_n)
    big = (r > din.max_int) | (h > din.max_int)
    _, gamma = _vector_angle(cfg, np.where(big, r >> 1, r), np.where(big, h >> 1, h))

    angles = np.stack([coxa, ang.wrap(alpha - gamma), ang.wrap(alpha + beta)], axis=-1)
    return {"angles": angles, "unreachable": unreachable, "rho": rho, "r": r, "h": h,
            "d2": d2, "a": a, "b": b, "s": s, "alpha": alpha, "beta": beta, "gamma": gamma}


def leg_ik_float(cfg: LegIKConfig, x, y, z) -> dict:
    """The float model on the same input codes (dequantised exactly): ``angles`` (n, 3) in
    radians and ``unreachable``."""
    x, y, z = _codes(cfg, x, y, z)
    foot = cfg.length.to_float(np.stack([x, y, z], axis=-1))
    angles, unreachable = leg_ik(foot, cfg.geom)
    return {"angles": angles, "unreachable": unreachable}


def angle_codes_to_rad(cfg: LegIKConfig, codes) -> np.ndarray:
    """Binary angle codes to radians."""
    return np.asarray(codes, dtype=np.float64) * (np.pi * cfg.angle.lsb)
