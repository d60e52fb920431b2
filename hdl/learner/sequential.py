"""The sequential learner: one state machine, one value at a time, a quarter of the area.

An experience is: a scan of ``Q(s, a)`` and row ``s'`` (max, greedy action, ``Q(s', a')``),
``rs(gamma * b)``, ``delta``, ``ad = rs(alpha * delta)``; for the trace algorithms
``gl = rs(gamma * lambda)`` and a walk over the old trace list, each kept entry's
``Q += rs(ad * e)`` and ``e <- rs(gl * e)`` written to its new place in the other half of
the list memory; last the visited pair, with ``e = 1`` for Q-learning and SARSA
(``rs(ad * 2**16) = ad``, so one path serves all four).  Every product goes through one
:class:`ShiftAddMultiplier`; :func:`cycles_per_update` counts the clocks.
"""

from __future__ import annotations

from types import SimpleNamespace

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, memory, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden import lfsr as golden_lfsr
from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.learner import (PARAM_FMT, Q_FMT, REWARD_FMT, TD_ERROR_FMT, TIMER_FMT,
                                     TRACE_FMT, Algorithm, Kind, tie_order)

from ..fixed import shape
from .common import (ERR_STATE, FRAC, ArchBuild, EpisodeTimer, Registers, RewardDivider,
                     epsilon_draw, index_check, is_terminal, lfsr_step, load_reward,
                     saturate_fast, trace_visit)

#: Clocks of one product on the multiplier (one step per multiplier bit, then the result
#: is read).
MUL_STEPS = TRACE_FMT.width


def cycles_per_update(algorithm: Algorithm, n_traces: int = 0, n_actions: int = 9) -> int:
    """Sustained clocks per experience (``n_traces``: list length after the visit).

    Every product is ``MUL_STEPS + 1`` clocks on the one multiplier: a row scan of
    ``n_actions + 3`` clocks, then the gamma and alpha products, and for the trace
    algorithms the gamma * lambda product, ``n - 1`` list entries of two products each, one
    slot skipped (the visited pair's old place, the evicted entry or an empty slot) and the
    visited pair itself.
    """
    mul = MUL_STEPS + 1
    one_step = 1 + (n_actions + 3) + 1 + 2 * mul + 1 + 1 + mul + 2
    if not Algorithm(algorithm).uses_traces:
        return one_step
    entry = 3 + 1 + mul + 2 + mul
    return one_step + mul + (n_traces - 1) * entry + 3 + mul


class ShiftAddMultiplier(wiring.Component):
    """``rs(a * b, 16)`` (round half up), ``a`` signed, ``b`` unsigned, one bit a clock.

    Right-shifting form: each step adds ``a`` (``b``'s low bit set) to the high half and
    shifts one product bit into the low half.  Rounding half up is a carry into the step
    that makes product bit 15; a carry is the low bit of an operand one bit wider.

    Members
    -------
    start : In(1)
        Take ``a`` and ``b`` (at any time; a product in progress is dropped).
    a : In(TD_ERROR_FMT)
    b : In(MUL_STEPS)
    done : Out(1)
        ``product`` is the result of the last start (:attr:`latency` clocks after it).
    product : Out(signed)
    """

    def __init__(self):
        super().__init__({
            "start": In(1),
            "a": In(shape(TD_ERROR_FMT)),
            "b": In(MUL_STEPS),
            "done": Out(1),
            "product": Out(signed(TD_ERROR_FMT.width + 1 + MUL_STEPS - FRAC)),
        })

    @property
    def latency(self) -> int:
        """Clocks from ``start`` to ``done``."""
        return MUL_STEPS

    def elaborate(self, platform):
        m = Module()
        mul_a = Signal(shape(TD_ERROR_FMT))
        mul_h = Signal(signed(TD_ERROR_FMT.width + 1))
        mul_l = Signal(MUL_STEPS)
        mul_cnt = Signal(range(MUL_STEPS + 1))
        addend = Signal(signed(TD_ERROR_FMT.width + 1))
        step_sum = Signal(signed(TD_ERROR_FMT.width + 3))
        rnd = Signal()
        m.d.comb += [
            self.done.eq(mul_cnt == 0),
            self.product.eq(Cat(mul_l[FRAC:], mul_h)),
            addend.eq(Mux(mul_l[0], mul_a, 0)),
            rnd.eq(mul_cnt == MUL_STEPS - FRAC + 1),
            step_sum.eq(Cat(rnd, mul_h).as_signed() + Cat(Const(1, 1), addend).as_signed()),
        ]
        with m.If(self.start):
            m.d.sync += [mul_a.eq(self.a), mul_l.eq(self.b), mul_h.eq(0),
                         mul_cnt.eq(MUL_STEPS)]
        with m.Elif(~self.done):
            m.d.sync += [mul_h.eq(step_sum[2:]), mul_l.eq(Cat(mul_l[1:], step_sum[1])),
                         mul_cnt.eq(mul_cnt - 1)]
        return m


def build(learner) -> Module:
    """The sequential datapath and control behind ``learner``'s ports."""
    return _Build(learner).m


class _Build(ArchBuild):
    """One elaboration: the stages, each a method, over shared signals (``self``)."""

    def __init__(self, learner):
        self.io = io = learner
        self.cfg = cfg = learner.config
        self.m = m = Module()
        # With more than one table (learner.tables), the one in service: every table word,
        # trace-list entry, LFSR and list length of a table is selected by it.
        self.nt = nt = learner.tables
        self.cur_t = Signal(range(nt), name="cur_table")
        self.regs = regs = Registers(learner.params, nt, self.cur_t, learner.seeds)
        m.submodules.timer = self.timer = EpisodeTimer()
        m.submodules.divider = self.divider = RewardDivider(cfg)
        m.submodules.mul = self.mul = ShiftAddMultiplier()
        self.n_trs = [Signal(range(cfg.max_traces + 1), name="n_tr" if nt == 1 else f"n_tr{t}")
                      for t in range(nt)]
        self.n_tr = self.per_table(self.n_trs)
        m.d.comb += [io.error.eq(regs.error), io.timer.eq(self.timer.count),
                     io.n_traces.eq(self.n_tr),
                     self.timer.tick.eq(io.tick), self.timer.restart.eq(io.restart)]
        self.memories()
        self.request_registers()
        self.row_scan()
        self.update_datapath()
        self.trace_walk_datapath()
        self.control()

    def per_table(self, signals):
        """The one signal of the table in service."""
        return signals[0] if self.nt == 1 else Array(signals)[self.cur_t]

    def at(self, addr):
        """A memory address in the table in service (its index in the top bits)."""
        return addr if self.nt == 1 else Cat(addr, self.cur_t)

    def t_ok(self, t):
        """``t`` is a table of the core (always, with one)."""
        return Const(1) if self.nt == 1 else t < self.nt

    def row_ok(self, payload):
        """A request's state (and table) are in range."""
        ok = self.s_ok(payload.s)
        return ok if self.nt == 1 else ok & self.t_ok(payload.table)

    def take_table(self, payload):
        """The request now taken names the table in service (table 0 for one out of range,
        so that no address leaves the memories)."""
        if self.nt > 1:
            t = payload.table
            self.m.d.sync += self.cur_t.eq(Mux(self.t_ok(t), t, 0))

    def memories(self):
        m, cfg = self.m, self.cfg
        sb, ab, qs = cfg.state_bits, cfg.action_bits, shape(Q_FMT)
        # Q(s, a) at word Cat(a, s): no adder in any address, and for 9 actions the unused
        # 7 words of 16 still fit the same two block RAMs as 540 packed words would.
        # Two memories side by side, 18 bits and the rest: each is one 1024 x 18 (2048 x 9)
        # block for the default table, where one 24-bit memory of 960 words became two
        # 512 x 36 blocks and a multiplexer after their slow clock-to-out.
        depth = cfg.n_states << ab
        if self.nt > 1:
            depth = (self.nt - 1 << sb + ab) + depth
        m.submodules.table_lo = table_lo = memory.Memory(shape=18, depth=depth, init=[])
        m.submodules.table_hi = table_hi = memory.Memory(shape=Q_FMT.width - 18, depth=depth,
                                                         init=[])
        # Separate signals, not one struct: Yosys writes a struct assigned in parts as a
        # `reg` with a bare `always @*` per part, which Icarus never runs while its inputs
        # keep their initial values (the first write to word 0 went to address X).
        aw = sb + ab + (ceil_log2(self.nt) if self.nt > 1 else 0)
        self.wr = wr = SimpleNamespace(en=Signal(), addr=Signal(aw), data=Signal(qs))
        self.rd = rd = SimpleNamespace(addr=Signal(aw), data=Signal(qs))
        for mem, bits in ((table_lo, slice(0, 18)), (table_hi, slice(18, Q_FMT.width))):
            w, r = mem.write_port(), mem.read_port()
            m.d.comb += [w.en.eq(wr.en), w.addr.eq(wr.addr), w.data.eq(wr.data[bits]),
                         r.addr.eq(rd.addr), rd.data[bits].eq(r.data)]
        # The trace list in two halves (Cat(index, half)): a walk reads one and writes the
        # other, so moving the visited pair to the front needs no shifting in place.
        self.kb = kb = max(1, ceil_log2(cfg.max_traces))
        entry = data.StructLayout({"s": unsigned(sb), "a": unsigned(ab),
                                   "e": shape(TRACE_FMT)})
        # Several tables' lists (192 words for six) would go to a block RAM, whose slow
        # clock-to-out ends in the walk's match test and the state machine (95 MHz):
        # distributed RAM, as one table's 32 words are, ends in the read port's register.
        attrs = {"ram_style": "distributed"} if self.nt > 1 else None
        m.submodules.traces = traces = memory.Memory(shape=entry, depth=self.nt * (2 << kb),
                                                     init=[], attrs=attrs)
        self.twr = traces.write_port()
        self.trd = traces.read_port()

    def request_registers(self):
        """The experience, the action or dump request in service."""
        sb, ab = self.cfg.state_bits, self.cfg.action_bits
        # The divider works on t_acc, which follows the timer while idle and holds the
        # accepted experience's value after: a register, not a state-selected multiplexer,
        # in front of the divider's restart test.
        self.t_acc = Signal(shape(TIMER_FMT))
        self.m.d.comb += self.divider.t.eq(self.t_acc)
        self.f_s, self.f_sn, self.act_s = Signal(sb), Signal(sb), Signal(sb)
        self.f_a, self.f_an = Signal(ab), Signal(ab)
        self.f_r = Signal(shape(REWARD_FMT))
        self.f_term = Signal()
        self.bad_s = Signal()
        self.act_a = Signal(ab)
        self.act_explored = Signal()
        self.leap_k = Signal(range(golden_lfsr.LEAP))
        # The table word in service outside a scan.
        self.cur_s = Signal(sb)
        self.cur_a = Signal(ab)

    def row_scan(self):
        """Q(s, a) first, then row ``scan_row`` in tie order: the max, its index,
        Q(s', a') and the dump row.

        Read, register the word, compare: the block RAM's clock-to-out ends in a register.
        """
        m, na, ab, qs = self.m, self.cfg.n_actions, self.cfg.action_bits, shape(Q_FMT)
        order = Array(Const(v, ab) for v in (0, *tie_order(na)))
        scan_on = Signal()
        scan_k = Signal(range(na + 1))
        scan_row = Signal(self.cfg.state_bits)
        d1_ok, d2_ok = Signal(), Signal()
        d1_k, d2_k = Signal.like(scan_k), Signal.like(scan_k)
        d1_col, d2_col = Signal(ab), Signal(ab)
        self.q_rd = q_rd = Signal(qs)
        self.best = best = Signal(qs)
        self.best_i = best_i = Signal(ab)
        self.q_sa = Signal(qs)
        self.q_next = Signal(qs)
        rows = Array(Signal(qs, name=f"dump_q{i}") for i in range(na))
        self.scan_last = Signal()
        m.d.comb += [
            self.rd.addr.eq(self.at(Mux(scan_on, Mux(scan_k == 0, Cat(self.f_a, self.f_s),
                                                     Cat(order[scan_k], scan_row)),
                                        Cat(self.cur_a, self.cur_s)))),
            self.scan_last.eq(d2_ok & (d2_k == na)),
        ]
        m.d.sync += [d1_ok.eq(scan_on), d1_k.eq(scan_k), d1_col.eq(order[scan_k]),
                     d2_ok.eq(d1_ok), d2_k.eq(d1_k), d2_col.eq(d1_col), q_rd.eq(self.rd.data)]
        # Datapath registers load under one enable each, outside the state machine, so
        # that Yosys sees a clock enable and one data input, not a multiplexer per state.
        self.scan_go = Signal()
        self.scan_row_in = Signal(self.cfg.state_bits)
        with m.If(self.scan_go):
            m.d.sync += [scan_on.eq(1), scan_k.eq(0), scan_row.eq(self.scan_row_in),
                         best.eq(Q_FMT.min_int), best_i.eq(tie_order(na)[0])]
        with m.Elif(scan_on):
            m.d.sync += scan_k.eq(scan_k + 1)
            with m.If(scan_k == na):
                m.d.sync += scan_on.eq(0)
        masked = Signal(qs)
        m.d.comb += masked.eq(Mux(self.bad_s, 0, q_rd))
        # q_rd > best as the sign of a difference: a carry chain, where Yosys and ABC made
        # the comparison a LUT tree repeated for every bit of `best`.
        best_diff = Signal(signed(Q_FMT.width + 1))
        m.d.comb += best_diff.eq(best - q_rd)
        with m.If(d2_ok):
            with m.If(d2_k == 0):
                m.d.sync += self.q_sa.eq(q_rd)
            with m.Else():
                with m.If(best_diff[-1]):
                    m.d.sync += [best.eq(q_rd), best_i.eq(d2_col)]
                with m.If(d2_col == self.f_an):
                    m.d.sync += self.q_next.eq(q_rd)
                # Every scan fills the dump row; only a dump shows it (zeros for a bad s).
                for i in range(na):
                    with m.If(d2_col == i):
                        m.d.sync += rows[i].eq(masked)
        m.d.comb += [self.io.dump.payload.q[i].eq(rows[i]) for i in range(na)]

    def start_scan(self, row):
        self.m.d.comb += [self.scan_go.eq(1), self.scan_row_in.eq(row)]

    def multiply(self, a, b):
        """Start a product on the multiplier (this clock's operands)."""
        self.m.d.comb += [self.mul.start.eq(1), self.mul.a.eq(a), self.mul.b.eq(b)]

    def update_datapath(self):
        """The update's registers and the new Q of the entry in service."""
        m, qs = self.m, shape(Q_FMT)
        self.k_td = Signal(signed(REWARD_FMT.width + 1))
        self.greedy_next = Signal()
        self.ad = Signal(shape(TD_ERROR_FMT))
        self.gl = Signal(shape(PARAM_FMT))
        self.cut = Signal()
        self.q_new = Signal(qs)
        # Q + rs(ad * e) is registered before its saturation: the sum's carry chain and the
        # rail test do not fit one clock at 115 MHz.
        self.q_sum = Signal(signed(self.mul.product.shape().width + 1))
        self.q_new_load = Signal()
        self.q_new_zero = Signal()
        with m.If(self.q_new_zero):
            m.d.sync += self.q_new.eq(0)
        with m.Elif(self.q_new_load):
            m.d.sync += self.q_new.eq(saturate_fast(m, self.q_sum, Q_FMT, "q_new_c"))

    def trace_walk_datapath(self):
        """The entry in service (a listed pair, or the visited pair: ``visiting``), the
        walk's place in the old list and the new one, and the visited pair's new trace."""
        m, nk, kb = self.m, self.cfg.max_traces, self.kb
        self.cur_e = Signal(shape(TRACE_FMT))
        self.cur_p = cur_p = Signal(kb)
        self.visiting = Signal()
        self.j = j = Signal(kb)
        self.found = Signal()
        self.skipped = Signal()
        self.e_old = Signal(shape(TRACE_FMT))
        self.last_nz = last_nz = Signal(range(nk + 1))
        self.banks = [Signal(name="bank" if self.nt == 1 else f"bank{t}")
                      for t in range(self.nt)]
        self.bank = bank = self.per_table(self.banks)
        self.e_visit = Signal(shape(TRACE_FMT))
        m.d.comb += [
            self.e_visit.eq(trace_visit(self.e_old, self.regs.uses_traces
                                        & self.regs.accumulating)),
            self.trd.addr.eq(self.at(Cat(j, bank))),
            self.wr.addr.eq(self.at(Cat(self.cur_a, self.cur_s))),
            self.wr.data.eq(self.q_new),
            self.twr.addr.eq(self.at(Cat(cur_p, ~bank))),
            self.twr.data.s.eq(self.cur_s), self.twr.data.a.eq(self.cur_a),
            self.twr.data.e.eq(self.mul.product),
        ]
        self.listed = listed = self.trd.data
        self.phantom = Signal()
        self.match = Signal()
        self.evict = Signal()
        # The walk's tests of j against the list length, for TR_GOT (j == n) and TR_NEXT
        # (j + 1 < n, j + 1 == n).  With several tables the length is a multiplexer on the
        # table register (which the host's row commands load too): registered here, one
        # clock ahead (j and the lengths hold from TR_READ to TR_GOT and from TR_GOT or
        # DECAY_WAIT to TR_NEXT), it leaves the carry chain into skipped's and e_old's
        # enables (83 MHz in the controller top).  One table: the register itself, tested live.
        self.at_end = Signal()
        self.next_lt = Signal()
        self.next_eq = Signal()
        tests = [self.at_end.eq(j == self.n_tr), self.next_lt.eq(j + 1 < self.n_tr),
                 self.next_eq.eq(j + 1 == self.n_tr)]
        if self.nt > 1:
            m.d.sync += tests
        else:
            m.d.comb += tests
        m.d.comb += [
            self.phantom.eq(self.at_end),
            self.match.eq(~self.phantom & (listed.s == self.f_s) & (listed.a == self.f_a)),
            self.evict.eq(~self.found & (j == nk - 1)),
        ]
        e_new = self.mul.product[:TRACE_FMT.width]
        self.nz_next = Signal.like(last_nz)
        m.d.comb += self.nz_next.eq(Mux((e_new != 0) & (cur_p + 1 > last_nz), cur_p + 1,
                                        last_nz))

    # --- control ---------------------------------------------------------------------

    def control(self):
        """The state machine, one method per run of states."""
        m, io = self.m, self.io
        with m.If(io.clear):
            m.d.sync += self.regs.clear_pending.eq(1)
        # The answers' payloads are the registers themselves, valid or not (no gating).
        if self.nt > 1:
            m.d.comb += io.dump.payload.table.eq(self.cur_t)
        m.d.comb += [io.dump.payload.s.eq(self.act_s), io.dump.payload.error.eq(self.bad_s),
                     io.action.payload.a.eq(self.act_a),
                     io.action.payload.explored.eq(self.act_explored),
                     io.action.payload.error.eq(self.bad_s)]
        with m.FSM():
            with m.State("IDLE"):
                idle = Signal(name="idle")
                m.d.comb += idle.eq(1)
                self.state_idle()
            self.table_states()
            self.dump_states()
            self.action_states()
            self.update_states()
            self.trace_walk_states()
            self.entry_states()
        self.flush_on_restart()
        m.d.comb += io.busy.eq(~idle | self.regs.clear_pending | self.regs.flush_pending)

    def state_idle(self):
        m, io, regs = self.m, self.io, self.regs
        m.d.sync += self.t_acc.eq(self.timer.count)
        m.d.comb += [
            io.cfg.ready.eq(~regs.clear_pending),
            # A bad row is refused at once; a good one is taken after its last word.
            io.load.ready.eq(~regs.clear_pending & ~io.cfg.valid
                             & ~self.row_ok(io.load.payload)),
            io.dump_req.ready.eq(~regs.clear_pending & ~io.cfg.valid & ~io.load.valid),
            io.exp.ready.eq(~self.higher()),
            io.action_req.ready.eq(~self.higher() & ~io.exp.valid),
        ]
        with m.If(regs.clear_pending):
            m.d.comb += self.q_new_zero.eq(1)
            m.d.sync += [regs.clear_pending.eq(io.clear), self.cur_s.eq(0), self.cur_a.eq(0)]
            if self.nt > 1:
                m.d.sync += self.cur_t.eq(0)
            m.next = "CLEAR"
        with m.Elif(io.cfg.valid):
            regs.write(m, io.cfg.payload)
        with m.Elif(io.load.valid):
            with m.If(self.row_ok(io.load.payload)):
                m.d.sync += [self.cur_s.eq(io.load.payload.s), self.cur_a.eq(0)]
                self.take_table(io.load.payload)
                m.next = "LOAD"
            with m.Else():
                regs.flag(m, ERR_STATE)
        with m.Elif(io.dump_req.valid):
            s, ok = io.dump_req.payload.s, self.row_ok(io.dump_req.payload)
            m.d.sync += [self.act_s.eq(s), self.bad_s.eq(~ok)]
            self.take_table(io.dump_req.payload)
            self.start_scan(Mux(ok, s, 0))
            m.next = "DUMP_SCAN"
        with m.Elif(regs.flush_pending):
            self.flush(*self.n_trs)
        with m.Elif(io.exp.valid):
            self.accept_experience()
        with m.Elif(io.action_req.valid):
            s, ok = io.action_req.payload.s, self.row_ok(io.action_req.payload)
            m.d.sync += [self.act_s.eq(s), self.bad_s.eq(~ok)]
            self.take_table(io.action_req.payload)
            with m.If(ok):
                self.start_scan(s)
                m.d.sync += self.leap_k.eq(0)
                m.next = "ACT_SCAN"
            with m.Else():
                m.d.sync += [self.act_a.eq(0), self.act_explored.eq(0)]
                regs.flag(m, ERR_STATE)
                m.next = "ACT_OUT"

    def accept_experience(self):
        """The offered experience is taken: latched, or refused with an error flag."""
        m, p = self.m, self.io.exp.payload
        good, flags = index_check(self.cfg, p, self.nt)
        with m.If(~good):
            self.regs.flag(m, flags)
        with m.Else():
            term = is_terminal(p)
            m.d.sync += [self.f_s.eq(p.s), self.f_a.eq(p.a), self.f_sn.eq(p.s_next),
                         self.f_an.eq(p.a_next), self.f_term.eq(term), self.bad_s.eq(0),
                         self.visiting.eq(0)]
            load_reward(m, self.f_r, p)
            self.take_table(p)
            with m.If(term):
                m.d.comb += self.timer.start.eq(1)
            with m.If(p.kind == Kind.TARGET):
                m.next = "EXP_WAIT"
            with m.Else():
                self.start_scan(p.s_next)
                m.next = "SCAN"

    def table_states(self):
        """Clear the table word by word; load a row value by value."""
        m, io, na = self.m, self.io, self.cfg.n_actions
        word = self.at(Cat(self.cur_a, self.cur_s))
        last = (self.cfg.n_states << self.cfg.action_bits) - 1
        if self.nt > 1:
            last += self.nt - 1 << self.cfg.state_bits + self.cfg.action_bits
        with m.State("CLEAR"):
            m.d.comb += [self.wr.en.eq(1), self.timer.zero.eq(1)]
            m.d.sync += [word.eq(word + 1), *(n.eq(0) for n in self.n_trs),
                         self.regs.error.eq(0)]
            with m.If(word == last):
                m.next = "IDLE"
        with m.State("LOAD"):
            m.d.comb += [self.wr.en.eq(1), self.wr.data.eq(io.load.payload.q[self.cur_a])]
            m.d.sync += self.cur_a.eq(self.cur_a + 1)
            with m.If(self.cur_a == na - 1):
                m.d.comb += io.load.ready.eq(1)
                m.next = "IDLE"

    def dump_states(self):
        m, io = self.m, self.io
        with m.State("DUMP_SCAN"):
            with m.If(self.scan_last):
                m.next = "DUMP_OUT"
        with m.State("DUMP_OUT"):
            m.d.comb += io.dump.valid.eq(1)
            with m.If(io.dump.ready):
                with m.If(self.bad_s):
                    self.regs.flag(m, ERR_STATE)
                m.next = "IDLE"

    def action_states(self):
        """LEAP single LFSR steps (one per clock) while the row is scanned, then the draw."""
        m, io, lfsr = self.m, self.io, self.regs.lfsr
        with m.State("ACT_SCAN"):
            m.d.sync += [lfsr.eq(lfsr_step(lfsr)), self.leap_k.eq(self.leap_k + 1)]
            with m.If(self.leap_k == golden_lfsr.LEAP - 1):
                m.next = "ACT_DECIDE"
        with m.State("ACT_DECIDE"):
            explore, a_rand = epsilon_draw(lfsr, self.regs.epsilon, self.cfg.n_actions)
            m.d.sync += [self.act_a.eq(Mux(explore, a_rand, self.best_i)),
                         self.act_explored.eq(explore)]
            m.next = "ACT_OUT"
        with m.State("ACT_OUT"):
            m.d.comb += io.action.valid.eq(1)
            with m.If(io.action.ready):
                m.next = "IDLE"

    def update_states(self):
        """Wait for 60/t, scan, then delta = r - Q(s, a) + rs(gamma * b),
        ad = rs(alpha * delta) and, with traces, gl = rs(gamma * lambda)."""
        m, regs, mul = self.m, self.regs, self.mul
        with m.State("EXP_WAIT"):
            with m.If(self.divider.ready):
                m.d.sync += self.f_r.eq(self.divider.code)
                self.start_scan(self.f_sn)
                m.next = "SCAN"
        with m.State("SCAN"):
            with m.If(self.scan_last):
                m.next = "G_START"
        with m.State("G_START"):
            self.multiply(Mux(regs.on_max, self.best, self.q_next), regs.gamma)
            m.d.sync += [self.k_td.eq(self.f_r - self.q_sa),
                         self.greedy_next.eq(self.q_next == self.best)]
            m.next = "G_WAIT"
        with m.State("G_WAIT"):
            with m.If(mul.done):
                self.multiply(self.k_td + Mux(self.f_term, 0, mul.product), regs.alpha)
                m.next = "AD_WAIT"
        with m.State("AD_WAIT"):
            with m.If(mul.done):
                m.d.sync += [self.ad.eq(mul.product), self.j.eq(0), self.found.eq(0),
                             self.skipped.eq(0), self.e_old.eq(0), self.last_nz.eq(0),
                             self.cut.eq(self.f_term | ((regs.algorithm == Algorithm.WATKINS)
                                                        & ~self.greedy_next))]
                with m.If(regs.uses_traces):
                    self.multiply(regs.gamma, regs.lam)
                    m.next = "GL_WAIT"
                with m.Else():
                    m.next = "VISIT"
        with m.State("GL_WAIT"):
            with m.If(mul.done):
                m.d.sync += self.gl.eq(mul.product)
                m.next = "TR_READ"

    def trace_walk_states(self):
        """Over the old list: skip the visited pair's old place, the evicted last entry and
        the empty slot after the list; serve every other entry; the visited pair last."""
        m, listed, j = self.m, self.listed, self.j
        with m.State("TR_READ"):
            m.next = "TR_GOT"
        with m.State("TR_GOT"):
            m.d.sync += [self.cur_s.eq(listed.s), self.cur_a.eq(listed.a),
                         self.cur_e.eq(listed.e), self.cur_p.eq(Mux(self.found, j, j + 1))]
            with m.If(self.match):
                m.d.sync += [self.found.eq(1), self.e_old.eq(listed.e)]
            with m.If(self.match | self.evict):
                m.d.sync += self.skipped.eq(1)
            with m.If(self.phantom | self.match | self.evict):
                m.next = "TR_NEXT"
            with m.Else():
                m.next = "ENTRY"
        with m.State("TR_NEXT"):
            with m.If(self.next_lt | (self.next_eq & ~self.skipped)):
                m.d.sync += j.eq(j + 1)
                m.next = "TR_READ"
            with m.Else():
                m.next = "VISIT"
        with m.State("VISIT"):
            m.d.sync += [self.cur_s.eq(self.f_s), self.cur_a.eq(self.f_a),
                         self.cur_e.eq(self.e_visit), self.cur_p.eq(0), self.visiting.eq(1)]
            m.next = "ENTRY"

    def entry_states(self):
        """One entry: Q += rs(ad * e) (read, product, sum, saturate, write), then with
        traces e <- rs(gl * e) to the new list."""
        m, mul, regs = self.m, self.mul, self.regs
        with m.State("ENTRY"):
            self.multiply(self.ad, self.cur_e)
            m.next = "ENTRY_WAIT"
        with m.State("ENTRY_WAIT"):
            with m.If(mul.done):
                m.d.sync += self.q_sum.eq(self.q_rd + mul.product)
                m.next = "ENTRY_SAT"
        with m.State("ENTRY_SAT"):
            m.d.comb += self.q_new_load.eq(1)
            m.next = "ENTRY_WRITE"
        with m.State("ENTRY_WRITE"):
            m.d.comb += self.wr.en.eq(1)
            with m.If(regs.uses_traces):
                self.multiply(self.gl, self.cur_e)
                m.next = "DECAY_WAIT"
            with m.Else():
                m.next = "IDLE"
        with m.State("DECAY_WAIT"):
            with m.If(mul.done):
                m.d.comb += self.twr.en.eq(1)
                m.d.sync += self.last_nz.eq(self.nz_next)
                with m.If(self.visiting):
                    m.d.sync += [self.n_tr.eq(Mux(self.cut, 0, self.nz_next)),
                                 self.bank.eq(~self.bank)]
                    m.next = "IDLE"
                with m.Else():
                    m.next = "TR_NEXT"
