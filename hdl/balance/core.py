"""The balance core: paper 002's step-end learning around the LWPR core, bit for bit
:class:`gaitcore.golden.balance_bittrue.BalanceBitTrue`.

Three parts: the **state store**, a block RAM of two banks of ``capacity`` states (one
recording the current step while the other is learnt) and one of ``capacity`` targets;
the **gradient unit** (:class:`.gradient.Gradient`); and the **sequencer**, which issues
commands to the LWPR core (:class:`gaitcore.hdl.lwpr.Lwpr`, instantiated): at a step's end
the prediction at every stored state (the targets ``sat(B(x_i) + eta G)``, from the map
before the step's first update), then an update per state.  Between any two of these
commands a waiting query goes first, so a query waits at most for the LWPR command in
progress (one update: 46,320 clocks at 32 fields all taking part) and its own prediction
(5,262: 0.52 ms at 100 MHz in all), never for the rest of the step's learning.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Shape, Signal, unsigned
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.balance_bittrue import ETA_G, MAX_CAPACITY, STEP_ERR, STORE_CAPACITY
from gaitcore.golden.fixedpoint import ceil_log2
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import X, Y
from gaitcore.golden.pitch_bittrue import PITCH

from ..fixed import saturate, shape
from ..lwpr import OP_PREDICT, OP_UPDATE, REFUSED_WIDTH, Lwpr
from ..lwpr.core import dump_docs, dump_members
from .gradient import Gradient

__all__ = ["Balance", "DROPPED_WIDTH"]

#: The dropped-states counter's width (it saturates).
DROPPED_WIDTH = 16


class Balance(wiring.Component):
    """``B_p`` with paper 002's step-end learning (eq. 4 and 5).

    Parameters
    ----------
    lwpr : LwprConfig
        The map's settings, as :class:`gaitcore.hdl.lwpr.Lwpr` accepts them.
    params : BalanceParams, optional
        Eq. 4 and 5's constants (default: the paper's).
    capacity : int, optional
        States stored per step, 1..1024 (default 64: golden/balance_bittrue.py says why).

    Members
    -------
    state : In(stream.Signature(StructLayout{x}))
        A state of the current step (``n_in`` lwpr_x words), one a control tick; stored,
        or dropped and counted past ``capacity``.  Waits while a step end is offered.
    step : In(stream.Signature(StructLayout{theta_e, s_err, fallen}))
        The step's end: ``theta_E`` (pitch), ``S~`` (balance_step_err), ``fallen``.  Taken
        once the previous step's learning is done.
    query : In(stream.Signature(StructLayout{x}))
        A state at which to read the activation (not stored).
    clear : In(1)
        Strobe: the running step's stored states are dropped (a walk restarts with its
        step open: the model's ``BalanceBitTrue._states = []``); a step end already taken
        is learnt as before.  A state offered in the same clock is the new step's first.
    act : Out(stream.Signature(StructLayout{a, pending}))
        Per query, ``A = B(x)`` (lwpr_y) and the previous step's updates still pending when
        it was read (0: the map had learnt the whole step).
    learning : Out(1)
        A step's targets or updates are running.
    dropped, n_fields, refused : Out
        States dropped past capacity (saturating); the LWPR core's status.
    dump_req, dump : In, Out
        The LWPR core's read-out port (:class:`gaitcore.hdl.lwpr.Lwpr`): a field's stored
        word per request, no effect on the learning.
    """

    def __init__(self, lwpr: LwprConfig, params: BalanceParams | None = None,
                 capacity: int = STORE_CAPACITY):
        if not isinstance(capacity, int) or isinstance(capacity, bool) \
                or not 1 <= capacity <= MAX_CAPACITY:
            raise ValueError(f"capacity must be an integer in [1, {MAX_CAPACITY}], "
                             f"got {capacity!r}")
        self._params = BalanceParams() if params is None else params
        self._lwpr = Lwpr(lwpr)          # validates the LWPR settings
        self._gradient = Gradient(self._params)
        self._cap = capacity
        n_in = lwpr.n_in
        xs = data.StructLayout({"x": data.ArrayLayout(shape(X), n_in)})
        super().__init__({
            "state": In(stream.Signature(xs)),
            "step": In(stream.Signature(data.StructLayout({
                "theta_e": shape(PITCH), "s_err": shape(STEP_ERR), "fallen": unsigned(1)}))),
            "query": In(stream.Signature(xs)),
            "clear": In(1),
            "act": Out(stream.Signature(data.StructLayout({
                "a": shape(Y), "pending": Shape.cast(range(capacity + 1))}))),
            "learning": Out(1),
            "dropped": Out(DROPPED_WIDTH),
            "n_fields": Out(range(lwpr.max_fields + 1)),
            "refused": Out(REFUSED_WIDTH),
            **dump_members(self._lwpr.program),
        })

    @property
    def capacity(self) -> int:
        return self._cap

    @property
    def config(self) -> LwprConfig:
        return self._lwpr.config

    @property
    def latency(self) -> str:
        """The clocks in words (docs/balance.md): they depend on the map."""
        return ("query: the LWPR command in progress (at most one update), then the LWPR "
                f"core's prediction plus 4 clocks; step end: {Gradient.latency} clocks for the "
                "gradient, then per stored state one LWPR prediction and one update, plus 3 "
                "clocks each")

    @property
    def interval(self) -> str:
        return ("a state a clock; a step end once the last step is learnt; a query between "
                "two LWPR commands (clocks as latency)")

    def port_docs(self) -> dict:
        n = self.config.n_in
        xs = {f"{s}.payload.x.{j}": {"format": X, "unit": "1",
                                     "meaning": f"state input {j} divided by norm_in"}
              for s in ("state", "query") for j in range(n)}
        return {**xs,
                "step.payload.theta_e": {"format": PITCH, "unit": "rad",
                                         "meaning": "trunk pitch at the step's end"},
                "step.payload.s_err": {"format": STEP_ERR, "unit": "m",
                                       "meaning": "step-size error S_E - S_cmd"},
                "step.payload.fallen": {"format": None, "unit": "flag",
                                        "meaning": "the step ended fallen: learn nothing"},
                "act.payload.a": {"format": Y, "unit": "1", "meaning": "activation B(x)"},
                "act.payload.pending": {"format": None, "unit": "count",
                                        "meaning": "updates of the last step still pending"},
                "learning": {"format": None, "unit": "flag", "meaning": "a step is learnt"},
                "clear": {"format": None, "unit": "",
                          "meaning": "strobe: the running step's stored states are dropped"},
                "dropped": {"format": None, "unit": "count",
                            "meaning": "states dropped past capacity (saturating)"},
                "n_fields": {"format": None, "unit": "count", "meaning": "fields in use"},
                "refused": {"format": None, "unit": "count",
                            "meaning": "inputs refused a field (saturating)"},
                **dump_docs()}

    def elaborate(self, platform):
        m = Module()
        cap, n_in = self._cap, self.config.n_in
        m.submodules.lwpr = lwpr = self._lwpr
        m.submodules.gradient = grad = self._gradient
        xs = data.ArrayLayout(shape(X), n_in)
        ab = ceil_log2(cap) if cap > 1 else 1
        m.submodules.states = smem = memory.Memory(shape=xs, depth=2 << ab, init=[])
        m.submodules.targets = tmem = memory.Memory(shape=shape(Y), depth=cap, init=[])
        s_wr, s_rd = smem.write_port(), smem.read_port()
        t_wr, t_rd = tmem.write_port(), tmem.read_port()

        m.d.comb += [self.n_fields.eq(lwpr.n_fields), self.refused.eq(lwpr.refused)]
        wiring.connect(m, wiring.flipped(self.dump_req), lwpr.dump_req)
        wiring.connect(m, lwpr.dump, wiring.flipped(self.dump))

        # --- recording: the current step's states into bank rec
        rec = Signal()
        count = Signal(range(cap + 1))
        dropped = Signal(DROPPED_WIDTH)
        m.d.comb += [self.dropped.eq(dropped), self.state.ready.eq(~self.step.valid),
                     s_wr.addr.eq((rec << ab) | count), s_wr.data.eq(self.state.payload.x)]
        # (separate conditions, not one If/Elif chain: the chain's Verilog is a casez whose
        # patterns overlap, which Verilator's lint refuses)
        take = Signal()
        m.d.comb += take.eq(self.state.valid & self.state.ready)
        with m.If(take & ~self.clear & (count < cap)):
            m.d.comb += s_wr.en.eq(1)
            m.d.sync += count.eq(count + 1)
        with m.If(take & ~self.clear & (count >= cap)
                  & (dropped != (1 << DROPPED_WIDTH) - 1)):
            m.d.sync += dropped.eq(dropped + 1)
        with m.If(self.clear):
            # a state taken in this clock is the new step's first, at the bank's start
            m.d.sync += count.eq(take)
            with m.If(take):
                m.d.comb += [s_wr.en.eq(1), s_wr.addr.eq(rec << ab)]

        # --- the sequencer
        n = Signal(range(cap + 1))
        i = Signal(range(cap + 1))
        eta_g = Signal(shape(ETA_G))
        targets = Signal()       # the targets' predictions run (else the updates)
        m.d.comb += [s_rd.addr.eq((~rec << ab) | i), t_rd.addr.eq(i),
                     t_wr.addr.eq(i), t_wr.data.eq(saturate(lwpr.o.payload.y + eta_g, Y)),
                     grad.i.payload.theta_e.eq(self.step.payload.theta_e),
                     grad.i.payload.s_err.eq(self.step.payload.s_err)]
        pending = Signal(range(cap + 1))
        m.d.comb += [pending.eq(Mux(targets, n, n - i)), self.learning.eq(targets | (i < n))]

        with m.If(self.act.valid & self.act.ready):
            m.d.sync += self.act.valid.eq(0)

        with m.FSM():
            with m.State("IDLE"):
                with m.If(self.query.valid):
                    m.next = "QUERY"
                with m.Elif(~lwpr.i.ready):
                    # the LWPR core still updates after its answer: a command issued now
                    # would hold a query arriving meanwhile behind two updates
                    pass
                with m.Elif(i < n):
                    m.next = "READ"
                with m.Elif(targets & (n != 0)):
                    m.d.sync += [targets.eq(0), i.eq(0)]
                with m.Elif(self.step.valid):
                    m.d.comb += self.step.ready.eq(1)
                    m.d.sync += [rec.eq(~rec), count.eq(0), i.eq(0), n.eq(0)]
                    with m.If(~self.step.payload.fallen & (count != 0)):
                        m.d.sync += [n.eq(count), targets.eq(1)]
                        m.d.comb += grad.i.valid.eq(1)
                        m.next = "GRADIENT"
            with m.State("GRADIENT"):
                m.d.comb += grad.o.ready.eq(1)
                with m.If(grad.o.valid):
                    m.d.sync += eta_g.eq(grad.o.payload.eta_g)
                    m.next = "IDLE"
            with m.State("QUERY"):
                m.d.comb += [lwpr.i.valid.eq(1), lwpr.i.payload.op.eq(OP_PREDICT),
                             lwpr.i.payload.x.eq(self.query.payload.x),
                             self.query.ready.eq(lwpr.i.ready)]
                with m.If(lwpr.i.ready):
                    m.next = "QUERY_WAIT"
            with m.State("QUERY_WAIT"):
                with m.If(lwpr.o.valid & ~self.act.valid):
                    m.d.comb += lwpr.o.ready.eq(1)
                    m.d.sync += [self.act.payload.a.eq(lwpr.o.payload.y),
                                 self.act.payload.pending.eq(pending),
                                 self.act.valid.eq(1)]
                    m.next = "IDLE"
            with m.State("READ"):      # the stores' read ports settle on i
                m.next = "ISSUE"
            with m.State("ISSUE"):
                m.d.comb += [lwpr.i.valid.eq(1), lwpr.i.payload.x.eq(s_rd.data),
                             lwpr.i.payload.op.eq(Mux(targets, OP_PREDICT, OP_UPDATE)),
                             lwpr.i.payload.y.eq(t_rd.data)]
                with m.If(lwpr.i.ready):
                    m.next = "ISSUE_WAIT"
            with m.State("ISSUE_WAIT"):
                m.d.comb += lwpr.o.ready.eq(1)
                with m.If(lwpr.o.valid):
                    m.d.comb += t_wr.en.eq(targets)
                    m.d.sync += i.eq(i + 1)
                    m.next = "IDLE"
        return m
