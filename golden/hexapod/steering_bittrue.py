"""The steered tripod gait, bit-true model of the core :mod:`gaitcore.hdl.hexapod.gait`.

The foot paths of :func:`gaitcore.golden.hexapod.steering.steered_offsets` (read that
module's docstring) in integer codes, with the operations the project's cores have: one
CORDIC rotation per sine (:func:`gaitcore.golden.cordic.cordic_bittrue`, the leg IK's
engine), products rounded half up, additions and saturation.  An iteration of ``n``
samples (``samples``; 25 = the 0.25 s transfer time at the 10 ms control tick), sample
``k = 1 .. n`` at ``u_k = k / n`` of the iteration:

1. ``u = round(k 2**F / n)`` in :attr:`SteeredGaitConfig.phase` (``F`` = the binary
   angle's 23 fraction bits, so ``pi u`` is the angle code ``u`` and ``2 pi u`` is ``2 u``;
   ``u_n = 2**F`` exactly);
2. ``sin(pi u)`` and ``sin(2 pi u)``: the CORDIC's ROTATE of ``(data_in max, 0)`` by those
   angles, its ``y`` (``data_out``, 23 fraction bits);
3. the cycloid ``c = u - round(sin(2 pi u) / (2 pi))`` (a constant product) and the lift
   ``dz = round(F_C sin(pi u))`` in length codes (the leg IK's ``hexik_length24``);
4. per leg and axis, from the stroke ``s`` (``hexnav_step``, the navigation level's),
   ``h = s / 2`` (exact: a shift), ``b = round(s t_T / t_S)`` (exact for ``beta = 1/2``)
   and the start offset ``p0`` (:attr:`SteeredGaitConfig.offset`):
   swing ``p = p0 + round((h - p0 + b) c) - round(b u)``, stance
   ``p = p0 + round((-h - p0) u)``, saturated to the offset format;
5. the leg-frame target ``neutral + p_forward e_f + p_left e_l + dz e_z`` (``e_f``, ``e_l``
   the body's +x and +y in the leg frame, ``+-1`` on one axis: legs square to the body),
   saturated to the length format: the leg IK core's input.

At ``k = n`` the offsets become the next iteration's ``p0`` (:func:`steered_iteration_
bittrue`); a restart (standing, or a fall's reset) sets ``p0 = 0``.  Every input word has
a defined result: any stroke code (beyond the gait's reach the offsets and targets
saturate), any leg state.  ``tests/test_hexapod_gait_core.py`` holds the offsets within
:data:`OFFSET_BOUND_M` of the float model on the same input codes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from gaitcore.golden.cordic import Mode, cordic_bittrue
from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.ik import body_to_leg, leg_to_body
from gaitcore.golden.hexapod.ik_bittrue import DEFAULT_LEG_IK, LegIKConfig
from gaitcore.golden.hexapod.navigation_bittrue import NAV_STEP

__all__ = ["SteeredGaitConfig", "DEFAULT_STEERED_GAIT", "OFFSET_BOUND_M", "phase_codes",
           "sines_bittrue", "steered_sample_bittrue", "foot_targets_bittrue",
           "steered_iteration_bittrue"]

#: Fraction bits of the constants ``t_T / t_S`` and ``1 / (2 pi)``.
_RATIO_FRAC = 24
_INV2PI_FRAC = 26
#: The bit-true offsets and lift differ from the float model's by less than this (m) on
#: the same input codes: a few length LSBs (6e-8 m) of rounding and the sines' CORDIC error.
OFFSET_BOUND_M = 2e-7


def _axis(v) -> tuple[int, int]:
    """``(axis, sign)`` of a unit vector along a coordinate axis, else a ValueError."""
    v = np.asarray(v, dtype=np.float64)
    a = int(np.argmax(np.abs(v)))
    if abs(abs(v[a]) - 1.0) > 1e-9 or np.abs(np.delete(v, a)).max() > 1e-9:
        raise ValueError(f"SteeredGaitConfig: legs must be square to the body (the body's "
                         f"axes along leg axes), got {v}")
    return a, 1 if v[a] > 0 else -1


@dataclass(frozen=True)
class SteeredGaitConfig:
    """Parameters of the steered gait core and every constant derived from them.

    Parameters
    ----------
    gait : TripodGait
        Duty factor (``t_T / t_S``) and clearance ``F_C``.
    ik : LegIKConfig
        The leg IK core the targets feed: its geometry, length format and CORDIC.
    samples : int
        Samples per iteration ``n``, 1 to 4096.
    """

    gait: TripodGait = DEFAULT_GAIT
    ik: LegIKConfig = DEFAULT_LEG_IK
    samples: int = 25

    def __post_init__(self):
        if not isinstance(self.gait, TripodGait):
            raise ValueError(f"SteeredGaitConfig.gait must be a TripodGait, got {self.gait!r}")
        if not isinstance(self.ik, LegIKConfig):
            raise ValueError(f"SteeredGaitConfig.ik must be a LegIKConfig, got {self.ik!r}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) \
                or not 1 <= self.samples <= 4096:
            raise ValueError(f"SteeredGaitConfig.samples must be an integer in [1, 4096], "
                             f"got {self.samples!r}")
        if self.step_shift < 1:
            raise ValueError("SteeredGaitConfig.ik: the length format must have more "
                             "fraction bits than hexnav_step")
        self.mounts  # noqa: B018 (validates the legs' mounts)

    @property
    def length(self) -> Fixed:
        return self.ik.length

    @cached_property
    def offset(self) -> Fixed:
        """Foot offsets from neutral (body frame): the length LSB, +-1 m."""
        f = self.length.frac_bits
        return Fixed(True, 1, f, name=f"hexgait_offset{f + 1}", unit="m",
                     meaning="steered foot offset from neutral, body frame, +-1 m")

    @cached_property
    def phase(self) -> Fixed:
        """``u`` of the iteration, ``[0, 1]``: the binary angle's fraction bits."""
        f = self.ik.cordic.angle.frac_bits
        return Fixed(False, 1, f, name=f"hexgait_phase{f + 1}", unit="1",
                     meaning="fraction u of the iteration, [0, 1]; pi u is the angle code")

    @property
    def step_shift(self) -> int:
        """Left shift from a ``hexnav_step`` code to length codes."""
        return self.length.frac_bits - NAV_STEP.frac_bits

    @property
    def ratio_frac(self) -> int:
        return _RATIO_FRAC

    @property
    def inv2pi_frac(self) -> int:
        return _INV2PI_FRAC

    @cached_property
    def ratio(self) -> int:
        """``t_T / t_S`` with ``ratio_frac`` fraction bits (at most 1.0)."""
        return round(self.gait.transfer_time / self.gait.support_time * (1 << _RATIO_FRAC))

    @cached_property
    def inv2pi(self) -> int:
        return round((1 << _INV2PI_FRAC) / (2 * math.pi))

    @cached_property
    def clearance(self) -> int:
        """``F_C`` in length codes."""
        return int(self.length.to_int(self.gait.clearance))

    @property
    def amplitude(self) -> int:
        """The CORDIC input ``x`` of the sines: ``data_in``'s largest code."""
        return self.ik.cordic.data_in.max_int

    @cached_property
    def mounts(self) -> tuple:
        """Per leg: neutral foot (length codes, leg frame), ``(axis, sign)`` of the body's
        +x and of its +y in the leg frame."""
        geom, out = self.ik.geom, []
        for leg in LEGS:
            n_leg = np.array(geom.neutral_foot(leg))
            n_body = leg_to_body(n_leg, leg, geom)
            fwd = _axis(body_to_leg(n_body + (1.0, 0.0, 0.0), leg, geom) - n_leg)
            left = _axis(body_to_leg(n_body + (0.0, 1.0, 0.0), leg, geom) - n_leg)
            if 2 in (fwd[0], left[0]):
                raise ValueError("SteeredGaitConfig: the body's plane must be the legs' xy")
            neutral = tuple(int(c) for c in self.length.to_int(n_leg))
            out.append((neutral, fwd, left))
        return tuple(out)


DEFAULT_STEERED_GAIT = SteeredGaitConfig()
register(DEFAULT_STEERED_GAIT.offset)
register(DEFAULT_STEERED_GAIT.phase)


def phase_codes(cfg: SteeredGaitConfig) -> np.ndarray:
    """``u_k`` for ``k = 1 .. n``: ``k 2**F / n`` rounded half up, exactly."""
    n, f = cfg.samples, cfg.phase.frac_bits
    k = np.arange(1, n + 1, dtype=np.int64)
    return (k * (1 << (f + 1)) + n) // (2 * n)


def sines_bittrue(cfg: SteeredGaitConfig, u: int) -> tuple[int, int, int, int]:
    """``(sin(pi u), sin(2 pi u), c, dz)`` codes of phase code ``u``."""
    cfg.phase.check_code(u, "u")
    ang = cfg.ik.cordic.angle
    _, s = cordic_bittrue(cfg.ik.cordic, Mode.ROTATE, cfg.amplitude, 0,
                          [ang.wrap(u), ang.wrap(2 * u)])[:2]
    s1, s2 = int(s[0]), int(s[1])
    cyc = u - int(round_shift(s2 * cfg.inv2pi, cfg.inv2pi_frac))
    dz = int(round_shift(s1 * cfg.clearance, cfg.phase.frac_bits))
    return s1, s2, cyc, dz


def _leg_words(cfg: SteeredGaitConfig, protract, p0, strokes):
    pro = np.asarray(protract, dtype=bool).reshape(6)
    p0 = np.asarray(p0, dtype=np.int64).reshape(6, 2)
    s = np.asarray(strokes, dtype=np.int64).reshape(6, 2)
    cfg.offset.check_code(p0, "p0")
    NAV_STEP.check_code(s, "strokes")
    return pro, p0, s


def steered_sample_bittrue(cfg: SteeredGaitConfig, protract, p0, strokes, u: int
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Offsets ``p`` (6, 2) (offset codes, body frame) and lifts ``dz`` (6,) (length codes)
    at phase code ``u``, from the leg states ``protract`` (6 bools), start offsets ``p0``
    (6, 2) offset codes and ``strokes`` (6, 2) ``hexnav_step`` codes."""
    pro, p0, s = _leg_words(cfg, protract, p0, strokes)
    _, _, cyc, dz = sines_bittrue(cfg, u)
    f = cfg.phase.frac_bits
    h = s << (cfg.step_shift - 1)
    b = round_shift(s * cfg.ratio, cfg.ratio_frac - cfg.step_shift)
    sw = pro[:, None]
    a = np.where(sw, h - p0 + b, -h - p0)
    w = np.where(sw, cyc, u)
    bb = np.where(sw, b, 0)
    p = cfg.offset.saturate(p0 + round_shift(a * w, f) - round_shift(bb * u, f))
    return p, np.where(pro, dz, 0)


def foot_targets_bittrue(cfg: SteeredGaitConfig, p, dz) -> np.ndarray:
    """Leg-frame foot targets (6, 3) in length codes: the leg IK core's input words."""
    p = np.asarray(p, dtype=np.int64).reshape(6, 2)
    dz = np.asarray(dz, dtype=np.int64).reshape(6)
    out = np.zeros((6, 3), dtype=np.int64)
    for j, (neutral, fwd, left) in enumerate(cfg.mounts):
        t = list(neutral)
        t[fwd[0]] += fwd[1] * int(p[j, 0])
        t[left[0]] += left[1] * int(p[j, 1])
        t[2] += int(dz[j])
        out[j] = cfg.length.saturate(np.array(t))
    return out


def steered_iteration_bittrue(cfg: SteeredGaitConfig, protract, p0, strokes
                              ) -> tuple[np.ndarray, np.ndarray]:
    """One iteration: the targets (n, 6, 3) of samples ``k = 1 .. n`` and the offsets at
    its end (6, 2), the next iteration's ``p0``."""
    targets, p = [], None
    for u in phase_codes(cfg):
        p, dz = steered_sample_bittrue(cfg, protract, p0, strokes, int(u))
        targets.append(foot_targets_bittrue(cfg, p, dz))
    return np.stack(targets), p
