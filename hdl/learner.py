"""Reinforcement-learning datapath: Q-table, epsilon-greedy, reward of eq. 21, four updates.

The core computes exactly :class:`gaitcore.golden.learner_bittrue.LearnerBitTrue`.  It
serves one transaction at a time from an idle state, in this priority order: a pending
clear, a config write, a table-row load, a dump request, an experience, an action request
(so an action asked for together with an experience sees the updated table).

Storage: the Q-table is one memory of ``n_states`` words, a word holding a whole row
(``n_actions`` values), so ``max_a' Q(s', a')`` and ``Q(s, a)`` come from two reads in the
same cycle (read port A for ``s``, B for ``s'``).  The trace list is ``max_traces``
registers of ``(s, a, e)`` kept in move-to-front order.

Cycles (clock edges from accepting an experience to accepting the next, inputs always
valid): Q-learning and SARSA 3 (accept and read; max tree; TD error; write and accept the
next, the read ports being transparent to the write); Q(lambda) and SARSA(lambda)
``5 + n`` with ``n`` the trace-list length after the visit (one list entry per clock).  A ``TARGET``
experience waits for the 60/t divider if the timer changed less than
:attr:`Learner.divider_cycles` clocks ago; the divider works in the background, so at a
tick rate far below the clock it is always ready.
"""

from __future__ import annotations

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden import lfsr as golden_lfsr
from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.learner import (
    PARAM_FMT, PARAM_ONE, Q_FMT, REWARD_FMT, TD_ERROR_FMT, TD_TARGET_FMT, TIMER_FMT,
    TRACE_FMT, Algorithm, Kind, LearnerConfig, LearnerParams, TraceMode, tie_order)

from .fixed import round_shift, saturate, shape

__all__ = ["Learner", "Reg", "ERR_STATE", "ERR_ACTION", "ERR_CONFIG", "default_core"]

_FRAC = PARAM_FMT.frac_bits


class Reg:
    """Config register addresses (``cfg.payload.addr``)."""
    ALPHA = 0
    GAMMA = 1
    LAMBDA = 2
    EPSILON = 3
    ALGORITHM = 4
    TRACE_MODE = 5
    SEED = 6
    ERROR_CLEAR = 7


#: Sticky error flag bits.
ERR_STATE = 1
ERR_ACTION = 2
ERR_CONFIG = 4


def _argmax(m: Module, values, name: str):
    """Max and its index, all comparisons side by side (one comparator deep, not a tree).

    With the values in :func:`tie_order`, position ``p`` wins when it is greater than every
    earlier position and at least every later one: the first maximum in tie order.  Then
    the winner's one-hot flags select the value and the index.
    """
    order = tie_order(len(values))
    width = max(1, ceil_log2(len(values)))
    n = len(order)
    ge = {}
    for p in range(n):
        for q in range(p + 1, n):
            ge[p, q] = Signal(name=f"{name}_ge{p}_{q}")
            m.d.comb += ge[p, q].eq(values[order[p]] >= values[order[q]])
    best = Signal.like(values[0], name=f"{name}_max")
    index = Signal(width, name=f"{name}_index")
    pick_v, pick_i = 0, 0
    for p in range(n):
        win = Signal(name=f"{name}_win{p}")
        m.d.comb += win.eq(Cat(*[ge[p, q] for q in range(p + 1, n)],
                               *[~ge[q, p] for q in range(p)]).all())
        pick_v = pick_v | Mux(win, values[order[p]].as_unsigned(), 0)
        pick_i = pick_i | Mux(win, order[p], 0)
    m.d.comb += [best.eq(pick_v), index.eq(pick_i)]
    return best, index


class Learner(wiring.Component):
    """Tabular Q-learning, SARSA, Q(lambda) and SARSA(lambda) core.

    Parameters
    ----------
    config : LearnerConfig
        Table size, trace-list length and timer tick rate.

    Members
    -------
    action_req : In(stream.Signature(StructLayout{s}))
        Ask for the epsilon-greedy action of state ``s``.
    action : Out(stream.Signature(StructLayout{a, explored, error}))
        The answer, one per request.  ``error`` = 1 (and ``a`` = 0, no LFSR draw) for an
        out-of-range ``s``.
    exp : In(stream.Signature(StructLayout{s, a, kind, s_next, a_next, r, terminal}))
        An experience; ``kind`` is a :class:`~gaitcore.golden.learner.Kind`, ``r`` and
        ``terminal`` count only for ``Kind.GIVEN``.  Out-of-range indices: ignored, error flag.
    load : In(stream.Signature(StructLayout{s, q}))
        Write row ``s`` of the table (``q``: ``n_actions`` values in ``learner_q``).
    dump_req : In(stream.Signature(StructLayout{s}))
        Ask for row ``s``.
    dump : Out(stream.Signature(StructLayout{s, q, error}))
        The row, one per request (``error`` = 1 and ``q`` = 0 for an out-of-range ``s``).
    cfg : In(stream.Signature(StructLayout{addr, data}))
        Register write (:class:`Reg`).  A value out of range is refused (the register keeps
        its value) and sets ``ERR_CONFIG``.
    clear : In(1)
        Strobe: empty the table and the traces, restart the timer, clear the error flags.
    tick : In(1)
        Episode-timer tick (``config.tick_hz`` per second).
    busy : Out(1)
    error : Out(3)
        Sticky flags ``ERR_STATE | ERR_ACTION | ERR_CONFIG``.
    timer : Out(16)
        Ticks since the episode began.
    n_traces : Out
        Length of the trace list.
    """

    def __init__(self, config: LearnerConfig = LearnerConfig()):
        if not isinstance(config, LearnerConfig):
            raise TypeError(f"config must be a LearnerConfig, got {config!r}")
        self._cfg = config
        sb, ab, na = config.state_bits, config.action_bits, config.n_actions
        row = data.ArrayLayout(shape(Q_FMT), na)
        self._row = row
        super().__init__({
            "action_req": In(stream.Signature(data.StructLayout({"s": unsigned(sb)}))),
            "action": Out(stream.Signature(data.StructLayout({
                "a": unsigned(ab), "explored": unsigned(1), "error": unsigned(1)}))),
            "exp": In(stream.Signature(data.StructLayout({
                "s": unsigned(sb), "a": unsigned(ab), "kind": unsigned(2),
                "s_next": unsigned(sb), "a_next": unsigned(ab), "r": shape(REWARD_FMT),
                "terminal": unsigned(1)}))),
            "load": In(stream.Signature(data.StructLayout({"s": unsigned(sb), "q": row}))),
            "dump_req": In(stream.Signature(data.StructLayout({"s": unsigned(sb)}))),
            "dump": Out(stream.Signature(data.StructLayout({
                "s": unsigned(sb), "q": row, "error": unsigned(1)}))),
            "cfg": In(stream.Signature(data.StructLayout({
                "addr": unsigned(3), "data": unsigned(32)}))),
            "clear": In(1),
            "tick": In(1),
            "busy": Out(1),
            "error": Out(3),
            "timer": Out(TIMER_FMT.width),
            "n_traces": Out(range(config.max_traces + 1)),
        })

    @property
    def config(self) -> LearnerConfig:
        return self._cfg

    @property
    def latency(self):
        """None: the time per transaction depends on the algorithm and the trace list."""
        return None

    @property
    def divider_cycles(self) -> int:
        """Clocks the 60/t divider needs after the timer changes."""
        return REWARD_FMT.width - 1 + 1

    def cycles_per_update(self, algorithm: Algorithm, n_traces: int = 0) -> int:
        """Sustained clocks per experience (``n_traces``: list length after the visit)."""
        return 5 + n_traces if Algorithm(algorithm).uses_traces else 3

    def port_docs(self) -> dict:
        idx = {"format": None, "unit": "index"}
        rows = {f"{port}.payload.q.{a}": {"format": Q_FMT, "unit": "reward",
                                          "meaning": f"Q(s, {a})"}
                for port in ("load", "dump") for a in range(self._cfg.n_actions)}
        return {**rows,
            "action_req.payload.s": {**idx, "meaning": "state, zero-based (paper's s - 1)"},
            "action.payload.a": {**idx, "meaning": "action index (ACTION_PHI gives phi)"},
            "action.payload.explored": {"format": None, "unit": "flag",
                                        "meaning": "1 if epsilon chose a random action"},
            "action.payload.error": {"format": None, "unit": "flag",
                                     "meaning": "1 if s was out of range"},
            "exp.payload.s": {**idx, "meaning": "state s"},
            "exp.payload.a": {**idx, "meaning": "action a taken in s"},
            "exp.payload.kind": {"format": None, "unit": "enum",
                                 "meaning": "0 normal (r=0), 1 target (r=60/t, end), "
                                            "2 danger (r=-1, end), 3 given (r, terminal)"},
            "exp.payload.s_next": {**idx, "meaning": "next state s'"},
            "exp.payload.a_next": {**idx, "meaning": "action a' taken in s' (SARSA)"},
            "exp.payload.r": {"format": REWARD_FMT, "unit": "reward",
                              "meaning": "reward, kind 3 only"},
            "exp.payload.terminal": {"format": None, "unit": "flag",
                                     "meaning": "episode ends, kind 3 only"},
            "load.payload.s": {**idx, "meaning": "row to write"},
            "dump_req.payload.s": {**idx, "meaning": "row to read"},
            "dump.payload.s": {**idx, "meaning": "row read"},
            "dump.payload.error": {"format": None, "unit": "flag",
                                   "meaning": "1 if s was out of range"},
            "cfg.payload.addr": {"format": None, "unit": "register",
                                 "meaning": "0 alpha, 1 gamma, 2 lambda, 3 epsilon, "
                                            "4 algorithm, 5 trace mode, 6 LFSR seed, "
                                            "7 clear error flags"},
            "cfg.payload.data": {"format": None, "unit": "code",
                                 "meaning": "learner_param code in [0, 65536] for 0-3; "
                                            "0-3 for 4; 0-1 for 5; nonzero for 6"},
            "clear": {"format": None, "unit": "strobe",
                      "meaning": "empty table and traces, restart timer, clear errors"},
            "tick": {"format": None, "unit": "strobe",
                     "meaning": f"episode timer tick, {self._cfg.tick_hz} per second"},
            "busy": {"format": None, "unit": "flag", "meaning": "a transaction is running"},
            "error": {"format": None, "unit": "flags",
                      "meaning": "sticky: 1 bad state, 2 bad action, 4 bad config value"},
            "timer": {"format": TIMER_FMT, "unit": "tick",
                      "meaning": "ticks since the episode began"},
            "n_traces": {"format": None, "unit": "count",
                         "meaning": "length of the trace list"},
        }

    def elaborate(self, platform):
        cfg = self._cfg
        ns, na, nk = cfg.n_states, cfg.n_actions, cfg.max_traces
        m = Module()

        m.submodules.table = table = memory.Memory(shape=self._row, depth=ns, init=[])
        wr = table.write_port()
        rd_a = table.read_port(transparent_for=(wr,))
        rd_b = table.read_port(transparent_for=(wr,))

        # --- registers -------------------------------------------------------------------
        defaults = LearnerParams()
        codes = defaults.codes()
        alpha = Signal(shape(PARAM_FMT), init=codes["alpha"])
        gamma = Signal(shape(PARAM_FMT), init=codes["gamma"])
        lam = Signal(shape(PARAM_FMT), init=codes["lam"])
        epsilon = Signal(shape(PARAM_FMT), init=codes["epsilon"])
        algorithm = Signal(2, init=int(defaults.algorithm))
        trace_mode = Signal(1, init=int(defaults.trace_mode))
        lfsr = Signal(golden_lfsr.LFSR_WIDTH, init=golden_lfsr.LFSR_DEFAULT_SEED)
        error = Signal(3)
        clear_pending = Signal()
        timer = Signal(shape(TIMER_FMT))
        m.d.comb += [self.error.eq(error), self.timer.eq(timer)]

        uses_traces = (algorithm == Algorithm.WATKINS) | (algorithm == Algorithm.SARSA_LAMBDA)
        on_max = (algorithm == Algorithm.Q) | (algorithm == Algorithm.WATKINS)

        # Transaction latches.
        cur_s = Signal(cfg.state_bits)
        cur_a = Signal(cfg.action_bits)
        cur_sn = Signal(cfg.state_bits)
        cur_an = Signal(cfg.action_bits)
        cur_kind = Signal(2)
        cur_r = Signal(shape(REWARD_FMT))
        cur_term = Signal()
        t_acc = Signal(shape(TIMER_FMT))
        act_explored = Signal()
        clr_i = Signal(range(ns))

        # --- 60/t divider, restarted whenever its operand changes --------------------------
        qbits = REWARD_FMT.width - 1
        num_const = 2 * cfg.reward_numerator
        div_want = Signal(shape(TIMER_FMT))
        div_for = Signal(shape(TIMER_FMT), init=0)
        div_den = Signal(TIMER_FMT.width + 1)
        div_rem = Signal(TIMER_FMT.width + 2)
        div_low = Signal(qbits)
        div_q = Signal(qbits)
        div_cnt = Signal(range(qbits + 1), init=qbits)
        div_sat = Signal(init=1)
        reward_ready = Signal()
        reward_code = Signal(shape(REWARD_FMT))
        m.d.comb += [
            reward_ready.eq((div_cnt == qbits) & (div_for == div_want)),
            reward_code.eq(Mux(div_sat, REWARD_FMT.max_int, div_q)),
        ]
        with m.If(div_for != div_want):
            num = num_const + div_want
            den = Cat(Const(0, 1), div_want)
            m.d.sync += [
                div_for.eq(div_want), div_low.eq(num[:qbits]), div_den.eq(den),
                div_rem.eq(num >> qbits), div_q.eq(0), div_cnt.eq(0),
                div_sat.eq((num >> qbits) >= den),
            ]
        with m.Elif(div_cnt != qbits):
            trial = Cat(div_low[-1], div_rem[:-1])
            fits = trial >= div_den
            m.d.sync += [
                div_low.eq(div_low << 1),
                div_rem.eq(Mux(fits, trial - div_den, trial)),
                div_q.eq(Cat(fits, div_q[:-1])),
                div_cnt.eq(div_cnt + 1),
            ]

        # --- trace list --------------------------------------------------------------------
        ts = Array(Signal(cfg.state_bits, name=f"trace{i}_s") for i in range(nk))
        ta = Array(Signal(cfg.action_bits, name=f"trace{i}_a") for i in range(nk))
        te = Array(Signal(shape(TRACE_FMT), name=f"trace{i}_e") for i in range(nk))
        n_tr = Signal(range(nk + 1))
        m.d.comb += self.n_traces.eq(n_tr)

        # --- LFSR leap: LEAP single steps as one XOR network ----------------------------
        leap = lfsr
        for k in range(golden_lfsr.LEAP):
            step = Signal(golden_lfsr.LFSR_WIDTH, name=f"lfsr_leap{k}")
            taps = Const(golden_lfsr.LFSR_TAPS, golden_lfsr.LFSR_WIDTH)
            m.d.comb += step.eq((leap >> 1) ^ Mux(leap[0], taps, 0))
            leap = step
        draw_u = leap[16:32]
        draw_v = leap[0:16]

        # --- datapath --------------------------------------------------------------------
        row_a = rd_a.data
        row_b = rd_b.data
        max_b, _ = _argmax(m, [row_b[i] for i in range(na)], "max_next")
        _, greedy_a = _argmax(m, [row_a[i] for i in range(na)], "greedy")

        q_sa = Signal(shape(Q_FMT))
        q_next = Signal(shape(Q_FMT))
        boot = Signal(shape(Q_FMT))
        reward = Signal(shape(REWARD_FMT))
        m.d.comb += [
            q_sa.eq(row_a[cur_a]),
            q_next.eq(row_b[cur_an]),
            boot.eq(Mux(on_max, max_b, q_next)),
        ]
        with m.Switch(cur_kind):
            with m.Case(Kind.NORMAL):
                m.d.comb += reward.eq(0)
            with m.Case(Kind.TARGET):
                m.d.comb += reward.eq(cur_r)
            with m.Case(Kind.DANGER):
                m.d.comb += reward.eq(REWARD_FMT.to_int(-1.0))
            with m.Case(Kind.GIVEN):
                m.d.comb += reward.eq(cur_r)

        # Pipeline registers: the max tree, the gamma product and the alpha product each
        # get a clock of their own.
        boot_r = Signal(shape(Q_FMT))
        q_sa_r = Signal(shape(Q_FMT))
        greedy_next = Signal()
        gl = Signal(shape(PARAM_FMT))
        td_target = Signal(shape(TD_TARGET_FMT))
        delta = Signal(shape(TD_ERROR_FMT))
        ad = Signal(shape(TD_ERROR_FMT))
        ad_now = Signal(shape(TD_ERROR_FMT))
        q_upd = Signal(shape(Q_FMT))
        m.d.comb += [
            td_target.eq(Mux(cur_term, reward, reward + round_shift(gamma * boot_r, _FRAC))),
            ad_now.eq(round_shift(alpha * delta, _FRAC)),
            q_upd.eq(saturate(q_sa_r + ad_now, Q_FMT)),
        ]

        # Move-to-front of (cur_s, cur_a) in the trace list.
        match = Signal(nk)
        for i in range(nk):
            m.d.comb += match[i].eq((i < n_tr) & (ts[i] == cur_s) & (ta[i] == cur_a))
        e_old = Signal(shape(TRACE_FMT))
        m.d.comb += e_old.eq(0)
        for i in range(nk):
            with m.If(match[i]):
                m.d.comb += e_old.eq(te[i])
        e_visit = Signal(shape(TRACE_FMT))
        e_plus = e_old + PARAM_ONE
        # An unsigned sum has only the upper rail (a lower-rail test would be constant).
        m.d.comb += e_visit.eq(Mux(trace_mode == TraceMode.ACCUMULATING,
                                   Mux(e_plus > TRACE_FMT.max_int, TRACE_FMT.max_int, e_plus),
                                   PARAM_ONE))

        # Sweep pipeline: stage A reads entry j's row, stage B updates it.
        sw_j = Signal(range(nk + 1))
        # The products of entry j are taken in stage A, beside its row read.
        p_valid = Signal()
        p_s = Signal(cfg.state_bits)
        p_a = Signal(cfg.action_bits)
        p_j = Signal(range(nk))
        last_nz = Signal(range(nk + 1))
        cut = Signal()
        p_inc = Signal(signed(TD_ERROR_FMT.width + TRACE_FMT.width - _FRAC + 2))
        p_decay = Signal(shape(TRACE_FMT))
        q_sweep = Signal(shape(Q_FMT))
        m.d.comb += q_sweep.eq(saturate(row_a[p_a] + p_inc, Q_FMT))

        # Defaults.
        m.d.comb += [
            rd_a.addr.eq(cur_s), rd_b.addr.eq(cur_sn), wr.en.eq(0), div_want.eq(timer),
        ]
        with m.If(self.clear):
            m.d.sync += clear_pending.eq(1)

        # The timer: ticks, saturating; restarted at terminals and clears (below).
        timer_next = Signal.like(timer)
        m.d.comb += timer_next.eq(Mux(self.tick & (timer != TIMER_FMT.max_int),
                                      timer + 1, timer))
        m.d.sync += timer.eq(timer_next)

        # Grant logic shared by the idle state and the chained accept of a one-step update.
        higher = clear_pending | self.cfg.valid | self.load.valid | self.dump_req.valid
        def s_ok(s):
            return s < ns

        def a_ok(a):
            return a < na

        def accept_experience(may):
            """Drive the ready and read addresses for an experience; returns the handshake."""
            p = self.exp.payload
            take = Signal(name=f"take_exp_{may.name}")
            m.d.comb += [self.exp.ready.eq(may & ~higher), take.eq(self.exp.valid & may
                                                                  & ~higher)]
            with m.If(take):
                m.d.comb += [rd_a.addr.eq(p.s), rd_b.addr.eq(p.s_next)]
                good = s_ok(p.s) & s_ok(p.s_next) & a_ok(p.a) & a_ok(p.a_next)
                term = (p.kind == Kind.TARGET) | (p.kind == Kind.DANGER) | (
                    (p.kind == Kind.GIVEN) & p.terminal)
                with m.If(~good):
                    m.d.sync += error.eq(error | Mux(s_ok(p.s) & s_ok(p.s_next), 0, ERR_STATE)
                                         | Mux(a_ok(p.a) & a_ok(p.a_next), 0, ERR_ACTION))
                    m.next = "IDLE"
                with m.Else():
                    m.d.sync += [
                        cur_s.eq(p.s), cur_a.eq(p.a), cur_sn.eq(p.s_next), cur_an.eq(p.a_next),
                        cur_kind.eq(p.kind), cur_r.eq(p.r), cur_term.eq(term), t_acc.eq(timer),
                    ]
                    with m.If(term):
                        m.d.sync += timer.eq(self.tick)
                    with m.If((p.kind == Kind.TARGET) & ~reward_ready):
                        m.next = "EXP_WAIT"
                    with m.Else():
                        with m.If(p.kind == Kind.TARGET):
                            m.d.sync += cur_r.eq(reward_code)
                        m.next = "EXP1"
            return take

        with m.FSM():
            with m.State("IDLE"):
                idle_exp = Signal(name="idle")
                m.d.comb += [
                    idle_exp.eq(1),
                    self.cfg.ready.eq(~clear_pending),
                    self.load.ready.eq(~clear_pending & ~self.cfg.valid),
                    self.dump_req.ready.eq(~clear_pending & ~self.cfg.valid & ~self.load.valid),
                ]
                take_exp = accept_experience(idle_exp)
                m.d.comb += self.action_req.ready.eq(~higher & ~self.exp.valid)
                with m.If(clear_pending):
                    m.d.sync += [clear_pending.eq(self.clear), clr_i.eq(0)]
                    m.next = "CLEAR"
                with m.Elif(self.cfg.valid):
                    self._config_write(m, {
                        Reg.ALPHA: alpha, Reg.GAMMA: gamma, Reg.LAMBDA: lam,
                        Reg.EPSILON: epsilon, Reg.ALGORITHM: algorithm,
                        Reg.TRACE_MODE: trace_mode, Reg.SEED: lfsr}, error)
                with m.Elif(self.load.valid):
                    with m.If(s_ok(self.load.payload.s)):
                        m.d.comb += [wr.en.eq(1), wr.addr.eq(self.load.payload.s),
                                     wr.data.eq(self.load.payload.q)]
                    with m.Else():
                        m.d.sync += error.eq(error | ERR_STATE)
                with m.Elif(self.dump_req.valid):
                    m.d.comb += rd_a.addr.eq(self.dump_req.payload.s)
                    m.d.sync += cur_s.eq(self.dump_req.payload.s)
                    m.next = "DUMP_OUT"
                with m.Elif(take_exp):
                    pass
                with m.Elif(self.action_req.valid):
                    m.d.comb += rd_a.addr.eq(self.action_req.payload.s)
                    m.d.sync += cur_s.eq(self.action_req.payload.s)
                    m.next = "ACT1"

            with m.State("EXP_WAIT"):
                m.d.comb += div_want.eq(t_acc)
                with m.If(reward_ready):
                    m.d.sync += cur_r.eq(reward_code)
                    m.next = "EXP1"

            with m.State("EXP1"):
                m.d.sync += [
                    boot_r.eq(boot),
                    q_sa_r.eq(q_sa),
                    greedy_next.eq(q_next == max_b),
                    gl.eq(round_shift(gamma * lam, _FRAC)),
                ]
                m.next = "EXP_TD"

            with m.State("EXP_TD"):
                m.d.sync += delta.eq(td_target - q_sa_r)
                m.next = "EXP2"

            with m.State("EXP2"):
                with m.If(~uses_traces):
                    m.d.comb += [wr.en.eq(1), wr.addr.eq(cur_s)]
                    for i in range(na):
                        m.d.comb += wr.data[i].eq(Mux(cur_a == i, q_upd, row_a[i]))
                    m.next = "IDLE"
                    chain = Signal(name="chain")
                    m.d.comb += chain.eq(1)
                    accept_experience(chain)
                with m.Else():
                    m.d.sync += [ad.eq(ad_now), sw_j.eq(0), p_valid.eq(0), last_nz.eq(0),
                                 cut.eq(cur_term | ((algorithm == Algorithm.WATKINS)
                                                    & ~greedy_next))]
                    m.d.sync += [ts[0].eq(cur_s), ta[0].eq(cur_a), te[0].eq(e_visit)]
                    for i in range(1, nk):
                        stays = Signal(name=f"trace{i}_stays")
                        m.d.comb += stays.eq(match[:i].any())
                        with m.If(~stays):
                            m.d.sync += [ts[i].eq(ts[i - 1]), ta[i].eq(ta[i - 1]),
                                         te[i].eq(te[i - 1])]
                    with m.If(~match.any() & (n_tr != nk)):
                        m.d.sync += n_tr.eq(n_tr + 1)
                    m.next = "SWEEP"

            with m.State("SWEEP"):
                with m.If(sw_j != n_tr):
                    m.d.comb += rd_a.addr.eq(ts[sw_j])
                    e_j = te[sw_j]
                    m.d.sync += [p_valid.eq(1), p_s.eq(ts[sw_j]), p_a.eq(ta[sw_j]),
                                 p_inc.eq(round_shift(ad * e_j, _FRAC)),
                                 p_decay.eq(round_shift(gl * e_j, _FRAC)),
                                 p_j.eq(sw_j), sw_j.eq(sw_j + 1)]
                with m.Else():
                    m.d.sync += p_valid.eq(0)
                final_nz = Signal.like(last_nz)
                m.d.comb += final_nz.eq(last_nz)
                with m.If(p_valid):
                    m.d.comb += [wr.en.eq(1), wr.addr.eq(p_s)]
                    for i in range(na):
                        m.d.comb += wr.data[i].eq(Mux(p_a == i, q_sweep, row_a[i]))
                    for i in range(nk):
                        with m.If(p_j == i):
                            m.d.sync += te[i].eq(p_decay)
                    with m.If(p_decay != 0):
                        m.d.comb += final_nz.eq(p_j + 1)
                    m.d.sync += last_nz.eq(final_nz)
                with m.If((sw_j == n_tr) & p_valid):
                    m.d.sync += n_tr.eq(Mux(cut, 0, final_nz))
                    m.next = "IDLE"

            with m.State("ACT1"):
                explore = draw_u < epsilon
                a_rand = (draw_v * na) >> 16
                with m.If(s_ok(cur_s)):
                    m.d.sync += [lfsr.eq(leap), cur_a.eq(Mux(explore, a_rand, greedy_a)),
                                 act_explored.eq(explore)]
                with m.Else():
                    m.d.sync += [cur_a.eq(0), act_explored.eq(0), error.eq(error | ERR_STATE)]
                m.next = "ACT_OUT"

            with m.State("ACT_OUT"):
                m.d.comb += [
                    self.action.valid.eq(1),
                    self.action.payload.a.eq(cur_a),
                    self.action.payload.explored.eq(act_explored),
                    self.action.payload.error.eq(~s_ok(cur_s)),
                ]
                with m.If(self.action.ready):
                    m.next = "IDLE"

            with m.State("DUMP_OUT"):
                bad = ~s_ok(cur_s)
                m.d.comb += [
                    self.dump.valid.eq(1),
                    self.dump.payload.s.eq(cur_s),
                    self.dump.payload.error.eq(bad),
                ]
                for i in range(na):
                    m.d.comb += self.dump.payload.q[i].eq(Mux(bad, 0, row_a[i]))
                with m.If(self.dump.ready):
                    with m.If(bad):
                        m.d.sync += error.eq(error | ERR_STATE)
                    m.next = "IDLE"

            with m.State("CLEAR"):
                m.d.comb += [wr.en.eq(1), wr.addr.eq(clr_i), wr.data.eq(0)]
                m.d.sync += [clr_i.eq(clr_i + 1), n_tr.eq(0), timer.eq(0), error.eq(0)]
                with m.If(clr_i == ns - 1):
                    m.next = "IDLE"

        m.d.comb += self.busy.eq(~idle_exp | clear_pending)
        return m

    def _config_write(self, m, regs, error):
        """The register write offered on ``cfg`` (accepted this cycle)."""
        addr, value = self.cfg.payload.addr, self.cfg.payload.data
        checks = {
            Reg.ALPHA: value <= PARAM_ONE, Reg.GAMMA: value <= PARAM_ONE,
            Reg.LAMBDA: value <= PARAM_ONE, Reg.EPSILON: value <= PARAM_ONE,
            Reg.ALGORITHM: value < len(Algorithm), Reg.TRACE_MODE: value < len(TraceMode),
            Reg.SEED: value != 0,
        }
        with m.Switch(addr):
            for reg, ok in checks.items():
                with m.Case(reg):
                    with m.If(ok):
                        m.d.sync += regs[reg].eq(value)
                    with m.Else():
                        m.d.sync += error.eq(error | ERR_CONFIG)
            with m.Case(Reg.ERROR_CLEAR):
                m.d.sync += error.eq(0)


def default_core() -> Learner:
    """The default configuration (60 x 9 table, 16 traces, 100 Hz timer)."""
    return Learner(LearnerConfig())
