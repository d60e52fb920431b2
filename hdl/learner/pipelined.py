"""The pipelined learner: a row per table word, an 8-stage update pipeline, for throughput.

Storage: the Q-table is one memory of ``n_states`` words, a word holding a whole row
(``n_actions`` values), so ``max_a' Q(s', a')`` and ``Q(s, a)`` come from two reads in the
same cycle (read port A for ``s``, B for ``s'``).  The trace list is ``max_traces``
registers of ``(s, a, e)`` kept in move-to-front order.

Cycles (clock edges from accepting an experience to accepting the next, inputs always
valid): Q-learning and SARSA 4, through an 8-stage pipeline that holds two updates at
once and forwards the rows they change (:meth:`_Build.pipeline_control`); Q(lambda) and
SARSA(lambda) ``9 + 5 n`` with ``n`` the trace-list length after the visit (the update
runs alone, then 5 clocks per list entry).  A ``TARGET`` experience passes through a wait
state that also waits for the 60/t divider if the timer changed less than
:attr:`~gaitcore.hdl.learner.Learner.divider_cycles` clocks ago; the divider works in the
background, so at a tick rate far below the clock it is always ready.  Action requests
take 5 clocks plus the wait for ``action.ready``, dump requests 3.
"""

from __future__ import annotations

from amaranth.hdl import Array, Module, Mux, Signal, signed
from amaranth.lib import memory

from gaitcore.golden import lfsr as golden_lfsr
from gaitcore.golden.learner import (PARAM_FMT, Q_FMT, REWARD_FMT, TD_ERROR_FMT, TIMER_FMT,
                                     TRACE_FMT, Algorithm, Kind)

from ..fixed import round_shift, shape
from .common import (ERR_STATE, FRAC, ArchBuild, EpisodeTimer, Registers, RewardDivider,
                     csa_sum, epsilon_draw, index_check, is_terminal, lfsr_step, load_reward,
                     row_layout, saturate_fast, split17, tie_flags, tie_pick, trace_visit)


def cycles_per_update(algorithm: Algorithm, n_traces: int = 0) -> int:
    """Sustained clocks per experience: 4 for Q-learning and SARSA, ``9 + 5 n`` with
    traces (``n``: list length after the visit)."""
    return 9 + 5 * n_traces if Algorithm(algorithm).uses_traces else 4


def build(learner) -> Module:
    """The pipelined datapath and control behind ``learner``'s ports."""
    return _Build(learner).m


class _Build(ArchBuild):
    """One elaboration: the stages, each a method, over shared signals (``self``)."""

    def __init__(self, learner):
        self.io = learner
        self.cfg = cfg = learner.config
        self.row = row_layout(cfg)
        self.m = m = Module()
        self.regs = regs = Registers(learner.params, seeds=learner.seeds)
        m.submodules.timer = self.timer = EpisodeTimer()
        m.submodules.divider = self.divider = RewardDivider(cfg)
        m.d.comb += [learner.error.eq(regs.error), learner.timer.eq(self.timer.count),
                     self.timer.tick.eq(learner.tick), self.timer.restart.eq(learner.restart)]
        self.memory()
        self.lfsr_draw()
        self.trace_decay_factor()
        self.pipeline_registers()
        self.front_half()
        self.back_half()
        self.trace_list()
        self.sweep_datapath()
        self.control()

    def memory(self):
        # The read ports are not transparent: every read that can meet a write of the same
        # row in the same clock takes the row from the forwarding registers instead, which
        # keeps the block RAM's 5.8 ns clock-to-out free of bypass logic.
        self.m.submodules.table = table = memory.Memory(shape=self.row,
                                                        depth=self.cfg.n_states, init=[])
        self.wr = table.write_port()
        self.rd_a = table.read_port()
        self.rd_b = table.read_port()

    def lfsr_draw(self):
        """The LFSR leap (LEAP single steps as one XOR network) and what the draw decides.

        They run free, two clocks behind the register: the LFSR changes only in ACT3 and by
        a seed write, both at least 3 clocks before the next ACT3 reads them.
        """
        m, regs = self.m, self.regs
        leap = regs.lfsr
        for k in range(golden_lfsr.LEAP):
            step = Signal(golden_lfsr.LFSR_WIDTH, name=f"lfsr_leap{k}")
            m.d.comb += step.eq(lfsr_step(leap))
            leap = step
        self.leap_r = Signal(golden_lfsr.LFSR_WIDTH)
        self.explore = Signal()
        self.a_rand = Signal(self.cfg.action_bits)
        explore, a_rand = epsilon_draw(self.leap_r, regs.epsilon, self.cfg.n_actions)
        m.d.sync += [self.leap_r.eq(leap), self.explore.eq(explore), self.a_rand.eq(a_rand)]

    def trace_decay_factor(self):
        """gamma * lambda for the trace decay: the parameters change only between
        transactions, so a free-running two-clock product is always current when used."""
        gl_p = Signal(2 * PARAM_FMT.width)
        self.gl = Signal(shape(PARAM_FMT))
        self.m.d.sync += [gl_p.eq(self.regs.gamma * self.regs.lam),
                          self.gl.eq(round_shift(gl_p, FRAC))]

    def pipeline_registers(self):
        """The update pipeline's stage registers.

        One experience enters every 4 clocks and takes 8: front half F0-F3 (F0 accepts and
        addresses the RAM, F1 registers the rows, F2 forwards and compares, F3 picks the
        max), back half B0-B3 (gamma products, TD error, alpha product, new Q(s, a)), then
        the row is written in the next B0.  So while update j is in its front half, j-1 is
        in its back half and j-2's row is being written ("w").  Every dependence on them
        goes through the single value U each of them changes:

        * j-2's U (written in j's F0, so the RAM read misses it) is forwarded in F2;
        * j-1's U arrives at j's B0: Q(s, a) and the bootstrap take it there.  For the max,
          F2 leaves j-1's entry out and B0 takes max(E, U), using
          rs(gamma * max(E, U)) = max(rs(gamma * E), rs(gamma * U)) for gamma >= 0, so
          both products start at once and the choice comes after them.

        Every datapath register runs free; the control says when a value counts.
        """
        sb, ab = self.cfg.state_bits, self.cfg.action_bits
        self.ph = Signal(2)                # clock of the four in the current half
        self.f_valid = Signal()
        self.b_valid = Signal()
        self.w_valid = Signal()
        self.f_s, self.f_sn = Signal(sb), Signal(sb)
        self.f_a, self.f_an = Signal(ab), Signal(ab)
        self.f_r = Signal(shape(REWARD_FMT))
        self.f_term = Signal()
        self.b_s, self.b_sn = Signal(sb), Signal(sb)
        self.b_a, self.b_an = Signal(ab), Signal(ab)
        self.b_r = Signal(shape(REWARD_FMT))
        self.b_term = Signal()
        self.w_s = Signal(sb)
        self.w_a = Signal(ab)
        self.u = Signal(shape(Q_FMT))      # the new Q(s, a) of the update at "w"
        self.t_acc = Signal(shape(TIMER_FMT))

    def front_half(self):
        """F1-F3: rows as read, forwarded, compared; the max and the greedy action."""
        m, na, qs, on_max = self.m, self.cfg.n_actions, shape(Q_FMT), self.regs.on_max
        u = self.u
        # F1: the rows as read, and which entries the forwarding replaces.
        self.ra_raw = ra_raw = Signal(self.row)
        self.rb_raw = rb_raw = Signal(self.row)
        fa_sel = Signal(na)
        fb_sel = Signal(na)
        ex_sel = Signal(na)
        m.d.sync += [ra_raw.eq(self.rd_a.data), rb_raw.eq(self.rd_b.data)]
        for i in range(na):
            m.d.sync += [
                fa_sel[i].eq(self.w_valid & (self.f_s == self.w_s) & (self.w_a == i)),
                fb_sel[i].eq(self.w_valid & (self.f_sn == self.w_s) & (self.w_a == i)),
                ex_sel[i].eq(self.b_valid & on_max & (self.f_sn == self.b_s)
                             & (self.b_a == i)),
            ]

        # F2: forwarded rows, the comparisons for the max (and for the greedy action),
        # Q(s, a) and Q(s', a') as far as known.
        ra_fc = [Signal(qs, name=f"ra_fc{i}") for i in range(na)]
        rbx_c = [Signal(qs, name=f"rbx_c{i}") for i in range(na)]
        rb_fc = [Signal(qs, name=f"rb_fc{i}") for i in range(na)]
        for i in range(na):
            m.d.comb += [
                ra_fc[i].eq(Mux(fa_sel[i], u, ra_raw[i])),
                rb_fc[i].eq(Mux(fb_sel[i], u, rb_raw[i])),
                rbx_c[i].eq(Mux(ex_sel[i], Q_FMT.min_int, rb_fc[i])),
            ]
        ge_c = tie_flags(m, rbx_c, "max")
        ge = {k: Signal(name=f"max_ge{k[0]}_{k[1]}_r") for k in ge_c}
        self.ra_f = Signal(self.row)
        rbx = [Signal(qs, name=f"rbx{i}") for i in range(na)]
        self.q_sa_e = Signal(qs)
        self.q_nx_e = Signal(qs)
        m.d.sync += [ge[k].eq(v) for k, v in ge_c.items()]
        m.d.sync += [self.ra_f[i].eq(ra_fc[i]) for i in range(na)]
        m.d.sync += [rbx[i].eq(rbx_c[i]) for i in range(na)]
        m.d.sync += [self.q_sa_e.eq(Array(ra_fc)[self.f_a]),
                     self.q_nx_e.eq(Array(rb_fc)[self.f_an])]

        # F3: the max and the greedy action.
        max_v, self.max_i = tie_pick(m, rbx, ge, "max")
        self.e_boot = Signal(qs)
        m.d.comb += self.e_boot.eq(Mux(on_max, max_v, self.q_nx_e))

    def back_half(self):
        """B0-B3: the TD error and the new Q(s, a), ``u``, with j-1's U forwarded in B0."""
        m, na, qs, regs = self.m, self.cfg.n_actions, shape(Q_FMT), self.regs
        u = self.u
        # Back-half registers, loaded at the end of F3.
        self.b_row = Signal(self.row)
        self.b_e = b_e = Signal(qs)
        self.b_qsa = Signal(qs)
        self.b_qnx = Signal(qs)
        self.h_b = Signal()                # s' is the row that j-1 writes
        self.h_bp = Signal()               # (s', a') is j-1's entry
        self.h_ap = Signal()               # (s, a) is j-1's entry
        self.h_asel = Signal(na)           # entries of row s that j-1 changes

        # B0: gamma products of E and of j-1's U, which of them counts, TD error's known
        # part, forwarded Q(s, a) and row.
        q_sa = Signal(qs)
        m.d.comb += q_sa.eq(Mux(self.h_ap, u, self.b_qsa))
        self.row_w = Signal(self.row)
        for i in range(na):
            m.d.comb += self.row_w[i].eq(Mux(self.h_asel[i], u, self.b_row[i]))
        e_lo, e_hi = split17(b_e)
        u_lo, u_hi = split17(u)
        pe_lo = Signal(34)
        pe_hi = Signal(signed(PARAM_FMT.width + 1 + e_hi.shape().width))
        pu_lo = Signal(34)
        pu_hi = Signal.like(pe_hi)
        sel_u = Signal()
        k_td = Signal(signed(REWARD_FMT.width + 1))
        self.greedy_next = Signal()
        q_sa_r = Signal(qs)
        m.d.sync += [
            q_sa_r.eq(q_sa),
            pe_lo.eq(regs.gamma * e_lo), pe_hi.eq(regs.gamma * e_hi),
            pu_lo.eq(regs.gamma * u_lo), pu_hi.eq(regs.gamma * u_hi),
            sel_u.eq(Mux(regs.on_max, self.h_b & (u > b_e), self.h_bp)),
            k_td.eq(self.b_r - q_sa),
            self.greedy_next.eq(self.b_qnx == b_e),
        ]

        # B1: delta = r - Q(s, a) + rs(gamma * b) (no bootstrap at a terminal).
        g_lo = Signal(34)
        g_hi = Signal.like(pe_hi)
        m.d.comb += [
            g_lo.eq(Mux(self.b_term, 0, Mux(sel_u, pu_lo, pe_lo))),
            g_hi.eq(Mux(self.b_term, 0, Mux(sel_u, pu_hi, pe_hi))),
        ]
        delta_c = csa_sum(m, "delta_c", TD_ERROR_FMT.width,
                          [k_td, g_hi << 1, g_lo >> FRAC], g_lo[FRAC - 1])
        delta = Signal(shape(TD_ERROR_FMT))
        m.d.sync += delta.eq(delta_c)

        # B2: alpha * delta.
        d_lo, d_hi = split17(delta)
        pa_lo = Signal(34)
        pa_hi = Signal(signed(PARAM_FMT.width + 1 + d_hi.shape().width))
        m.d.sync += [pa_lo.eq(regs.alpha * d_lo), pa_hi.eq(regs.alpha * d_hi)]

        # B3: ad = rs(alpha * delta) and the new Q(s, a).
        self.ad_c = Signal(shape(TD_ERROR_FMT))
        m.d.comb += self.ad_c.eq((pa_hi << 1) + (pa_lo >> FRAC) + pa_lo[FRAC - 1])
        q_upd_c = csa_sum(m, "q_upd_c", Q_FMT.width + 3,
                          [q_sa_r, pa_hi << 1, pa_lo >> FRAC], pa_lo[FRAC - 1])
        self.q_upd = saturate_fast(m, q_upd_c, Q_FMT, "q_upd")
        self.ad = Signal(shape(TD_ERROR_FMT))
        self.w_row = Signal(self.row)

    def trace_list(self):
        """The list registers, and the visit's place in it and its new trace.

        The place and the trace run free during the back half (b_s, b_a and the list hold
        still then) and are used in TRACE_LIST.
        """
        m, nk = self.m, self.cfg.max_traces
        sb, ab = self.cfg.state_bits, self.cfg.action_bits
        self.ts = ts = Array(Signal(sb, name=f"trace{i}_s") for i in range(nk))
        self.ta = ta = Array(Signal(ab, name=f"trace{i}_a") for i in range(nk))
        self.te = te = Array(Signal(shape(TRACE_FMT), name=f"trace{i}_e") for i in range(nk))
        self.n_tr = Signal(range(nk + 1))
        m.d.comb += self.io.n_traces.eq(self.n_tr)
        self.match = match = Signal(nk)
        for i in range(nk):
            m.d.sync += match[i].eq((i < self.n_tr) & (ts[i] == self.b_s)
                                    & (ta[i] == self.b_a))
        e_old = Signal(shape(TRACE_FMT))
        e_old_c = Signal(shape(TRACE_FMT))
        m.d.comb += e_old_c.eq(0)
        for i in range(nk):
            with m.If(match[i]):
                m.d.comb += e_old_c.eq(te[i])
        m.d.sync += e_old.eq(e_old_c)
        self.e_visit = Signal(shape(TRACE_FMT))
        m.d.sync += self.e_visit.eq(trace_visit(e_old, self.regs.accumulating))

    def sweep_datapath(self):
        """The trace sweep's entry in service (``p_*``) and its products: Q += rs(ad * e),
        e <- rs(gl * e), from 18x18 parts (registered), summed with the rounding next."""
        m, nk, qs = self.m, self.cfg.max_traces, shape(Q_FMT)
        self.sw_j = Signal(range(nk + 1))
        self.p_s = Signal(self.cfg.state_bits)
        self.p_a = Signal(self.cfg.action_bits)
        self.p_j = Signal(range(nk))
        self.p_e = p_e = Signal(shape(TRACE_FMT))
        self.last_nz = Signal(range(nk + 1))
        self.cut = Signal()
        ad_lo, ad_hi = split17(self.ad)
        e_lo2, e_hi2 = split17(p_e)
        t_ll = Signal(34)
        t_hl = Signal(signed(ad_hi.shape().width + 18))
        t_lh = Signal(17 + e_hi2.shape().width)
        t_hh = Signal(signed(ad_hi.shape().width + e_hi2.shape().width + 1))
        t_gl = Signal(34)
        t_gh = Signal(17 + e_hi2.shape().width)
        m.d.sync += [t_ll.eq(ad_lo * e_lo2), t_hl.eq(ad_hi * e_lo2), t_lh.eq(ad_lo * e_hi2),
                     t_hh.eq(ad_hi * e_hi2), t_gl.eq(self.gl * e_lo2),
                     t_gh.eq(self.gl * e_hi2)]
        inc_w = TD_ERROR_FMT.width + TRACE_FMT.width - FRAC + 2
        p_inc_c = csa_sum(m, "p_inc_c", inc_w,
                          [t_hh << 18, t_hl << 1, t_lh << 1, t_ll >> FRAC], t_ll[FRAC - 1])
        p_inc = Signal(signed(inc_w))
        self.p_decay = Signal(shape(TRACE_FMT))
        q_old = Signal(qs)
        self.q_new = Signal(qs)
        q_sum = Signal(signed(inc_w + 1))
        m.d.comb += q_sum.eq(q_old + p_inc)
        m.d.sync += [
            p_inc.eq(p_inc_c),
            self.p_decay.eq((t_gh << 1) + (t_gl >> FRAC) + t_gl[FRAC - 1]),
            q_old.eq(self.ra_raw[self.p_a]),
            self.q_new.eq(saturate_fast(m, q_sum, Q_FMT, "q_new")),
        ]

    # --- control ---------------------------------------------------------------------

    def control(self):
        """The state machine, one method per state or run of states."""
        m, io = self.m, self.io
        self.act_explored = Signal()
        self.act_s = Signal(self.cfg.state_bits)
        self.act_a = Signal(self.cfg.action_bits)
        self.clr_i = Signal(range(self.cfg.n_states))

        # Read addresses: in the states that can take an experience the RAM reads what is
        # offered, taken or not (a row read for nothing is never used), so the address does
        # not wait for the grant logic; elsewhere the latched f_s and f_sn (the sweep loads
        # f_s with the next entry's state before SWEEP_READ).
        m.d.comb += [self.rd_a.addr.eq(self.f_s), self.rd_b.addr.eq(self.f_sn),
                     self.wr.en.eq(0), self.divider.t.eq(self.timer.count)]
        with m.If(io.clear):
            m.d.sync += self.regs.clear_pending.eq(1)

        with m.FSM():
            with m.State("IDLE"):
                idle = Signal(name="idle")
                m.d.comb += idle.eq(1)
                self.state_idle()
            with m.State("EXP_WAIT"):
                m.d.comb += self.divider.t.eq(self.t_acc)
                with m.If(self.divider.ready):
                    m.d.sync += [self.f_r.eq(self.divider.code), self.ph.eq(1)]
                    m.next = "PIPE"
            with m.State("PIPE"):
                self.state_pipe()
            with m.State("TRACE_LIST"):
                self.state_trace_list()
            self.sweep_states()
            self.action_states()
            self.dump_states()
            with m.State("CLEAR"):
                m.d.comb += [self.wr.en.eq(1), self.wr.addr.eq(self.clr_i), self.wr.data.eq(0)]
                m.d.comb += self.timer.zero.eq(1)
                m.d.sync += [self.clr_i.eq(self.clr_i + 1), self.n_tr.eq(0),
                             self.regs.error.eq(0)]
                with m.If(self.clr_i == self.cfg.n_states - 1):
                    m.next = "IDLE"
        self.flush_on_restart()

        m.d.comb += io.busy.eq(~idle | self.regs.clear_pending | self.regs.flush_pending)

    def accept_experience(self, name, chained):
        """F0: take an experience if offered; returns (taken, taken and valid).

        A TARGET experience always passes through EXP_WAIT, where its 60/t is checked, so
        the grant never waits on the divider's comparison; a chained accept (while earlier
        updates are in flight) leaves it to the idle state.
        """
        m, io, regs = self.m, self.io, self.regs
        p = io.exp.payload
        take = Signal(name=f"take_exp_{name}")
        enter = Signal(name=f"enter_exp_{name}")
        waits = p.kind == Kind.TARGET
        ok = ~self.higher() & ~waits & ~regs.uses_traces if chained else ~self.higher()
        m.d.comb += [io.exp.ready.eq(ok), take.eq(io.exp.valid & ok)]
        good, flags = index_check(self.cfg, p)
        m.d.comb += enter.eq(take & good)
        with m.If(take):
            term = is_terminal(p)
            with m.If(~good):
                regs.flag(m, flags)
            with m.Else():
                m.d.sync += [
                    self.f_s.eq(p.s), self.f_a.eq(p.a), self.f_sn.eq(p.s_next),
                    self.f_an.eq(p.a_next), self.f_term.eq(term),
                    self.t_acc.eq(self.timer.count), self.f_valid.eq(1),
                ]
                load_reward(m, self.f_r, p, target=self.divider.code)
                with m.If(term):
                    m.d.comb += self.timer.start.eq(1)
                if not chained:
                    with m.If(waits):
                        m.next = "EXP_WAIT"
                    with m.Else():
                        m.d.sync += self.ph.eq(1)
                        m.next = "PIPE"
        return take, enter

    def state_idle(self):
        m, io, regs = self.m, self.io, self.regs
        offer_b = Signal(self.cfg.state_bits)
        m.d.comb += offer_b.eq(Mux(io.dump_req.valid, io.dump_req.payload.s,
                                   Mux(io.exp.valid, io.exp.payload.s_next,
                                       io.action_req.payload.s)))
        m.d.comb += [
            self.rd_a.addr.eq(io.exp.payload.s), self.rd_b.addr.eq(offer_b),
            io.cfg.ready.eq(~regs.clear_pending),
            io.load.ready.eq(~regs.clear_pending & ~io.cfg.valid),
            io.dump_req.ready.eq(~regs.clear_pending & ~io.cfg.valid & ~io.load.valid),
        ]
        take_exp, _ = self.accept_experience("idle", chained=False)
        m.d.comb += io.action_req.ready.eq(~self.higher() & ~io.exp.valid)
        with m.If(regs.clear_pending):
            m.d.sync += [regs.clear_pending.eq(io.clear), self.clr_i.eq(0)]
            m.next = "CLEAR"
        with m.Elif(io.cfg.valid):
            regs.write(m, io.cfg.payload)
        with m.Elif(io.load.valid):
            with m.If(self.s_ok(io.load.payload.s)):
                m.d.comb += [self.wr.en.eq(1), self.wr.addr.eq(io.load.payload.s),
                             self.wr.data.eq(io.load.payload.q)]
            with m.Else():
                regs.flag(m, ERR_STATE)
        with m.Elif(io.dump_req.valid):
            m.d.sync += [self.f_sn.eq(io.dump_req.payload.s),
                         self.act_s.eq(io.dump_req.payload.s)]
            m.next = "DUMP1"
        with m.Elif(regs.flush_pending):
            self.flush(self.n_tr)
        with m.Elif(take_exp):
            pass
        with m.Elif(io.action_req.valid):
            m.d.sync += [self.f_sn.eq(io.action_req.payload.s),
                         self.act_s.eq(io.action_req.payload.s)]
            m.next = "ACT1"

    def state_pipe(self):
        """Four clocks per half: write j-2's row and take the next experience at ph 0,
        move the front half into the back half at ph 3."""
        m, io, na = self.m, self.io, self.cfg.n_actions
        m.d.comb += [self.rd_a.addr.eq(io.exp.payload.s),
                     self.rd_b.addr.eq(io.exp.payload.s_next)]
        m.d.sync += self.ph.eq(self.ph + 1)
        with m.If(self.ph == 0):
            with m.If(self.w_valid):
                m.d.comb += [self.wr.en.eq(1), self.wr.addr.eq(self.w_s)]
                for i in range(na):
                    m.d.comb += self.wr.data[i].eq(Mux(self.w_a == i, self.u, self.w_row[i]))
            # Trace updates run alone: the sweep shares the RAM ports.
            _, enter = self.accept_experience("chained", chained=True)
            with m.If(~self.b_valid & ~enter):
                m.d.sync += [self.w_valid.eq(0), self.ph.eq(0)]
                m.next = "IDLE"
        with m.If(self.ph == 3):
            self.advance()

    def advance(self):
        """End of F3 and of B3: the front half's update moves on, the back half's to "w"."""
        m, na = self.m, self.cfg.n_actions
        b_valid, f_s, f_a, f_sn, f_an = self.b_valid, self.f_s, self.f_a, self.f_sn, self.f_an
        b_s, b_a = self.b_s, self.b_a
        m.d.sync += [
            self.f_valid.eq(0), b_valid.eq(self.f_valid),
            b_s.eq(f_s), b_a.eq(f_a), self.b_sn.eq(f_sn), self.b_an.eq(f_an),
            self.b_r.eq(self.f_r), self.b_term.eq(self.f_term),
            self.b_row.eq(self.ra_f), self.b_e.eq(self.e_boot), self.b_qsa.eq(self.q_sa_e),
            self.b_qnx.eq(self.q_nx_e),
            self.h_b.eq(b_valid & (f_sn == b_s)),
            self.h_bp.eq(b_valid & (f_sn == b_s) & (f_an == b_a)),
            self.h_ap.eq(b_valid & (f_s == b_s) & (f_a == b_a)),
            self.w_valid.eq(b_valid & ~self.regs.uses_traces),
            self.w_s.eq(b_s), self.w_a.eq(b_a), self.w_row.eq(self.row_w),
            self.u.eq(self.q_upd), self.ad.eq(self.ad_c),
        ]
        for i in range(na):
            m.d.sync += self.h_asel[i].eq(b_valid & (f_s == b_s) & (b_a == i))
        with m.If(b_valid & self.regs.uses_traces):
            m.d.sync += b_valid.eq(0)
            m.next = "TRACE_LIST"

    def state_trace_list(self):
        """(s, a) moves to the front of the list; ad, gl and the cut are known."""
        m, nk = self.m, self.cfg.max_traces
        ts, ta, te, match, n_tr = self.ts, self.ta, self.te, self.match, self.n_tr
        m.d.sync += [self.sw_j.eq(0), self.last_nz.eq(0), self.f_s.eq(self.b_s),
                     self.cut.eq(self.b_term | ((self.regs.algorithm == Algorithm.WATKINS)
                                                & ~self.greedy_next))]
        m.d.sync += [ts[0].eq(self.b_s), ta[0].eq(self.b_a), te[0].eq(self.e_visit)]
        for i in range(1, nk):
            stays = Signal(name=f"trace{i}_stays")
            m.d.comb += stays.eq(match[:i].any())
            with m.If(~stays):
                m.d.sync += [ts[i].eq(ts[i - 1]), ta[i].eq(ta[i - 1]), te[i].eq(te[i - 1])]
        with m.If(~match.any() & (n_tr != nk)):
            m.d.sync += n_tr.eq(n_tr + 1)
        m.next = "SWEEP_READ"

    def sweep_states(self):
        """Entry by entry: read, products, sums, new Q, write (5 clocks an entry)."""
        m, na, nk = self.m, self.cfg.n_actions, self.cfg.max_traces
        sw_j, p_j, last_nz = self.sw_j, self.p_j, self.last_nz
        # The row read for SWEEP_READ stays in ra_raw until SWEEP_WRITE (no write between).
        with m.State("SWEEP_READ"):
            m.d.sync += [self.p_s.eq(self.ts[sw_j]), self.p_a.eq(self.ta[sw_j]),
                         self.p_e.eq(self.te[sw_j]), p_j.eq(sw_j), sw_j.eq(sw_j + 1)]
            m.next = "SWEEP_MUL"
        with m.State("SWEEP_MUL"):
            m.next = "SWEEP_SUM"
        with m.State("SWEEP_SUM"):
            m.next = "SWEEP_ADD"
        with m.State("SWEEP_ADD"):
            m.next = "SWEEP_WRITE"
        with m.State("SWEEP_WRITE"):
            m.d.comb += [self.wr.en.eq(1), self.wr.addr.eq(self.p_s)]
            for i in range(na):
                m.d.comb += self.wr.data[i].eq(Mux(self.p_a == i, self.q_new, self.ra_raw[i]))
            for i in range(nk):
                with m.If(p_j == i):
                    m.d.sync += self.te[i].eq(self.p_decay)
            final_nz = Signal.like(last_nz)
            m.d.comb += final_nz.eq(Mux(self.p_decay != 0, p_j + 1, last_nz))
            m.d.sync += last_nz.eq(final_nz)
            with m.If(sw_j == self.n_tr):
                m.d.sync += self.n_tr.eq(Mux(self.cut, 0, final_nz))
                m.next = "IDLE"
            with m.Else():
                m.d.sync += self.f_s.eq(self.ts[sw_j])
                m.next = "SWEEP_READ"

    def action_states(self):
        """Row ``s`` is read (ACT1), registered and compared (ACT2), picked (ACT3)."""
        m, io, regs = self.m, self.io, self.regs
        with m.State("ACT1"):
            m.next = "ACT2"
        with m.State("ACT2"):
            m.next = "ACT3"
        with m.State("ACT3"):
            with m.If(self.s_ok(self.act_s)):
                m.d.sync += [regs.lfsr.eq(self.leap_r),
                             self.act_a.eq(Mux(self.explore, self.a_rand, self.max_i)),
                             self.act_explored.eq(self.explore)]
            with m.Else():
                m.d.sync += [self.act_a.eq(0), self.act_explored.eq(0)]
                regs.flag(m, ERR_STATE)
            m.next = "ACT_OUT"
        with m.State("ACT_OUT"):
            m.d.comb += [
                io.action.valid.eq(1),
                io.action.payload.a.eq(self.act_a),
                io.action.payload.explored.eq(self.act_explored),
                io.action.payload.error.eq(~self.s_ok(self.act_s)),
            ]
            with m.If(io.action.ready):
                m.next = "IDLE"

    def dump_states(self):
        m, io, na = self.m, self.io, self.cfg.n_actions
        with m.State("DUMP1"):
            m.next = "DUMP_OUT"
        with m.State("DUMP_OUT"):
            bad = ~self.s_ok(self.act_s)
            m.d.comb += [
                io.dump.valid.eq(1),
                io.dump.payload.s.eq(self.act_s),
                io.dump.payload.error.eq(bad),
            ]
            for i in range(na):
                m.d.comb += io.dump.payload.q[i].eq(Mux(bad, 0, self.rb_raw[i]))
            with m.If(io.dump.ready):
                with m.If(bad):
                    self.regs.flag(m, ERR_STATE)
                m.next = "IDLE"
