"""Bit-true model of the oscillator core (:mod:`gaitcore.hdl.oscillator`).

The same sequencer and the same phase plan as the float model (:mod:`gaitcore.golden.gait`),
computed with the integer codes the hardware holds.  Every step below is one the core
does, so the core must equal this model on every bit of every sample.

Arithmetic
----------
1. Parameters become a register image (:func:`encode_params`): lengths in ``gait_pos``,
   phase increments ``inc = round(2**28 / N)`` for the phases of ``N`` ticks.
2. At a stride boundary the turning command phi (``gait_phi``, degrees) is latched, at
   every step (each phase of a gait cycle) the step command: stride (signed) and lift
   (``gait_pos``).  The plan operands are ``S/4 = round_shift(S, 2)`` and the yaw split
   ``yaw3 = round_shift(|phi| * K3, 14)``, ``yaw7 = round_shift(|phi| * K7, 14)`` with
   ``K3 = 0.3 pi/180``, ``K7 = 0.7 pi/180`` in ``gait_yaw_per_deg``.
3. At a phase start ``(A, B)`` of every coordinate are set in ``gait_coef`` (one more
   fraction bit than ``gait_pos``, so the halves of a blend are exact): WAVE ``(2 v0, 2 amp)``,
   RISE ``(2 v0, 2 (t - v0))``, FALL ``(2 t, 2 (v0 - t))``, BLEND ``(v0 + t, v0 - t)``.
4. Each tick the phase accumulator ``acc`` (``gait_phase``, u = acc / 2**28) steps by
   ``inc``; it starts at 0 on a phase's first tick, so the phase lasts exactly ``N`` ticks.
   The shape angle (binary angle, 2**28 a turn) is ``acc >> 2`` (S_QTR), ``(acc >> 2) +
   2**26`` (C_QTR), ``acc >> 1`` (S_HALF), ``(acc >> 1) + 2**26`` (C_HALF), ``acc``
   (S_FULL); the sine comes from a quarter-wave table of ``2**table_bits`` segments
   (entries ``sin(pi/2 k / 2**table_bits)`` in ``gait_shape``, the last one exactly 1.0)
   with linear interpolation: ``s = T[i] + round_shift((T[i+1] - T[i]) * f, fb)``.
5. ``v = saturate(round_shift(A * 2**18 + B * s, 19))`` in ``gait_pos`` / ``gait_yaw``.

At ``u = 0`` a blend evaluates to ``v0`` exactly (``cos 0`` is the table's exact 1.0), so the
first sample of every phase equals where the previous phase was heading: no jumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple, Sequence

import numpy as np

from .fixedpoint import Fixed, register, round_shift
from .gait import (
    PHASES, Basis, Coord, GaitParams, GaitSample, Kind, Sequencer, StrideValues, drive,
    phase_plan, samples_to_arrays)

__all__ = [
    "POS", "YAW", "COEF", "SHAPE", "PHASE", "PHI", "YAW_PER_DEG", "PHASE_BITS",
    "OscConfig", "DEFAULT_OSC", "encode_params", "ParamCodes", "BitTrueGait", "CodeSample",
    "bittrue_trajectory", "shape_code", "eval_code", "coef_codes", "K3_CODE", "K7_CODE",
]

POS = register(Fixed(True, 1, 20, name="gait_pos", unit="m",
                     meaning="waist or ankle coordinate of a gait sample (body frame)"))
YAW = register(Fixed(True, 1, 20, name="gait_yaw", unit="rad",
                     meaning="hip yaw of an ankle in a gait sample, + turns the foot left"))
COEF = register(Fixed(True, 2, 21, name="gait_coef", unit="m or rad",
                      meaning="A or B of v = A + B f(u) for one coordinate in one phase"))
SHAPE = register(Fixed(True, 2, 18, name="gait_shape", unit="1",
                       meaning="phase shape f(u) (interpolated sine, exact at 1.0)"))
PHASE_BITS = 28
PHASE = register(Fixed(False, 0, PHASE_BITS, name="gait_phase", unit="phase",
                       meaning="u, the elapsed fraction of the current phase"))
PHI = register(Fixed(True, 6, 10, name="gait_phi", unit="deg",
                     meaning="turning command phi, degrees of hip yaw"))
YAW_PER_DEG = register(Fixed(False, 0, 24, name="gait_yaw_per_deg", unit="rad/deg",
                             meaning="0.3 and 0.7 of pi/180: the 3:7 split of eq. 17-18"))

K3_CODE = YAW_PER_DEG.to_int(0.3 * math.pi / 180)
K7_CODE = YAW_PER_DEG.to_int(0.7 * math.pi / 180)
# |phi| * K has PHI.frac_bits + YAW_PER_DEG.frac_bits fraction bits; YAW has 20.
YAW_SHIFT = PHI.frac_bits + YAW_PER_DEG.frac_bits - YAW.frac_bits
# A * 2**SHAPE.frac_bits + B * s has COEF + SHAPE fraction bits; the result has POS's.
EVAL_SHIFT = COEF.frac_bits + SHAPE.frac_bits - POS.frac_bits
QUARTER_TURN = 1 << (PHASE_BITS - 2)
TICK_BITS = 12
STRIDE_BITS = 16
DIV_BITS = 24

assert POS.frac_bits == YAW.frac_bits and POS.width == YAW.width
assert COEF.frac_bits == POS.frac_bits + 1


@dataclass(frozen=True)
class OscConfig:
    """Build-time configuration of the oscillator core.

    Parameters
    ----------
    table_bits : int
        log2 of the quarter-wave sine table's segments, 3 to 10.
    """

    table_bits: int = 6

    def __post_init__(self):
        if not isinstance(self.table_bits, int) or not 3 <= self.table_bits <= 10:
            raise ValueError(f"table_bits must be an integer in [3, 10], got "
                             f"{self.table_bits!r}")

    @property
    def frac_bits(self) -> int:
        """Interpolation fraction bits: the angle bits below the table index."""
        return PHASE_BITS - 2 - self.table_bits

    @cached_property
    def table(self) -> tuple[int, ...]:
        n = 1 << self.table_bits
        return tuple(SHAPE.to_int(np.sin(0.5 * np.pi * np.arange(n + 1) / n)).tolist())

    @cached_property
    def table_array(self) -> np.ndarray:
        """:attr:`table` as a read-only int64 array."""
        arr = np.array(self.table, dtype=np.int64)
        arr.flags.writeable = False
        return arr


DEFAULT_OSC = OscConfig()


def shape_code(cfg: OscConfig, angle):
    """Interpolated sine of a binary angle (2**PHASE_BITS a turn) as a ``SHAPE`` code.

    Vectorised over numpy int64 arrays.
    """
    table = cfg.table_array
    n = 1 << cfg.table_bits
    a = np.asarray(angle, dtype=np.int64) & ((1 << PHASE_BITS) - 1)
    quadrant = a >> (PHASE_BITS - 2)
    r = a & (QUARTER_TURN - 1)
    r = np.where(quadrant & 1, QUARTER_TURN - r, r)
    i = np.minimum(r >> cfg.frac_bits, n - 1)
    f = r - (i << cfg.frac_bits)
    t0 = table[i]
    s = t0 + round_shift((table[i + 1] - t0) * f, cfg.frac_bits)
    return np.where(quadrant >= 2, -s, s)


#: Per basis: the right shift of the phase and the offset that make its binary angle.
_BASIS_SHIFT = {Basis.S_QTR: (2, 0), Basis.C_QTR: (2, QUARTER_TURN),
                Basis.S_HALF: (1, 0), Basis.C_HALF: (1, QUARTER_TURN)}


def basis_angle(basis: Basis, acc: int) -> int:
    """The binary angle whose sine is the basis shape at phase ``acc``."""
    if basis == Basis.S_QTR:
        return acc >> 2
    if basis == Basis.C_QTR:
        return (acc >> 2) + QUARTER_TURN
    if basis == Basis.S_HALF:
        return acc >> 1
    if basis == Basis.C_HALF:
        return (acc >> 1) + QUARTER_TURN
    return acc


def coef_codes(kind: Kind, v0: int, operand: int) -> tuple[int, int]:
    """``(A, B)`` codes (``COEF``) from the start value and operand (``POS`` codes)."""
    if kind == Kind.WAVE:
        a, b = 2 * v0, 2 * operand
    elif kind == Kind.RISE:
        a, b = 2 * v0, 2 * (operand - v0)
    elif kind == Kind.FALL:
        a, b = 2 * operand, 2 * (v0 - operand)
    else:
        a, b = v0 + operand, v0 - operand
    return COEF.saturate(a), COEF.saturate(b)


def eval_code(a: int, b: int, s):
    """``v = saturate(round_shift(A * 2**18 + B * s, 19))`` (``POS`` rails)."""
    return POS.saturate(round_shift((a << SHAPE.frac_bits) + b * s, EVAL_SHIFT))


class ParamCodes(NamedTuple):
    """The register image the host loads into the core while it is idle."""
    ticks_half: int
    inc_half: int
    inc_gait: int
    sway_x: int
    sway_y: int
    bob_z: int
    lift_start: int
    lift_end: int
    hip_y: int
    height: int


def encode_params(p: GaitParams) -> ParamCodes:
    """Gait parameters as register codes (what the host writes into the core)."""
    n = p.ticks_half
    if not 2 <= n < (1 << (TICK_BITS - 1)):
        raise ValueError(f"period * tick_rate / 2 must be in [2, {(1 << (TICK_BITS - 1)) - 1}]"
                         f" ticks for the core's counters, got {n}")
    inc = lambda ticks: int(math.floor((1 << PHASE_BITS) / ticks + 0.5))
    c = POS.to_int
    return ParamCodes(n, inc(n), inc(2 * n), c(p.sway_x), c(p.sway_y), c(p.bob_z),
                      c(p.lift_start), c(p.lift_end), c(p.hip_y), c(p.height))


def rest_codes(pc: ParamCodes) -> list[int]:
    v = [0] * len(Coord)
    v[Coord.LY], v[Coord.RY] = pc.hip_y, -pc.hip_y
    v[Coord.LZ] = v[Coord.RZ] = -pc.height
    return v


class CodeSample(NamedTuple):
    """One sample as the core sends it: integer codes and sequencer state."""
    phase: int
    stride: int
    boundary: bool
    last: bool
    codes: tuple[int, ...]   # Coord order: POS codes, YAW codes for LYAW/RYAW


def stride_values(pc: ParamCodes, phi: int, stride: int, lift: int) -> StrideValues:
    """Plan operands from latched command codes (the model's twin of the core's)."""
    mag = abs(phi)
    return StrideValues(
        quarter=round_shift(stride, 2), lift_start=pc.lift_start, lift_gait=lift,
        lift_end=pc.lift_end, sway_x=pc.sway_x, sway_y=pc.sway_y, bob_z=pc.bob_z,
        yaw3=round_shift(mag * K3_CODE, YAW_SHIFT), yaw7=round_shift(mag * K7_CODE, YAW_SHIFT),
        phi_sign=(phi > 0) - (phi < 0))


class BitTrueGait:
    """Bit-true gait generator with the API of :class:`~gaitcore.golden.gait.FloatGait`.

    Commands are taken as floats (validated against the parameters, then quantised) or, by
    :meth:`set_codes`, as the raw codes the core's inputs carry.  :meth:`tick_codes` returns
    the core's sample; :meth:`tick` the same sample converted to floats.
    """

    def __init__(self, params: GaitParams, phi: float = 0.0, cfg: OscConfig = DEFAULT_OSC,
                 codes: ParamCodes | None = None):
        self.params = params
        self.cfg = cfg
        self.pc = encode_params(params) if codes is None else codes
        self._seq = Sequencer(self.pc.ticks_half)
        self._pending = (PHI.to_int(params.check_phi(phi)), POS.to_int(params.stride),
                         POS.to_int(params.lift_gait))
        self._latched = self._pending
        self._values = rest_codes(self.pc)
        self._coef = [(2 * v, 0, Basis.S_HALF) for v in self._values]
        self._arrays = None
        self._acc = 0
        self._n = 0
        self.last_sample: CodeSample | None = None

    def set_phi(self, phi: float) -> None:
        self._pending = (PHI.to_int(self.params.check_phi(phi)),) + self._pending[1:]

    def set_stride(self, length: float, lift: float) -> None:
        s, h = self.params.check_stride(length, lift)
        self._pending = (self._pending[0], POS.to_int(s), POS.to_int(h))

    def set_codes(self, phi: int, stride: int, lift: int) -> None:
        """Raw command codes, as on the core's ``phi``, ``stride``, ``lift`` inputs."""
        PHI.check_code(phi, "phi")
        POS.check_code(stride, "stride")
        POS.check_code(lift, "lift")
        self._pending = (int(phi), int(stride), int(lift))

    def set_step_codes(self, stride: int, lift: int) -> None:
        """Raw step command codes (the core's ``stride`` and ``lift`` inputs), latched at the
        next step; the turning command stays."""
        self.set_codes(self._pending[0], stride, lift)

    def request_stop(self) -> None:
        self._seq.stop_requested = True

    @property
    def done(self) -> bool:
        return self._seq.done

    def tick_codes(self) -> CodeSample | None:
        """Advance one tick; ``None`` once the walk is over."""
        seq = self._seq
        phase, index, new_phase, new_stride = seq.advance()
        self._n += 1
        if phase == 0:
            return None
        if new_stride:
            self._latched = (self._pending[0],) + self._latched[1:]
        if seq.new_step:
            self._latched = (self._latched[0],) + self._pending[1:]
        if new_phase:
            self._acc = 0
            plan = phase_plan(phase, stride_values(self.pc, *self._latched))
            coef = []
            for i, (kind, basis, operand) in enumerate(plan):
                a, b = coef_codes(kind, self._values[i], int(operand))
                coef.append((a, b, basis))
                if kind != Kind.WAVE:
                    self._values[i] = int(operand)
            self._coef = coef
            self._arrays = None
        else:
            self._acc += self.pc.inc_half if PHASES[phase].half else self.pc.inc_gait
        if self._arrays is None:
            # The phase's coefficients as arrays: every coordinate in one numpy pass, the
            # same integer operations as basis_angle, shape_code and eval_code per scalar.
            shift_off = [_BASIS_SHIFT.get(basis, (0, 0)) for _, _, basis in self._coef]
            self._arrays = tuple(np.array(col, dtype=np.int64) for col in (
                [c[0] for c in self._coef], [c[1] for c in self._coef],
                [s for s, _ in shift_off], [o for _, o in shift_off]))
        a, b, shift, offset = self._arrays
        s = shape_code(self.cfg, (self._acc >> shift) + offset)
        codes = tuple(eval_code(a, b, s).tolist())
        last = phase == 6 and index == seq.ticks(6) - 1
        return CodeSample(phase, seq.stride, new_stride, last, codes)

    def tick(self) -> GaitSample:
        t = self._n / self.params.tick_rate
        s = self.last_sample = self.tick_codes()
        if s is None:
            v = [POS.to_float(c) for c in rest_codes(self.pc)]
            return GaitSample(t, "idle", 0, self._seq.stride, None, tuple(v[0:3]),
                              tuple(v[3:7]), tuple(v[7:11]), False,
                              PHI.to_float(self._latched[0]))
        return code_sample_to_float(s, t, PHI.to_float(self._latched[0]))


def code_sample_to_float(s: CodeSample, t: float, phi: float) -> GaitSample:
    v = [POS.to_float(c) for c in s.codes]
    info = PHASES[s.phase]
    return GaitSample(t, info.mode, s.phase, s.stride, info.swing, tuple(v[0:3]),
                      tuple(v[3:7]), tuple(v[7:11]), s.boundary, phi)


def bittrue_trajectory(params: GaitParams, phis: Sequence[float],
                       strides: Sequence[tuple[float, float]] | None = None,
                       cfg: OscConfig = DEFAULT_OSC) -> dict[str, np.ndarray]:
    """The walk of :func:`~gaitcore.golden.gait.trajectory`, bit-true.

    Same keys, plus ``codes`` (N, 11) int64 and ``last`` (bool).
    """
    gait = BitTrueGait(params, phi=phis[0] if len(phis) else 0.0, cfg=cfg)
    codes, lasts = [], []

    def record(_sample):
        codes.append(gait.last_sample.codes)
        lasts.append(gait.last_sample.last)

    out = samples_to_arrays(drive(gait, phis, strides, on_sample=record))
    out["codes"] = np.array(codes, dtype=np.int64).reshape(-1, len(Coord))
    out["last"] = np.array(lasts, dtype=bool)
    return out
