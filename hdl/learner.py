"""Reinforcement-learning datapath: Q-table, epsilon-greedy, reward of eq. 21, four updates.

The core computes exactly :class:`gaitcore.golden.learner_bittrue.LearnerBitTrue`.  It
serves one transaction at a time from an idle state, in this priority order: a pending
clear, a config write, a table-row load, a dump request, an experience, an action request
(so an action asked for together with an experience sees the updated table).  Two
architectures share the ports and the results (``Learner(arch=...)``): the pipelined one
described here, for throughput, and the sequential one (``_elaborate_sequential``), a
quarter of the area at 84 clocks per Q-learning or SARSA update and ``131 + 50 (n - 1)``
with traces (:func:`cycles_per_update`), which the gait controller uses.

Pipelined storage: the Q-table is one memory of ``n_states`` words, a word holding a whole row
(``n_actions`` values), so ``max_a' Q(s', a')`` and ``Q(s, a)`` come from two reads in the
same cycle (read port A for ``s``, B for ``s'``).  The trace list is ``max_traces``
registers of ``(s, a, e)`` kept in move-to-front order.

Cycles (clock edges from accepting an experience to accepting the next, inputs always
valid): Q-learning and SARSA 4, through an 8-stage pipeline that holds two updates at
once and forwards the rows they change (see ``elaborate``); Q(lambda) and SARSA(lambda)
``9 + 5 n`` with ``n`` the trace-list length after the visit (the update runs alone, then
5 clocks per list entry).  A ``TARGET`` experience passes through a wait state that also
waits for the 60/t divider if the timer changed less than :attr:`Learner.divider_cycles`
clocks ago; the divider works in the background, so at a tick rate far below the clock
it is always ready.  Action requests take 5 clocks plus the wait for ``action.ready``,
dump requests 3.
"""

from __future__ import annotations

from types import SimpleNamespace

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, Value, signed, unsigned
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden import lfsr as golden_lfsr
from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.learner import (
    PARAM_FMT, PARAM_ONE, Q_FMT, REWARD_FMT, TD_ERROR_FMT, TD_TARGET_FMT, TIMER_FMT,
    TRACE_FMT, Algorithm, Kind, LearnerConfig, LearnerParams, TraceMode, tie_order)

from .fixed import round_shift, shape

__all__ = ["Learner", "Reg", "ERR_STATE", "ERR_ACTION", "ERR_CONFIG", "ARCHS",
           "default_core", "sequential_core", "cycles_per_update"]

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


def _tie_flags(m: Module, values, name: str):
    """The pairwise comparisons of :func:`_tie_pick`, to be registered before the pick.

    With the values in :func:`tie_order`, ``ge[p, q]`` (``p < q``) says position ``p`` is
    at least position ``q``; all comparisons side by side, one comparator deep.
    """
    order = tie_order(len(values))
    n = len(order)
    ge = {}
    for p in range(n):
        for q in range(p + 1, n):
            ge[p, q] = Signal(name=f"{name}_ge{p}_{q}")
            m.d.comb += ge[p, q].eq(values[order[p]] >= values[order[q]])
    return ge


def _tie_pick(m: Module, values, ge, name: str):
    """Max and its index from registered values and comparisons (first maximum in tie order).

    Position ``p`` wins when it is greater than every earlier position and at least every
    later one; the winner's one-hot flag selects the value and the index.
    """
    order = tie_order(len(values))
    width = max(1, ceil_log2(len(values)))
    n = len(order)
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


def _csa_sum(m: Module, name: str, width: int, terms, cin=0):
    """``sum(terms) + cin`` (modulo ``2**width``, signed) with carry-save adders and one
    carry chain: Yosys would chain one carry chain per ``+``.  ``cin`` (one bit) rides in
    the free low bit of the last carry vector."""
    terms = list(terms)
    ops = []
    for k, t in enumerate(terms):
        s = Signal(signed(width), name=f"{name}_t{k}")
        m.d.comb += s.eq(t)
        ops.append(s)
    level = 0
    while len(ops) > 2:
        a, b, c = ops[:3]
        s = Signal(signed(width), name=f"{name}_s{level}")
        cy = Signal(signed(width), name=f"{name}_c{level}")
        m.d.comb += [s.eq(a ^ b ^ c), cy.eq((a & b) | (a & c) | (b & c))]
        shifted = Signal(signed(width), name=f"{name}_cs{level}")
        m.d.comb += shifted.eq(Cat(cin, cy[:-1]))
        cin = 0
        ops = ops[3:] + [s, shifted]
        level += 1
    out = Signal(signed(width), name=name)
    m.d.comb += out.eq(ops[0] + ops[1] + cin if len(ops) == 2 else ops[0] + cin)
    return out


def _saturate_fast(m: Module, value, fmt, name: str):
    """:func:`saturate` of a signed value to a signed format, by its top bits: in range
    when they all equal the sign, so no comparator carry chain follows the sum."""
    value = Value.cast(value)
    top = value[fmt.width - 1:]
    fits = Signal(name=f"{name}_fits")
    m.d.comb += fits.eq(top.all() | ~top.any())
    out = Signal(shape(fmt), name=name)
    m.d.comb += out.eq(Mux(fits, value[:fmt.width],
                           Mux(value[-1], fmt.min_int, fmt.max_int)))
    return out


def _split17(x):
    """``x = hi * 2**17 + lo`` with ``lo`` unsigned 17 bits, so each part fits one 18x18
    multiplier beside an unsigned 17-bit parameter."""
    return x[:17], x[17:].as_signed() if x.shape().signed else x[17:]


def _reward_divider(m: Module, cfg: LearnerConfig, div_want):
    """60/t of eq. 21 for the timer value ``div_want``: a restoring divider that restarts
    whenever its operand changes; returns ``(ready, code)``, ``ready`` once ``code`` is
    the reward for the current ``div_want`` (``divider_cycles`` clocks after a change)."""
    qbits = REWARD_FMT.width - 1
    num_const = 2 * cfg.reward_numerator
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
    return reward_ready, reward_code


#: The learner's architectures (:class:`Learner` ``arch``).
ARCHS = ("pipelined", "sequential")

#: Clocks of one product on the sequential learner's shift-and-add multiplier (one step per
#: multiplier bit, then the result is read).
_MUL_STEPS = TRACE_FMT.width


def _check_arch(arch) -> str:
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {', '.join(map(repr, ARCHS))}, got {arch!r}")
    return arch


def cycles_per_update(algorithm: Algorithm, n_traces: int = 0, arch: str = "pipelined",
                      n_actions: int = 9) -> int:
    """Sustained clocks per experience (``n_traces``: list length after the visit).

    Pipelined: 4 for Q-learning and SARSA, ``9 + 5 n`` with traces.  Sequential (every
    product is ``_MUL_STEPS + 1`` clocks on the one multiplier): a row scan of
    ``n_actions + 3`` clocks, then the gamma and alpha products, and for the trace
    algorithms the gamma * lambda product, ``n - 1`` list entries of two products each,
    one slot skipped (the visited pair's old place, the evicted entry or an empty slot) and
    the visited pair itself.
    """
    alg = Algorithm(algorithm)
    if _check_arch(arch) == "pipelined":
        return 9 + 5 * n_traces if alg.uses_traces else 4
    mul = _MUL_STEPS + 1
    one_step = 1 + (n_actions + 3) + 1 + 2 * mul + 1 + 1 + mul + 2
    if not alg.uses_traces:
        return one_step
    entry = 3 + 1 + mul + 2 + mul
    return one_step + mul + (n_traces - 1) * entry + 3 + mul


class Learner(wiring.Component):
    """Tabular Q-learning, SARSA, Q(lambda) and SARSA(lambda) core.

    Parameters
    ----------
    config : LearnerConfig
        Table size, trace-list length and timer tick rate.
    arch : {"pipelined", "sequential"}
        ``"pipelined"``: the throughput design (one Q/SARSA update every 4 clocks, a row per
        table word, 36 comparators for the greedy choice).  ``"sequential"``: the compact
        one (one value per table word, one comparator scanning the row, one shift-and-add
        multiplier for every product, the trace list in a memory walked entry by entry;
        :func:`cycles_per_update`).  Both compute the same, bit for bit, on the same ports.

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
    restart : In(1)
        Strobe: an episode begins; the timer restarts at 0 (nothing else changes, and a tick
        in the same clock is not counted).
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

    def __init__(self, config: LearnerConfig = LearnerConfig(), arch: str = "pipelined"):
        if not isinstance(config, LearnerConfig):
            raise TypeError(f"config must be a LearnerConfig, got {config!r}")
        self._arch = _check_arch(arch)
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
            "restart": In(1),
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
    def arch(self) -> str:
        return self._arch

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
        return cycles_per_update(algorithm, n_traces, self._arch, self._cfg.n_actions)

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
            "restart": {"format": None, "unit": "strobe",
                        "meaning": "an episode begins: the timer to 0"},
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
        if self._arch == "sequential":
            return self._elaborate_sequential(platform)
        return self._elaborate_pipelined(platform)

    def _elaborate_pipelined(self, platform):
        cfg = self._cfg
        ns, na, nk = cfg.n_states, cfg.n_actions, cfg.max_traces
        sb, ab = cfg.state_bits, cfg.action_bits
        qs = shape(Q_FMT)
        m = Module()

        # The read ports are not transparent: every read that can meet a write of the same
        # row in the same clock takes the row from the forwarding registers instead, which
        # keeps the block RAM's 5.8 ns clock-to-out free of bypass logic.
        m.submodules.table = table = memory.Memory(shape=self._row, depth=ns, init=[])
        wr = table.write_port()
        rd_a = table.read_port()
        rd_b = table.read_port()

        # --- registers -------------------------------------------------------------------
        (alpha, gamma, lam, epsilon, algorithm, trace_mode, lfsr, error, clear_pending,
         timer) = self._registers()
        m.d.comb += [self.error.eq(error), self.timer.eq(timer)]

        uses_traces = (algorithm == Algorithm.WATKINS) | (algorithm == Algorithm.SARSA_LAMBDA)
        on_max = (algorithm == Algorithm.Q) | (algorithm == Algorithm.WATKINS)

        t_acc = Signal(shape(TIMER_FMT))
        act_explored = Signal()
        act_s = Signal(sb)
        act_a = Signal(ab)
        clr_i = Signal(range(ns))

        div_want = Signal(shape(TIMER_FMT))
        reward_ready, reward_code = _reward_divider(m, cfg, div_want)

        # --- trace list --------------------------------------------------------------------
        ts = Array(Signal(sb, name=f"trace{i}_s") for i in range(nk))
        ta = Array(Signal(ab, name=f"trace{i}_a") for i in range(nk))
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
        # The leap and what the draw decides run free, two clocks behind the register: the
        # LFSR changes only in ACT3 and by a seed write, both at least 3 clocks before the
        # next ACT3 reads them.  v * n_actions as shifts and adds: Yosys would spend a
        # multiplier block on the constant.
        leap_r = Signal(golden_lfsr.LFSR_WIDTH)
        explore = Signal()
        a_rand = Signal(ab)
        m.d.sync += [leap_r.eq(leap), explore.eq(leap_r[16:32] < epsilon),
                     a_rand.eq(sum(leap_r[0:16] << k for k in range(na.bit_length())
                                   if na >> k & 1) >> 16)]

        # gamma * lambda for the trace decay: the parameters change only between
        # transactions, so a free-running two-clock product is always current when used.
        gl_p = Signal(2 * PARAM_FMT.width)
        gl = Signal(shape(PARAM_FMT))
        m.d.sync += [gl_p.eq(gamma * lam), gl.eq(round_shift(gl_p, _FRAC))]

        # --- the update pipeline -----------------------------------------------------------
        # One experience enters every 4 clocks and takes 8: front half F0-F3 (F0 accepts and
        # addresses the RAM, F1 registers the rows, F2 forwards and compares, F3 picks the
        # max), back half B0-B3 (gamma products, TD error, alpha product, new Q(s, a)), then
        # the row is written in the next B0.  So while update j is in its front half, j-1
        # is in its back half and j-2's row is being written ("w").  Every dependence on
        # them goes through the single value U each of them changes:
        #   * j-2's U (written in j's F0, so the RAM read misses it) is forwarded in F2;
        #   * j-1's U arrives at j's B0: Q(s, a) and the bootstrap take it there.  For the
        #     max, F2 leaves j-1's entry out and B0 takes max(E, U), using
        #     rs(gamma * max(E, U)) = max(rs(gamma * E), rs(gamma * U)) for gamma >= 0, so
        #     both products start at once and the choice comes after them.
        # Every datapath register below runs free; the control says when a value counts.
        ph = Signal(2)                     # clock of the four in the current half
        f_valid = Signal()
        b_valid = Signal()
        w_valid = Signal()

        f_s, f_sn = Signal(sb), Signal(sb)
        f_a, f_an = Signal(ab), Signal(ab)
        f_r = Signal(shape(REWARD_FMT))
        f_term = Signal()
        b_s, b_sn = Signal(sb), Signal(sb)
        b_a, b_an = Signal(ab), Signal(ab)
        b_r = Signal(shape(REWARD_FMT))
        b_term = Signal()
        w_s = Signal(sb)
        w_a = Signal(ab)
        u = Signal(qs)                     # the new Q(s, a) of the update at "w"

        # F1: the rows as read, and which entries the forwarding replaces.
        ra_raw = Signal(self._row)
        rb_raw = Signal(self._row)
        fa_sel = Signal(na)
        fb_sel = Signal(na)
        ex_sel = Signal(na)
        m.d.sync += [ra_raw.eq(rd_a.data), rb_raw.eq(rd_b.data)]
        for i in range(na):
            m.d.sync += [
                fa_sel[i].eq(w_valid & (f_s == w_s) & (w_a == i)),
                fb_sel[i].eq(w_valid & (f_sn == w_s) & (w_a == i)),
                ex_sel[i].eq(b_valid & on_max & (f_sn == b_s) & (b_a == i)),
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
        ge_c = _tie_flags(m, rbx_c, "max")
        ge = {k: Signal(name=f"max_ge{k[0]}_{k[1]}_r") for k in ge_c}
        ra_f = Signal(self._row)
        rbx = [Signal(qs, name=f"rbx{i}") for i in range(na)]
        q_sa_e = Signal(qs)
        q_nx_e = Signal(qs)
        m.d.sync += [ge[k].eq(v) for k, v in ge_c.items()]
        m.d.sync += [ra_f[i].eq(ra_fc[i]) for i in range(na)]
        m.d.sync += [rbx[i].eq(rbx_c[i]) for i in range(na)]
        m.d.sync += [q_sa_e.eq(Array(ra_fc)[f_a]), q_nx_e.eq(Array(rb_fc)[f_an])]

        # F3: the max and the greedy action.
        max_v, max_i = _tie_pick(m, rbx, ge, "max")
        e_boot = Signal(qs)
        m.d.comb += e_boot.eq(Mux(on_max, max_v, q_nx_e))

        # Back-half registers, loaded at the end of F3.
        b_row = Signal(self._row)
        b_e = Signal(qs)
        b_qsa = Signal(qs)
        b_qnx = Signal(qs)
        h_b = Signal()                     # s' is the row that j-1 writes
        h_bp = Signal()                    # (s', a') is j-1's entry
        h_ap = Signal()                    # (s, a) is j-1's entry
        h_asel = Signal(na)                # entries of row s that j-1 changes

        # B0: gamma products of E and of j-1's U, which of them counts, TD error's known
        # part, forwarded Q(s, a) and row.
        q_sa = Signal(qs)
        m.d.comb += q_sa.eq(Mux(h_ap, u, b_qsa))
        row_w = Signal(self._row)
        for i in range(na):
            m.d.comb += row_w[i].eq(Mux(h_asel[i], u, b_row[i]))
        e_lo, e_hi = _split17(b_e)
        u_lo, u_hi = _split17(u)
        pe_lo = Signal(34)
        pe_hi = Signal(signed(PARAM_FMT.width + 1 + e_hi.shape().width))
        pu_lo = Signal(34)
        pu_hi = Signal.like(pe_hi)
        sel_u = Signal()
        k_td = Signal(signed(REWARD_FMT.width + 1))
        greedy_next = Signal()
        q_sa_r = Signal(qs)
        m.d.sync += [
            q_sa_r.eq(q_sa),
            pe_lo.eq(gamma * e_lo), pe_hi.eq(gamma * e_hi),
            pu_lo.eq(gamma * u_lo), pu_hi.eq(gamma * u_hi),
            sel_u.eq(Mux(on_max, h_b & (u > b_e), h_bp)),
            k_td.eq(b_r - q_sa),
            greedy_next.eq(b_qnx == b_e),
        ]

        # B1: delta = r - Q(s, a) + rs(gamma * b) (no bootstrap at a terminal).
        g_lo = Signal(34)
        g_hi = Signal.like(pe_hi)
        m.d.comb += [
            g_lo.eq(Mux(b_term, 0, Mux(sel_u, pu_lo, pe_lo))),
            g_hi.eq(Mux(b_term, 0, Mux(sel_u, pu_hi, pe_hi))),
        ]
        delta_c = _csa_sum(m, "delta_c", TD_ERROR_FMT.width,
                           [k_td, g_hi << 1, g_lo >> _FRAC], g_lo[_FRAC - 1])
        delta = Signal(shape(TD_ERROR_FMT))
        m.d.sync += delta.eq(delta_c)

        # B2: alpha * delta.
        d_lo, d_hi = _split17(delta)
        pa_lo = Signal(34)
        pa_hi = Signal(signed(PARAM_FMT.width + 1 + d_hi.shape().width))
        m.d.sync += [pa_lo.eq(alpha * d_lo), pa_hi.eq(alpha * d_hi)]

        # B3: ad = rs(alpha * delta) and the new Q(s, a).
        ad_c = Signal(shape(TD_ERROR_FMT))
        m.d.comb += ad_c.eq((pa_hi << 1) + (pa_lo >> _FRAC) + pa_lo[_FRAC - 1])
        q_upd_c = _csa_sum(m, "q_upd_c", Q_FMT.width + 3,
                           [q_sa_r, pa_hi << 1, pa_lo >> _FRAC], pa_lo[_FRAC - 1])
        q_upd = _saturate_fast(m, q_upd_c, Q_FMT, "q_upd")
        ad = Signal(shape(TD_ERROR_FMT))
        w_row = Signal(self._row)

        # --- trace sweep: entry by entry, read, products, sums, new Q, write ---------------
        # The visit's place in the list and its new trace run free during the back half
        # (b_s, b_a and the list hold still then) and are used in TRACE_LIST.
        match = Signal(nk)
        for i in range(nk):
            m.d.sync += match[i].eq((i < n_tr) & (ts[i] == b_s) & (ta[i] == b_a))
        e_old = Signal(shape(TRACE_FMT))
        e_old_c = Signal(shape(TRACE_FMT))
        m.d.comb += e_old_c.eq(0)
        for i in range(nk):
            with m.If(match[i]):
                m.d.comb += e_old_c.eq(te[i])
        m.d.sync += e_old.eq(e_old_c)
        e_visit = Signal(shape(TRACE_FMT))
        e_plus = e_old + PARAM_ONE
        # An unsigned sum has only the upper rail (a lower-rail test would be constant).
        m.d.sync += e_visit.eq(Mux(trace_mode == TraceMode.ACCUMULATING,
                                   Mux(e_plus > TRACE_FMT.max_int, TRACE_FMT.max_int, e_plus),
                                   PARAM_ONE))
        sw_j = Signal(range(nk + 1))
        p_s = Signal(sb)
        p_a = Signal(ab)
        p_j = Signal(range(nk))
        p_e = Signal(shape(TRACE_FMT))
        last_nz = Signal(range(nk + 1))
        cut = Signal()
        ad_lo, ad_hi = _split17(ad)
        e_lo2, e_hi2 = _split17(p_e)
        # ad * e and gl * e from 18x18 parts (registered), summed with the rounding next.
        t_ll = Signal(34)
        t_hl = Signal(signed(ad_hi.shape().width + 18))
        t_lh = Signal(17 + e_hi2.shape().width)
        t_hh = Signal(signed(ad_hi.shape().width + e_hi2.shape().width + 1))
        t_gl = Signal(34)
        t_gh = Signal(17 + e_hi2.shape().width)
        m.d.sync += [t_ll.eq(ad_lo * e_lo2), t_hl.eq(ad_hi * e_lo2), t_lh.eq(ad_lo * e_hi2),
                     t_hh.eq(ad_hi * e_hi2), t_gl.eq(gl * e_lo2), t_gh.eq(gl * e_hi2)]
        inc_w = TD_ERROR_FMT.width + TRACE_FMT.width - _FRAC + 2
        p_inc_c = _csa_sum(m, "p_inc_c", inc_w,
                           [t_hh << 18, t_hl << 1, t_lh << 1, t_ll >> _FRAC], t_ll[_FRAC - 1])
        p_inc = Signal(signed(inc_w))
        p_decay = Signal(shape(TRACE_FMT))
        q_old = Signal(qs)
        q_new = Signal(qs)
        q_sum = Signal(signed(inc_w + 1))
        m.d.comb += q_sum.eq(q_old + p_inc)
        m.d.sync += [
            p_inc.eq(p_inc_c),
            p_decay.eq((t_gh << 1) + (t_gl >> _FRAC) + t_gl[_FRAC - 1]),
            q_old.eq(ra_raw[p_a]),
            q_new.eq(_saturate_fast(m, q_sum, Q_FMT, "q_new")),
        ]

        # Read addresses: in the states that can take an experience the RAM reads what is
        # offered, taken or not (a row read for nothing is never used), so the address does
        # not wait for the grant logic; elsewhere the latched f_s and f_sn (the sweep loads
        # f_s with the next entry's state before SWEEP_READ).
        m.d.comb += [rd_a.addr.eq(f_s), rd_b.addr.eq(f_sn), wr.en.eq(0), div_want.eq(timer)]
        offer_b = Signal(sb)
        m.d.comb += offer_b.eq(Mux(self.dump_req.valid, self.dump_req.payload.s,
                                   Mux(self.exp.valid, self.exp.payload.s_next,
                                       self.action_req.payload.s)))
        with m.If(self.clear):
            m.d.sync += clear_pending.eq(1)

        # The timer: ticks, saturating; restarted at terminals and clears (below).
        timer_next = Signal.like(timer)
        m.d.comb += timer_next.eq(Mux(self.tick & (timer != TIMER_FMT.max_int),
                                      timer + 1, timer))
        m.d.sync += timer.eq(timer_next)

        higher = clear_pending | self.cfg.valid | self.load.valid | self.dump_req.valid

        def s_ok(s):
            return s < ns

        def a_ok(a):
            return a < na

        def accept_experience(name, chained):
            """F0: take an experience if offered; returns (taken, taken and valid).

            A TARGET experience always passes through EXP_WAIT, where its 60/t is checked,
            so the grant never waits on the divider's comparison; a chained accept (while
            earlier updates are in flight) leaves it to the idle state.
            """
            p = self.exp.payload
            take = Signal(name=f"take_exp_{name}")
            enter = Signal(name=f"enter_exp_{name}")
            waits = p.kind == Kind.TARGET
            ok = ~higher & ~waits & ~uses_traces if chained else ~higher
            m.d.comb += [self.exp.ready.eq(ok), take.eq(self.exp.valid & ok)]
            good = s_ok(p.s) & s_ok(p.s_next) & a_ok(p.a) & a_ok(p.a_next)
            m.d.comb += enter.eq(take & good)
            with m.If(take):
                term = (p.kind == Kind.TARGET) | (p.kind == Kind.DANGER) | (
                    (p.kind == Kind.GIVEN) & p.terminal)
                with m.If(~good):
                    m.d.sync += error.eq(error | Mux(s_ok(p.s) & s_ok(p.s_next), 0, ERR_STATE)
                                         | Mux(a_ok(p.a) & a_ok(p.a_next), 0, ERR_ACTION))
                with m.Else():
                    m.d.sync += [
                        f_s.eq(p.s), f_a.eq(p.a), f_sn.eq(p.s_next), f_an.eq(p.a_next),
                        f_term.eq(term), t_acc.eq(timer), f_valid.eq(1),
                    ]
                    with m.Switch(p.kind):
                        with m.Case(Kind.NORMAL):
                            m.d.sync += f_r.eq(0)
                        with m.Case(Kind.TARGET):
                            m.d.sync += f_r.eq(reward_code)
                        with m.Case(Kind.DANGER):
                            m.d.sync += f_r.eq(REWARD_FMT.to_int(-1.0))
                        with m.Case(Kind.GIVEN):
                            m.d.sync += f_r.eq(p.r)
                    with m.If(term):
                        m.d.sync += timer.eq(self.tick)
                    if not chained:
                        with m.If(waits):
                            m.next = "EXP_WAIT"
                        with m.Else():
                            m.d.sync += ph.eq(1)
                            m.next = "PIPE"
            return take, enter

        with m.FSM():
            with m.State("IDLE"):
                idle = Signal(name="idle")
                m.d.comb += [
                    idle.eq(1), rd_a.addr.eq(self.exp.payload.s), rd_b.addr.eq(offer_b),
                    self.cfg.ready.eq(~clear_pending),
                    self.load.ready.eq(~clear_pending & ~self.cfg.valid),
                    self.dump_req.ready.eq(~clear_pending & ~self.cfg.valid & ~self.load.valid),
                ]
                take_exp, _ = accept_experience("idle", chained=False)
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
                    m.d.sync += [f_sn.eq(self.dump_req.payload.s),
                                 act_s.eq(self.dump_req.payload.s)]
                    m.next = "DUMP1"
                with m.Elif(take_exp):
                    pass
                with m.Elif(self.action_req.valid):
                    m.d.sync += [f_sn.eq(self.action_req.payload.s),
                                 act_s.eq(self.action_req.payload.s)]
                    m.next = "ACT1"

            with m.State("EXP_WAIT"):
                m.d.comb += div_want.eq(t_acc)
                with m.If(reward_ready):
                    m.d.sync += [f_r.eq(reward_code), ph.eq(1)]
                    m.next = "PIPE"

            with m.State("PIPE"):
                m.d.comb += [rd_a.addr.eq(self.exp.payload.s),
                             rd_b.addr.eq(self.exp.payload.s_next)]
                m.d.sync += ph.eq(ph + 1)
                with m.If(ph == 0):
                    with m.If(w_valid):
                        m.d.comb += [wr.en.eq(1), wr.addr.eq(w_s)]
                        for i in range(na):
                            m.d.comb += wr.data[i].eq(Mux(w_a == i, u, w_row[i]))
                    # Trace updates run alone: the sweep shares the RAM ports.
                    _, enter = accept_experience("chained", chained=True)
                    with m.If(~b_valid & ~enter):
                        m.d.sync += [w_valid.eq(0), ph.eq(0)]
                        m.next = "IDLE"
                with m.If(ph == 3):
                    m.d.sync += [
                        f_valid.eq(0), b_valid.eq(f_valid),
                        b_s.eq(f_s), b_a.eq(f_a), b_sn.eq(f_sn), b_an.eq(f_an),
                        b_r.eq(f_r), b_term.eq(f_term),
                        b_row.eq(ra_f), b_e.eq(e_boot), b_qsa.eq(q_sa_e), b_qnx.eq(q_nx_e),
                        h_b.eq(b_valid & (f_sn == b_s)),
                        h_bp.eq(b_valid & (f_sn == b_s) & (f_an == b_a)),
                        h_ap.eq(b_valid & (f_s == b_s) & (f_a == b_a)),
                        w_valid.eq(b_valid & ~uses_traces),
                        w_s.eq(b_s), w_a.eq(b_a), w_row.eq(row_w), u.eq(q_upd), ad.eq(ad_c),
                    ]
                    for i in range(na):
                        m.d.sync += h_asel[i].eq(b_valid & (f_s == b_s) & (b_a == i))
                    with m.If(b_valid & uses_traces):
                        m.d.sync += b_valid.eq(0)
                        m.next = "TRACE_LIST"

            with m.State("TRACE_LIST"):
                # (s, a) moves to the front of the list; ad, gl and the cut are known.
                m.d.sync += [sw_j.eq(0), last_nz.eq(0), f_s.eq(b_s),
                             cut.eq(b_term | ((algorithm == Algorithm.WATKINS)
                                              & ~greedy_next))]
                m.d.sync += [ts[0].eq(b_s), ta[0].eq(b_a), te[0].eq(e_visit)]
                for i in range(1, nk):
                    stays = Signal(name=f"trace{i}_stays")
                    m.d.comb += stays.eq(match[:i].any())
                    with m.If(~stays):
                        m.d.sync += [ts[i].eq(ts[i - 1]), ta[i].eq(ta[i - 1]),
                                     te[i].eq(te[i - 1])]
                with m.If(~match.any() & (n_tr != nk)):
                    m.d.sync += n_tr.eq(n_tr + 1)
                m.next = "SWEEP_READ"

            # The row read for SWEEP_READ stays in ra_raw until SWEEP_WRITE (no write between).
            with m.State("SWEEP_READ"):
                m.d.sync += [p_s.eq(ts[sw_j]), p_a.eq(ta[sw_j]), p_e.eq(te[sw_j]),
                             p_j.eq(sw_j), sw_j.eq(sw_j + 1)]
                m.next = "SWEEP_MUL"

            with m.State("SWEEP_MUL"):
                m.next = "SWEEP_SUM"

            with m.State("SWEEP_SUM"):
                m.next = "SWEEP_ADD"

            with m.State("SWEEP_ADD"):
                m.next = "SWEEP_WRITE"

            with m.State("SWEEP_WRITE"):
                m.d.comb += [wr.en.eq(1), wr.addr.eq(p_s)]
                for i in range(na):
                    m.d.comb += wr.data[i].eq(Mux(p_a == i, q_new, ra_raw[i]))
                for i in range(nk):
                    with m.If(p_j == i):
                        m.d.sync += te[i].eq(p_decay)
                final_nz = Signal.like(last_nz)
                m.d.comb += final_nz.eq(Mux(p_decay != 0, p_j + 1, last_nz))
                m.d.sync += last_nz.eq(final_nz)
                with m.If(sw_j == n_tr):
                    m.d.sync += n_tr.eq(Mux(cut, 0, final_nz))
                    m.next = "IDLE"
                with m.Else():
                    m.d.sync += f_s.eq(ts[sw_j])
                    m.next = "SWEEP_READ"

            with m.State("ACT1"):
                m.next = "ACT2"

            with m.State("ACT2"):
                m.next = "ACT3"

            with m.State("ACT3"):
                with m.If(s_ok(act_s)):
                    m.d.sync += [lfsr.eq(leap_r), act_a.eq(Mux(explore, a_rand, max_i)),
                                 act_explored.eq(explore)]
                with m.Else():
                    m.d.sync += [act_a.eq(0), act_explored.eq(0), error.eq(error | ERR_STATE)]
                m.next = "ACT_OUT"

            with m.State("ACT_OUT"):
                m.d.comb += [
                    self.action.valid.eq(1),
                    self.action.payload.a.eq(act_a),
                    self.action.payload.explored.eq(act_explored),
                    self.action.payload.error.eq(~s_ok(act_s)),
                ]
                with m.If(self.action.ready):
                    m.next = "IDLE"

            with m.State("DUMP1"):
                m.next = "DUMP_OUT"

            with m.State("DUMP_OUT"):
                bad = ~s_ok(act_s)
                m.d.comb += [
                    self.dump.valid.eq(1),
                    self.dump.payload.s.eq(act_s),
                    self.dump.payload.error.eq(bad),
                ]
                for i in range(na):
                    m.d.comb += self.dump.payload.q[i].eq(Mux(bad, 0, rb_raw[i]))
                with m.If(self.dump.ready):
                    with m.If(bad):
                        m.d.sync += error.eq(error | ERR_STATE)
                    m.next = "IDLE"

            with m.State("CLEAR"):
                m.d.comb += [wr.en.eq(1), wr.addr.eq(clr_i), wr.data.eq(0)]
                m.d.sync += [clr_i.eq(clr_i + 1), n_tr.eq(0), timer.eq(0), error.eq(0)]
                with m.If(clr_i == ns - 1):
                    m.next = "IDLE"

        m.d.comb += self.busy.eq(~idle | clear_pending)
        # Last, so that it wins over a tick and a terminal's restart in the same clock.
        with m.If(self.restart):
            m.d.sync += timer.eq(0)
        return m

    def _elaborate_sequential(self, platform):
        """The compact learner: one state machine, one value at a time.

        An experience is: a scan of ``Q(s, a)`` and row ``s'`` (max, greedy action,
        ``Q(s', a')``), ``rs(gamma * b)``, ``delta``, ``ad = rs(alpha * delta)``; for the
        trace algorithms ``gl = rs(gamma * lambda)`` and a walk over the old trace list, each
        kept entry's ``Q += rs(ad * e)`` and ``e <- rs(gl * e)`` written to its new place in
        the other half of the list memory; last the visited pair, with ``e = 1`` for
        Q-learning and SARSA (``rs(ad * 2**16) = ad``, so one path serves all four).
        """
        cfg = self._cfg
        ns, na, nk = cfg.n_states, cfg.n_actions, cfg.max_traces
        sb, ab = cfg.state_bits, cfg.action_bits
        kb = max(1, ceil_log2(nk))
        qs = shape(Q_FMT)
        m = Module()

        # Q(s, a) at word Cat(a, s): no adder in any address, and for 9 actions the unused
        # 7 words of 16 still fit the same two block RAMs as 540 packed words would.
        # Two memories side by side, 18 bits and the rest: each is one 1024 x 18 (2048 x 9)
        # block for the default table, where one 24-bit memory of 960 words became two
        # 512 x 36 blocks and a multiplexer after their slow clock-to-out.
        depth = ns << ab
        m.submodules.table_lo = table_lo = memory.Memory(shape=18, depth=depth, init=[])
        m.submodules.table_hi = table_hi = memory.Memory(shape=Q_FMT.width - 18, depth=depth,
                                                         init=[])
        # Separate signals, not one struct: Yosys writes a struct assigned in parts as a
        # `reg` with a bare `always @*` per part, which Icarus never runs while its inputs
        # keep their initial values (the first write to word 0 went to address X).
        wr = SimpleNamespace(en=Signal(), addr=Signal(sb + ab), data=Signal(qs))
        rd = SimpleNamespace(addr=Signal(sb + ab), data=Signal(qs))
        for k, (mem, bits) in enumerate(((table_lo, slice(0, 18)),
                                         (table_hi, slice(18, Q_FMT.width)))):
            w, r = mem.write_port(), mem.read_port()
            m.d.comb += [w.en.eq(wr.en), w.addr.eq(wr.addr), w.data.eq(wr.data[bits]),
                         r.addr.eq(rd.addr), rd.data[bits].eq(r.data)]
        # The trace list in two halves (Cat(index, half)): a walk reads one and writes the
        # other, so moving the visited pair to the front needs no shifting in place.
        entry = data.StructLayout({"s": unsigned(sb), "a": unsigned(ab),
                                   "e": shape(TRACE_FMT)})
        m.submodules.traces = traces = memory.Memory(shape=entry, depth=2 << kb, init=[])
        twr = traces.write_port()
        trd = traces.read_port()

        # --- registers -------------------------------------------------------------------
        (alpha, gamma, lam, epsilon, algorithm, trace_mode, lfsr, error, clear_pending,
         timer) = self._registers()
        n_tr = Signal(range(nk + 1))
        m.d.comb += [self.error.eq(error), self.timer.eq(timer), self.n_traces.eq(n_tr)]
        uses_traces = (algorithm == Algorithm.WATKINS) | (algorithm == Algorithm.SARSA_LAMBDA)
        on_max = (algorithm == Algorithm.Q) | (algorithm == Algorithm.WATKINS)

        # The divider works on t_acc, which follows the timer while idle and holds the
        # accepted experience's value after: a register, not a state-selected multiplexer,
        # in front of the divider's restart test.
        t_acc = Signal(shape(TIMER_FMT))
        reward_ready, reward_code = _reward_divider(m, cfg, t_acc)

        # The experience, the action or dump request in service.
        f_s, f_sn, act_s = Signal(sb), Signal(sb), Signal(sb)
        f_a, f_an = Signal(ab), Signal(ab)
        f_r = Signal(shape(REWARD_FMT))
        f_term = Signal()
        bad_s = Signal()
        act_a = Signal(ab)
        act_explored = Signal()
        leap_k = Signal(range(golden_lfsr.LEAP))

        # --- the shift-and-add multiplier: rs(A * B, 16), A signed, B unsigned ------------
        # Right-shifting form: each step adds A (B's low bit set) to the high half and shifts
        # one product bit into the low half.  Rounding half up is a carry into the step
        # that makes product bit 15; a carry is the low bit of an operand one bit wider.
        mul_a = Signal(shape(TD_ERROR_FMT))
        mul_h = Signal(signed(TD_ERROR_FMT.width + 1))
        mul_l = Signal(_MUL_STEPS)
        mul_cnt = Signal(range(_MUL_STEPS + 1))
        mul_go = Signal()
        mul_a_in = Signal(shape(TD_ERROR_FMT))
        mul_b_in = Signal(_MUL_STEPS)
        mul_done = Signal()
        mul_res = Signal(signed(TD_ERROR_FMT.width + 1 + _MUL_STEPS - _FRAC))
        addend = Signal(signed(TD_ERROR_FMT.width + 1))
        step_sum = Signal(signed(TD_ERROR_FMT.width + 3))
        rnd = Signal()
        m.d.comb += [
            mul_done.eq(mul_cnt == 0),
            mul_res.eq(Cat(mul_l[_FRAC:], mul_h)),
            addend.eq(Mux(mul_l[0], mul_a, 0)),
            rnd.eq(mul_cnt == _MUL_STEPS - _FRAC + 1),
            step_sum.eq(Cat(rnd, mul_h).as_signed() + Cat(Const(1, 1), addend).as_signed()),
        ]
        with m.If(mul_go):
            m.d.sync += [mul_a.eq(mul_a_in), mul_l.eq(mul_b_in), mul_h.eq(0),
                         mul_cnt.eq(_MUL_STEPS)]
        with m.Elif(~mul_done):
            m.d.sync += [mul_h.eq(step_sum[2:]), mul_l.eq(Cat(mul_l[1:], step_sum[1])),
                         mul_cnt.eq(mul_cnt - 1)]

        # --- row scan: Q(s, a) first, then row `scan_row` in tie order -------------------
        # Read, register the word, compare: the block RAM's clock-to-out ends in a register.
        order = Array(Const(v, ab) for v in (0, *tie_order(na)))
        scan_on = Signal()
        scan_k = Signal(range(na + 1))
        scan_row = Signal(sb)
        d1_ok, d2_ok = Signal(), Signal()
        d1_k, d2_k = Signal.like(scan_k), Signal.like(scan_k)
        d1_col, d2_col = Signal(ab), Signal(ab)
        q_rd = Signal(qs)
        best = Signal(qs)
        best_i = Signal(ab)
        q_sa = Signal(qs)
        q_next = Signal(qs)
        rows = Array(Signal(qs, name=f"dump_q{i}") for i in range(na))
        scan_last = Signal()
        cur_s = Signal(sb)
        cur_a = Signal(ab)
        m.d.comb += [
            rd.addr.eq(Mux(scan_on, Mux(scan_k == 0, Cat(f_a, f_s), Cat(order[scan_k], scan_row)),
                           Cat(cur_a, cur_s))),
            scan_last.eq(d2_ok & (d2_k == na)),
        ]
        m.d.sync += [d1_ok.eq(scan_on), d1_k.eq(scan_k), d1_col.eq(order[scan_k]),
                     d2_ok.eq(d1_ok), d2_k.eq(d1_k), d2_col.eq(d1_col), q_rd.eq(rd.data)]
        # Datapath registers load under one enable each, outside the state machine, so
        # that Yosys sees a clock enable and one data input, not a multiplexer per state.
        scan_go = Signal()
        scan_row_in = Signal(sb)
        with m.If(scan_go):
            m.d.sync += [scan_on.eq(1), scan_k.eq(0), scan_row.eq(scan_row_in),
                         best.eq(Q_FMT.min_int), best_i.eq(tie_order(na)[0])]
        with m.Elif(scan_on):
            m.d.sync += scan_k.eq(scan_k + 1)
            with m.If(scan_k == na):
                m.d.sync += scan_on.eq(0)
        masked = Signal(qs)
        m.d.comb += masked.eq(Mux(bad_s, 0, q_rd))
        # q_rd > best as the sign of a difference: a carry chain, where Yosys and ABC made
        # the comparison a LUT tree repeated for every bit of `best`.
        best_diff = Signal(signed(Q_FMT.width + 1))
        m.d.comb += best_diff.eq(best - q_rd)
        with m.If(d2_ok):
            with m.If(d2_k == 0):
                m.d.sync += q_sa.eq(q_rd)
            with m.Else():
                with m.If(best_diff[-1]):
                    m.d.sync += [best.eq(q_rd), best_i.eq(d2_col)]
                with m.If(d2_col == f_an):
                    m.d.sync += q_next.eq(q_rd)
                # Every scan fills the dump row; only a dump shows it (zeros for a bad s).
                for i in range(na):
                    with m.If(d2_col == i):
                        m.d.sync += rows[i].eq(masked)

        def start_scan(row):
            m.d.comb += [scan_go.eq(1), scan_row_in.eq(row)]

        # --- the update ----------------------------------------------------------------
        k_td = Signal(signed(REWARD_FMT.width + 1))
        greedy_next = Signal()
        ad = Signal(shape(TD_ERROR_FMT))
        gl = Signal(shape(PARAM_FMT))
        cut = Signal()
        q_new = Signal(qs)
        # Q + rs(ad * e) is registered before its saturation: the sum's carry chain and the
        # rail test do not fit one clock at 115 MHz.
        q_sum = Signal(signed(mul_res.shape().width + 1))
        q_new_load = Signal()
        q_new_zero = Signal()
        with m.If(q_new_zero):
            m.d.sync += q_new.eq(0)
        with m.Elif(q_new_load):
            m.d.sync += q_new.eq(_saturate_fast(m, q_sum, Q_FMT, "q_new_c"))
        # The entry in service: a listed pair, or the visited pair (`visiting`).
        cur_e = Signal(shape(TRACE_FMT))
        cur_p = Signal(kb)
        visiting = Signal()
        j = Signal(kb)
        found = Signal()
        skipped = Signal()
        e_old = Signal(shape(TRACE_FMT))
        last_nz = Signal(range(nk + 1))
        bank = Signal()
        e_plus = Signal(TRACE_FMT.width + 1)
        e_visit = Signal(shape(TRACE_FMT))
        m.d.comb += [
            e_plus.eq(e_old + PARAM_ONE),
            # An unsigned sum has only the upper rail.
            e_visit.eq(Mux(uses_traces & (trace_mode == TraceMode.ACCUMULATING),
                           Mux(e_plus > TRACE_FMT.max_int, TRACE_FMT.max_int, e_plus),
                           PARAM_ONE)),
            trd.addr.eq(Cat(j, bank)),
            wr.addr.eq(Cat(cur_a, cur_s)),
            wr.data.eq(q_new),
            twr.addr.eq(Cat(cur_p, ~bank)),
            twr.data.s.eq(cur_s), twr.data.a.eq(cur_a), twr.data.e.eq(mul_res),
        ]
        listed = trd.data
        phantom = Signal()
        match = Signal()
        evict = Signal()
        m.d.comb += [
            phantom.eq(j == n_tr),
            match.eq(~phantom & (listed.s == f_s) & (listed.a == f_a)),
            evict.eq(~found & (j == nk - 1)),
        ]
        e_new = mul_res[:TRACE_FMT.width]
        nz_next = Signal.like(last_nz)
        m.d.comb += nz_next.eq(Mux((e_new != 0) & (cur_p + 1 > last_nz), cur_p + 1, last_nz))

        # The timer: ticks, saturating; restarted at terminals, clears and `restart`.
        m.d.sync += timer.eq(Mux(self.tick & (timer != TIMER_FMT.max_int), timer + 1, timer))
        with m.If(self.clear):
            m.d.sync += clear_pending.eq(1)

        higher = clear_pending | self.cfg.valid | self.load.valid | self.dump_req.valid

        def s_ok(s):
            return s < ns

        def a_ok(a):
            return a < na

        # The answers' payloads are the registers themselves, valid or not (no gating).
        m.d.comb += [self.dump.payload.s.eq(act_s), self.dump.payload.error.eq(bad_s),
                     self.action.payload.a.eq(act_a),
                     self.action.payload.explored.eq(act_explored),
                     self.action.payload.error.eq(bad_s)]
        m.d.comb += [self.dump.payload.q[i].eq(rows[i]) for i in range(na)]

        with m.FSM():
            with m.State("IDLE"):
                idle = Signal(name="idle")
                p = self.exp.payload
                m.d.sync += t_acc.eq(timer)
                m.d.comb += [
                    idle.eq(1),
                    self.cfg.ready.eq(~clear_pending),
                    # A bad row is refused at once; a good one is taken after its last word.
                    self.load.ready.eq(~clear_pending & ~self.cfg.valid
                                       & ~s_ok(self.load.payload.s)),
                    self.dump_req.ready.eq(~clear_pending & ~self.cfg.valid & ~self.load.valid),
                    self.exp.ready.eq(~higher),
                    self.action_req.ready.eq(~higher & ~self.exp.valid),
                ]
                with m.If(clear_pending):
                    m.d.comb += q_new_zero.eq(1)
                    m.d.sync += [clear_pending.eq(self.clear), cur_s.eq(0), cur_a.eq(0)]
                    m.next = "CLEAR"
                with m.Elif(self.cfg.valid):
                    self._config_write(m, {
                        Reg.ALPHA: alpha, Reg.GAMMA: gamma, Reg.LAMBDA: lam,
                        Reg.EPSILON: epsilon, Reg.ALGORITHM: algorithm,
                        Reg.TRACE_MODE: trace_mode, Reg.SEED: lfsr}, error)
                with m.Elif(self.load.valid):
                    with m.If(s_ok(self.load.payload.s)):
                        m.d.sync += [cur_s.eq(self.load.payload.s), cur_a.eq(0)]
                        m.next = "LOAD"
                    with m.Else():
                        m.d.sync += error.eq(error | ERR_STATE)
                with m.Elif(self.dump_req.valid):
                    s = self.dump_req.payload.s
                    m.d.sync += [act_s.eq(s), bad_s.eq(~s_ok(s))]
                    start_scan(Mux(s_ok(s), s, 0))
                    m.next = "DUMP_SCAN"
                with m.Elif(self.exp.valid):
                    good = s_ok(p.s) & s_ok(p.s_next) & a_ok(p.a) & a_ok(p.a_next)
                    with m.If(~good):
                        m.d.sync += error.eq(error | Mux(s_ok(p.s) & s_ok(p.s_next), 0, ERR_STATE)
                                             | Mux(a_ok(p.a) & a_ok(p.a_next), 0, ERR_ACTION))
                    with m.Else():
                        term = (p.kind == Kind.TARGET) | (p.kind == Kind.DANGER) | (
                            (p.kind == Kind.GIVEN) & p.terminal)
                        m.d.sync += [f_s.eq(p.s), f_a.eq(p.a), f_sn.eq(p.s_next),
                                     f_an.eq(p.a_next), f_term.eq(term), bad_s.eq(0),
                                     visiting.eq(0)]
                        with m.Switch(p.kind):
                            with m.Case(Kind.NORMAL):
                                m.d.sync += f_r.eq(0)
                            with m.Case(Kind.DANGER):
                                m.d.sync += f_r.eq(REWARD_FMT.to_int(-1.0))
                            with m.Case(Kind.GIVEN):
                                m.d.sync += f_r.eq(p.r)
                        with m.If(term):
                            m.d.sync += timer.eq(self.tick)
                        with m.If(p.kind == Kind.TARGET):
                            m.next = "EXP_WAIT"
                        with m.Else():
                            start_scan(p.s_next)
                            m.next = "SCAN"
                with m.Elif(self.action_req.valid):
                    s = self.action_req.payload.s
                    m.d.sync += [act_s.eq(s), bad_s.eq(~s_ok(s))]
                    with m.If(s_ok(s)):
                        start_scan(s)
                        m.d.sync += leap_k.eq(0)
                        m.next = "ACT_SCAN"
                    with m.Else():
                        m.d.sync += [act_a.eq(0), act_explored.eq(0),
                                     error.eq(error | ERR_STATE)]
                        m.next = "ACT_OUT"

            with m.State("CLEAR"):
                m.d.comb += wr.en.eq(1)
                m.d.sync += [Cat(cur_a, cur_s).eq(Cat(cur_a, cur_s) + 1), n_tr.eq(0),
                             timer.eq(0), error.eq(0)]
                with m.If(Cat(cur_a, cur_s) == (ns << ab) - 1):
                    m.next = "IDLE"

            with m.State("LOAD"):
                m.d.comb += [wr.en.eq(1), wr.data.eq(self.load.payload.q[cur_a])]
                m.d.sync += cur_a.eq(cur_a + 1)
                with m.If(cur_a == na - 1):
                    m.d.comb += self.load.ready.eq(1)
                    m.next = "IDLE"

            with m.State("DUMP_SCAN"):
                with m.If(scan_last):
                    m.next = "DUMP_OUT"

            with m.State("DUMP_OUT"):
                m.d.comb += self.dump.valid.eq(1)
                with m.If(self.dump.ready):
                    with m.If(bad_s):
                        m.d.sync += error.eq(error | ERR_STATE)
                    m.next = "IDLE"

            with m.State("ACT_SCAN"):
                # LEAP single LFSR steps (one per clock) while the row is scanned.
                m.d.sync += [lfsr.eq((lfsr >> 1) ^ Mux(lfsr[0], golden_lfsr.LFSR_TAPS, 0)),
                             leap_k.eq(leap_k + 1)]
                with m.If(leap_k == golden_lfsr.LEAP - 1):
                    m.next = "ACT_DECIDE"

            with m.State("ACT_DECIDE"):
                explore = lfsr[16:32] < epsilon
                a_rand = sum(lfsr[0:16] << k for k in range(na.bit_length()) if na >> k & 1) >> 16
                m.d.sync += [act_a.eq(Mux(explore, a_rand, best_i)), act_explored.eq(explore)]
                m.next = "ACT_OUT"

            with m.State("ACT_OUT"):
                m.d.comb += self.action.valid.eq(1)
                with m.If(self.action.ready):
                    m.next = "IDLE"

            with m.State("EXP_WAIT"):
                with m.If(reward_ready):
                    m.d.sync += f_r.eq(reward_code)
                    start_scan(f_sn)
                    m.next = "SCAN"

            with m.State("SCAN"):
                with m.If(scan_last):
                    m.next = "G_START"

            with m.State("G_START"):
                m.d.comb += [mul_go.eq(1), mul_a_in.eq(Mux(on_max, best, q_next)),
                             mul_b_in.eq(gamma)]
                m.d.sync += [k_td.eq(f_r - q_sa), greedy_next.eq(q_next == best)]
                m.next = "G_WAIT"

            with m.State("G_WAIT"):
                with m.If(mul_done):
                    m.d.comb += [mul_go.eq(1), mul_a_in.eq(k_td + Mux(f_term, 0, mul_res)),
                                 mul_b_in.eq(alpha)]
                    m.next = "AD_WAIT"

            with m.State("AD_WAIT"):
                with m.If(mul_done):
                    m.d.sync += [ad.eq(mul_res), j.eq(0), found.eq(0), skipped.eq(0),
                                 e_old.eq(0), last_nz.eq(0),
                                 cut.eq(f_term | ((algorithm == Algorithm.WATKINS)
                                                  & ~greedy_next))]
                    with m.If(uses_traces):
                        m.d.comb += [mul_go.eq(1), mul_a_in.eq(gamma), mul_b_in.eq(lam)]
                        m.next = "GL_WAIT"
                    with m.Else():
                        m.next = "VISIT"

            with m.State("GL_WAIT"):
                with m.If(mul_done):
                    m.d.sync += gl.eq(mul_res)
                    m.next = "TR_READ"

            with m.State("TR_READ"):
                m.next = "TR_GOT"

            with m.State("TR_GOT"):
                m.d.sync += [cur_s.eq(listed.s), cur_a.eq(listed.a), cur_e.eq(listed.e),
                             cur_p.eq(Mux(found, j, j + 1))]
                with m.If(match):
                    m.d.sync += [found.eq(1), e_old.eq(listed.e)]
                with m.If(match | evict):
                    m.d.sync += skipped.eq(1)
                with m.If(phantom | match | evict):
                    m.next = "TR_NEXT"
                with m.Else():
                    m.next = "ENTRY"

            with m.State("TR_NEXT"):
                with m.If((j + 1 < n_tr) | ((j + 1 == n_tr) & ~skipped)):
                    m.d.sync += j.eq(j + 1)
                    m.next = "TR_READ"
                with m.Else():
                    m.next = "VISIT"

            with m.State("VISIT"):
                m.d.sync += [cur_s.eq(f_s), cur_a.eq(f_a), cur_e.eq(e_visit), cur_p.eq(0),
                             visiting.eq(1)]
                m.next = "ENTRY"

            with m.State("ENTRY"):
                m.d.comb += [mul_go.eq(1), mul_a_in.eq(ad), mul_b_in.eq(cur_e)]
                m.next = "ENTRY_WAIT"

            with m.State("ENTRY_WAIT"):
                with m.If(mul_done):
                    m.d.sync += q_sum.eq(q_rd + mul_res)
                    m.next = "ENTRY_SAT"

            with m.State("ENTRY_SAT"):
                m.d.comb += q_new_load.eq(1)
                m.next = "ENTRY_WRITE"

            with m.State("ENTRY_WRITE"):
                m.d.comb += wr.en.eq(1)
                with m.If(uses_traces):
                    m.d.comb += [mul_go.eq(1), mul_a_in.eq(gl), mul_b_in.eq(cur_e)]
                    m.next = "DECAY_WAIT"
                with m.Else():
                    m.next = "IDLE"

            with m.State("DECAY_WAIT"):
                with m.If(mul_done):
                    m.d.comb += twr.en.eq(1)
                    m.d.sync += last_nz.eq(nz_next)
                    with m.If(visiting):
                        m.d.sync += [n_tr.eq(Mux(cut, 0, nz_next)), bank.eq(~bank)]
                        m.next = "IDLE"
                    with m.Else():
                        m.next = "TR_NEXT"

        m.d.comb += self.busy.eq(~idle | clear_pending)
        # Last, so that it wins over a tick and a terminal's restart in the same clock.
        with m.If(self.restart):
            m.d.sync += timer.eq(0)
        return m

    @staticmethod
    def _registers():
        """The registers both architectures keep: the parameters (at their defaults), the
        LFSR, the error flags, a pending clear and the episode timer."""
        defaults = LearnerParams()
        codes = defaults.codes()
        return (Signal(shape(PARAM_FMT), init=codes["alpha"], name="alpha"),
                Signal(shape(PARAM_FMT), init=codes["gamma"], name="gamma"),
                Signal(shape(PARAM_FMT), init=codes["lam"], name="lam"),
                Signal(shape(PARAM_FMT), init=codes["epsilon"], name="epsilon"),
                Signal(2, init=int(defaults.algorithm), name="algorithm"),
                Signal(1, init=int(defaults.trace_mode), name="trace_mode"),
                Signal(golden_lfsr.LFSR_WIDTH, init=golden_lfsr.LFSR_DEFAULT_SEED,
                       name="lfsr"),
                Signal(3, name="error"), Signal(name="clear_pending"),
                Signal(shape(TIMER_FMT), name="timer"))

    def _config_write(self, m, regs, error):
        """The register write offered on ``cfg`` (accepted this cycle)."""
        addr, value = self.cfg.payload.addr, self.cfg.payload.data

        def below_pow2(n):
            # By the zero bits above, not a 32-bit comparator (n is a power of two).
            assert n & (n - 1) == 0
            return ~value[ceil_log2(n):].any()

        # value <= 2**16: below 2**17, and 2**16 itself only with no lower bit set.
        param_ok = Signal()
        m.d.comb += param_ok.eq(below_pow2(2 * PARAM_ONE)
                                & ~(value[_FRAC] & value[:_FRAC].any()))
        checks = {
            Reg.ALPHA: param_ok, Reg.GAMMA: param_ok, Reg.LAMBDA: param_ok,
            Reg.EPSILON: param_ok, Reg.ALGORITHM: below_pow2(len(Algorithm)),
            Reg.TRACE_MODE: below_pow2(len(TraceMode)), Reg.SEED: value.any(),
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
    """The default configuration (60 x 9 table, 16 traces, 100 Hz timer), pipelined."""
    return Learner(LearnerConfig())


def sequential_core() -> Learner:
    """The default configuration on the sequential architecture."""
    return Learner(LearnerConfig(), arch="sequential")
