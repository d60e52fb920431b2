"""What both learner architectures share: registers, error codes, experience decoding, the
episode timer, the 60/t divider, the tie rule, the epsilon draw and the adder helpers.

Names here are public to the package's modules; :mod:`gaitcore.hdl.learner` exports only
the learner's own API.
"""

from __future__ import annotations

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, Value, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden import lfsr as golden_lfsr
from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.learner import (ERR_ACTION, ERR_CONFIG, ERR_STATE, PARAM_FMT, PARAM_ONE,
                                     Q_FMT, REWARD_FMT, TIMER_FMT, TRACE_FMT, Algorithm, Kind,
                                     LearnerConfig, LearnerParams, Reg, TraceMode, tie_order)

from ..fixed import shape

#: Fraction bits of a parameter: ``rs(x * p)`` shifts by this much.
FRAC = PARAM_FMT.frac_bits

#: The learner's architectures (:class:`~gaitcore.hdl.learner.Learner` ``arch``).
ARCHS = ("pipelined", "sequential")

# The register map (Reg) and the error bits (ERR_*) are the models'
# (gaitcore.golden.learner), imported above for the architectures and the package.


def row_layout(config: LearnerConfig) -> data.ArrayLayout:
    """A row of the Q-table (``load`` and ``dump`` payloads; a pipelined table word)."""
    return data.ArrayLayout(shape(Q_FMT), config.n_actions)


def check_arch(arch) -> str:
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {', '.join(map(repr, ARCHS))}, got {arch!r}")
    return arch


# --- registers ---------------------------------------------------------------------------

class ArchBuild:
    """What the builders of both architectures share: they hold the learner's ports as
    ``io``, its configuration as ``cfg`` and the register set as ``regs``."""

    def higher(self):
        """A transaction that goes before an experience is offered."""
        io = self.io
        return (self.regs.clear_pending | self.regs.flush_pending | io.cfg.valid
                | io.load.valid | io.dump_req.valid)

    def flush_on_restart(self) -> None:
        """The restart strobe empties the trace list once no update is in flight: it sets
        ``flush_pending``, which holds experiences back (:meth:`higher`) until the idle
        state empties the list (:meth:`flush`).  Call after the state machine,
        so that a strobe in the clock of a flush keeps the flag up."""
        with self.m.If(self.io.restart):
            self.m.d.sync += self.regs.flush_pending.eq(1)

    def flush(self, *n_tr) -> None:
        """The idle state's branch for a pending restart, in its chain of transactions
        after those of :meth:`higher` and before the experience: the trace list empties
        (every table's, ``n_tr`` one length register per table)."""
        self.m.d.sync += [*(n.eq(0) for n in n_tr), self.regs.flush_pending.eq(0)]

    def s_ok(self, s):
        """``s`` is a state of the table."""
        return s < self.cfg.n_states


class Registers:
    """The registers both architectures keep: the parameters (at their defaults), the LFSR,
    the error flags, a pending clear and a pending trace flush (an episode began).

    ``params`` gives the reset values (the :class:`LearnerParams` defaults when None).
    With ``n_tables`` > 1 (the sequential core's tables, :class:`~gaitcore.hdl.learner.Learner`
    ``tables``) there is one LFSR per table, reset to ``seeds`` (one each; all the default
    seed when None): :attr:`lfsr` is then the one of table ``select``, and a seed write
    goes to the table its payload names.  The other registers are shared."""

    def __init__(self, params: LearnerParams | None = None, n_tables: int = 1, select=None,
                 seeds=None):
        defaults = LearnerParams() if params is None else params
        codes = defaults.codes()
        self.alpha = Signal(shape(PARAM_FMT), init=codes["alpha"], name="alpha")
        self.gamma = Signal(shape(PARAM_FMT), init=codes["gamma"], name="gamma")
        self.lam = Signal(shape(PARAM_FMT), init=codes["lam"], name="lam")
        self.epsilon = Signal(shape(PARAM_FMT), init=codes["epsilon"], name="epsilon")
        self.algorithm = Signal(2, init=int(defaults.algorithm), name="algorithm")
        self.trace_mode = Signal(1, init=int(defaults.trace_mode), name="trace_mode")
        self.n_tables = n_tables
        if n_tables == 1:
            seed = golden_lfsr.LFSR_DEFAULT_SEED if seeds is None else seeds[0]
            self.lfsr = Signal(golden_lfsr.LFSR_WIDTH, init=seed, name="lfsr")
            self.lfsrs = [self.lfsr]
        else:
            seeds = [golden_lfsr.LFSR_DEFAULT_SEED] * n_tables if seeds is None else seeds
            self.lfsrs = [Signal(golden_lfsr.LFSR_WIDTH, init=seeds[t], name=f"lfsr{t}")
                          for t in range(n_tables)]
            self.lfsr = Array(self.lfsrs)[select]
        self.error = Signal(3, name="error")
        self.clear_pending = Signal(name="clear_pending")
        self.flush_pending = Signal(name="flush_pending")

    def _is(self, which) -> Value:
        """The algorithm register holds one of the algorithms for which ``which`` holds."""
        return Cat(*(self.algorithm == alg for alg in Algorithm if which(alg))).any()

    @property
    def uses_traces(self) -> Value:
        return self._is(lambda alg: alg.uses_traces)

    @property
    def on_max(self) -> Value:
        """The update bootstraps on ``max_a' Q(s', a')`` (else on ``Q(s', a')``)."""
        return self._is(lambda alg: alg.bootstraps_on_max)

    @property
    def accumulating(self) -> Value:
        return self.trace_mode == TraceMode.ACCUMULATING

    def flag(self, m: Module, bits) -> None:
        """Set error flags (sticky)."""
        m.d.sync += self.error.eq(self.error | bits)

    def write(self, m: Module, payload) -> None:
        """The register write offered on ``cfg`` (accepted this cycle)."""
        addr, value = payload.addr, payload.data

        def below_pow2(n):
            # By the zero bits above, not a 32-bit comparator (n is a power of two).
            assert n & (n - 1) == 0
            return ~value[ceil_log2(n):].any()

        # value <= 2**16: below 2**17, and 2**16 itself only with no lower bit set.
        param_ok = Signal()
        m.d.comb += param_ok.eq(below_pow2(2 * PARAM_ONE)
                                & ~(value[FRAC] & value[:FRAC].any()))
        seed_reg, seed_ok = self.lfsr, value.any()
        if self.n_tables > 1:
            # The seed of the table the write names; a table out of range is refused.
            seed_reg = Array(self.lfsrs)[payload.table]
            seed_ok = seed_ok & (payload.table < self.n_tables)
        regs = {Reg.ALPHA: self.alpha, Reg.GAMMA: self.gamma, Reg.LAMBDA: self.lam,
                Reg.EPSILON: self.epsilon, Reg.ALGORITHM: self.algorithm,
                Reg.TRACE_MODE: self.trace_mode, Reg.SEED: seed_reg}
        checks = {
            Reg.ALPHA: param_ok, Reg.GAMMA: param_ok, Reg.LAMBDA: param_ok,
            Reg.EPSILON: param_ok, Reg.ALGORITHM: below_pow2(len(Algorithm)),
            Reg.TRACE_MODE: below_pow2(len(TraceMode)), Reg.SEED: seed_ok,
        }
        with m.Switch(addr):
            for reg, ok in checks.items():
                with m.Case(reg):
                    with m.If(ok):
                        m.d.sync += regs[reg].eq(value)
                    with m.Else():
                        self.flag(m, ERR_CONFIG)
            with m.Case(Reg.ERROR_CLEAR):
                m.d.sync += self.error.eq(0)


# --- experiences -------------------------------------------------------------------------

def is_terminal(p) -> Value:
    """The experience ``p`` (an ``exp`` payload) ends the episode
    (:meth:`~gaitcore.golden.learner.Experience.is_terminal`)."""
    return (p.kind == Kind.TARGET) | (p.kind == Kind.DANGER) | (
        (p.kind == Kind.GIVEN) & p.terminal)


def index_check(cfg: LearnerConfig, p, n_tables: int = 1):
    """``(good, flags)`` of an experience's indices: all in range, else the error bits
    (a table index out of range, with ``n_tables`` > 1, counts as a bad state)."""
    s_ok = (p.s < cfg.n_states) & (p.s_next < cfg.n_states)
    if n_tables > 1:
        s_ok = s_ok & (p.table < n_tables)
    a_ok = (p.a < cfg.n_actions) & (p.a_next < cfg.n_actions)
    return s_ok & a_ok, Mux(s_ok, 0, ERR_STATE) | Mux(a_ok, 0, ERR_ACTION)


def load_reward(m: Module, r, p, target=None) -> None:
    """``r`` <- the reward of experience ``p`` by its kind; for ``Kind.TARGET`` ``target``
    (the 60/t code), or nothing when the reward comes later."""
    with m.Switch(p.kind):
        with m.Case(Kind.NORMAL):
            m.d.sync += r.eq(0)
        if target is not None:
            with m.Case(Kind.TARGET):
                m.d.sync += r.eq(target)
        with m.Case(Kind.DANGER):
            m.d.sync += r.eq(REWARD_FMT.to_int(-1.0))
        with m.Case(Kind.GIVEN):
            m.d.sync += r.eq(p.r)


# --- episode timer -----------------------------------------------------------------------

class EpisodeTimer(wiring.Component):
    """Ticks since the episode began, saturating at :data:`TIMER_FMT`'s top.

    Members
    -------
    tick : In(1)
        Count one.
    start : In(1)
        A terminal experience is taken: the next episode begins, counting this ``tick``.
    zero : In(1)
        To 0 (a clear).
    restart : In(1)
        To 0, over everything else (an episode begins; a tick in the same clock is lost).
    count : Out(TIMER_FMT)
    """

    def __init__(self):
        super().__init__({"tick": In(1), "start": In(1), "zero": In(1), "restart": In(1),
                          "count": Out(shape(TIMER_FMT))})

    def elaborate(self, platform):
        m = Module()
        count = self.count
        m.d.sync += count.eq(Mux(self.tick & (count != TIMER_FMT.max_int), count + 1, count))
        with m.If(self.zero):
            m.d.sync += count.eq(0)
        with m.Elif(self.start):
            m.d.sync += count.eq(self.tick)
        with m.If(self.restart):
            m.d.sync += count.eq(0)
        return m


# --- 60/t divider ------------------------------------------------------------------------

#: Clocks the 60/t divider needs after the timer changes: one per quotient bit, then the
#: code is read.
DIVIDER_CYCLES = REWARD_FMT.width - 1 + 1


class RewardDivider(wiring.Component):
    """60/t of eq. 21 for the timer value ``t``: a restoring divider that restarts whenever
    ``t`` changes.

    Parameters
    ----------
    config : LearnerConfig
        The tick rate (``reward_numerator``).

    Members
    -------
    t : In(TIMER_FMT)
        Ticks since the episode began.
    ready : Out(1)
        ``code`` is the reward for the current ``t`` (:attr:`latency` clocks after a change).
    code : Out(REWARD_FMT)
        The reward code, :data:`REWARD_FMT` max for a quotient beyond it (``t`` = 0 too).
    """

    def __init__(self, config: LearnerConfig):
        if not isinstance(config, LearnerConfig):
            raise TypeError(f"config must be a LearnerConfig, got {config!r}")
        self._cfg = config
        super().__init__({"t": In(shape(TIMER_FMT)), "ready": Out(1),
                          "code": Out(shape(REWARD_FMT))})

    @property
    def latency(self) -> int:
        """Clocks from a change of ``t`` to ``ready``."""
        return DIVIDER_CYCLES

    def elaborate(self, platform):
        m = Module()
        qbits = REWARD_FMT.width - 1
        num_const = 2 * self._cfg.reward_numerator
        div_for = Signal(shape(TIMER_FMT), init=0)
        div_den = Signal(TIMER_FMT.width + 1)
        div_rem = Signal(TIMER_FMT.width + 2)
        div_low = Signal(qbits)
        div_q = Signal(qbits)
        div_cnt = Signal(range(qbits + 1), init=qbits)
        div_sat = Signal(init=1)
        m.d.comb += [
            self.ready.eq((div_cnt == qbits) & (div_for == self.t)),
            self.code.eq(Mux(div_sat, REWARD_FMT.max_int, div_q)),
        ]
        with m.If(div_for != self.t):
            num = num_const + self.t
            den = Cat(Const(0, 1), self.t)
            m.d.sync += [
                div_for.eq(self.t), div_low.eq(num[:qbits]), div_den.eq(den),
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
        return m


# --- epsilon-greedy draw -----------------------------------------------------------------

def lfsr_step(v) -> Value:
    """One step of the Galois LFSR of :mod:`gaitcore.golden.lfsr`."""
    return (v >> 1) ^ Mux(v[0], Const(golden_lfsr.LFSR_TAPS, golden_lfsr.LFSR_WIDTH), 0)


def epsilon_draw(v, epsilon, n_actions: int):
    """``(explore, a_rand)`` from LFSR state ``v``: explore when the upper half is below
    epsilon; the random action is the lower half times ``n_actions``, as shifts and adds
    (Yosys would spend a multiplier block on the constant), over 2**16."""
    explore = v[16:32] < epsilon
    a_rand = sum(v[0:16] << k for k in range(n_actions.bit_length())
                 if n_actions >> k & 1) >> 16
    return explore, a_rand


# --- tie rule ----------------------------------------------------------------------------

def tie_flags(m: Module, values, name: str):
    """The pairwise comparisons of :func:`tie_pick`, to be registered before the pick.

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


def tie_pick(m: Module, values, ge, name: str):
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


# --- adders and saturation ---------------------------------------------------------------

def csa_sum(m: Module, name: str, width: int, terms, cin=0):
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


def saturate_fast(m: Module, value, fmt, name: str):
    """:func:`~gaitcore.hdl.fixed.saturate` of a signed value to a signed format, by its
    top bits: in range when they all equal the sign, so no comparator carry chain follows
    the sum."""
    value = Value.cast(value)
    top = value[fmt.width - 1:]
    fits = Signal(name=f"{name}_fits")
    m.d.comb += fits.eq(top.all() | ~top.any())
    out = Signal(shape(fmt), name=name)
    m.d.comb += out.eq(Mux(fits, value[:fmt.width],
                           Mux(value[-1], fmt.min_int, fmt.max_int)))
    return out


def split17(x):
    """``x = hi * 2**17 + lo`` with ``lo`` unsigned 17 bits, so each part fits one 18x18
    multiplier beside an unsigned 17-bit parameter."""
    return x[:17], x[17:].as_signed() if x.shape().signed else x[17:]


def trace_visit(e_old, accumulating) -> Value:
    """The visited pair's new trace: ``e + 1`` saturated (accumulating) or 1 (replacing).
    An unsigned sum has only the upper rail (a lower-rail test would be constant)."""
    e_plus = e_old + PARAM_ONE
    return Mux(accumulating, Mux(e_plus > TRACE_FMT.max_int, TRACE_FMT.max_int, e_plus),
               PARAM_ONE)

