"""The six-phase oscillator gait generator as hardware.

Its arithmetic is specified step by step in :mod:`gaitcore.golden.gait_bittrue`, and the
phase plan (what every coordinate does in every phase) is the very function the float and
bit-true models use, :func:`gaitcore.golden.gait.phase_plan`, evaluated here on Amaranth
values: the three cannot disagree on the reading of Table 3.

Datapath: one tick runs the sequencer (one cycle), at a phase start the plan sets ``A``,
``B`` of all eleven coordinates at once (one cycle), then the eleven coordinates are
evaluated one after the other, one a clock, through an eight-stage pipeline: one quarter-wave
sine table with linear interpolation and one multiply-add.  The sample is then offered on the
output stream and held until taken.
"""

from __future__ import annotations

from amaranth.hdl import Array, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from gaitcore.golden.gait import PHASES, Basis, Coord, Kind, StrideValues, phase_plan
from gaitcore.golden.gait_bittrue import (
    COEF, DEFAULT_OSC, DIV_BITS, EVAL_SHIFT, K3_CODE, K7_CODE, PHASE, PHASE_BITS, PHI, POS,
    QUARTER_TURN, SHAPE, STRIDE_BITS, TICK_BITS, YAW, YAW_SHIFT, OscConfig,
    ParamCodes)

from .fixed import round_shift, saturate, shape

__all__ = ["Oscillator", "PARAM_LAYOUT", "SAMPLE_LAYOUT", "MODE_CODES", "SWING_CODES",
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

# Pipeline stages of the evaluation (angle, table, slope product, interpolate, select the
# coordinate's coefficients, product, add and saturate, and the angle register): each
# multiplier has a clock of its own, so no path runs through a multiplier and an adder
# (39.6 MHz when it did).
_STAGES = 8


def cfg_payload(codes: ParamCodes, tick_div: int = 0) -> dict:
    """The ``cfg`` stream payload for a register image (``tick_div`` 0: external ticks)."""
    if not 0 <= tick_div < (1 << DIV_BITS):
        raise ValueError(f"tick_div must be in [0, {(1 << DIV_BITS) - 1}] clock cycles, "
                         f"got {tick_div!r}")
    return {**codes._asdict(), "tick_div": int(tick_div)}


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
    stop : In(1)
        Pulse: finish the current gait cycle, then walk the end mode.
    tick : In(1)
        Control tick pulse, used when ``tick_div`` is 0; otherwise an internal divider
        makes one tick every ``tick_div`` clock cycles.
    phi, stride, lift : In
        Turning direction (``gait_phi``, deg), stride S^G and lift H^G (``gait_pos``, m),
        sampled at each stride boundary.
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
    latency : None
        Variable (see :attr:`max_cycles_per_sample`).
    max_cycles_per_sample : int
        Clock cycles from taking a tick to the sample becoming valid, at most.
    """

    def __init__(self, config: OscConfig = DEFAULT_OSC):
        if not isinstance(config, OscConfig):
            raise TypeError(f"config must be an OscConfig, got {type(config).__name__}")
        self._cfg = config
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
    def latency(self):
        return None

    @property
    def max_cycles_per_sample(self) -> int:
        # sequencer, plan, one coordinate a clock, pipeline drain
        return 2 + len(Coord) + _STAGES - 1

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
                       "meaning": "stride S^G, latched at stride boundaries"},
            "lift": {"format": POS, "unit": "m",
                     "meaning": "lift H^G, latched at stride boundaries"},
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

    # --- pieces ----------------------------------------------------------------------------
    def _sine(self, m, angle, issue, kidx):
        """Interpolated sine of ``angle`` in a four-stage pipeline (see the model).

        ``issue`` marks a valid angle for coordinate ``kidx``; returns the registered sine
        with its valid bit and coordinate index, four clocks later.
        """
        cfg = self._cfg
        fb = cfg.frac_bits
        n = 1 << cfg.table_bits
        quadrant = angle[PHASE_BITS - 2:PHASE_BITS]
        r = angle[:PHASE_BITS - 2]
        rr = Signal(PHASE_BITS - 1, name="sine_r")
        m.d.comb += rr.eq(Mux(quadrant[0], QUARTER_TURN - r, r))
        idx = Signal(cfg.table_bits + 1, name="sine_idx")
        m.d.comb += idx.eq(rr >> fb)
        i_sat = Mux(idx == n, n - 1, idx)[:cfg.table_bits]
        # The table as a ROM with two synchronous read ports (entries i and i + 1): block
        # or distributed RAM in synthesis, and no combinational decode of constants that
        # a Verilog simulator could leave undefined at time 0.
        m.submodules.sine_rom = rom = Memory(shape=shape(SHAPE), depth=n + 1,
                                             init=list(cfg.table))
        rd0 = rom.read_port(domain="sync")
        rd1 = rom.read_port(domain="sync")
        m.d.comb += [rd0.addr.eq(i_sat), rd1.addr.eq(i_sat + 1)]

        # Stage 1: table entries read, interpolation fraction, sign.
        v1, k1 = Signal(name="v1"), Signal.like(kidx, name="k1")
        f_r = Signal(fb + 1, name="sine_f")
        neg_r = Signal(name="sine_neg")
        m.d.sync += [v1.eq(issue), k1.eq(kidx), f_r.eq(rr - (i_sat << fb)),
                     neg_r.eq(quadrant[1])]
        # Stage 2: first entry and slope.
        v2, k2 = Signal(name="v2"), Signal.like(kidx, name="k2")
        t0_r = Signal(shape(SHAPE), name="sine_t0")
        d_r = Signal(signed(SHAPE.width + 1), name="sine_d")
        f2, neg2 = Signal.like(f_r, name="sine_f2"), Signal(name="sine_neg2")
        m.d.sync += [v2.eq(v1), k2.eq(k1), t0_r.eq(rd0.data), d_r.eq(rd1.data - rd0.data),
                     f2.eq(f_r), neg2.eq(neg_r)]
        # Stage 3: slope times fraction.
        v3, k3 = Signal(name="v3"), Signal.like(kidx, name="k3")
        prod = d_r * f2
        p_r = Signal(prod.shape(), name="sine_p")
        t0_3, neg3 = Signal.like(t0_r, name="sine_t0_3"), Signal(name="sine_neg3")
        m.d.sync += [v3.eq(v2), k3.eq(k2), p_r.eq(prod), t0_3.eq(t0_r), neg3.eq(neg2)]
        # Stage 4: interpolation.
        v4, k4 = Signal(name="v4"), Signal.like(kidx, name="k4")
        s_r = Signal(shape(SHAPE), name="sine_s")
        interp = t0_3 + round_shift(p_r, fb)
        m.d.sync += [v4.eq(v3), k4.eq(k3), s_r.eq(Mux(neg3, -interp, interp))]
        return s_r, v4, k4

    # --- the core ------------------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        cfg = self._cfg
        ncoord = len(Coord)

        prm = Signal(PARAM_LAYOUT, name="prm")
        loaded = Signal(name="loaded")

        # Sequencer state.
        phase = Signal(3, name="phase")
        index = Signal(TICK_BITS, name="index")
        stride_cnt = Signal(STRIDE_BITS, name="stride_cnt")
        started = Signal(name="started")
        stop_req = Signal(name="stop_req")
        new_phase = Signal(name="new_phase")
        new_stride = Signal(name="new_stride")
        acc = Signal(shape(PHASE), name="acc")

        # Commands latched at a stride boundary.
        phi_l = Signal(shape(PHI), name="phi_l")
        # The 3:7 split of |phi| is latched with phi: out of PLAN's clock, which already
        # derives and saturates every coordinate's A and B.
        yaw3 = Signal(shape(YAW), name="yaw3")
        yaw7 = Signal(shape(YAW), name="yaw7")
        mag = Signal(PHI.width, name="phi_mag")
        yaw3_in = Signal(shape(YAW), name="yaw3_in")
        yaw7_in = Signal(shape(YAW), name="yaw7_in")
        m.d.comb += [mag.eq(Mux(self.phi < 0, -self.phi, self.phi)),
                     yaw3_in.eq(round_shift(mag * K3_CODE, YAW_SHIFT)),
                     yaw7_in.eq(round_shift(mag * K7_CODE, YAW_SHIFT))]
        stride_l = Signal(shape(POS), name="stride_l")
        lift_l = Signal(shape(POS), name="lift_l")
        latched = (phi_l, yaw3, yaw7, stride_l, lift_l)
        inputs = (self.phi, yaw3_in, yaw7_in, self.stride, self.lift)

        # Per coordinate: where it is heading (E), the phase's A, B and shape.
        end = [Signal(shape(POS), name=f"end_{c.name.lower()}") for c in Coord]
        coef_a = [Signal(shape(COEF), name=f"a_{c.name.lower()}") for c in Coord]
        coef_b = [Signal(shape(COEF), name=f"b_{c.name.lower()}") for c in Coord]
        basis = [Signal(3, name=f"basis_{c.name.lower()}") for c in Coord]
        out = [Signal(shape(POS), name=f"out_{c.name.lower()}") for c in Coord]

        # Tick source and the one-deep pending tick.
        div_cnt = Signal(DIV_BITS, name="div_cnt")
        div_tick = Signal(name="div_tick")
        tick_now = Signal(name="tick_now")
        pending = Signal(name="pending")
        take = Signal(name="take")
        with m.If(div_cnt == 0):
            m.d.comb += div_tick.eq(self.busy)
            m.d.sync += div_cnt.eq(prm.tick_div - 1)
        with m.Else():
            m.d.sync += div_cnt.eq(div_cnt - 1)
        m.d.comb += tick_now.eq(Mux(prm.tick_div == 0, self.tick & self.busy, div_tick))
        with m.If(take):
            m.d.sync += pending.eq(pending & tick_now)
        with m.Elif(tick_now):
            m.d.sync += pending.eq(1)
            with m.If(pending):
                m.d.sync += self.overrun.eq(1)

        with m.If(self.busy & self.stop):
            m.d.sync += stop_req.eq(1)

        # Evaluation pipeline: coordinate k enters, five clocks later its sine is ready and
        # three more its value.
        k = Signal(range(ncoord), name="coord")
        issue = Signal(name="issue")

        acc_q = acc >> 2
        acc_h = acc >> 1
        basis_k = Array(basis)[k]
        angle = Signal(PHASE_BITS, name="angle")
        with m.Switch(basis_k):
            with m.Case(Basis.S_QTR):
                m.d.comb += angle.eq(acc_q)
            with m.Case(Basis.C_QTR):
                m.d.comb += angle.eq(acc_q + QUARTER_TURN)
            with m.Case(Basis.S_HALF):
                m.d.comb += angle.eq(acc_h)
            with m.Case(Basis.C_HALF):
                m.d.comb += angle.eq(acc_h + QUARTER_TURN)
            with m.Default():
                m.d.comb += angle.eq(acc)
        # The angle in a clock of its own: the basis choice and its adder would otherwise run
        # into the table's folding and fraction adders.
        angle_r = Signal(PHASE_BITS, name="angle_r")
        issue_r, k_r = Signal(name="issue_r"), Signal.like(k, name="k_r")
        m.d.sync += [angle_r.eq(angle), issue_r.eq(issue), k_r.eq(k)]
        s_r, s_valid, s_k = self._sine(m, angle_r, issue_r, k_r)
        # The coordinate's A and B, picked out of eleven, in a clock of their own.
        a_r = Signal.like(coef_a[0], name="eval_a")
        b_r = Signal.like(coef_b[0], name="eval_b")
        s5 = Signal.like(s_r, name="eval_s")
        v5, k5 = Signal(name="v5"), Signal.like(k, name="k5")
        m.d.sync += [a_r.eq(Array(coef_a)[s_k]), b_r.eq(Array(coef_b)[s_k]), s5.eq(s_r),
                     v5.eq(s_valid), k5.eq(s_k)]
        prod = b_r * s5
        p_r = Signal(prod.shape(), name="eval_p")
        a6 = Signal.like(a_r, name="eval_a6")
        v6, k6 = Signal(name="v6"), Signal.like(k, name="k6")
        m.d.sync += [p_r.eq(prod), a6.eq(a_r), v6.eq(v5), k6.eq(k5)]
        value = saturate(_widened(m, round_shift((a6 << SHAPE.frac_bits) + p_r, EVAL_SHIFT),
                                  POS, "v"), POS)
        with m.If(v6):
            with m.Switch(k6):
                for c in Coord:
                    with m.Case(c):
                        m.d.sync += out[c].eq(value)

        half_phase = Signal(name="half_phase")
        m.d.comb += half_phase.eq((phase == 1) | (phase == 2) | (phase == 5) | (phase == 6))
        ticks_cur = Mux(half_phase, prm.ticks_half, prm.ticks_half << 1)

        # Output payload, held in registers until taken.
        for c, (part, axis) in zip(Coord, _COORD_FIELDS):
            m.d.comb += getattr(getattr(self.o.payload, part), axis).eq(out[c])
        mode = Signal(2, name="mode")
        swing = Signal(2, name="swing")
        with m.Switch(phase):
            for ph, info in PHASES.items():
                with m.Case(ph):
                    m.d.comb += [mode.eq(MODE_CODES[info.mode]),
                                 swing.eq(SWING_CODES[info.swing])]
        last = Signal(name="last")
        m.d.comb += last.eq((phase == 6) & (index == prm.ticks_half - 1))
        m.d.comb += [self.o.payload.phase.eq(phase), self.o.payload.mode.eq(mode),
                     self.o.payload.swing.eq(swing), self.o.payload.stride.eq(stride_cnt),
                     self.o.payload.boundary.eq(new_stride), self.o.payload.last.eq(last)]

        # busy is high exactly outside IDLE; a plain expression of a register (rather than
        # a decode of the FSM state) is defined from time 0 in every Verilog simulator.
        m.d.comb += self.cfg.ready.eq(~self.busy)

        with m.FSM(name="osc"):
            with m.State("IDLE"):
                with m.If(self.cfg.valid):
                    m.d.sync += [prm.eq(self.cfg.payload), loaded.eq(1)]
                with m.If(self.start & loaded):
                    m.d.sync += [self.busy.eq(1), started.eq(0), stop_req.eq(0),
                                 self.overrun.eq(0), pending.eq(0), div_cnt.eq(0)]
                    m.d.sync += [e.eq(0) for e in end]
                    m.d.sync += [end[Coord.LY].eq(prm.hip_y), end[Coord.RY].eq(-prm.hip_y),
                                 end[Coord.LZ].eq(-prm.height), end[Coord.RZ].eq(-prm.height)]
                    m.next = "WAIT"

            with m.State("WAIT"):
                m.d.comb += take.eq(pending | tick_now)
                with m.If(take):
                    m.next = "SEQ"

            with m.State("SEQ"):
                with m.If(~started):
                    m.d.sync += [started.eq(1), phase.eq(1), index.eq(0), stride_cnt.eq(0),
                                 new_phase.eq(1), new_stride.eq(1), acc.eq(0)]
                    m.d.sync += [r.eq(v) for r, v in zip(latched, inputs)]
                    m.next = "PLAN"
                with m.Elif(index + 1 < ticks_cur):
                    m.d.sync += [index.eq(index + 1), new_phase.eq(0), new_stride.eq(0),
                                 acc.eq(acc + Mux(half_phase, prm.inc_half, prm.inc_gait))]
                    m.next = "EVAL"
                with m.Else():
                    m.d.sync += [index.eq(0), new_phase.eq(1), acc.eq(0)]
                    nxt = Signal(3, name="next_phase")
                    with m.Switch(phase):
                        with m.Case(1):
                            m.d.comb += nxt.eq(2)
                        with m.Case(2, 4):
                            m.d.comb += nxt.eq(Mux(stop_req, 5, 3))
                        with m.Case(3):
                            m.d.comb += nxt.eq(4)
                        with m.Default():
                            m.d.comb += nxt.eq(6)
                    m.d.sync += phase.eq(nxt)
                    with m.If((nxt == 3) | (nxt == 5)):
                        m.d.sync += [new_stride.eq(1), stride_cnt.eq(stride_cnt + 1)]
                        m.d.sync += [r.eq(v) for r, v in zip(latched, inputs)]
                    with m.Else():
                        m.d.sync += new_stride.eq(0)
                    m.next = "PLAN"

            with m.State("PLAN"):
                self._plan(m, phase, prm, phi_l, yaw3, yaw7, stride_l, lift_l, end, coef_a,
                           coef_b, basis)
                m.next = "EVAL"

            with m.State("EVAL"):
                m.d.comb += issue.eq(1)
                with m.If(k == ncoord - 1):
                    m.d.sync += k.eq(0)
                    m.next = "DRAIN"
                with m.Else():
                    m.d.sync += k.eq(k + 1)

            with m.State("DRAIN"):
                with m.If(v6 & (k6 == ncoord - 1)):
                    m.next = "OUT"

            with m.State("OUT"):
                m.d.comb += self.o.valid.eq(1)
                with m.If(self.o.ready):
                    with m.If(last):
                        m.d.sync += self.busy.eq(0)
                        m.next = "IDLE"
                    with m.Else():
                        m.next = "WAIT"
        return m

    def _plan(self, m, phase, prm, phi_l, yaw3, yaw7, stride_l, lift_l, end, coef_a, coef_b,
              basis):
        """Set A, B, shape and the end value of every coordinate for the new phase."""
        quarter = Signal(shape(POS), name="quarter")
        m.d.comb += quarter.eq(round_shift(stride_l, 2))

        def values(sign):
            return StrideValues(quarter=quarter, lift_start=prm.lift_start, lift_gait=lift_l,
                                lift_end=prm.lift_end, sway_x=prm.sway_x,
                                sway_y=prm.sway_y, bob_z=prm.bob_z, yaw3=yaw3, yaw7=yaw7,
                                phi_sign=sign)

        def apply(plan):
            for c, (kind, shape_, operand) in enumerate(plan):
                v0 = end[c]
                if kind == Kind.WAVE:
                    a, b = v0 * 2, operand * 2
                elif kind == Kind.RISE:
                    a, b = v0 * 2, (operand - v0) * 2
                elif kind == Kind.FALL:
                    a, b = operand * 2, (v0 - operand) * 2
                else:
                    a, b = v0 + operand, v0 - operand
                m.d.sync += [coef_a[c].eq(saturate(_widened(m, a, COEF, f"a{c}"), COEF)),
                             coef_b[c].eq(saturate(_widened(m, b, COEF, f"b{c}"), COEF)),
                             basis[c].eq(int(shape_))]
                if kind != Kind.WAVE:
                    m.d.sync += end[c].eq(operand)

        with m.Switch(phase):
            for ph in PHASES:
                with m.Case(ph):
                    if ph in (3, 4):
                        with m.If(phi_l > 0):
                            apply(phase_plan(ph, values(1)))
                        with m.Elif(phi_l < 0):
                            apply(phase_plan(ph, values(-1)))
                        with m.Else():
                            apply(phase_plan(ph, values(0)))
                    else:
                        apply(phase_plan(ph, values(0)))


def _widened(m, value, fmt, name):
    """``value`` sign-extended to at least ``fmt.width + 1`` bits.

    :func:`gaitcore.hdl.fixed.saturate` slices ``value[:fmt.width]``; a value narrower
    than the format would come back zero-extended, so it is widened first.
    """
    w = Signal(signed(max(len(value), fmt.width) + 1), name=f"wide_{name}")
    m.d.comb += w.eq(value)
    return w


def default_core() -> Oscillator:
    """The oscillator in its default configuration (for ``gaitcore verilog``)."""
    return Oscillator(DEFAULT_OSC)
