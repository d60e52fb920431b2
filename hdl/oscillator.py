"""The six-phase oscillator gait generator as hardware.

Its arithmetic is specified step by step in :mod:`gaitcore.golden.gait_bittrue`, whose
formats and codes it shares.  The phase plan (what every coordinate does in every phase,
:data:`PHASE_PLAN`) and the rest pose (:data:`REST_POSE`) are the hardware's own reading of
Table 3, written out here, not taken from the models: tests/test_oscillator_plan.py checks
them entry by entry against :func:`gaitcore.golden.gait.phase_plan`, so a slip in either
reading shows up there even where the bit-true model would share it.

Datapath: one tick runs the sequencer (one clock), then the eleven coordinates go through
one pipeline, a new coordinate every :data:`ROUND` clocks.  Every product of a sample is
made by one 18 x 18 signed multiplier with registered operands and a registered product (a
single MULT18X18D): per coordinate the interpolation slope times the fraction (two 17-bit
pieces of the fraction) and B times the shape (four pieces), and once per sample the two
products of the 3:7 yaw split.  At a phase start the plan sets A, B and the shape of each
coordinate on its way through the same pipeline.  The coordinates' A, B, shape and end
value live in a ring of registers that turns once per coordinate, so no coordinate is ever
selected out of eleven.  The sample is then offered on the output stream and held until
taken.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from gaitcore.golden.gait import Basis, Coord, Kind
from gaitcore.golden.gait_bittrue import (
    COEF, DEFAULT_OSC, DIV_BITS, K3_CODE, K7_CODE, PHASE, PHASE_BITS, PHI, POS,
    QUARTER_TURN, SHAPE, STRIDE_BITS, TICK_BITS, YAW, YAW_SHIFT, OscConfig, ParamCodes)

from .fixed import round_shift, shape

__all__ = ["Oscillator", "PARAM_LAYOUT", "SAMPLE_LAYOUT", "MODE_CODES", "SWING_CODES",
           "ROUND", "PLAN_SOURCES", "PHI_SIGN_CODES", "PlanEntry", "PHASE_PLAN", "REST_POSE",
           "PHASE_FIELDS",
           "default_core", "cfg_payload"]

#: ``mode`` field of a sample.
MODE_CODES = {"start": 1, "gait": 2, "end": 3}
#: ``swing`` field of a sample.
SWING_CODES = {None: 0, "L": 1, "R": 2}

PARAM_LAYOUT = data.StructLayout({
    "ticks_half": unsigned(TICK_BITS - 1),
    "inc_half": shape(PHASE),
    "inc_gait": shape(PHASE),
    "tick_div": unsigned(DIV_BITS),
    "sway_x": shape(POS),
    "sway_y": shape(POS),
    "bob_z": shape(POS),
    "lift_start": shape(POS),
    "lift_end": shape(POS),
    "hip_y": shape(POS),
    "height": shape(POS),
})

_XYZ = data.StructLayout({"x": shape(POS), "y": shape(POS), "z": shape(POS)})
_FOOT = data.StructLayout({"x": shape(POS), "y": shape(POS), "z": shape(POS),
                           "yaw": shape(YAW)})
SAMPLE_LAYOUT = data.StructLayout({
    "waist": _XYZ,
    "left": _FOOT,
    "right": _FOOT,
    "phase": unsigned(3),
    "mode": unsigned(2),
    "swing": unsigned(2),
    "stride": unsigned(STRIDE_BITS),
    "boundary": unsigned(1),
    "last": unsigned(1),
})

# Payload field of each coordinate, in Coord order.
_COORD_FIELDS = [("waist", "x"), ("waist", "y"), ("waist", "z"),
                 ("left", "x"), ("left", "y"), ("left", "z"), ("left", "yaw"),
                 ("right", "x"), ("right", "y"), ("right", "z"), ("right", "yaw")]

# --- the schedule ----------------------------------------------------------------------------
#: Clocks per coordinate: the multiplier's six products of one coordinate.
ROUND = 6
# An 18-bit signed multiplier port takes an unsigned piece of at most 17 bits.
_PIECE = 17
_PORT = _PIECE + 1

# Clock of each step in a coordinate's life, counted from the clock it enters (its round's
# first).  A step at clock c runs in slot c % ROUND of every round, for whichever coordinate
# is then at that step; a register written at clock c therefore holds its coordinate's value
# from c + 1 through c + ROUND, and every reader must fall in that window (checked below).
_C_PLAN = 0          # plan table: kind, shape and operand source; the start value v0
_C_PLAN_VAL = 1      # the operand's value
_C_PLAN_NEG = 2      # operand and v0 with their signs
_C_PLAN_SUM = 3      # A and B, unsaturated
_C_PLAN_SAT = 4      # A and B saturated: the coordinate's new ring entry
_C_RING = 5          # the ring turns: the coordinate leaves the head for the tail
_C_ANGLE = 1         # shape angle from the phase accumulator
_C_FOLD = 2          # quadrant folding
_C_ROM0 = 3          # table address i (entry read the clock after)
_C_ROM1 = 4          # table address i + 1; T[i] arrives
_C_SLOPE = 5         # T[i + 1] arrives: slope d
_C_I = (6, 7)        # d x low piece of the fraction, d x high piece
_C_X1 = 8            # first product arrives
_C_X2 = 9            # second product arrives: floor(d f / 2**piece)
_C_SMAG = 10         # |s| = T[i] + round_shift(d f, fb)
_C_S = 11            # s with its sign
_C_TAKE_AB = 11      # A and B taken from the ring's tail (A again one round later)
_C_E = (14, 15, 16, 17)  # Bl x sl, Bh x sl, Bl x sh, Bh x sh
_C_Y = (16, 17, 18, 19)  # those products arrive and are summed
_C_Z = 20            # round_shift(A 2**18 + B s, 19), before saturation
_C_OUT = 21          # saturated into the output register chain
_PRODUCT_LATENCY = 2  # operands registered, product registered

# The two yaw products of the 3:7 split take the first round's E slots: the first
# coordinate's B x shape products come two rounds later.
_YAW_ISSUE = _C_E[:2]
_YAW_ARRIVE = tuple(c + _PRODUCT_LATENCY for c in _YAW_ISSUE)

# (written at, read at) of every register between steps.
_READS = [
    (_C_PLAN, _C_PLAN_VAL), (_C_PLAN, _C_PLAN_NEG), (_C_PLAN, _C_PLAN_SUM),
    (_C_PLAN, _C_PLAN_SAT), (_C_PLAN, _C_ANGLE), (_C_PLAN_VAL, _C_PLAN_NEG),
    (_C_PLAN_NEG, _C_PLAN_SUM), (_C_PLAN_NEG, _C_PLAN_SAT), (_C_PLAN_SUM, _C_PLAN_SAT),
    (_C_PLAN_SAT, _C_RING), (_C_ANGLE, _C_FOLD), (_C_FOLD, _C_ROM0), (_C_ROM0, _C_ROM1),
    (_C_ROM1, _C_SLOPE), (_C_FOLD, _C_I[0]), (_C_FOLD, _C_I[1]), (_C_FOLD, _C_X1),
    (_C_SLOPE, _C_I[0]), (_C_SLOPE, _C_I[1]), (_C_X1, _C_X2), (_C_X2, _C_SMAG),
    (_C_ROM1, _C_SMAG), (_C_X1, _C_SMAG), (_C_SMAG, _C_S),
    *((_C_S, c) for c in _C_E), *((_C_TAKE_AB, c) for c in _C_E),
    *zip(_C_Y, _C_Y[1:]), (_C_Y[-1], _C_Z), (_C_TAKE_AB + ROUND, _C_Z), (_C_Z, _C_OUT),
]
assert all(w < r <= w + ROUND for w, r in _READS), "a value read after it was replaced"
assert len({c % ROUND for c in _C_I + _C_E}) == ROUND, "two products in one slot"
assert all(y - e == _PRODUCT_LATENCY for e, y in zip(_C_E, _C_Y))
assert _C_X1 - _C_I[0] == _C_X2 - _C_I[1] == _PRODUCT_LATENCY
# The head holds a coordinate through its first round, the tail through its second.
assert max(_C_PLAN, _C_ANGLE) <= _C_RING < ROUND <= _C_TAKE_AB < 2 * ROUND
assert all(c // ROUND == 2 for c in _C_E)


# --- the phase plan (the hardware's reading of Table 3) ---------------------------------------
#: Each phase's ``mode`` and swinging foot (``swing``) as a sample reports them: p1-p2 start,
#: p3-p4 gait (left, then right foot swings), p5-p6 end; the right foot steps in p2, the
#: left in p5.
PHASE_FIELDS = {1: ("start", None), 2: ("start", "R"), 3: ("gait", "L"), 4: ("gait", "R"),
                5: ("end", "L"), 6: ("end", None)}
#: Operand registers of the plan, in source-code order (code 0 is the zero operand): S/4 of
#: the latched stride, the three lifts (start p2, latched gait, end p5), the waist's sway
#: and bob, and 0.3 and 0.7 of the latched |phi| as hip yaw.
PLAN_SOURCES = ("quarter", "lift_start", "lift_gait", "lift_end", "sway_x", "sway_y",
                "bob_z", "yaw3", "yaw7")
#: ``phi_sign`` register code -> sign of the latched turning command.
PHI_SIGN_CODES = {0: 0, 1: +1, 2: -1}
_LEFT_TURN, _RIGHT_TURN = 1, 2


class PlanEntry(NamedTuple):
    """What one coordinate does in one phase: the operand is ``source`` (a register of
    :data:`PLAN_SOURCES`, or 0 when None), negated when ``negate``."""
    kind: Kind
    basis: Basis
    source: str | None
    negate: bool = False


def _entry(kind: Kind, basis: Basis, operand: str) -> PlanEntry:
    """``operand`` as ``"+reg"``, ``"-reg"`` or ``"0"``."""
    if operand == "0":
        return PlanEntry(kind, basis, None)
    sign, source = operand[0], operand[1:]
    if sign not in "+-" or source not in PLAN_SOURCES:
        raise ValueError(f"plan operand {operand!r} is not +reg, -reg or 0")
    return PlanEntry(kind, basis, source, sign == "-")


_WAVE, _RISE, _FALL, _BLEND = Kind.WAVE, Kind.RISE, Kind.FALL, Kind.BLEND
_S_QTR, _C_QTR, _S_HALF = Basis.S_QTR, Basis.C_QTR, Basis.S_HALF
_C_HALF, _S_FULL = Basis.C_HALF, Basis.S_FULL
#: A coordinate a phase does not list stands still: a wave of amplitude 0.
_HOLD = (_WAVE, _S_HALF, "0")

# Table 3, phase by phase: the coordinates that move (the others hold).  A coordinate that
# depends on the turning direction maps each phi sign code to its entry.  The operand is the
# target of RISE/FALL/BLEND and the amplitude of WAVE.  Hip yaw (eq. 17-18): the foot on the
# turning side swings first and both hips ramp to the 3:7 split during that swing; the next
# step ramps them back (left turn: out in p3, back in p4; right turn: out in p4, back in the
# next p3 or in p5).
_TABLE3 = {
    1: {  # start: the waist moves over the left foot
        Coord.WY: (_RISE, _S_QTR, "+sway_y"),
        Coord.WZ: (_WAVE, _S_HALF, "-bob_z"),
    },
    2: {  # start: the right foot's first half step
        Coord.WX: (_WAVE, _S_HALF, "+sway_x"),
        Coord.WY: (_FALL, _C_QTR, "0"),
        Coord.WZ: (_WAVE, _S_HALF, "+bob_z"),
        Coord.LX: (_RISE, _S_QTR, "-quarter"),
        Coord.RX: (_RISE, _S_QTR, "+quarter"),
        Coord.RZ: (_WAVE, _S_HALF, "+lift_start"),
    },
    3: {  # gait cycle: the left foot swings
        Coord.WX: (_WAVE, _S_FULL, "-sway_x"),
        Coord.WY: (_WAVE, _S_HALF, "-sway_y"),
        Coord.WZ: (_WAVE, _S_FULL, "-bob_z"),
        Coord.LX: (_BLEND, _C_HALF, "+quarter"),
        Coord.LZ: (_WAVE, _S_HALF, "+lift_gait"),
        Coord.LYAW: {0: (_BLEND, _C_HALF, "0"),
                     _LEFT_TURN: (_BLEND, _C_HALF, "+yaw3"),
                     _RIGHT_TURN: (_BLEND, _C_HALF, "0")},
        Coord.RX: (_BLEND, _C_HALF, "-quarter"),
        Coord.RYAW: {0: (_BLEND, _C_HALF, "0"),
                     _LEFT_TURN: (_BLEND, _C_HALF, "-yaw7"),
                     _RIGHT_TURN: (_BLEND, _C_HALF, "0")},
    },
    4: {  # gait cycle: the right foot swings
        Coord.WX: (_WAVE, _S_FULL, "-sway_x"),
        Coord.WY: (_WAVE, _S_HALF, "+sway_y"),
        Coord.WZ: (_WAVE, _S_FULL, "-bob_z"),
        Coord.LX: (_BLEND, _C_HALF, "-quarter"),
        Coord.LYAW: {0: (_BLEND, _C_HALF, "0"),
                     _LEFT_TURN: (_BLEND, _C_HALF, "0"),
                     _RIGHT_TURN: (_BLEND, _C_HALF, "+yaw7")},
        Coord.RX: (_BLEND, _C_HALF, "+quarter"),
        Coord.RZ: (_WAVE, _S_HALF, "+lift_gait"),
        Coord.RYAW: {0: (_BLEND, _C_HALF, "0"),
                     _LEFT_TURN: (_BLEND, _C_HALF, "0"),
                     _RIGHT_TURN: (_BLEND, _C_HALF, "-yaw3")},
    },
    5: {  # end: the left foot comes back beside the right
        Coord.WX: (_WAVE, _S_HALF, "-sway_x"),
        Coord.WY: (_RISE, _S_QTR, "-sway_y"),
        Coord.WZ: (_WAVE, _S_HALF, "-bob_z"),
        Coord.LX: (_FALL, _C_QTR, "0"),
        Coord.LZ: (_WAVE, _S_HALF, "+lift_end"),
        Coord.LYAW: (_BLEND, _C_HALF, "0"),
        Coord.RX: (_FALL, _C_QTR, "0"),
        Coord.RYAW: (_BLEND, _C_HALF, "0"),
    },
    6: {  # end: the waist comes back to the middle
        Coord.WY: (_FALL, _C_QTR, "0"),
        Coord.WZ: (_WAVE, _S_HALF, "+bob_z"),
    },
}


def _expand_plan() -> dict[tuple[int, int], tuple[PlanEntry, ...]]:
    table = {}
    for ph, moves in _TABLE3.items():
        for code in PHI_SIGN_CODES:
            row = []
            for c in Coord:
                spec = moves.get(c, _HOLD)
                row.append(_entry(*(spec[code] if isinstance(spec, dict) else spec)))
            table[ph, code] = tuple(row)
    return table


#: (phase 1..6, phi sign code) -> the :class:`PlanEntry` of each coordinate, in Coord order.
PHASE_PLAN = _expand_plan()

#: The rest pose the walk starts from, per coordinate: a field of the parameter registers
#: and its sign (None: 0).  The feet stand at hip width, ``height`` below the waist.
REST_POSE = tuple(
    {Coord.LY: ("hip_y", False), Coord.RY: ("hip_y", True),
     Coord.LZ: ("height", True), Coord.RZ: ("height", True)}.get(c, (None, False))
    for c in Coord)


def _piece_split(k: int) -> tuple[int, int]:
    """A constant as ``hi * 2**17 + lo`` with ``lo`` fitting an operand port."""
    lo, hi = k & ((1 << _PIECE) - 1), k >> _PIECE
    if hi not in (0, 1):
        raise ValueError(f"yaw split constant {k} needs more than 18 bits")
    return lo, hi


_K3 = _piece_split(K3_CODE)
_K7 = _piece_split(K7_CODE)
assert YAW_SHIFT <= _PIECE + 1


def _plus_one(x, y):
    """``x + y + 1`` on one carry chain: ``(2x + 1) + (2y + 1)`` halved.

    A sum with a rounding 1 otherwise becomes two adders in Yosys.
    """
    def odd(v):
        v = v if v.shape().signed else Cat(v, Const(0, 1)).as_signed()
        return Cat(Const(1, 1), v).as_signed()
    return (odd(x) + odd(y)) >> 1


def cfg_payload(codes: ParamCodes, tick_div: int = 0) -> dict:
    """The ``cfg`` stream payload for a register image (``tick_div`` 0: external ticks)."""
    if not 0 <= tick_div < (1 << DIV_BITS):
        raise ValueError(f"tick_div must be in [0, {(1 << DIV_BITS) - 1}] clock cycles, "
                         f"got {tick_div!r}")
    return {**codes._asdict(), "tick_div": int(tick_div)}


# --- the core's registers, by owner -----------------------------------------------------------
@dataclass(frozen=True)
class _Walk:
    """The sequencer's state: where the walk stands."""
    phase: Signal
    index: Signal
    stride_cnt: Signal
    started: Signal
    stop_req: Signal
    new_phase: Signal    # the sample is a phase's first: the plan sets its coordinates
    new_stride: Signal
    acc: Signal          # phase accumulator

    @classmethod
    def create(cls) -> _Walk:
        return cls(phase=Signal(3, name="phase"), index=Signal(TICK_BITS, name="index"),
                   stride_cnt=Signal(STRIDE_BITS, name="stride_cnt"),
                   started=Signal(name="started"), stop_req=Signal(name="stop_req"),
                   new_phase=Signal(name="new_phase"), new_stride=Signal(name="new_stride"),
                   acc=Signal(shape(PHASE), name="acc"))


@dataclass(frozen=True)
class _Commands:
    """Commands latched at a stride boundary, in the form the plan uses them."""
    phi_sign: Signal     # a PHI_SIGN_CODES code
    phi_mag: Signal
    quarter: Signal
    lift_l: Signal
    yaw3: Signal         # made by the yaw split in the first round of a sample
    yaw7: Signal

    @classmethod
    def create(cls) -> _Commands:
        return cls(phi_sign=Signal(2, name="phi_sign"),
                   phi_mag=Signal(PHI.width, name="phi_mag"),
                   quarter=Signal(shape(POS), name="quarter"),
                   lift_l=Signal(shape(POS), name="lift_l"),
                   yaw3=Signal(shape(YAW), name="yaw3"), yaw7=Signal(shape(YAW), name="yaw7"))


@dataclass(frozen=True)
class _Schedule:
    """Slot in the round and round (= the coordinate entering the pipeline)."""
    run: Signal
    slot: Signal
    rnd: Signal

    def at(self, c: int):
        """The clock of step ``c`` for whichever coordinate is at it."""
        return self.run & (self.slot == c % ROUND)


@dataclass(frozen=True)
class _Ticks:
    div_cnt: Signal
    div_tick: Signal
    now: Signal          # a tick this clock
    pending: Signal


class Oscillator(wiring.Component):
    """Oscillator gait generator: P_W, P_LA, P_RA and hip yaw, one sample per control tick.

    Parameters
    ----------
    config : OscConfig
        Sine table size.

    Members
    -------
    cfg : In(stream.Signature(PARAM_LAYOUT))
        Gait parameters (the register image of
        :func:`~gaitcore.golden.gait_bittrue.encode_params` plus ``tick_div``); taken only
        while the core is idle, so a new gait needs no new synthesis.
    start : In(1)
        Pulse: begin a walk with the loaded parameters (ignored until a ``cfg`` was taken).
        While a walk waits for its next tick, it abandons that walk: the next tick makes
        the first sample of a new one from the rest pose, as when idle (an episode the
        bridge stops by timeout is followed by a fresh walk, as the models do).
    stop : In(1)
        Pulse: finish the current gait cycle, then walk the end mode.
    tick : In(1)
        Control tick pulse, used when ``tick_div`` is 0; otherwise an internal divider
        makes one tick every ``tick_div`` clock cycles.
    phi, stride, lift : In
        Turning direction (``gait_phi``, deg), sampled at each stride boundary; stride S^G
        (signed) and lift H^G (``gait_pos``, m), sampled at every step (each phase of a
        gait cycle, and at the start).
    o : Out(stream.Signature(SAMPLE_LAYOUT))
        Samples: waist (x, y, z), left and right ankle (x, y, z in ``gait_pos``, yaw in
        ``gait_yaw``), phase 1..6, mode, swing foot, stride index, ``boundary`` (first
        sample of a stride) and ``last`` (final sample of the walk).
    busy : Out(1)
        A walk is in progress.
    overrun : Out(1)
        Sticky until the next start: a tick came while another was still pending (the
        output was not taken in time); that tick was lost.

    Attributes
    ----------
    latency : str
        The port map's words for :attr:`max_cycles_per_sample`: clocks from a tick to its
        sample (the core is not a one-in, one-out stream core; a tick is a pulse).
    interval : str
        One sample per tick: every ``tick_div`` clocks, or per ``tick`` pulse.
    max_cycles_per_sample : int
        Clock cycles from taking a tick to the sample becoming valid (every sample takes
        exactly this many).
    """

    def __init__(self, config: OscConfig = DEFAULT_OSC):
        if not isinstance(config, OscConfig):
            raise TypeError(f"config must be an OscConfig, got {type(config).__name__}")
        self._cfg = config
        table = config.table
        # The slope of a segment and the fraction's pieces must fit the multiplier ports.
        self._slope_bits = max(b - a for a, b in zip(table, table[1:])).bit_length()
        self._f_piece = min(_PIECE, config.frac_bits - 1)
        assert self._slope_bits <= _PIECE
        assert config.frac_bits + 1 - self._f_piece <= _PIECE
        super().__init__({
            "cfg": In(stream.Signature(PARAM_LAYOUT)),
            "start": In(1),
            "stop": In(1),
            "tick": In(1),
            "phi": In(shape(PHI)),
            "stride": In(shape(POS)),
            "lift": In(shape(POS)),
            "o": Out(stream.Signature(SAMPLE_LAYOUT)),
            "busy": Out(1),
            "overrun": Out(1),
        })

    @property
    def config(self) -> OscConfig:
        return self._cfg

    @property
    def latency(self) -> str:
        return (f"{self.max_cycles_per_sample} clocks from the clock a tick is taken (tick "
                f"high, or the tick_div divider's) to o.valid, for every sample")

    @property
    def interval(self) -> str:
        return ("one sample per tick: every tick_div clocks, or per tick pulse (tick_div "
                "= 0); a tick while another is pending is lost and sets overrun")

    @property
    def max_cycles_per_sample(self) -> int:
        # the tick's clock, the sequencer, then the last coordinate's round and its steps
        return 2 + ROUND * (len(Coord) - 1) + _C_OUT

    def port_docs(self) -> dict:
        docs = {
            "cfg.payload.ticks_half": {"format": None, "unit": "tick",
                                       "meaning": "ticks of a start/end phase (T/2)"},
            "cfg.payload.inc_half": {"format": PHASE, "unit": "phase/tick",
                                     "meaning": "phase step in a start/end phase"},
            "cfg.payload.inc_gait": {"format": PHASE, "unit": "phase/tick",
                                     "meaning": "phase step in a gait-cycle phase"},
            "cfg.payload.tick_div": {"format": None, "unit": "clock",
                                     "meaning": "clock cycles per tick; 0: tick input"},
            "cfg.payload.sway_x": {"format": POS, "unit": "m", "meaning": "S_Wx"},
            "cfg.payload.sway_y": {"format": POS, "unit": "m", "meaning": "S_Wy"},
            "cfg.payload.bob_z": {"format": POS, "unit": "m", "meaning": "H_W"},
            "cfg.payload.lift_start": {"format": POS, "unit": "m", "meaning": "H^S (p2)"},
            "cfg.payload.lift_end": {"format": POS, "unit": "m", "meaning": "H^E (p5)"},
            "cfg.payload.hip_y": {"format": POS, "unit": "m", "meaning": "d^y"},
            "cfg.payload.height": {"format": POS, "unit": "m", "meaning": "d^z"},
            "start": {"format": None, "unit": "", "meaning": "pulse: begin a walk"},
            "stop": {"format": None, "unit": "",
                     "meaning": "pulse: end the walk after the current gait cycle"},
            "tick": {"format": None, "unit": "", "meaning": "control tick (tick_div = 0)"},
            "phi": {"format": PHI, "unit": "deg",
                    "meaning": "turning direction, latched at stride boundaries"},
            "stride": {"format": POS, "unit": "m",
                       "meaning": "stride S^G (signed: < 0 steps backwards), latched at "
                                  "every step"},
            "lift": {"format": POS, "unit": "m",
                     "meaning": "lift H^G, latched at every step"},
            "busy": {"format": None, "unit": "", "meaning": "a walk is in progress"},
            "overrun": {"format": None, "unit": "", "meaning": "sticky: a tick was lost"},
            "o.payload.phase": {"format": None, "unit": "", "meaning": "phase 1..6"},
            "o.payload.mode": {"format": None, "unit": "",
                               "meaning": "1 start, 2 gait cycle, 3 end"},
            "o.payload.swing": {"format": None, "unit": "",
                                "meaning": "swing foot: 0 none, 1 left, 2 right"},
            "o.payload.stride": {"format": None, "unit": "",
                                 "meaning": "stride index: 0 start, 1.. gait cycles, end"},
            "o.payload.boundary": {"format": None, "unit": "",
                                   "meaning": "first sample of a stride"},
            "o.payload.last": {"format": None, "unit": "",
                               "meaning": "final sample of the walk"},
        }
        names = {"waist": "waist P_W", "left": "left ankle P_LA", "right": "right ankle P_RA"}
        for part, axis in _COORD_FIELDS:
            fmt = YAW if axis == "yaw" else POS
            docs[f"o.payload.{part}.{axis}"] = {
                "format": fmt, "unit": fmt.unit,
                "meaning": f"{names[part]} {axis} (body frame at the waist's rest point)"}
        return docs

    # --- the core ------------------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        rom_rd = self._sine_rom(m)
        prm = Signal(PARAM_LAYOUT, name="prm")
        loaded = Signal(name="loaded")
        walk = _Walk.create()
        cmd = _Commands.create()
        sch = self._schedule(m)

        head, tail, planned = self._ring(m, sch, walk.new_phase)
        plan_basis = self._plan(m, sch, walk.phase, cmd, prm, head, planned)
        neg, frac, t0, slope = self._sine_lookup(m, sch, walk, plan_basis, head, rom_rd)
        s = Signal(shape(SHAPE), name="sine_s")
        b_q = Signal(shape(COEF), name="eval_b")
        prod = self._multiplier(m, sch, slope, frac, s, b_q, cmd.phi_mag)
        self._yaw_split(m, sch, prod, cmd)
        self._interpolate(m, sch, prod, neg, t0, s)
        z = self._evaluate(m, sch, prod, tail, b_q, s)
        out, done = self._output_chain(m, sch, z)

        take = Signal(name="take")
        ticks = self._tick_source(m, prm, take)
        with m.If(self.busy & self.stop):
            m.d.sync += walk.stop_req.eq(1)
        half_phase, phase_ends = self._phase_length(m, walk, prm)
        last = self._sample_fields(m, out, walk, prm)
        # busy is high exactly outside IDLE; a plain expression of a register (rather than
        # a decode of the FSM state) is defined from time 0 in every Verilog simulator.
        m.d.comb += self.cfg.ready.eq(~self.busy)
        self._control(m, prm, loaded, walk, cmd, sch, ticks, take, half_phase, phase_ends,
                      done, last)
        return m

    def _sine_rom(self, m):
        """The quarter-wave table: one synchronous read port, read twice per coordinate
        (T[i] then T[i + 1]); a ROM rather than a decode of constants, which a Verilog
        simulator could leave undefined at time 0."""
        cfg = self._cfg
        table_width = cfg.table[-1].bit_length()
        m.submodules.sine_rom = rom = Memory(shape=unsigned(table_width),
                                             depth=(1 << cfg.table_bits) + 1,
                                             init=list(cfg.table))
        rom_rd = rom.read_port(domain="sync")
        return rom_rd

    def _schedule(self, m) -> _Schedule:
        """Slot in the round and round (the coordinate entering the pipeline), counted while
        ``run``."""
        sch = _Schedule(run=Signal(name="run"), slot=Signal(range(ROUND), name="slot"),
                        rnd=Signal(range(len(Coord) + _C_OUT // ROUND), name="round"))
        with m.If(sch.run):
            with m.If(sch.slot == ROUND - 1):
                m.d.sync += [sch.slot.eq(0), sch.rnd.eq(sch.rnd + 1)]
            with m.Else():
                m.d.sync += sch.slot.eq(sch.slot + 1)
        return sch

    def _ring(self, m, sch, new_phase):
        """The ring: A, B, shape and end value of every coordinate; the head is the
        coordinate entering the pipeline in this round.  At a phase start the tail takes
        ``planned`` instead of the head.  Returns (head, tail, planned)."""
        ncoord = len(Coord)
        end_shape = signed(POS.width + 1)   # -(-1 m) of a rest value needs one more bit
        entry = data.StructLayout({"a": shape(COEF), "b": shape(COEF), "basis": unsigned(3),
                                   "end": end_shape})
        ring = [Signal(entry, name=f"ring{i}") for i in range(ncoord)]
        head, tail = ring[0], ring[-1]
        planned = Signal(entry, name="planned")
        with m.If(sch.at(_C_RING) & (sch.rnd < ncoord)):
            m.d.sync += [r.eq(nxt) for r, nxt in zip(ring, ring[1:])]
            m.d.sync += tail.eq(Mux(new_phase, planned, head))
        return head, tail, planned

    # --- the plan ------------------------------------------------------------------------
    def _plan(self, m, sch, phase, cmd, prm, head, planned):
        """A, B, shape and end value of the coordinate entering, for a new phase.

        Runs every round (the ring takes ``planned`` only at a phase start); returns the
        plan's shape, registered, for the angle step.
        """
        values = {"quarter": cmd.quarter, "lift_start": prm.lift_start,
                  "lift_gait": cmd.lift_l, "lift_end": prm.lift_end, "sway_x": prm.sway_x,
                  "sway_y": prm.sway_y, "bob_z": prm.bob_z, "yaw3": cmd.yaw3,
                  "yaw7": cmd.yaw7}
        assert set(values) == set(PLAN_SOURCES)
        src_code = {None: 0, **{name: i + 1 for i, name in enumerate(PLAN_SOURCES)}}
        kind, basis, src, src_neg, v0_val, v0_neg = self._plan_lookup(
            m, sch, phase, cmd.phi_sign, prm, head, src_code)

        val = Signal(shape(POS), name="plan_val")
        with m.If(sch.at(_C_PLAN_VAL)):
            with m.Switch(src):
                for name, code in src_code.items():
                    with m.Case(code):
                        m.d.sync += val.eq(values[name] if name else 0)

        # Operand and start value with their signs; -(-1 m) needs the extra bit.
        op = Signal(signed(POS.width + 1), name="plan_op")
        v0 = Signal(signed(POS.width + 1), name="plan_v0")
        with m.If(sch.at(_C_PLAN_NEG)):
            m.d.sync += [op.eq(Mux(src_neg, -val, val)), v0.eq(Mux(v0_neg, -v0_val, v0_val))]

        self._plan_coefficients(m, sch, kind, basis, op, v0, planned)
        return basis

    def _plan_lookup(self, m, sch, phase, phi_sign, prm, head, src_code):
        """The coordinate's :data:`PHASE_PLAN` entry (kind, shape, operand source and sign)
        and its start value (the rest pose in phase 1, else where it ended) with its sign,
        registered."""
        kind = Signal(2, name="plan_kind")
        basis = Signal(3, name="plan_basis")
        src = Signal(range(len(src_code)), name="plan_src")
        src_neg = Signal(name="plan_src_neg")
        v0_val = Signal.like(head.end, name="plan_v0_val")
        v0_neg = Signal(name="plan_v0_neg")
        with m.If(sch.at(_C_PLAN)):
            with m.Switch(phase):
                for ph in PHASE_FIELDS:
                    with m.Case(ph):
                        with m.Switch(phi_sign):
                            for code in PHI_SIGN_CODES:
                                with m.Case(code):
                                    with m.Switch(sch.rnd):
                                        for c, e in enumerate(PHASE_PLAN[ph, code]):
                                            with m.Case(c):
                                                m.d.sync += [kind.eq(e.kind),
                                                             basis.eq(e.basis),
                                                             src.eq(src_code[e.source]),
                                                             src_neg.eq(e.negate)]
            # The walk's first phase starts from the rest pose.
            with m.If(phase == 1):
                with m.Switch(sch.rnd):
                    for c, (source, negate) in enumerate(REST_POSE):
                        with m.Case(c):
                            m.d.sync += [v0_val.eq(prm[source] if source else 0),
                                         v0_neg.eq(negate)]
            with m.Else():
                m.d.sync += [v0_val.eq(head.end), v0_neg.eq(0)]
        return kind, basis, src, src_neg, v0_val, v0_neg

    def _plan_coefficients(self, m, sch, kind, basis, op, v0, planned):
        """(A, B) as coef_codes, saturated, and the end value into ``planned``: WAVE (2 v0,
        2 op), RISE (2 v0, 2 (op - v0)), FALL (2 op, 2 (v0 - op)), BLEND (v0 + op,
        v0 - op)."""
        is_wave, is_rise = kind == Kind.WAVE, kind == Kind.RISE
        is_fall, is_blend = kind == Kind.FALL, kind == Kind.BLEND
        a1 = Mux(is_fall, op, v0)
        a2 = Mux(is_wave | is_rise, v0, op)
        b1 = Mux(is_wave | is_rise, op, v0)
        b2 = Mux(is_wave, 0, Mux(is_rise, v0, op))
        a_sum = Signal(signed(len(op) + 1), name="plan_a")
        b_dif = Signal(signed(len(op) + 1), name="plan_b")
        with m.If(sch.at(_C_PLAN_SUM)):
            m.d.sync += [a_sum.eq(a1 + a2), b_dif.eq(b1 - b2)]
        b_full = Mux(is_blend, b_dif, b_dif << 1)
        with m.If(sch.at(_C_PLAN_SAT)):
            m.d.sync += [planned.a.eq(_clip(a_sum, COEF)), planned.b.eq(_clip(b_full, COEF)),
                         planned.basis.eq(basis),
                         planned.end.eq(Mux(is_wave, v0, op))]

    # --- the shape -----------------------------------------------------------------------
    def _sine_lookup(self, m, sch, walk, plan_basis, head, rom_rd):
        """Angle from the phase accumulator, quadrant folding, and the two table reads.

        Returns (sign of the shape, fraction, T[i], slope T[i + 1] - T[i]).
        """
        cfg = self._cfg
        fb = cfg.frac_bits
        n = 1 << cfg.table_bits
        table_width = cfg.table[-1].bit_length()
        basis = Mux(walk.new_phase, plan_basis, head.basis)
        angle = Signal(PHASE_BITS, name="angle")
        acc_q, acc_h = walk.acc >> 2, walk.acc >> 1
        with m.If(sch.at(_C_ANGLE)):
            with m.Switch(basis):
                with m.Case(Basis.S_QTR):
                    m.d.sync += angle.eq(acc_q)
                with m.Case(Basis.C_QTR):
                    m.d.sync += angle.eq(_quarter_turn(acc_q))
                with m.Case(Basis.S_HALF):
                    m.d.sync += angle.eq(acc_h)
                with m.Case(Basis.C_HALF):
                    m.d.sync += angle.eq(_quarter_turn(acc_h))
                with m.Default():
                    m.d.sync += angle.eq(walk.acc)

        rr = Signal(PHASE_BITS - 1, name="sine_r")
        neg = Signal(name="sine_neg")
        quadrant = angle[PHASE_BITS - 2:]
        r = angle[:PHASE_BITS - 2]
        with m.If(sch.at(_C_FOLD)):
            m.d.sync += [rr.eq(Mux(quadrant[0], QUARTER_TURN - r, r)), neg.eq(quadrant[1])]
        # rr is at most a quarter turn; at exactly a quarter turn the last segment is used
        # with the fraction 2**fb, as the model saturates the index.
        peak = rr[PHASE_BITS - 2]
        i_sat = Mux(peak, n - 1, rr[fb:PHASE_BITS - 2])
        frac = Cat(rr[:fb], peak)
        i_r = Signal(cfg.table_bits, name="sine_i")
        m.d.comb += rom_rd.addr.eq(Mux(sch.slot == _C_ROM1 % ROUND, i_r + 1, i_sat))
        t0 = Signal(table_width, name="sine_t0")
        slope = Signal(self._slope_bits, name="sine_d")
        with m.If(sch.at(_C_ROM0)):
            m.d.sync += i_r.eq(i_sat)
        with m.If(sch.at(_C_ROM1)):
            m.d.sync += t0.eq(rom_rd.data)
        with m.If(sch.at(_C_SLOPE)):
            m.d.sync += slope.eq(rom_rd.data - t0)
        return neg, frac, t0, slope

    # --- the multiplier and what its products make -------------------------------------------
    def _multiplier(self, m, sch, slope, frac, s, b_q, phi_mag):
        """The one 18 x 18 multiplier, operands and product registered, with its operands
        for every slot: slope x fraction pieces, B pieces x shape pieces, and in the first
        round the two yaw split constants.  Returns the product."""
        mul_a = Signal(signed(_PORT), name="mul_a")
        mul_b = Signal(signed(_PORT), name="mul_b")
        prod = Signal(signed(2 * _PORT), name="mul_p")
        m.d.sync += prod.eq(mul_a * mul_b)

        b_lo, b_hi = b_q[:_PIECE], b_q[_PIECE:].as_signed()
        s_lo, s_hi = s[:_PIECE], s[_PIECE:].as_signed()
        fp = self._f_piece
        with m.If(sch.run):
            with m.Switch(sch.slot):
                with m.Case(_C_I[0] % ROUND):
                    m.d.sync += [mul_a.eq(slope), mul_b.eq(frac[:fp])]
                with m.Case(_C_I[1] % ROUND):
                    m.d.sync += [mul_a.eq(slope), mul_b.eq(frac[fp:])]
                yaw_k = dict(zip(_YAW_ISSUE, (_K3[0], _K7[0])))
                for c, (a, b) in zip(_C_E, ((b_lo, s_lo), (b_hi, s_lo), (b_lo, s_hi),
                                            (b_hi, s_hi))):
                    with m.Case(c % ROUND):
                        if c in yaw_k:
                            with m.If(sch.rnd == 0):
                                m.d.sync += [mul_a.eq(phi_mag), mul_b.eq(yaw_k[c])]
                            with m.Else():
                                m.d.sync += [mul_a.eq(a), mul_b.eq(b)]
                        else:
                            m.d.sync += [mul_a.eq(a), mul_b.eq(b)]
        return prod

    def _yaw_split(self, m, sch, prod, cmd):
        """The 3:7 split, once per sample: yaw = round_shift(|phi| K, 14) with
        K = hi 2**17 + lo and p = |phi| lo from the multiplier.  |phi| hi 2**17 is a
        multiple of 2**14, so yaw = floor((floor(p / 2**13) + 2 |phi| hi 2**3 + 1) / 2)."""
        for c, reg, (_, k_hi) in zip(_YAW_ARRIVE, (cmd.yaw3, cmd.yaw7), (_K3, _K7)):
            with m.If(sch.at(c) & (sch.rnd == 0)):
                extra = (cmd.phi_mag * k_hi) << (_PIECE - YAW_SHIFT + 1)
                m.d.sync += reg.eq(_plus_one(prod[YAW_SHIFT - 1:2 * _PORT - 1], extra) >> 1)

    def _interpolate(self, m, sch, prod, neg, t0, s):
        """The shape ``s``: |s| = T[i] + round_shift(d f, fb) from the two products, then
        its sign."""
        fb, fp = self._cfg.frac_bits, self._f_piece
        x1 = Signal(self._slope_bits, name="sine_x1")
        x2 = Signal(self._slope_bits + fb + 1 - fp + 1, name="sine_x2")
        neg_x, neg_s = Signal(name="sine_neg_x"), Signal(name="sine_neg_s")
        smag = Signal(SHAPE.width, name="sine_mag")
        with m.If(sch.at(_C_X1)):
            m.d.sync += [x1.eq(prod[fp:fp + len(x1)]), neg_x.eq(neg)]
        with m.If(sch.at(_C_X2)):
            m.d.sync += x2.eq(x1 + prod[:self._slope_bits + fb + 1 - fp])
        with m.If(sch.at(_C_SMAG)):
            # t0 + floor((floor(d f / 2**(fb - 1)) + 1) / 2), one carry chain
            m.d.sync += [smag.eq((Cat(Const(1, 1), t0) + (x2 >> (fb - 1 - fp))) >> 1),
                         neg_s.eq(neg_x)]
        with m.If(sch.at(_C_S)):
            m.d.sync += s.eq(Mux(neg_s, -smag, smag))

    def _evaluate(self, m, sch, prod, tail, b_q, s):
        """round_shift(A 2**18 + B s, 19), before saturation, with A and B (into ``b_q``)
        taken from the ring's tail.  Returns it."""
        a_q = Signal(shape(COEF), name="eval_a")
        a_z = Signal(shape(COEF), name="eval_a_z")
        with m.If(sch.at(_C_TAKE_AB)):
            m.d.sync += [b_q.eq(tail.b), a_q.eq(tail.a), a_z.eq(a_q)]
        # B s = Bl sl + 2**17 (Bh sl + Bl sh) + 2**34 Bh sh; the low 17 bits of Bl sl are
        # final at once, so the sum is kept as floor(B s / 2**17).
        b_hi, s_hi = b_q[_PIECE:], s[_PIECE:]
        w_e2 = len(b_hi) + _PIECE + 1
        w_e3 = _PIECE + 1 + len(s_hi)
        w_e4 = len(b_hi) + len(s_hi)
        y1 = Signal(_PIECE, name="eval_y1")
        y2 = Signal(signed(max(_PIECE + 1, w_e2) + 1), name="eval_y2")
        y3 = Signal(signed(max(len(y2), w_e3) + 1), name="eval_y3")
        y3_hi = y3[_PIECE:].as_signed() + prod[:w_e4].as_signed()
        y4 = Signal(signed(_PIECE + len(y3_hi)), name="eval_y4")
        z = Signal(signed(max(len(y4) - 1, COEF.width) + 1), name="eval_z")
        with m.If(sch.at(_C_Y[0])):
            m.d.sync += y1.eq(prod[_PIECE:2 * _PIECE])
        with m.If(sch.at(_C_Y[1])):
            m.d.sync += y2.eq(y1 + prod[:w_e2].as_signed())
        with m.If(sch.at(_C_Y[2])):
            m.d.sync += y3.eq(y2 + prod[:w_e3].as_signed())
        with m.If(sch.at(_C_Y[3])):
            m.d.sync += y4.eq(Cat(y3[:_PIECE], y3_hi).as_signed())
        with m.If(sch.at(_C_Z)):
            # floor((y4 + 2 A + 2) / 4) = floor((floor(y4 / 2) + A + 1) / 2)
            m.d.sync += z.eq(_plus_one(y4 >> 1, a_z) >> 1)
        return z

    def _output_chain(self, m, sch, z):
        """A register chain the values walk into, coordinate 0 first; it holds still from
        the last coordinate's arrival until the sample is taken.  Returns (the chain, done:
        the last coordinate arrives)."""
        out = [Signal(shape(POS), name=f"out_{c.name.lower()}") for c in Coord]
        first_out_round = _C_OUT // ROUND
        with m.If(sch.at(_C_OUT) & (sch.rnd >= first_out_round)):
            m.d.sync += [o.eq(nxt) for o, nxt in zip(out, out[1:])]
            m.d.sync += out[-1].eq(_clip(z, POS))
        done = sch.at(_C_OUT) & (sch.rnd == first_out_round + len(Coord) - 1)
        return out, done

    # --- sequencer, tick source, stream --------------------------------------------------
    def _tick_source(self, m, prm, take) -> _Ticks:
        """Ticks from the input or the internal divider; a tick not yet ``take``-n is
        pending, and one arriving while another is pending sets ``overrun``."""
        t = _Ticks(div_cnt=Signal(DIV_BITS, name="div_cnt"),
                   div_tick=Signal(name="div_tick"), now=Signal(name="tick_now"),
                   pending=Signal(name="pending"))
        with m.If(t.div_cnt == 0):
            m.d.comb += t.div_tick.eq(self.busy)
            m.d.sync += t.div_cnt.eq(prm.tick_div - 1)
        with m.Else():
            m.d.sync += t.div_cnt.eq(t.div_cnt - 1)
        m.d.comb += t.now.eq(Mux(prm.tick_div == 0, self.tick & self.busy, t.div_tick))
        with m.If(take):
            m.d.sync += t.pending.eq(t.pending & t.now)
        with m.Elif(t.now):
            m.d.sync += t.pending.eq(1)
            with m.If(t.pending):
                m.d.sync += self.overrun.eq(1)
        return t

    def _phase_length(self, m, walk, prm):
        """Whether the phase is a half one, and whether this tick ends it.  The latter is
        decided ahead: index and phase only change in SEQ, which a WAIT clock always
        precedes, so the sequencer's clock starts from a register instead of a comparison.
        """
        half_phase = Signal(name="half_phase")
        phase = walk.phase
        m.d.comb += half_phase.eq((phase == 1) | (phase == 2) | (phase == 5) | (phase == 6))
        ticks_cur = Mux(half_phase, prm.ticks_half, prm.ticks_half << 1)
        phase_ends = Signal(name="phase_ends")
        m.d.sync += phase_ends.eq(walk.index + 1 >= ticks_cur)
        return half_phase, phase_ends

    def _sample_fields(self, m, out, walk, prm):
        """The output payload: the coordinates and the sequencer's state.  Returns
        ``last``."""
        for c, (part, axis) in zip(Coord, _COORD_FIELDS):
            m.d.comb += getattr(getattr(self.o.payload, part), axis).eq(out[c])
        mode = Signal(2, name="mode")
        swing = Signal(2, name="swing")
        with m.Switch(walk.phase):
            for ph, (mode_name, swing_side) in PHASE_FIELDS.items():
                with m.Case(ph):
                    m.d.comb += [mode.eq(MODE_CODES[mode_name]),
                                 swing.eq(SWING_CODES[swing_side])]
        last = Signal(name="last")
        m.d.comb += last.eq((walk.phase == 6) & (walk.index == prm.ticks_half - 1))
        m.d.comb += [self.o.payload.phase.eq(walk.phase), self.o.payload.mode.eq(mode),
                     self.o.payload.swing.eq(swing),
                     self.o.payload.stride.eq(walk.stride_cnt),
                     self.o.payload.boundary.eq(walk.new_stride),
                     self.o.payload.last.eq(last)]
        return last

    def _latch_commands(self, cmd):
        """The turning command, latched at a stride boundary (and the step's, as at every
        step)."""
        mag = Mux(self.phi < 0, -self.phi, self.phi)
        return [cmd.phi_sign.eq(Mux(self.phi > 0, 1, Mux(self.phi < 0, 2, 0))),
                cmd.phi_mag.eq(mag), *self._latch_step(cmd)]

    def _latch_step(self, cmd):
        """The step command (stride, signed, and lift), latched at every step."""
        return [cmd.quarter.eq(round_shift(self.stride, 2)), cmd.lift_l.eq(self.lift)]

    def _control(self, m, prm, loaded, walk, cmd, sch, ticks, take, half_phase, phase_ends,
                 done, last):
        """IDLE (configuration) -> WAIT (for a tick) -> SEQ (the sequencer's clock) -> EVAL
        (the pipeline runs) -> OUT (the sample is offered) -> WAIT, or IDLE after the last."""
        with m.FSM(name="osc"):
            with m.State("IDLE"):
                with m.If(self.cfg.valid):
                    m.d.sync += [prm.eq(self.cfg.payload), loaded.eq(1)]
                with m.If(self.start & loaded):
                    m.d.sync += [self.busy.eq(1), walk.started.eq(0), walk.stop_req.eq(0),
                                 self.overrun.eq(0), ticks.pending.eq(0),
                                 ticks.div_cnt.eq(0)]
                    m.next = "WAIT"

            with m.State("WAIT"):
                with m.If(self.start):
                    # A new walk: the pending tick belongs to the old one.
                    m.d.sync += [walk.started.eq(0), walk.stop_req.eq(0), self.overrun.eq(0),
                                 ticks.pending.eq(0), ticks.div_cnt.eq(0)]
                with m.Else():
                    m.d.comb += take.eq(ticks.pending | ticks.now)
                    with m.If(take):
                        m.next = "SEQ"

            with m.State("SEQ"):
                m.d.sync += [sch.slot.eq(0), sch.rnd.eq(0)]
                m.next = "EVAL"
                self._step_walk(m, prm, walk, cmd, half_phase, phase_ends)

            with m.State("EVAL"):
                m.d.comb += sch.run.eq(1)
                with m.If(done):
                    m.next = "OUT"

            with m.State("OUT"):
                m.d.comb += self.o.valid.eq(1)
                with m.If(self.o.ready):
                    with m.If(last):
                        m.d.sync += self.busy.eq(0)
                        m.next = "IDLE"
                    with m.Else():
                        m.next = "WAIT"

    def _step_walk(self, m, prm, walk, cmd, half_phase, phase_ends):
        """The sequencer's clock: start the walk, step the phase's index and accumulator,
        or go to the next phase (latching the commands at a stride boundary)."""
        with m.If(~walk.started):
            m.d.sync += [walk.started.eq(1), walk.phase.eq(1), walk.index.eq(0),
                         walk.stride_cnt.eq(0), walk.new_phase.eq(1), walk.new_stride.eq(1),
                         walk.acc.eq(0)]
            m.d.sync += self._latch_commands(cmd)
        with m.Elif(~phase_ends):
            m.d.sync += [walk.index.eq(walk.index + 1), walk.new_phase.eq(0),
                         walk.new_stride.eq(0),
                         walk.acc.eq(walk.acc + Mux(half_phase, prm.inc_half, prm.inc_gait))]
        with m.Else():
            m.d.sync += [walk.index.eq(0), walk.new_phase.eq(1), walk.acc.eq(0)]
            nxt = Signal(3, name="next_phase")
            with m.Switch(walk.phase):
                with m.Case(1):
                    m.d.comb += nxt.eq(2)
                with m.Case(2, 4):
                    m.d.comb += nxt.eq(Mux(walk.stop_req, 5, 3))
                with m.Case(3):
                    m.d.comb += nxt.eq(4)
                with m.Default():
                    m.d.comb += nxt.eq(6)
            m.d.sync += walk.phase.eq(nxt)
            with m.If((nxt == 3) | (nxt == 5)):
                m.d.sync += [walk.new_stride.eq(1), walk.stride_cnt.eq(walk.stride_cnt + 1)]
                m.d.sync += self._latch_commands(cmd)
            with m.Else():
                m.d.sync += walk.new_stride.eq(0)
                with m.If(nxt == 4):
                    # The cycle's second step takes its own step command.
                    m.d.sync += self._latch_step(cmd)


def _clip(value, fmt):
    """``value`` (signed) saturated to the signed ``fmt``, as :func:`~.fixed.saturate` does,
    decided on the bits above the format (all equal to the sign: it fits) instead of two
    comparisons, which Yosys builds as two carry chains."""
    assert fmt.signed and value.shape().signed
    if len(value) <= fmt.width:
        return value
    top = value[fmt.width - 1:]
    fits = (top == 0) | (top == (1 << len(top)) - 1)
    lo, hi = Const(fmt.min_int, shape(fmt)), Const(fmt.max_int, shape(fmt))
    return Mux(fits, value[:fmt.width].as_signed(), Mux(value[-1], lo, hi))


def _quarter_turn(angle):
    """``angle`` (at most a turn wide) plus a quarter turn, mod a turn: only the quadrant
    bits change, so no carry chain runs through the other 26."""
    full = Cat(angle, Const(0, PHASE_BITS - len(angle)))
    return Cat(full[:PHASE_BITS - 2], full[PHASE_BITS - 2:] + 1)


def default_core() -> Oscillator:
    """The oscillator in its default configuration (for ``gaitcore verilog``)."""
    return Oscillator(DEFAULT_OSC)
