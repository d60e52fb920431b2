"""Reinforcement-learning datapath: Q-table, epsilon-greedy, reward of eq. 21, four updates.

The core computes exactly :class:`gaitcore.golden.learner_bittrue.LearnerBitTrue`.  It
serves one transaction at a time from an idle state, in this priority order: a pending
clear, a config write, a table-row load, a dump request, an experience, an action request
(so an action asked for together with an experience sees the updated table).  Two
architectures share the ports and the results (``Learner(arch=...)``), one module each
beside :mod:`.common`, which holds what they share (registers, error codes, the 60/t
divider, the tie rule): :mod:`.pipelined`, for throughput (4 clocks per Q-learning or
SARSA update), and :mod:`.sequential`, a quarter of the area at 84 clocks per update and
``131 + 50 (n - 1)`` with traces (:func:`cycles_per_update`), which the gait controller
uses.
"""

from __future__ import annotations

from amaranth.hdl import unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden import lfsr as golden_lfsr
from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.learner import (Q_FMT, REWARD_FMT, TIMER_FMT, Algorithm, LearnerConfig,
                                     LearnerParams)

from ..fixed import shape
from . import pipelined, sequential
from .common import (ARCHS, DIVIDER_CYCLES, ERR_ACTION, ERR_CONFIG, ERR_STATE, Reg, check_arch,
                     row_layout)

__all__ = ["Learner", "Reg", "ERR_STATE", "ERR_ACTION", "ERR_CONFIG", "ARCHS",
           "default_core", "sequential_core", "cycles_per_update"]

_BUILD = {"pipelined": pipelined.build, "sequential": sequential.build}


def cycles_per_update(algorithm: Algorithm, n_traces: int = 0, arch: str = "pipelined",
                      n_actions: int = 9) -> int:
    """Sustained clocks per experience (``n_traces``: list length after the visit).

    Pipelined: 4 for Q-learning and SARSA, ``9 + 5 n`` with traces
    (:func:`.pipelined.cycles_per_update`).  Sequential: a row scan, then one product after
    another on one multiplier (:func:`.sequential.cycles_per_update`).
    """
    if check_arch(arch) == "pipelined":
        return pipelined.cycles_per_update(algorithm, n_traces)
    return sequential.cycles_per_update(algorithm, n_traces, n_actions)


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
    tables : int
        Sequential only: Q-tables served by the one datapath, each with its own trace list
        and LFSR (``n`` agents time-sharing it, e.g. the hexapod's six legs,
        :mod:`gaitcore.hdl.hexapod.learners`).  With more than one, every request stream
        and ``dump`` carry a ``table`` field, a seed write goes to its table's LFSR, a
        restart empties every trace list and a clear every table; a table out of range is
        a bad state (``ERR_STATE``; for a seed write ``ERR_CONFIG``).  The parameters, the
        timer and the error flags are shared.  1 (the default) builds the one-table core,
        unchanged.
    params : LearnerParams, optional
        Reset values of the registers (default: the :class:`LearnerParams` defaults).
    seeds : sequence of int, optional
        Reset values of the LFSRs, one per table (default: the default seed).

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
        Strobe: an episode begins; the timer restarts at 0 (a tick in the same clock is not
        counted) and the trace list empties once the updates in flight are done (until then
        ``busy`` stays high and experiences wait); the table and the LFSR carry over.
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

    def __init__(self, config: LearnerConfig = LearnerConfig(), arch: str = "pipelined", *,
                 tables: int = 1, params: LearnerParams | None = None, seeds=None):
        if not isinstance(config, LearnerConfig):
            raise TypeError(f"config must be a LearnerConfig, got {config!r}")
        self._arch = check_arch(arch)
        self._cfg = config
        if isinstance(tables, bool) or not isinstance(tables, int) or tables < 1:
            raise ValueError(f"tables must be an integer >= 1, got {tables!r}")
        if tables > 1 and self._arch != "sequential":
            raise ValueError(f"tables > 1 needs arch 'sequential', got {arch!r}")
        if params is not None and not isinstance(params, LearnerParams):
            raise TypeError(f"params must be a LearnerParams or None, got {params!r}")
        if seeds is not None:
            seeds = tuple(golden_lfsr.check_seed(s) for s in seeds)
            if len(seeds) != tables:
                raise ValueError(f"seeds must hold one seed per table ({tables}), "
                                 f"got {len(seeds)}")
        self._tables, self._params, self._seeds = tables, params, seeds
        sb, ab = config.state_bits, config.action_bits
        row = row_layout(config)
        # The table a transaction is about (tables > 1 only, so the default ports stay).
        tbl = {"table": unsigned(ceil_log2(tables))} if tables > 1 else {}
        super().__init__({
            "action_req": In(stream.Signature(data.StructLayout({"s": unsigned(sb), **tbl}))),
            "action": Out(stream.Signature(data.StructLayout({
                "a": unsigned(ab), "explored": unsigned(1), "error": unsigned(1)}))),
            "exp": In(stream.Signature(data.StructLayout({
                "s": unsigned(sb), "a": unsigned(ab), "kind": unsigned(2),
                "s_next": unsigned(sb), "a_next": unsigned(ab), "r": shape(REWARD_FMT),
                "terminal": unsigned(1), **tbl}))),
            "load": In(stream.Signature(data.StructLayout({"s": unsigned(sb), "q": row,
                                                           **tbl}))),
            "dump_req": In(stream.Signature(data.StructLayout({"s": unsigned(sb), **tbl}))),
            "dump": Out(stream.Signature(data.StructLayout({
                "s": unsigned(sb), "q": row, "error": unsigned(1), **tbl}))),
            "cfg": In(stream.Signature(data.StructLayout({
                "addr": unsigned(3), "data": unsigned(32), **tbl}))),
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
    def tables(self) -> int:
        """Q-tables (each with its own trace list and LFSR) served by the one datapath."""
        return self._tables

    @property
    def params(self) -> LearnerParams | None:
        """Reset values of the registers (None: the :class:`LearnerParams` defaults)."""
        return self._params

    @property
    def seeds(self):
        """Reset values of the LFSRs, one per table (None: the default seed)."""
        return self._seeds

    @property
    def latency(self) -> str:
        """The port map's words for :meth:`cycles_per_update`: clocks an experience takes,
        by algorithm and trace-list length (it has no result stream; the next experience is
        taken that many clocks after it)."""
        q = self.cycles_per_update(Algorithm.Q)
        one = self.cycles_per_update(Algorithm.WATKINS, 1)
        per = self.cycles_per_update(Algorithm.WATKINS, 2) - one
        return (f"exp: {q} clocks per Q-learning or SARSA experience, {one - per} + {per} n "
                f"clocks with traces, n = trace-list length after the visit")

    @property
    def interval(self) -> str:
        """Experiences offered back to back are taken one per :attr:`latency` clocks."""
        return "exp: one experience per latency clocks, offered back to back"

    @property
    def divider_cycles(self) -> int:
        """Clocks the 60/t divider needs after the timer changes."""
        return DIVIDER_CYCLES

    def cycles_per_update(self, algorithm: Algorithm, n_traces: int = 0) -> int:
        """Sustained clocks per experience (``n_traces``: list length after the visit)."""
        return cycles_per_update(algorithm, n_traces, self._arch, self._cfg.n_actions)

    def port_docs(self) -> dict:
        idx = {"format": None, "unit": "index"}
        rows = {f"{port}.payload.q.{a}": {"format": Q_FMT, "unit": "reward",
                                          "meaning": f"Q(s, {a})"}
                for port in ("load", "dump") for a in range(self._cfg.n_actions)}
        tbl = {f"{port}.payload.table": {**idx, "meaning": "which Q-table (zero-based); out "
                                                         "of range: as a bad state"}
               for port in ("action_req", "exp", "load", "dump_req", "dump", "cfg")
               } if self._tables > 1 else {}
        return {**rows, **tbl,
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
                        "meaning": "an episode begins: the timer to 0, the traces emptied"},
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
        return _BUILD[self._arch](self)


def default_core() -> Learner:
    """The default configuration (60 x 9 table, 16 traces, 100 Hz timer), pipelined."""
    return Learner(LearnerConfig())


def sequential_core() -> Learner:
    """The default configuration on the sequential architecture."""
    return Learner(LearnerConfig(), arch="sequential")
