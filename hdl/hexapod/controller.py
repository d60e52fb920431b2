"""Paper 003's hexapod controller as one core: a tick's words to the 18 joint goals, bit
for bit :class:`gaitcore.golden.hexapod.controller.BitTrueHexapodController`.

One ``obs`` transaction per control tick in, one ``cmd`` out, with the model's sequence
(read :mod:`gaitcore.golden.hexapod.controller` for the words and the events):

1. take ``obs`` into a register;
2. where a step begins (``EVENT_START``; ``EVENT_FELL`` while walking; ``EVENT_NORMAL``
   once the iteration's ``n`` samples are out): a start or a fall resets the gait core
   (its state is then every foot at neutral, as a ``restart`` command would leave it);
   the learners' core (:class:`~gaitcore.hdl.hexapod.learners.HexapodLearners`) gets
   ``OP_BEGIN`` (a start) or ``OP_ITERATE`` with ``r``, ``s`` and ``fell``, while the
   navigation core (:class:`~gaitcore.hdl.hexapod.navigation.Navigation`) turns ``(y,
   theta)`` into the step command and strokes; both answers in, the gait core
   (:class:`~gaitcore.hdl.hexapod.gait.SteeredGait`) takes the iteration's command
   (``protract`` = the legs whose action is protraction, the strokes straight from the
   navigation core's output register);
3. every walking tick: the gait core's next six targets pass to the leg IK core
   (:class:`~gaitcore.hdl.hexapod.leg_ik.LegIK`, iterative), one leg after the other;
   the six answers are shifted into the goal register, leg 1 first;
4. ``cmd`` carries the goals and the tick's words.

Between ticks the host reads and writes the six legs' Q-tables through ``table_cmd`` and
``table_row`` (one row of one leg a transaction, the learners' core's ``OP_READ`` and
``OP_WRITE``): a trained table is loaded before a run and read back after it.  A command
on ``table_cmd`` is taken in ``IDLE`` only (an ``obs`` waiting there goes first), into a
register, and answered on ``table_row``: a read with the row, a write with ``q`` 0; ``leg`` 6 or 7 with
``error`` 1, ``q`` 0 and nothing written.

The sub-cores are used unchanged; the glue is a state machine, the gate that lets six
targets a tick from the gait core to the leg IK, and the registers of ``obs`` and
``cmd``.  Between ticks every sub-core is idle but the gait core, which has the next
sample's first target ready in its output register (a start or fall resets it).

Every input word is defined, as in the model: any ``s``, reward, ``y`` and ``theta`` code
is a value; ``EVENT_BAD`` is consumed and answered with the held words, ``decided`` 0 and
``refused`` 1; before the first start a tick changes nothing and is answered with the held
words (0 after reset), ``walking`` and ``decided`` 0.

Clocks per tick (:attr:`HexapodController.latency`): a sample is the gait core's first
target and six leg IK solutions (the gait core computes the next target while the IK
solves), about 1,900 clocks; a step's first tick adds the learners' iteration (at most
5,526 clocks with every trace list full) beside the navigation core's 108.  At 100 MHz
that is at most 75 us of the 10 ms tick.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Mux, ResetInserter, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.hexapod.controller import (EVENT_BAD, EVENT_BITS, EVENT_FELL,
                                                EVENT_NORMAL, EVENT_START, N_JOINTS,
                                                HexapodControllerConfig)
from gaitcore.golden.hexapod.geometry import LEG_JOINT_KINDS, LEGS
from gaitcore.golden.hexapod.learning import LEG_CONFIG, leg_seeds
from gaitcore.golden.hexapod.navigation_bittrue import ANGLE, NAV_STEP, NAV_TURN, NAV_Y
from gaitcore.golden.learner import Q_FMT, REWARD_FMT

from ..fixed import shape
from .gait import SteeredGait
from ..learner.common import row_layout
from .learners import (OP_BEGIN, OP_ITERATE, OP_READ, OP_WRITE, HexapodLearners,
                       iteration_cycles)
from .leg_ik import LegIK
from .navigation import Navigation

__all__ = ["HexapodController", "OBS_LAYOUT", "TABLE_CMD_LAYOUT", "TABLE_ROW_LAYOUT",
           "cmd_layout", "default_core"]

N_LEGS = len(LEGS)

OBS_LAYOUT = data.StructLayout({
    "event": unsigned(EVENT_BITS),
    "s": unsigned(LEG_CONFIG.state_bits),
    "r": data.ArrayLayout(shape(REWARD_FMT), N_LEGS),
    "y": shape(NAV_Y),
    "theta": shape(ANGLE),
})

#: A Q-table row command of the host: ``write`` 0 reads row ``s`` of leg ``leg`` (0-5 for
#: legs 1-6), 1 writes ``q`` there.
TABLE_CMD_LAYOUT = data.StructLayout({
    "write": unsigned(1),
    "leg": unsigned(3),
    "s": unsigned(LEG_CONFIG.state_bits),
    "q": row_layout(LEG_CONFIG),
})
#: Its answer: the row read (0 for a write or a bad leg), ``error`` for leg 6 or 7.
TABLE_ROW_LAYOUT = data.StructLayout({"q": row_layout(LEG_CONFIG), "error": unsigned(1)})


def cmd_layout(config: HexapodControllerConfig) -> data.StructLayout:
    return data.StructLayout({
        "goals": data.ArrayLayout(shape(config.gait.ik.angle), N_JOINTS),
        "unreachable": unsigned(N_LEGS),
        "actions": unsigned(N_LEGS),
        "forward": shape(NAV_STEP),
        "lateral": shape(NAV_STEP),
        "turn": shape(NAV_TURN),
        "sample": unsigned(config.gait.samples.bit_length()),
        "walking": unsigned(1),
        "decided": unsigned(1),
        "refused": unsigned(1),
    })


class HexapodController(wiring.Component):
    """Learners and navigation -> steered gait -> leg IK, one control tick per transaction.

    Parameters
    ----------
    config : HexapodControllerConfig
        The gait (and leg IK) configuration, the navigation constants, the learners'
        parameters and run seed (the learners' core's reset values).

    Members
    -------
    obs : In(stream.Signature(StructLayout{event, s, r[6], y, theta}))
        One per control tick: the event (0 normal, 1 the robot fell, 2 start, 3 refused),
        the air/ground state word and the six reward codes of the iteration just ended,
        the robot's lateral offset (``hexnav_y``) and heading (``angle24``).
    cmd : Out(stream.Signature(StructLayout{goals[18], unreachable, actions, forward,
        lateral, turn, sample, walking, decided, refused}))
        One per ``obs`` (:class:`~gaitcore.golden.hexapod.controller.HexTick`'s words).
    table_cmd : In(stream.Signature(StructLayout{write, leg, s, q[2]}))
        Between ticks: read (``write`` 0) or write one Q-table row of one leg.
    table_row : Out(stream.Signature(StructLayout{q[2], error}))
        One per ``table_cmd``: the row read; ``error`` for leg 6 or 7.
    """

    def __init__(self, config: HexapodControllerConfig = HexapodControllerConfig()):
        if not isinstance(config, HexapodControllerConfig):
            raise TypeError(f"config must be a HexapodControllerConfig, got {config!r}")
        self._cfg = config
        self.learners = HexapodLearners(config.learner, leg_seeds(config.seed))
        self.nav = Navigation(config.consts)
        self.gait = SteeredGait(config.gait)
        self.ik = LegIK(config.gait.ik, arch="iterative")
        super().__init__({
            "obs": In(stream.Signature(OBS_LAYOUT)),
            "cmd": Out(stream.Signature(cmd_layout(config))),
            "table_cmd": In(stream.Signature(TABLE_CMD_LAYOUT)),
            "table_row": Out(stream.Signature(TABLE_ROW_LAYOUT)),
        })

    @property
    def config(self) -> HexapodControllerConfig:
        return self._cfg

    @property
    def latency(self) -> str:
        """Clocks from ``obs`` to ``cmd``, in words over the sub-cores' figures."""
        return (f"a sample: the gait core's target and {N_LEGS} leg IK solutions "
                f"({self.ik.latency} clocks each) and a few clocks of glue; a step's first "
                f"tick adds the learners' iteration (at most {iteration_cycles()} clocks) "
                f"with the navigation core's {self.nav.latency} beside it")

    @property
    def interval(self) -> str:
        return ("one obs per tick: the next is taken the clock after cmd is taken; a "
                "table_cmd between ticks, about 10 clocks")

    def port_docs(self) -> dict:
        ang = self._cfg.gait.ik.angle
        docs = {
            "obs.payload.event": {"format": None, "unit": "enum",
                                  "meaning": "0 normal, 1 fell, 2 start, 3 refused"},
            "obs.payload.s": {"format": None, "unit": "flags",
                              "meaning": "air/ground state, bit j-1 leg j on the ground"},
            "obs.payload.y": {"format": NAV_Y, "unit": "m",
                              "meaning": "lateral offset from the path (read at a step)"},
            "obs.payload.theta": {"format": ANGLE, "unit": "pi rad",
                                  "meaning": "heading (read at a step)"},
            "cmd.payload.unreachable": {"format": None, "unit": "flags",
                                        "meaning": "bit j-1: leg j's target beyond reach"},
            "cmd.payload.actions": {"format": None, "unit": "flags",
                                    "meaning": "the iteration's actions, bit j-1 leg j: "
                                               "1 retraction, 0 protraction"},
            "cmd.payload.forward": {"format": NAV_STEP, "unit": "m",
                                    "meaning": "the iteration's step, forward"},
            "cmd.payload.lateral": {"format": NAV_STEP, "unit": "m",
                                    "meaning": "the iteration's step, lateral"},
            "cmd.payload.turn": {"format": NAV_TURN, "unit": "rad",
                                 "meaning": "the iteration's turn"},
            "cmd.payload.sample": {"format": None, "unit": "index",
                                   "meaning": "the sample's number in its iteration, 1..n"},
            "cmd.payload.walking": {"format": None, "unit": "flag",
                                    "meaning": "a start was taken"},
            "cmd.payload.decided": {"format": None, "unit": "flag",
                                    "meaning": "a step began at this tick"},
            "cmd.payload.refused": {"format": None, "unit": "flag",
                                    "meaning": "the obs's event was 3"},
            "table_cmd.payload.write": {"format": None, "unit": "flag",
                                        "meaning": "1 write the row, 0 read it"},
            "table_cmd.payload.leg": {"format": None, "unit": "index",
                                      "meaning": "leg 0-5 (legs 1-6); 6-7 refused"},
            "table_cmd.payload.s": {"format": None, "unit": "index",
                                    "meaning": "the row (air/ground state)"},
            "table_row.payload.error": {"format": None, "unit": "flag",
                                        "meaning": "leg 6 or 7: nothing read or written"},
        }
        for a in range(LEG_CONFIG.n_actions):
            docs[f"table_cmd.payload.q.{a}"] = {"format": Q_FMT, "unit": "reward",
                                                "meaning": f"Q(s, {a}) to write"}
            docs[f"table_row.payload.q.{a}"] = {"format": Q_FMT, "unit": "reward",
                                                "meaning": f"Q(s, {a}) read"}
        for j in range(N_LEGS):
            docs[f"obs.payload.r.{j}"] = {"format": REWARD_FMT, "unit": "reward",
                                          "meaning": f"leg {j + 1}'s reward (read at a step)"}
            for k, kind in enumerate(LEG_JOINT_KINDS):
                docs[f"cmd.payload.goals.{3 * j + k}"] = {
                    "format": ang, "unit": "pi rad", "meaning": f"leg {j + 1} {kind} goal"}
        return docs

    def elaborate(self, platform):
        m = Module()
        restart = Signal()
        m.submodules.learners = learners = self.learners
        m.submodules.nav = nav = self.nav
        m.submodules.gait = ResetInserter(restart)(self.gait)
        m.submodules.ik = self.ik

        obs = Signal(OBS_LAYOUT)
        resp = Signal(self.cmd.payload.shape())
        k = Signal(range(self._cfg.gait.samples + 1))
        in_table = Signal(name="in_table")
        tc = Signal(TABLE_CMD_LAYOUT, name="table_req")
        m.d.comb += [
            self.cmd.payload.eq(resp),
            # A tick's command, or in TABLE the host's row command (its fields unconditional,
            # so that the payload stays one continuous assignment).
            learners.i.payload.op.eq(Mux(in_table, Mux(tc.write, OP_WRITE, OP_READ),
                                         Mux(obs.event == EVENT_START, OP_BEGIN,
                                             OP_ITERATE))),
            learners.i.payload.s.eq(Mux(in_table, tc.s, obs.s)),
            learners.i.payload.leg.eq(tc.leg),
            learners.i.payload.q.eq(tc.q),
            learners.i.payload.fell.eq(obs.event == EVENT_FELL),
            learners.i.payload.r.eq(obs.r),
            nav.i.payload.y.eq(obs.y),
            nav.i.payload.theta.eq(obs.theta),
            self.gait.i.payload.restart.eq(obs.event != EVENT_NORMAL),
            self.gait.i.payload.protract.eq(~resp.actions),
            self.gait.i.payload.strokes.eq(nav.o.payload.strokes),
        ]
        with m.FSM():
            self._take(m, obs, resp, k, tc)
            self._step(m, restart, resp, k)
            self._solve(m, resp, k)
            self._table(m, in_table)
            with m.State("RESPOND"):
                m.d.comb += self.cmd.valid.eq(1)
                with m.If(self.cmd.ready):
                    m.next = "IDLE"
        return m

    def _take(self, m, obs, resp, k, tc):
        """IDLE: the obs into its register and the tick's path: a held answer, the next
        sample, or a step."""
        p = self.obs.payload
        with m.State("IDLE"):
            m.d.comb += self.obs.ready.eq(1)
            with m.If(self.obs.valid):
                m.d.sync += [obs.eq(p), resp.decided.eq(0), resp.refused.eq(0)]
                with m.If(p.event == EVENT_BAD):
                    m.d.sync += resp.refused.eq(1)
                    m.next = "RESPOND"
                with m.Elif((p.event != EVENT_START) & ~resp.walking):
                    m.next = "RESPOND"
                with m.Elif((p.event == EVENT_NORMAL) & (k != self._cfg.gait.samples)):
                    m.next = "SOLVE"
                with m.Elif(p.event == EVENT_NORMAL):
                    m.next = "STEP"
                with m.Else():
                    m.next = "RESTART"
            with m.Elif(self.table_cmd.valid):
                # Taken at once (the host offers the command, then waits for the row).
                m.d.comb += self.table_cmd.ready.eq(1)
                m.d.sync += tc.eq(self.table_cmd.payload)
                m.next = "TABLE"

    def _table(self, m, in_table):
        """TABLE: the host's row command (taken in IDLE) to the learners' core; its answer
        held in ``table_row`` until taken."""
        learners = self.learners
        row = Signal(TABLE_ROW_LAYOUT, name="table_ans")
        m.d.comb += self.table_row.payload.eq(row)
        with m.State("TABLE"):
            m.d.comb += [in_table.eq(1), learners.i.valid.eq(1), learners.o.ready.eq(1)]
            with m.If(learners.o.valid):
                m.d.sync += [row.q.eq(learners.o.payload.q),
                             row.error.eq(learners.o.payload.error)]
                m.next = "TABLE_ANSWER"
        with m.State("TABLE_ANSWER"):
            m.d.comb += self.table_row.valid.eq(1)
            with m.If(self.table_row.ready):
                m.next = "IDLE"

    def _step(self, m, restart, resp, k):
        """A step: the gait core reset (a start or a fall), the learners and the navigation
        core side by side, then the gait core's command."""
        learners, nav, gait = self.learners, self.nav, self.gait
        learnt = Signal(name="learnt")
        nav_sent = Signal(name="nav_sent")
        with m.State("RESTART"):
            m.d.comb += restart.eq(1)
            m.next = "STEP"
        with m.State("STEP"):
            m.d.comb += [learners.i.valid.eq(~learnt), learners.o.ready.eq(~learnt),
                         nav.i.valid.eq(~nav_sent)]
            with m.If(nav.i.ready):
                m.d.sync += nav_sent.eq(1)
            with m.If(learners.o.valid & ~learnt):
                m.d.sync += [learnt.eq(1), resp.actions.eq(learners.o.payload.a)]
            with m.If(learnt & nav.o.valid):
                m.next = "GAIT"
        with m.State("GAIT"):
            # The strokes go from the navigation core's output register, taken with them.
            m.d.comb += [gait.i.valid.eq(1), nav.o.ready.eq(gait.i.ready)]
            with m.If(gait.i.ready):
                o = nav.o.payload
                m.d.sync += [learnt.eq(0), nav_sent.eq(0), k.eq(0),
                             resp.forward.eq(o.forward), resp.lateral.eq(o.lateral),
                             resp.turn.eq(o.turn), resp.walking.eq(1), resp.decided.eq(1)]
                m.next = "SOLVE"

    def _solve(self, m, resp, k):
        """SOLVE: six targets through the gate to the leg IK; its six answers shifted into
        the goals, leg 1 first."""
        gait, ik = self.gait, self.ik
        sent = Signal(range(N_LEGS + 1), name="sent")
        got = Signal(range(N_LEGS), name="got")
        with m.State("SOLVE"):
            open_ = sent != N_LEGS
            m.d.comb += [ik.i.payload.eq(gait.o.payload),
                         ik.i.valid.eq(gait.o.valid & open_),
                         gait.o.ready.eq(ik.i.ready & open_),
                         ik.o.ready.eq(1)]
            with m.If(ik.i.valid & ik.i.ready):
                m.d.sync += sent.eq(sent + 1)
            with m.If(ik.o.valid):
                a = ik.o.payload.angles
                m.d.sync += [resp.goals[i].eq(resp.goals[i + 3]) for i in range(N_JOINTS - 3)]
                m.d.sync += [resp.goals[N_JOINTS - 3 + c].eq(getattr(a, kind))
                             for c, kind in enumerate(LEG_JOINT_KINDS)]
                m.d.sync += [resp.unreachable.eq(Cat(resp.unreachable[1:],
                                                     ik.o.payload.unreachable)),
                             got.eq(got + 1)]
                with m.If(got == N_LEGS - 1):
                    m.d.sync += [got.eq(0), sent.eq(0), k.eq(k + 1), resp.sample.eq(k + 1)]
                    m.next = "RESPOND"


def default_core() -> HexapodController:
    """The default configuration (Table 11's gait in 25 samples, the default navigation
    law, :data:`~gaitcore.golden.hexapod.learning.LEG_PARAMS`, run seed 0)."""
    return HexapodController()
