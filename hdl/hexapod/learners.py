"""Paper 003's distributed learner in hardware: six Q(lambda) / SARSA(lambda) agents, one per
leg, on one time-shared sequential learner datapath.

Computes, bit for bit, :class:`gaitcore.golden.hexapod.learning.LegLearners` with
``bit_true=True`` (six :class:`~gaitcore.golden.learner_bittrue.LearnerBitTrue` agents, 64
states x 2 actions, trace lists of 16, one LFSR seed per leg): every algorithm the learner
core has (Watkins Q(lambda), SARSA(lambda), one-step Q and SARSA), accumulating or replacing
traces, rewards given as codes, a fall terminal for every agent.

**Why one core time-shared over six tables, not six cores.**  Area is what the LFE5U-25F
is short of; cycles are not.  ``gaitcore synth learner_sequential`` (docs/img/perf/
synth.json, 60 x 9 table) places 1768 LUT4, 1007 FF, 2 DP16KD and 16 TRELLIS_DPR16X4 at
116 MHz: six of them would take about 10,600 LUT4 (44 % of the part's 24,288), 6,000 FF
and 12 DP16KD, each pair of block RAMs holding a 128-word table (a 64 x 2 core scans
shorter rows and is somewhat smaller, but each of six would still hold the whole datapath,
registers and state machine the shared core has once).  Six tables of 64 x 2
values are 768 words, which fit the same two DP16KD one core has (1024 x 18 each), and the
six trace lists (2 x 16 entries each, 192 words of 24 bits) one distributed RAM; what is
per leg in registers is the LFSR (32 bits), the list length and the list half, 38 FF a
leg.  ``gaitcore synth hexapod_learners`` places 1833 LUT4 (2045 with the carry cells),
963 FF, 2 DP16KD, 84 TRELLIS_DPR16X4 and no MULT18X18D at 118.60 MHz: about a sixth of the
LUT4 and FF of six 60 x 9 cores, a sixth of their block RAM.  The price is time: an iteration serves
the legs one after another, per leg one action (41 clocks: the row scan, the 32 LFSR steps
of a draw, the answer) and one update of :func:`~gaitcore.hdl.learner.cycles_per_update`
(77 clocks for Q-learning or SARSA, ``74 + 50 n`` with ``n`` traces listed, at most 874 for
16), so at most ``6 x (874 + 41 + 6)`` = 5,526 clocks, 55 us at 100 MHz, against the 0.5 s
of gait an iteration of the hexapod is (:func:`iteration_cycles`): 0.011 % of it (measured
in the Amaranth simulator: 5,457 clocks with all six lists at 16, 219 for a begin).

The core is :class:`~gaitcore.hdl.learner.Learner` (``arch="sequential"``) with
``tables=6``, its generalisation to several Q-tables on one datapath (each table with its
trace list and LFSR, selected per transaction); with one table it builds the straight
walk's learner unchanged.  This module adds the iteration's sequencing only.

**Interface**: one command stream in, one answer per command out, in order (a command is
taken when its answer is: its payload is read while it waits, as the stream rules hold it).

``i.payload.op``:

* :data:`OP_ITERATE`: learn from the iteration just ended and choose the next actions:
  ``r`` the six legs' reward codes (:data:`~gaitcore.golden.learner.REWARD_FMT`, any code),
  ``s`` the air/ground state now (6 bits, every word a state), ``fell`` (terminal for every
  agent).  Algorithms 1-2's order per leg, as :meth:`LegLearners.observe`: one-step Q
  updates then acts, the others act in ``s`` first (SARSA's ``a'``).  Answer ``a``: bit
  ``j - 1`` the action of leg ``j`` (1 retraction, 0 protraction).  Before the first
  :data:`OP_BEGIN` (after a reset or a clear), where the model has no episode: nothing is
  learned, no LFSR drawn, the answer is ``error = 1``, ``a = 0``.
* :data:`OP_BEGIN`: an episode begins in ``s`` (:meth:`LegLearners.begin`): every trace
  list empties, the first actions are drawn; answer ``a``.
* :data:`OP_READ`: row ``s`` of leg ``leg``'s Q-table (``leg`` 0-5 for legs 1-6); answer
  ``q``.  ``leg`` 6 or 7: ``error = 1``, ``q = 0``.
* :data:`OP_CONFIG`: a learner register write (:class:`~gaitcore.hdl.learner.Reg`:
  ``addr``, ``data``), shared by the six agents except the LFSR seed (``Reg.SEED``), which
  goes to leg ``leg``'s.  A value the learner refuses (a parameter above 1.0, an
  algorithm above 3, a trace mode above 1, a zero seed, a seed for leg 6 or 7) leaves the
  register and is answered ``error = 1``.
* :data:`OP_CLEAR`: every Q-table to 0 and every trace list emptied (the LFSRs and
  registers stay); the next iteration needs an :data:`OP_BEGIN` again.
* :data:`OP_WRITE`: row ``s`` of leg ``leg``'s Q-table <- ``q`` (``load_row``); ``leg`` 6
  or 7: nothing written, ``error = 1``.
* 6, 7: nothing is done; answered ``error = 1``.

Answers other than those named carry ``a = 0``, ``q = 0``, ``error = 0``; ``op`` echoes
the command's.  The reset values of the registers are ``params`` and the LFSRs ``seeds``
(:data:`~gaitcore.golden.hexapod.learning.LEG_PARAMS` and ``leg_seeds(0)`` by default).
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.learning import LEG_CONFIG, LEG_PARAMS, leg_seeds
from gaitcore.golden.learner import (ERR_CONFIG, Q_FMT, REWARD_FMT, Algorithm, Kind,
                                     LearnerParams, Reg)

from ..fixed import shape
from ..learner import Learner, cycles_per_update
from ..learner.common import row_layout

__all__ = ["OP_ITERATE", "OP_BEGIN", "OP_READ", "OP_CONFIG", "OP_CLEAR", "OP_WRITE",
           "HexapodLearners",
           "iteration_cycles", "default_core"]

OP_ITERATE = 0
OP_BEGIN = 1
OP_READ = 2
OP_CONFIG = 3
OP_CLEAR = 4
OP_WRITE = 5

N_LEGS = len(LEGS)
#: Clocks of one action on the sequential learner (scan, LFSR leap, decision, answer) and
#: of the wrapper's hand-over per leg (request, answer taken, next leg).
_ACTION_CYCLES = 41
_LEG_OVERHEAD = 6


def iteration_cycles(algorithm: Algorithm = LEG_PARAMS.algorithm,
                     n_traces: int = LEG_CONFIG.max_traces) -> int:
    """Upper bound on the clocks of one :data:`OP_ITERATE` with every leg's trace list at
    ``n_traces`` after its visit (six legs, one action and one update each)."""
    upd = cycles_per_update(algorithm, n_traces, "sequential", LEG_CONFIG.n_actions)
    return N_LEGS * (upd + _ACTION_CYCLES + _LEG_OVERHEAD)


class HexapodLearners(wiring.Component):
    """The six legs' learners on one sequential learner with six tables.

    Parameters
    ----------
    params : LearnerParams
        Reset values of the shared registers.
    seeds : sequence of 6 int
        Reset values of the legs' LFSRs (nonzero 32-bit).

    Members
    -------
    i : In(stream.Signature(StructLayout{op, s, fell, r, leg, addr, data, q}))
        A command (module docstring); fields a command does not use are ignored.
    o : Out(stream.Signature(StructLayout{op, a, q, error}))
        Its answer.
    busy : Out(1)
        A command is being served.
    """

    def __init__(self, params: LearnerParams = LEG_PARAMS, seeds=None):
        if not isinstance(params, LearnerParams):
            raise TypeError(f"params must be a LearnerParams, got {params!r}")
        self._params = params
        self._seeds = tuple(leg_seeds(0) if seeds is None else seeds)
        if len(self._seeds) != N_LEGS:
            raise ValueError(f"seeds must hold {N_LEGS} seeds (legs 1-6), "
                             f"got {len(self._seeds)}")
        cfg = LEG_CONFIG
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({
                "op": unsigned(3), "s": unsigned(cfg.state_bits), "fell": unsigned(1),
                "r": data.ArrayLayout(shape(REWARD_FMT), N_LEGS), "leg": unsigned(3),
                "addr": unsigned(3), "data": unsigned(32), "q": row_layout(cfg)}))),
            "o": Out(stream.Signature(data.StructLayout({
                "op": unsigned(3), "a": unsigned(N_LEGS), "q": row_layout(cfg),
                "error": unsigned(1)}))),
            "busy": Out(1),
        })

    @property
    def params(self) -> LearnerParams:
        return self._params

    @property
    def seeds(self) -> tuple:
        return self._seeds

    @property
    def latency(self) -> str:
        """Clocks a command takes, in words (they depend on the trace lists)."""
        return (f"i: OP_ITERATE at most {iteration_cycles()} clocks (six legs, 16 traces "
                f"each), OP_BEGIN at most {N_LEGS * (_ACTION_CYCLES + _LEG_OVERHEAD)}, "
                f"OP_READ about 10 clocks")

    @property
    def interval(self) -> str:
        return "i: one command at a time, taken in the clock its answer is (latency clocks)"

    def port_docs(self) -> dict:
        idx = {"format": None, "unit": "index"}
        docs = {
            "i.payload.op": {"format": None, "unit": "enum",
                             "meaning": "0 iterate, 1 begin, 2 read row, 3 config, 4 clear, "
                                        "5 write row; 6-7 answered with error"},
            "i.payload.s": {**idx, "meaning": "air/ground state (bit j-1: leg j on the "
                                              "ground); the row to read"},
            "i.payload.fell": {"format": None, "unit": "flag",
                               "meaning": "the robot fell (terminal for every leg)"},
            "i.payload.leg": {**idx, "meaning": "leg 0-5 (legs 1-6) of a read, a write or "
                                                "a seed write; 6-7 refused"},
            "i.payload.addr": {"format": None, "unit": "register",
                               "meaning": "learner register (Reg) of a config write"},
            "i.payload.data": {"format": None, "unit": "code",
                               "meaning": "value of a config write"},
            "o.payload.op": {"format": None, "unit": "enum", "meaning": "the command's op"},
            "o.payload.a": {"format": None, "unit": "flags",
                            "meaning": "next actions, bit j-1 leg j: 1 retraction, "
                                       "0 protraction (iterate, begin)"},
            "o.payload.error": {"format": None, "unit": "flag",
                                "meaning": "command refused (bad leg, value or op; iterate "
                                           "before begin)"},
            "busy": {"format": None, "unit": "flag", "meaning": "a command is being served"},
        }
        for j in range(N_LEGS):
            docs[f"i.payload.r.{j}"] = {"format": REWARD_FMT, "unit": "reward",
                                        "meaning": f"reward of leg {j + 1}"}
        for a in range(LEG_CONFIG.n_actions):
            docs[f"o.payload.q.{a}"] = {"format": Q_FMT, "unit": "reward",
                                        "meaning": f"Q(s, {a}) of the leg read"}
            docs[f"i.payload.q.{a}"] = {"format": Q_FMT, "unit": "reward",
                                        "meaning": f"Q(s, {a}) to write"}
        return docs

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = Learner(LEG_CONFIG, "sequential", tables=N_LEGS,
                                           params=self._params, seeds=self._seeds)
        p = self.i.payload
        cfg = LEG_CONFIG

        s_old = Signal(cfg.state_bits)         # the state the current actions were taken in
        a_old = Signal(N_LEGS)                 # the current actions
        a_new = Signal(N_LEGS)
        begun = Signal()
        # A copy of "the algorithm is one-step Q", which orders act and update; kept by the
        # config writes the core takes.
        alg_q = Signal(init=int(self._params.algorithm == Algorithm.Q))
        j = Signal(range(N_LEGS))
        beginning = Signal()
        out_q = Signal(row_layout(cfg))
        out_err = Signal()
        show_a = Signal()

        m.d.comb += [
            core.tick.eq(0),
            self.o.payload.op.eq(p.op),
            self.o.payload.a.eq(Mux(show_a, a_old, 0)),
            self.o.payload.q.eq(out_q),
            self.o.payload.error.eq(out_err),
            # Requests the sequencer sends (valid only in their states).
            core.action_req.payload.s.eq(p.s),
            core.action_req.payload.table.eq(j),
            core.exp.payload.s.eq(s_old),
            core.exp.payload.a.eq(a_old.bit_select(j, 1)),
            core.exp.payload.kind.eq(Kind.GIVEN),
            core.exp.payload.s_next.eq(p.s),
            core.exp.payload.a_next.eq(Mux(alg_q, 0, a_new.bit_select(j, 1))),
            core.exp.payload.r.eq(p.r[j]),
            core.exp.payload.terminal.eq(p.fell),
            core.exp.payload.table.eq(j),
            core.dump_req.payload.s.eq(p.s),
            core.dump_req.payload.table.eq(p.leg),
            core.load.payload.s.eq(p.s),
            core.load.payload.table.eq(p.leg),
            core.load.payload.q.eq(p.q),
            core.cfg.payload.data.eq(p.data),
            core.cfg.payload.table.eq(p.leg),
        ]
        last_leg = j == N_LEGS - 1

        idle = Signal()
        m.d.comb += self.busy.eq(~idle)
        with m.FSM():
            with m.State("IDLE"):
                m.d.comb += idle.eq(1)
                with m.If(self.i.valid & ~core.busy):
                    m.d.sync += [j.eq(0), out_q.eq(0), out_err.eq(0), show_a.eq(0),
                                 beginning.eq(p.op == OP_BEGIN)]
                    with m.Switch(p.op):
                        with m.Case(OP_ITERATE):
                            with m.If(~begun):
                                m.d.sync += out_err.eq(1)
                                m.next = "ANSWER"
                            with m.Elif(alg_q):
                                m.next = "EXP"
                            with m.Else():
                                m.next = "ACT"
                        with m.Case(OP_BEGIN):
                            m.d.comb += core.restart.eq(1)
                            m.next = "ACT"
                        with m.Case(OP_READ):
                            m.next = "READ"
                        with m.Case(OP_CONFIG):
                            m.next = "CFG_CLEAR"
                        with m.Case(OP_WRITE):
                            m.next = "WRITE"
                        with m.Case(OP_CLEAR):
                            m.d.comb += core.clear.eq(1)
                            m.next = "WAIT"
                        with m.Default():
                            m.d.sync += out_err.eq(1)
                            m.next = "ANSWER"
            with m.State("ACT"):
                m.d.comb += core.action_req.valid.eq(1)
                with m.If(core.action_req.ready):
                    m.next = "ACT_WAIT"
            with m.State("ACT_WAIT"):
                m.d.comb += core.action.ready.eq(1)
                with m.If(core.action.valid):
                    m.d.sync += a_new.bit_select(j, 1).eq(core.action.payload.a)
                    with m.If(alg_q | beginning):
                        m.next = "NEXT"
                    with m.Else():
                        m.next = "EXP"
            with m.State("EXP"):
                m.d.comb += core.exp.valid.eq(1)
                with m.If(core.exp.ready):
                    with m.If(alg_q):
                        m.next = "ACT"
                    with m.Else():
                        m.next = "NEXT"
            with m.State("NEXT"):
                with m.If(last_leg):
                    m.next = "SETTLE"
                with m.Else():
                    m.d.sync += j.eq(j + 1)
                    with m.If(alg_q & ~beginning):
                        m.next = "EXP"
                    with m.Else():
                        m.next = "ACT"
            with m.State("SETTLE"):
                # The last update done, the new state and actions are the episode's.
                with m.If(~core.busy):
                    m.d.sync += [s_old.eq(p.s), a_old.eq(a_new), begun.eq(1),
                                 show_a.eq(1)]
                    m.next = "ANSWER"
            with m.State("READ"):
                m.d.comb += core.dump_req.valid.eq(1)
                with m.If(core.dump_req.ready):
                    m.next = "READ_WAIT"
            with m.State("READ_WAIT"):
                m.d.comb += core.dump.ready.eq(1)
                with m.If(core.dump.valid):
                    m.d.sync += [out_q.eq(Mux(core.dump.payload.error, 0,
                                              core.dump.payload.q.as_value())),
                                 out_err.eq(core.dump.payload.error)]
                    m.next = "ANSWER"
            with m.State("WRITE"):
                # A bad leg is refused at once, a good row taken after its last value.
                m.d.comb += core.load.valid.eq(1)
                with m.If(core.load.ready):
                    m.d.sync += out_err.eq(p.leg >= N_LEGS)
                    m.next = "ANSWER"
            with m.State("CFG_CLEAR"):
                # The core's flags cleared first, so that its ERR_CONFIG says whether this
                # write was refused.
                m.d.comb += [core.cfg.valid.eq(1), core.cfg.payload.addr.eq(Reg.ERROR_CLEAR)]
                with m.If(core.cfg.ready):
                    m.next = "CFG_WRITE"
            with m.State("CFG_WRITE"):
                m.d.comb += [core.cfg.valid.eq(1), core.cfg.payload.addr.eq(p.addr)]
                with m.If(core.cfg.ready):
                    m.next = "CFG_CHECK"
            with m.State("CFG_CHECK"):
                refused = (core.error & ERR_CONFIG).any()
                m.d.sync += out_err.eq(refused)
                with m.If((p.addr == Reg.ALGORITHM) & ~refused):
                    m.d.sync += alg_q.eq(p.data == Algorithm.Q)
                m.next = "ANSWER"
            with m.State("WAIT"):
                # A clear: the core is busy from the next clock until the tables are 0.
                m.next = "CLEAR_WAIT"
            with m.State("CLEAR_WAIT"):
                with m.If(~core.busy):
                    m.d.sync += begun.eq(0)
                    m.next = "ANSWER"
            with m.State("ANSWER"):
                m.d.comb += self.o.valid.eq(1)
                with m.If(self.o.ready):
                    m.d.comb += self.i.ready.eq(1)
                    m.next = "IDLE"
        return m


def default_core() -> HexapodLearners:
    """:data:`LEG_PARAMS` (Watkins Q(lambda), accumulating traces), seeds ``leg_seeds(0)``."""
    return HexapodLearners()
