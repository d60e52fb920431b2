"""Leg inverse kinematics core on the shared CORDIC engine.

Computes, bit for bit, :func:`gaitcore.golden.ik_bittrue.ik_bittrue`: per leg one ROTATE and
four VECTOR operations on one :class:`~gaitcore.hdl.cordic.Cordic` and one rounded square
root on one :class:`~gaitcore.hdl.isqrt.Isqrt`, shared by ``lanes`` leg solvers.

Structure
---------
* Dispatcher: leg ``k`` goes to lane ``k mod lanes``; the collector hands results out in the
  same order, so the output stream is in input order.
* Each lane holds one leg and one multiplier: a product of unsigned operands split into
  17-bit tiles (one MULT18X18D each), registered operands, registered tile products and a
  registered adder tree.  The set-up runs on a fixed schedule of :attr:`LegIK.setup_cycles`
  clocks: the squares of ``|Lx|``, ``|Ly|``, ``|Lz|`` go in on three successive clocks and
  are summed into ``r^2`` as they come out; then ``A``, ``B`` and the triangle vectors are
  formed (a clock for the offset sums, a clock for the clamps), then ``A * B`` goes through
  the same multiplier.  ``Lz`` saturates at ``lz_min`` from below on the first clock.
  Meanwhile the lane requests its CORDIC operations as their operands
  become ready, and its square root once ``A * B`` is out.  ROTATE needs only the input;
  the roll VECTOR waits for ROTATE, the gamma VECTOR for the roll VECTOR; the alpha and beta
  VECTORs wait for the square root.  The CORDIC operands are the target halved when a
  coordinate lies beyond a quarter of the length format (a flag set as the leg is taken).
* The last two clocks of a leg: the joint angles (sums of CORDIC angles) into a register,
  then the goal positions from it.
* Arbiters give the CORDIC and the square root to the lowest-numbered requesting lane and
  push ``(lane, operation)`` into a tag FIFO; results come back in issue order, so the tag at
  the FIFO's head says where each result goes.  The engines' outputs are always taken.
"""

from __future__ import annotations

import operator

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, fifo, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import ARCHS, Mode
from gaitcore.golden.ik_bittrue import CORDIC_OPS_PER_LEG, DEFAULT_IK, GOAL, IKConfig
from gaitcore.golden.shared.geometry import JOINTS, SIDES

from .cordic import Cordic
from .fixed import round_shift, saturate, shape
from .isqrt import Isqrt

__all__ = ["LegIK", "ARCHS", "default_lanes", "default_core", "iterative_core"]

# ARCHS: ``pipelined``: pipelined CORDIC and square root, two lanes (both legs in flight at
# once); ``iterative``: iterative CORDIC and square root, one lane (one leg at a time).
_DEFAULT_LANES = {"pipelined": 2, "iterative": 1}


def default_lanes(arch: str) -> int:
    """Lanes of a configuration when ``lanes`` is not given."""
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {ARCHS}, got {arch!r}")
    return _DEFAULT_LANES[arch]

# CORDIC operations of one leg, in request priority (the ROTATE-roll-gamma chain first).
OP_ROTATE, OP_ROLL, OP_GAMMA, OP_ALPHA, OP_BETA = range(CORDIC_OPS_PER_LEG)

# Operand bits per multiplier tile: an unsigned 17-bit chunk fits the 18 x 18 signed
# multiplier block whatever signedness the synthesis tool gives it.
_TILE = 17


def _pair_up(terms):
    """One registered adder level: neighbours by weight, a lone last term rides along."""
    terms = sorted(terms, key=lambda t: t[1])
    return [terms[k:k + 2] for k in range(0, len(terms), 2)]


def _tree_levels(width: int) -> int:
    """Adder levels that sum the tile products of a ``width`` x ``width`` product."""
    chunks = -(-width // _TILE)
    terms = [(None, _TILE * (i + j)) for i in range(chunks) for j in range(chunks)]
    levels = 0
    while len(terms) > 1:
        terms = [pair[0] for pair in _pair_up(terms)]
        levels += 1
    return levels


def _setup_schedule(cfg: IKConfig) -> dict:
    """Set-up clocks of a leg (counted from the clock after it is taken).

    ``square``: the clocks the three squares go into the multiplier; ``sum``: the clocks
    their products come out and add into ``r^2``; ``offset``: the clock that forms the
    offset sums of ``A``, ``B``, ``N1``, ``N2`` from ``r^2``; ``clamp``: the clock that
    clamps them (``A`` and ``B`` straight into the multiplier's operands); ``done``: the
    clock ``A * B`` is out (the square root may start).
    """
    # Operand register, tile register, one register per adder level.
    delay = 2 + _tree_levels(_mul_width(cfg))
    offset = 2 + delay + 1
    return {"square": (0, 1, 2), "sum": (delay, delay + 1, delay + 2), "offset": offset,
            "clamp": offset + 1, "done": offset + 1 + delay}


def _mul_width(cfg: IKConfig) -> int:
    """Operand width of the set-up multiplier: ``|L|`` (a signed length code's magnitude
    fits its width unsigned) or ``A``, ``B``."""
    return max(cfg.length.width, cfg.a_bits, cfg.b_bits)


# Selections are written as Mux chains, not If blocks: they become continuous assignments
# in the Verilog, which Icarus evaluates at time zero even when no input ever changes.
def _first(conds, values):
    """The value of the first true condition (the last value if none is).

    Neighbours holding the same value (the same object, or equal integers) share one Mux
    input, their conditions ORed."""
    groups = []
    for c, v in zip(conds, values):
        prev = groups[-1][1] if groups else None
        if groups and (prev is v or (isinstance(v, int) and isinstance(prev, int)
                                     and prev == v)):
            groups[-1][0].append(c)
        else:
            groups.append(([c], v))
    out = groups[-1][1]
    for cs, v in reversed(groups[:-1]):
        out = Mux(_any(cs), v, out)
    return out


def _pick(index, values):
    """``values[index]`` for a small constant list."""
    if len(values) == 1:
        return values[0]
    return _first([index == k for k in range(len(values))], values)


def _half(shift: int) -> int:
    """The rounding half of a right shift by ``shift`` (none for a left shift)."""
    return 1 << (shift - 1) if shift > 0 else 0


def _shift_right(value, shift: int):
    """``value >> shift``, a left shift for ``shift < 0``: with :func:`_half` added first,
    the twin of the models' round-half-up ``round_shift``."""
    return value >> shift if shift >= 0 else value << -shift


def _plus_const(value, c: int):
    """Signed ``value + c``; the bits of ``value`` below the constant's lowest set bit pass
    by the adder (a rounding half, alone, costs a carry chain only from its own bit up)."""
    if c == 0:
        return value if value.shape().signed else Cat(value, Const(0, 1)).as_signed()
    j = (c & -c).bit_length() - 1
    return Cat(value[:j], (value >> j) + (c >> j)).as_signed()


def _below_half(value, shift: int):
    """``value < 2**(shift - 1)`` (``value < 0`` for ``shift <= 0``) for a signed value, as
    a sign bit and an all-zero test instead of a comparator."""
    if shift <= 0:
        return value[-1]
    high = value[shift - 1:]
    return high[-1] | (high == 0)


def _clamp_unsigned(value, bits: int):
    """A signed ``value`` clipped to ``[0, 2**bits - 1]`` with bit tests (the sign, an OR of
    the bits above), no comparator."""
    top = Const((1 << bits) - 1, bits)
    above = value[bits:-1].any() if len(value) > bits + 1 else Const(0)
    return Mux(value[-1], 0, Mux(above, top, value[:bits]))


def _beyond_quarter(leg):
    """A coordinate outside ``[-quarter, quarter)`` of the length format (its top two bits
    differ); ``lz`` only upwards, as its clamp at ``lz_min`` makes it positive (so the test
    gives the same on ``lz`` before and after the clamp)."""
    lx, ly, lz = leg.lx, leg.ly, leg.lz
    return (lx[-1] ^ lx[-2]) | (ly[-1] ^ ly[-2]) | (~lz[-1] & lz[-2])


def _any(conds):
    out = conds[0]
    for c in conds[1:]:
        out = out | c
    return out


def input_layout(cfg: IKConfig) -> data.StructLayout:
    return data.StructLayout({
        "side": unsigned(1),
        "lx": shape(cfg.length),
        "ly": shape(cfg.length),
        "lz": shape(cfg.length),
        "yaw": shape(cfg.angle),
    })


def output_layout(cfg: IKConfig) -> data.StructLayout:
    return data.StructLayout({
        "side": unsigned(1),
        "unreachable": unsigned(1),
        "angles": data.StructLayout({j: shape(cfg.angle) for j in JOINTS}),
        "goals": data.StructLayout({j: shape(GOAL) for j in JOINTS}),
    })


class _Lane:
    """Registers of one leg solver (plain signals; the logic is built by :class:`LegIK`)."""

    def __init__(self, cfg: IKConfig, k: int):
        din = cfg.cordic.data_in
        ang = shape(cfg.angle)
        n = self.prefix = f"lane{k}"
        mw = _mul_width(cfg)
        self.busy = Signal(name=f"{n}_busy")
        self.setup = Signal(range(_setup_schedule(cfg)["done"] + 1), name=f"{n}_setup")
        self.leg = Signal(input_layout(cfg), name=f"{n}_leg")
        self.op_a = Signal(unsigned(mw), name=f"{n}_op_a")
        self.op_b = Signal(unsigned(mw), name=f"{n}_op_b")
        # The multiplier's last adder level (a register); it holds A * B from the set-up's
        # last clock until the lane's next leg (the operands stay still), so it feeds the
        # square root.
        self.prod = Signal(unsigned(2 * mw), name=f"{n}_prod")
        self.r2 = Signal(unsigned(cfg.r2_bits), name=f"{n}_r2")
        self.flag = Signal(name=f"{n}_flag")
        self.lz_low = Signal(name=f"{n}_lz_low")
        # The CORDIC sees the target halved (a coordinate beyond a quarter of the format).
        self.half = Signal(name=f"{n}_half")
        # Offset sums before the clamps: r2_max + 1/2 - r^2 and the like, two bits of
        # headroom for the sign and the carry.
        self.a_raw = Signal(signed(cfg.r2_bits + 2), name=f"{n}_a_raw")
        self.b_raw = Signal(signed(cfg.r2_bits + 2), name=f"{n}_b_raw")
        c1_bits = max(cfg.r2_bits, abs(cfg.c1).bit_length()) + 2
        self.n1_raw = Signal(signed(c1_bits), name=f"{n}_n1_raw")
        self.n2_raw = Signal(signed(c1_bits), name=f"{n}_n2_raw")
        self.n1 = Signal(shape(din), name=f"{n}_n1")
        self.n2 = Signal(shape(din), name=f"{n}_n2")
        self.sq_issued = Signal(name=f"{n}_sq_issued")
        self.sq_done = Signal(name=f"{n}_sq_done")
        self.s = Signal(shape(din), name=f"{n}_s")
        self.issued = Signal(CORDIC_OPS_PER_LEG, name=f"{n}_issued")
        self.done = Signal(CORDIC_OPS_PER_LEG, name=f"{n}_done")
        self.lxp = Signal(shape(din), name=f"{n}_lxp")
        self.lyp = Signal(shape(din), name=f"{n}_lyp")
        self.lzp = Signal(shape(din), name=f"{n}_lzp")
        self.roll = Signal(ang, name=f"{n}_roll")
        self.gamma = Signal(ang, name=f"{n}_gamma")
        self.alpha = Signal(ang, name=f"{n}_alpha")
        self.beta = Signal(ang, name=f"{n}_beta")
        self.angled = Signal(name=f"{n}_angled")
        self.full = Signal(name=f"{n}_full")
        self.result = Signal(output_layout(cfg), name=f"{n}_result")
        # Combinational: this lane's CORDIC request.
        self.req = Signal(name=f"{n}_req")
        self.req_op = Signal(range(CORDIC_OPS_PER_LEG), name=f"{n}_req_op")
        self.req_x = Signal(shape(din), name=f"{n}_req_x")
        self.req_y = Signal(shape(din), name=f"{n}_req_y")
        self.req_z = Signal(ang, name=f"{n}_req_z")
        self.req_mode = Signal(2, name=f"{n}_req_mode")
        self.sq_req = Signal(name=f"{n}_sq_req")


class LegIK(wiring.Component):
    """Inverse kinematics of one leg per transaction: ankle position to joint angles and
    servo goal positions, with the reach flag.

    Parameters
    ----------
    config : IKConfig
        Geometry, CORDIC configuration, servo map and internal widths.
    arch : str
        ``"pipelined"`` or ``"iterative"``: the architecture of the shared CORDIC and
        square root (see :data:`ARCHS`).
    lanes : int or None
        Leg solvers sharing the engines, 1 to 4 (legs in flight at once).  ``None``: 2 for
        ``pipelined``, 1 for ``iterative``.

    Members
    -------
    i : In(stream.Signature(StructLayout{side, lx, ly, lz, yaw}))
        ``side`` 0 = left, 1 = right (selects servo signs and offsets); ``lx, ly, lz`` in
        ``config.length`` (ankle relative to the hip, ``lz`` downwards); ``yaw`` (hip yaw)
        in ``config.angle``.
    o : Out(stream.Signature(StructLayout{side, unreachable, angles, goals}))
        ``angles.<joint>`` in ``config.angle`` (binary angle), ``goals.<joint>`` 12-bit goal
        positions, ``unreachable`` set when the target was saturated: ``lz`` below
        ``config.lz_min`` (raised to it) or out of reach (moved along its direction to the
        reach limit).  Every input word has a defined result.  In input order.

    Attributes
    ----------
    latency : int or str
        Clocks from taking a leg to its result becoming valid, ``Lc`` and ``Lq`` being the
        CORDIC's and the square root's latencies: iterative, the five CORDIC operations back
        to back, ``5 Lc + 7`` (317 by default); pipelined, the ROTATE-roll-gamma chain or
        the square root's path, ``max(3 (Lc + 2) + 3, setup_cycles + Lq + Lc + 7)`` (81 by
        default).  A number with one lane; with more, a formula in words: that figure for a
        leg alone in the core, and a leg that overlaps another lane's can lose clocks to
        the CORDIC arbiter (81 to 83 in the tests, default pipelined).
    interval : int or str
        Clocks between taken legs with the output always ready: a lane takes its next leg
        the clock after its result is taken, so ``lanes`` legs per ``latency + 1`` clocks.
    setup_cycles : int
        Clocks from taking a leg to its ``A * B`` being ready for the square root (12 by
        default); the CORDIC's ROTATE chain runs beside it.
    """

    def __init__(self, config: IKConfig = DEFAULT_IK, arch: str = "pipelined",
                 lanes: int | None = None):
        if not isinstance(config, IKConfig):
            raise TypeError(f"config must be an IKConfig, got {config!r}")
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {ARCHS}, got {arch!r}")
        lanes = default_lanes(arch) if lanes is None else lanes
        try:
            lanes = operator.index(lanes)
        except TypeError:
            raise TypeError(f"lanes must be an integer, got {lanes!r}") from None
        if not 1 <= lanes <= 4:
            raise ValueError(f"lanes must be in [1, 4], got {lanes}")
        self._cfg = config
        self._arch = arch
        self._lanes = lanes
        super().__init__({
            "i": In(stream.Signature(input_layout(config))),
            "o": Out(stream.Signature(output_layout(config))),
        })

    @property
    def config(self) -> IKConfig:
        return self._cfg

    @property
    def arch(self) -> str:
        return self._arch

    @property
    def lanes(self) -> int:
        return self._lanes

    def _alone(self) -> tuple[int, str]:
        """Latency of a leg alone in the core, and its formula."""
        lc = self._cfg.cordic.latency(self._arch)
        if self._arch == "iterative":
            return CORDIC_OPS_PER_LEG * lc + 7, "5 Lc + 7"
        lq = self._cfg.isqrt.latency(self._arch)
        return (max(3 * (lc + 2) + 3, self.setup_cycles + lq + lc + 7),
                "max(3 (Lc + 2) + 3, setup + Lq + Lc + 7)")

    @property
    def latency(self) -> int | str:
        alone, formula = self._alone()
        if self._lanes == 1:
            return alone
        return (f"{alone} clocks for a leg alone in the core ({formula}); more while "
                f"another lane's leg shares the CORDIC")

    @property
    def interval(self) -> int | str:
        alone, _ = self._alone()
        if self._lanes == 1:
            return alone + 1
        return f"{self._lanes} legs per {alone + 1} clocks (one leg per lane)"

    def port_docs(self) -> dict:
        cfg = self._cfg
        docs = {
            "i.payload.side": {"format": None, "unit": "",
                               "meaning": "0 left leg, 1 right leg (servo signs, offsets)"},
            "i.payload.lx": {"format": cfg.length, "unit": "m",
                             "meaning": "ankle x relative to the hip (forward)"},
            "i.payload.ly": {"format": cfg.length, "unit": "m",
                             "meaning": "ankle y relative to the hip (left)"},
            "i.payload.lz": {"format": cfg.length, "unit": "m",
                             "meaning": "hip-to-ankle vertical distance, downwards "
                                        "(saturates at lz_min from below)"},
            "i.payload.yaw": {"format": cfg.angle, "unit": "pi rad",
                              "meaning": "hip yaw from the gait's turning oscillator"},
            "o.payload.side": {"format": None, "unit": "", "meaning": "the input's side"},
            "o.payload.unreachable": {"format": None, "unit": "",
                                      "meaning": "target saturated: lz below lz_min, or "
                                                 "out of reach (to the reach limit)"},
        }
        for j in JOINTS:
            docs[f"o.payload.angles.{j}"] = {"format": cfg.angle, "unit": "pi rad",
                                             "meaning": f"{j} joint angle (docs/ik.md)"}
            docs[f"o.payload.goals.{j}"] = {"format": GOAL, "unit": "tick",
                                            "meaning": f"{j} servo goal position"}
        return docs

    @property
    def setup_cycles(self) -> int:
        """Clocks from taking a leg to its ``A * B`` being ready for the square root."""
        return _setup_schedule(self._cfg)["done"]

    # --- pieces ---------------------------------------------------------------------------
    def _multiplier(self, m, lane):
        """``lane.prod = lane.op_a * lane.op_b`` on tiles, ``_setup_schedule`` clocks after
        the operands are loaded: the tile products and every adder level are registered."""
        a, b = lane.op_a, lane.op_b
        w = len(a)
        chunks = [(k, min(w, k + _TILE)) for k in range(0, w, _TILE)]
        terms = []
        for lo_a, hi_a in chunks:
            for lo_b, hi_b in chunks:
                p = Signal(unsigned((hi_a - lo_a) + (hi_b - lo_b)),
                           name=f"{lane.prefix}_p{lo_a // _TILE}{lo_b // _TILE}")
                m.d.sync += p.eq(a[lo_a:hi_a] * b[lo_b:hi_b])
                top = ((1 << (hi_a - lo_a)) - 1) * ((1 << (hi_b - lo_b)) - 1)
                terms.append((p, lo_a + lo_b, top))
        level = 0
        while len(terms) > 1:
            nxt = []
            for k, pair in enumerate(_pair_up(terms)):
                if len(pair) == 1:
                    (v, sh, top), = pair
                    r = Signal(len(v), name=f"{lane.prefix}_t{level}_{k}")
                    m.d.sync += r.eq(v)
                    nxt.append((r, sh, top))
                    continue
                (u, su, tu), (v, sv, tv) = pair
                d = sv - su
                top = tu + (tv << d)
                r = Signal(unsigned(top.bit_length()), name=f"{lane.prefix}_t{level}_{k}")
                # The low ``d`` bits of the lighter term pass by the adder.
                if len(u) <= d:
                    m.d.sync += r.eq(Cat(u, Const(0, d - len(u)), v))
                else:
                    m.d.sync += r.eq(Cat(u[:d], u[d:] + v))
                nxt.append((r, su, top))
            terms = nxt
            level += 1
        (v, _, _), = terms
        m.d.comb += lane.prod.eq(v)

    def _setup(self, m, lane):
        """The set-up schedule (:func:`_setup_schedule`): r^2, A, B, N1, N2, flag, A * B."""
        cfg = self._cfg
        din = cfg.cordic.data_in
        leg = lane.leg
        sched = _setup_schedule(cfg)
        at = {k: lane.busy & (lane.setup == k) for k in range(sched["done"] + 1)}
        self._multiplier(m, lane)
        with m.If(lane.busy & (lane.setup < sched["done"])):
            m.d.sync += lane.setup.eq(lane.setup + 1)

        # One magnitude for the three squares: the coordinate is picked first.
        squares = [at[t] for t in sched["square"]]
        v = Signal(shape(cfg.length), name=f"{lane.prefix}_sq_in")
        m.d.comb += v.eq(_first(squares, [leg.lx, leg.ly, leg.lz]))
        mag = Mux(v[-1], -v, v)[:len(v)]
        with m.If(_any(squares)):
            m.d.sync += [lane.op_a.eq(mag), lane.op_b.eq(mag)]
        # Lz saturates at lz_min from below (a power of two: a bit test), before its square
        # (clock 2) and its CORDIC operation (after ROTATE) read it.
        lz_low = _below_half(leg.lz, cfg.lz_min.bit_length())
        with m.If(at[0]):
            m.d.sync += [lane.lz_low.eq(lz_low), leg.lz.eq(Mux(lz_low, cfg.lz_min, leg.lz))]
        # Cleared, then accumulated (a clear is the flip-flops' own reset, no Mux).
        with m.If(at[0]):
            m.d.sync += lane.r2.eq(0)
        with m.If(_any([at[t] for t in sched["sum"]])):
            m.d.sync += lane.r2.eq(lane.r2 + lane.prod)

        with m.If(at[sched["offset"]]):
            half_ab = _half(cfg.ab_shift)
            half_n = _half(cfg.r2_frac - cfg.nq)
            m.d.sync += [
                lane.a_raw.eq(Const(cfg.r2_max + half_ab, signed(len(lane.a_raw))) - lane.r2),
                lane.b_raw.eq(_plus_const(lane.r2, half_ab - cfg.r2_min)),
                lane.n1_raw.eq(_plus_const(lane.r2, cfg.c1 + half_n)),
                lane.n2_raw.eq(_plus_const(lane.r2, half_n - cfg.c1)),
            ]
        with m.If(at[sched["clamp"]]):
            a = _shift_right(lane.a_raw, cfg.ab_shift)
            b = _shift_right(lane.b_raw, cfg.ab_shift)
            shift = cfg.r2_frac - cfg.nq
            # r^2 > r2_max exactly when r2_max + 1/2 - r^2 < 1/2 (the offset sum's bits
            # from the half up are <= 0); too near likewise from B's offset sum.  With equal
            # thigh and calf nothing is too near (r2_min = 0).
            too_far = _below_half(lane.a_raw, cfg.ab_shift)
            too_near = _below_half(lane.b_raw, cfg.ab_shift) if cfg.r2_min > 0 else Const(0)
            m.d.sync += [
                lane.op_a.eq(_clamp_unsigned(a, cfg.a_bits)),
                lane.op_b.eq(_clamp_unsigned(b, cfg.b_bits)),
                lane.flag.eq(too_far | too_near | lane.lz_low),
                lane.n1.eq(saturate(_shift_right(lane.n1_raw, shift), din)),
                lane.n2.eq(saturate(_shift_right(lane.n2_raw, shift), din)),
            ]

    def _request(self, m, lane):
        """The lane's next CORDIC operation whose operands are ready (combinational)."""
        # Each operand bound once, so that operations sharing it share a Mux input.
        lx, ly, lz = (Mux(lane.half, v >> 1, v) for v in (lane.leg.lx, lane.leg.ly,
                                                          lane.leg.lz))
        yaw = lane.leg.yaw
        ready = [
            lane.busy,
            lane.done[OP_ROTATE],
            lane.done[OP_ROLL],
            lane.sq_done,
            lane.sq_done,
        ]
        operands = [
            (Mode.ROTATE, lx, ly, (-yaw)[:len(yaw)].as_signed()),
            (Mode.VECTOR, lz, lane.lyp, 0),
            (Mode.VECTOR, lane.lzp, lane.lxp, 0),
            (Mode.VECTOR, lane.n1, lane.s, 0),
            (Mode.VECTOR, lane.n2, lane.s, 0),
        ]
        want = [ready[op] & ~lane.issued[op] for op in range(CORDIC_OPS_PER_LEG)]
        m.d.comb += [
            lane.req.eq(_any(want)),
            lane.req_op.eq(_first(want, list(range(CORDIC_OPS_PER_LEG)))),
            lane.req_mode.eq(_first(want, [int(op[0]) for op in operands])),
            lane.req_x.eq(_first(want, [op[1] for op in operands])),
            lane.req_y.eq(_first(want, [op[2] for op in operands])),
            lane.req_z.eq(_first(want, [op[3] for op in operands])),
        ]
        m.d.comb += lane.sq_req.eq(lane.busy & (lane.setup == self.setup_cycles)
                                   & ~lane.sq_issued)

    def _finish(self, m, lane):
        """All five results in: the joint angles into the result, then (a clock later) the
        goal positions from them and the flag; held for output."""
        cfg = self._cfg
        aw = cfg.angle.width
        angles = {
            "hip_yaw": lane.leg.yaw,
            "hip_roll": lane.roll,
            "hip_pitch": (lane.alpha + lane.gamma)[:aw].as_signed(),
            "knee": (lane.alpha + lane.beta)[:aw].as_signed(),
            "ankle_pitch": (lane.beta - lane.gamma)[:aw].as_signed(),
            "ankle_roll": lane.roll,
        }
        complete = lane.busy & ~lane.angled & (lane.done == (1 << CORDIC_OPS_PER_LEG) - 1)
        with m.If(complete):
            m.d.sync += [lane.angled.eq(1), lane.result.side.eq(lane.leg.side),
                         lane.result.unreachable.eq(lane.flag)]
            m.d.sync += [lane.result.angles[j].eq(angles[j]) for j in JOINTS]
        with m.If(lane.busy & lane.angled & ~lane.full):
            m.d.sync += lane.full.eq(1)
            for k, j in enumerate(JOINTS):
                m.d.sync += lane.result.goals[j].eq(
                    self._goal(m, lane.result.angles[j], lane.result.side, k,
                               f"{lane.prefix}_{j}"))

    def _goal(self, m, code, side, joint, name):
        """Goal position of one joint for either side with one adder: ``bias + code``, or
        ``bias - code = (bias + 1) + ~code``, the constant and the inversion picked by side."""
        cfg = self._cfg
        consts, inverts = [], []
        for sd in SIDES:
            negative = int(cfg.servo_map.sign(sd)[joint]) < 0
            consts.append(int(cfg.goal_bias(sd)[joint]) + int(negative))
            inverts.append(Const(int(negative), 1))
        width = len(code) + 3
        k = Signal(signed(width), name=f"{name}_bias")
        inv = Signal(name=f"{name}_inv")
        m.d.comb += [k.eq(Mux(side, consts[1], consts[0])), inv.eq(Mux(side, *inverts[::-1]))]
        raw = Signal(signed(width), name=f"{name}_raw")
        m.d.comb += raw.eq((k + (code ^ inv.replicate(len(code)).as_signed()))
                           >> cfg.goal_shift)
        goal = Signal(shape(GOAL), name=f"{name}_goal")
        m.d.comb += goal.eq(_clamp_unsigned(raw, GOAL.width))
        return goal

    # --- top ------------------------------------------------------------------------------
    def elaborate(self, platform):
        cfg = self._cfg
        m = Module()
        n = self._lanes
        m.submodules.cordic = cordic = Cordic(cfg.cordic, arch=self._arch,
                                              modes=cfg.cordic_modes)
        m.submodules.isqrt = isqrt = Isqrt(cfg.isqrt, arch=self._arch)
        lane_bits = max(1, (n - 1).bit_length())
        op_bits = (CORDIC_OPS_PER_LEG - 1).bit_length()
        m.submodules.cordic_tags = ctags = fifo.SyncFIFO(width=lane_bits + op_bits,
                                                         depth=n * CORDIC_OPS_PER_LEG)
        # Depth 2 at least: a one-entry FIFO has a zero-width address, which Verilog cannot
        # declare (Yosys writes [-1:0]).
        m.submodules.isqrt_tags = stags = fifo.SyncFIFO(width=lane_bits, depth=max(2, n))
        lanes = [_Lane(cfg, k) for k in range(n)]
        din = cfg.cordic.data_in

        def one_hot(index):
            return Const(1, CORDIC_OPS_PER_LEG) << index

        in_ptr = Signal(range(max(n, 2)), name="in_ptr")
        out_ptr = Signal(range(max(n, 2)), name="out_ptr")

        # Dispatcher: the next leg goes to lane in_ptr once it is free.
        m.d.comb += self.i.ready.eq(~_pick(in_ptr, [lane.busy for lane in lanes]))
        with m.If(self.i.valid & self.i.ready):
            m.d.sync += in_ptr.eq(Mux(in_ptr == n - 1, 0, in_ptr + 1))
            for k, lane in enumerate(lanes):
                with m.If(in_ptr == k):
                    m.d.sync += [lane.leg.eq(self.i.payload), lane.busy.eq(1),
                                 lane.half.eq(_beyond_quarter(self.i.payload)),
                                 lane.setup.eq(0), lane.issued.eq(0), lane.done.eq(0),
                                 lane.angled.eq(0),
                                 lane.sq_issued.eq(0), lane.sq_done.eq(0)]

        for lane in lanes:
            self._setup(m, lane)
            self._request(m, lane)
            self._finish(m, lane)

        # CORDIC arbiter: lowest-numbered requesting lane, into a request register (so the
        # choice among lanes and operations and the CORDIC's pre-rotation are in separate
        # clocks).  The register loads whenever it is empty or being taken; the lane marks
        # the operation issued as it loads.
        reqs = [lane.req for lane in lanes]
        creq = Signal(cordic.i.payload.shape(), name="creq")
        creq_valid = Signal(name="creq_valid")
        creq_tag = Signal(len(ctags.w_data), name="creq_tag")
        load = Signal(name="creq_load")
        m.d.comb += [
            load.eq(~creq_valid | cordic.i.ready),
            cordic.i.valid.eq(creq_valid),
            cordic.i.payload.eq(creq),
            ctags.w_data.eq(creq_tag),
            ctags.w_en.eq(cordic.i.valid & cordic.i.ready),
        ]
        granted = Signal(range(max(n, 2)), name="cordic_grant")
        m.d.comb += granted.eq(_first(reqs, list(range(n))))
        with m.If(load):
            m.d.sync += [
                creq_valid.eq(_any(reqs)),
                creq.mode.eq(_first(reqs, [lane.req_mode for lane in lanes])),
                creq.x.eq(_first(reqs, [lane.req_x for lane in lanes])),
                creq.y.eq(_first(reqs, [lane.req_y for lane in lanes])),
                creq.z.eq(_first(reqs, [lane.req_z for lane in lanes])),
                creq_tag.eq(_first(reqs, [k | (lane.req_op << lane_bits)
                                          for k, lane in enumerate(lanes)])),
            ]
            with m.If(_any(reqs)):
                for k, lane in enumerate(lanes):
                    with m.If(granted == k):
                        m.d.sync += lane.issued.eq(lane.issued | one_hot(lane.req_op))

        # CORDIC results, routed by the tag at the FIFO head.
        m.d.comb += [cordic.o.ready.eq(1), ctags.r_en.eq(cordic.o.valid)]
        tag_lane = ctags.r_data[:lane_bits]
        tag_op = ctags.r_data[lane_bits:]
        res = cordic.o.payload
        with m.If(cordic.o.valid):
            for k, lane in enumerate(lanes):
                with m.If(tag_lane == k if n > 1 else 1):
                    m.d.sync += lane.done.eq(lane.done | one_hot(tag_op))
                    with m.If(tag_op == OP_ROTATE):
                        m.d.sync += [lane.lxp.eq(saturate(res.x, din)),
                                     lane.lyp.eq(saturate(res.y, din))]
                    with m.Elif(tag_op == OP_ROLL):
                        m.d.sync += [lane.lzp.eq(saturate(res.x, din)), lane.roll.eq(res.z)]
                    with m.Elif(tag_op == OP_GAMMA):
                        m.d.sync += lane.gamma.eq(res.z)
                    with m.Elif(tag_op == OP_ALPHA):
                        m.d.sync += lane.alpha.eq(res.z)
                    with m.Else():
                        m.d.sync += lane.beta.eq(res.z)

        # Square-root arbiter and results.
        sq_reqs = [lane.sq_req for lane in lanes]
        m.d.comb += [
            isqrt.i.valid.eq(_any(sq_reqs)),
            isqrt.i.payload.x.eq(_first(sq_reqs, [lane.prod[:cfg.isqrt.width]
                                                  for lane in lanes])),
            stags.w_data.eq(_first(sq_reqs, list(range(n)))),
            stags.w_en.eq(isqrt.i.valid & isqrt.i.ready),
            isqrt.o.ready.eq(1),
            stags.r_en.eq(isqrt.o.valid),
        ]
        with m.If(isqrt.i.valid & isqrt.i.ready):
            for k, lane in enumerate(lanes):
                with m.If(stags.w_data == k if n > 1 else 1):
                    m.d.sync += lane.sq_issued.eq(1)
        s_scaled = saturate(round_shift(isqrt.o.payload.r, cfg.sq_frac - cfg.nq), din)
        with m.If(isqrt.o.valid):
            for k, lane in enumerate(lanes):
                with m.If(stags.r_data == k if n > 1 else 1):
                    m.d.sync += [lane.s.eq(s_scaled), lane.sq_done.eq(1)]

        # Collector: results in input order.
        m.d.comb += [self.o.valid.eq(_pick(out_ptr, [lane.full for lane in lanes])),
                     self.o.payload.eq(_pick(out_ptr, [lane.result.as_value()
                                                       for lane in lanes]))]
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += out_ptr.eq(Mux(out_ptr == n - 1, 0, out_ptr + 1))
            for k, lane in enumerate(lanes):
                with m.If(out_ptr == k):
                    m.d.sync += [lane.full.eq(0), lane.busy.eq(0)]
        return m


def default_core() -> LegIK:
    """The default configuration (pipelined engines, two lanes), as ``gaitcore verilog``
    emits it."""
    return LegIK(DEFAULT_IK, arch="pipelined")


def iterative_core() -> LegIK:
    """The small configuration: iterative engines, one leg at a time."""
    return LegIK(DEFAULT_IK, arch="iterative")
