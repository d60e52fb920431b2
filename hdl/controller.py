"""The gait controller's top level: learner, oscillator, leg IK, episode timer and reward.

One ``obs`` transaction per control tick in, one ``cmd`` transaction out, with the very
sequence of :mod:`gaitcore.golden.controller` (which :class:`BitTrueController` runs on the
bit-true models and this core must equal bit for bit):

1. take ``obs`` (state ``s`` of the robot's cell, event); the learner's episode timer counts
   the tick;
2. a terminal event (``TARGET`` or ``DANGER``) sends the last decision's experience; the
   learner computes the reward of eq. 21 (60/t from its timer, or -1) and the episode ends;
3. at a stride boundary the learner decides (Q-learning: experience, then action request;
   the other algorithms need the next action in their update: action request, then
   experience), and
   ``phi = actions[a]`` goes to the oscillator, which latches it at this tick;
4. the oscillator makes the tick's sample; the glue turns waist and ankle into each leg's
   hip-relative target (the IK's length and angle formats); the IK solves left then right;
5. ``cmd`` carries the twelve goal positions and what was decided.

Configuration goes through the cores' own ports: ``osc_cfg`` (the oscillator's register
image, which must use the external tick, ``tick_div = 0``), ``learner_cfg`` (alpha, gamma,
lambda, epsilon, algorithm, seed), ``load``/``dump_req``/``dump`` (the Q-table), ``clear``.
``start`` starts an episode and restarts the learner's episode timer (so an episode that
ended by timeout leaves nothing in the next one's 60/t).

Every input word is defined (the models do the same, :mod:`gaitcore.golden.controller`):

* an ``obs`` out of range (state >= ``n_states``, event 3) is consumed and changes no
  state: no timer tick, no experience, no decision, no oscillator step.  Its ``cmd`` holds
  the last goals (0 after reset), ``walking`` as it is, ``decided``, ``explored`` and
  ``unreachable`` 0; ``error`` gets ``ControllerError.OBS``;
* an ``osc_cfg`` image the controller cannot run (``ticks_half`` < 2, or ``tick_div``
  not 0) is consumed at once and not passed on: ``ControllerError.OSC_CONFIG``.  A good
  image waits until the oscillator is idle (before the first ``start``);
* a ``learner_cfg`` value out of range is refused by the learner (``ERR_CONFIG``).

The sticky flags clear on the ``clear`` strobe and on a ``learner_cfg`` write to
``Reg.ERROR_CLEAR``, the controller's own bits together with the learner's.
"""

from __future__ import annotations

from amaranth.hdl import Module, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.controller import OBS_EVENT_BITS, obs_state_bits
from gaitcore.golden.gait_bittrue import PHI, POS, TICK_BITS
from gaitcore.golden.ik_bittrue import DEFAULT_IK, GOAL, IKConfig
from gaitcore.golden.learner import LearnerConfig
from gaitcore.golden.shared.actions import ACTION_PHI, check_actions
from gaitcore.golden.shared.geometry import JOINTS

from .episode import (ERROR_BITS, LEARNER_PORTS, Episode, decision_docs, decision_states,
                      error_flags, forwarded_docs, phi_rom, snoop_algorithm, start_episode)
from .fixed import shape
from .gait_ik import leg_target, osc_cfg_gate, yaw_to_angle
from .ik import LegIK
from .learner import Learner
from .oscillator import Oscillator

__all__ = ["Controller", "OBS_LAYOUT", "obs_layout", "cmd_layout", "default_core",
           "heading_core", "HEADING_STATES", "ERROR_BITS"]


def obs_layout(config: LearnerConfig) -> data.StructLayout:
    """The ``obs`` word of a table of ``config.n_states`` states: the state field
    :func:`gaitcore.golden.controller.obs_state_bits` wide (the models check the same
    width), then the event."""
    return data.StructLayout({"state": unsigned(obs_state_bits(config)),
                              "event": unsigned(OBS_EVENT_BITS)})


#: The ``obs`` word of paper 000's 60 states (a 6-bit state).
OBS_LAYOUT = obs_layout(LearnerConfig())


def cmd_layout(config: LearnerConfig) -> data.StructLayout:
    return data.StructLayout({
        "goals": data.ArrayLayout(shape(GOAL), 12),
        "walking": unsigned(1),
        "decided": unsigned(1),
        "state": unsigned(config.state_bits),
        "action": unsigned(config.action_bits),
        "explored": unsigned(1),
        "unreachable": unsigned(1),
    })


class Controller(wiring.Component):
    """Learner -> oscillator -> two-leg IK, one control tick per transaction.

    Parameters
    ----------
    ik_arch : str
        Architecture of the IK's CORDIC and square root (``"pipelined"``, ``"iterative"``).
    learner_config : LearnerConfig
        Q-table size (60 x 9 by default; any ``n_states`` of :class:`LearnerConfig`, the
        ``obs`` state field then :func:`~gaitcore.golden.controller.obs_state_bits` wide)
        and timer rate; ``n_actions`` must be ``len(actions)``.
    ik_config : IKConfig
    actions : tuple of int
        phi (degrees) of each action index, a ROM the learner's action reads (paper 000's
        ``ACTION_PHI`` by default; any table of
        :func:`~gaitcore.golden.shared.actions.check_actions`, as ``ControllerConfig.actions``).

    Members
    -------
    obs : In(stream.Signature(StructLayout{state, event}))
        One per control tick: the robot's state (0..``n_states - 1``: the cell 0..59, or
        ``cell + 60 * heading bin``) and ``Kind`` (0 normal, 1 target, 2 danger or fall).
        Out of range (a state ``n_states`` up to the field's largest, 60..63 for the
        paper's table; event 3): consumed, nothing changes, ``ControllerError.OBS``
        (module docstring).
    cmd : Out(stream.Signature(cmd_layout))
        One per ``obs``: twelve goal positions (left hip yaw .. ankle roll, then right),
        ``walking`` (0 once the episode ended), ``decided`` with ``state``, ``action``,
        ``explored`` when a decision was made at this tick, ``unreachable``.
    start : In(1)
        Strobe: start an episode (the oscillator starts its walk).
    stride, lift : In(gait_pos)
        Stride length S^G (signed) and gait lift H^G, held by the host; the oscillator
        latches them at every step (a balance learner may modulate them step by step; the
        closed loop of paper 000 holds them constant).
    osc_cfg, learner_cfg, load, dump_req, dump, clear
        The oscillator's and the learner's configuration and table ports.  ``osc_cfg``
        consumes an image the controller cannot run without passing it on.
    walking : Out(1)
    error : Out(ERROR_BITS)
        Sticky :class:`~gaitcore.golden.controller.ControllerError` flags: the learner's
        three (1 state, 2 action, 4 config value) and the controller's own (8 bad ``obs``,
        16 bad ``osc_cfg`` image).  Cleared by ``clear`` and by a ``learner_cfg`` write to
        ``Reg.ERROR_CLEAR``.
    """

    def __init__(self, ik_arch: str = "pipelined",
                 learner_config: LearnerConfig = LearnerConfig(),
                 ik_config: IKConfig = DEFAULT_IK, actions=ACTION_PHI):
        self._actions = check_actions(actions, "actions")
        if learner_config.n_actions != len(self._actions):
            raise ValueError(f"learner_config.n_actions must be {len(self._actions)} (one per "
                             f"action), got {learner_config.n_actions}")
        self._lc = learner_config
        self._ik_cfg = ik_config
        self.osc = Oscillator()
        self.learner = Learner(learner_config, arch="sequential")
        self.ik = LegIK(ik_config, arch=ik_arch)
        super().__init__({
            "obs": In(stream.Signature(obs_layout(learner_config))),
            "cmd": Out(stream.Signature(cmd_layout(learner_config))),
            "start": In(1),
            "stride": In(shape(POS)),
            "lift": In(shape(POS)),
            "osc_cfg": In(self.osc.cfg.signature.flip()),
            "learner_cfg": In(self.learner.cfg.signature.flip()),
            "load": In(self.learner.load.signature.flip()),
            "dump_req": In(self.learner.dump_req.signature.flip()),
            "dump": Out(self.learner.dump.signature),
            "clear": In(1),
            "walking": Out(1),
            "error": Out(ERROR_BITS),
        })

    @property
    def latency(self) -> str:
        """Per control tick, ``obs`` to ``cmd``, in words over the sub-cores' own figures."""
        return (f"per tick, obs to cmd: a few FSM clocks, the oscillator's sample "
                f"({self.osc.max_cycles_per_sample} clocks), per leg the IK input's settling "
                f"(the yaw product's bit-serial steps) and the IK's leg ({self.ik.latency}), "
                f"the legs left then right; at a stride boundary also the learner's "
                f"experience ({self.learner.latency}) and its action")

    @property
    def interval(self) -> str:
        """One ``cmd`` per ``obs``; the next ``obs`` is taken once ``cmd`` is."""
        return "one obs per tick: the next is taken the clock after cmd is taken"

    def port_docs(self) -> dict:
        docs = {
            "start": {"format": None, "unit": "",
                      "meaning": "strobe: start an episode (the oscillator's walk)"},
            "stride": {"format": POS, "unit": "m",
                       "meaning": "stride length S^G (signed), latched at every step"},
            "lift": {"format": POS, "unit": "m",
                     "meaning": "gait lift H^G, latched at every step"},
            "clear": {"format": None, "unit": "",
                      "meaning": "strobe: empty the Q-table and traces, restart the timer"},
            "walking": {"format": None, "unit": "", "meaning": "the episode goes on"},
            "error": {"format": None, "unit": "flags",
                      "meaning": "sticky: 1 bad state, 2 bad action, 4 bad learner_cfg "
                                 "value (the learner's), 8 bad obs, 16 bad osc_cfg image; "
                                 "clear or learner_cfg ERROR_CLEAR clears"},
        }
        # The forwarded configuration and table ports keep their cores' documentation.
        docs |= forwarded_docs([("osc_cfg", self.osc, "cfg"),
                                *((ours, self.learner, theirs)
                                  for ours, theirs in LEARNER_PORTS)])
        n, top = self._lc.n_states, (1 << obs_state_bits(self._lc)) - 1
        return docs | {
            "obs.payload.state": {"format": None, "unit": "state",
                                  "meaning": ("cell of the robot, 12 * dy + dx (0..59)"
                                              if n == 60 else
                                              f"cell 12 * dy + dx (0..59) + 60 * heading "
                                              f"bin (0..{n - 1})")
                                  + (f"; {n}..{top}: ignored, error 8" if n <= top else "")},
            "obs.payload.event": {"format": None, "unit": "",
                                  "meaning": "0 normal, 1 target, 2 danger (or fall); "
                                             "3: ignored, error 8"},
            **{f"cmd.payload.goals.{k}": {
                "format": GOAL, "unit": "tick",
                "meaning": f"servo goal position, {('left', 'right')[k // 6]} "
                           f"{JOINTS[k % 6]}"} for k in range(12)},
            **decision_docs(self._actions),
            "cmd.payload.unreachable": {"format": None, "unit": "",
                                        "meaning": "an IK target was saturated to reach"},
        }

    def elaborate(self, platform):
        m = Module()
        m.submodules.osc = osc = self.osc
        m.submodules.learner = learner = self.learner
        m.submodules.ik = ik = self.ik

        osc_ok = self._osc_cfg_gate(m)
        wiring.connect(m, wiring.flipped(self.learner_cfg), learner.cfg)
        wiring.connect(m, wiring.flipped(self.load), learner.load)
        wiring.connect(m, wiring.flipped(self.dump_req), learner.dump_req)
        wiring.connect(m, wiring.flipped(self.dump), learner.dump)
        m.d.comb += [learner.clear.eq(self.clear), learner.restart.eq(self.start)]
        bad_obs = self._error_flags(m, osc_ok)

        ticks_half, act_first = self._snoop_config(m)
        ep = Episode.create(self._lc)
        m.d.comb += self.walking.eq(ep.walking)
        m.d.comb += osc.start.eq(self.start)
        start_episode(m, self.start, ep, ticks_half)

        # Decision and response registers.
        phi = Signal(shape(PHI))
        m.d.comb += [osc.phi.eq(phi), osc.stride.eq(self.stride), osc.lift.eq(self.lift)]
        resp = Signal(self.cmd.payload.shape())

        sample = Signal(osc.o.payload.shape())
        side = Signal()
        lx, ly, lz, fyaw = self._leg_target(m, sample, side)
        yaw, prep, prep_done = self._yaw_to_angle(m, fyaw)
        m.d.comb += [
            ik.i.payload.side.eq(side),
            ik.i.payload.lx.eq(lx), ik.i.payload.ly.eq(ly), ik.i.payload.lz.eq(lz),
            ik.i.payload.yaw.eq(yaw),
        ]

        exp = Signal(learner.exp.payload.shape())
        m.d.comb += self.cmd.payload.eq(resp)

        with m.FSM():
            self._decide(m, ep, exp, resp, phi, ticks_half, act_first, bad_obs)
            self._sample_and_solve(m, resp, sample, side, prep, prep_done)
        return m

    def _osc_cfg_gate(self, m):
        """``osc_cfg`` to the oscillator through the shared gate (:func:`.gait_ik.
        osc_cfg_gate`).  Returns the comb "image good" signal."""
        return osc_cfg_gate(m, self.osc, self.osc_cfg)

    def _error_flags(self, m, osc_ok):
        """The controller's sticky flags beside the learner's (:func:`.episode.
        error_flags`): a bad image (here) or a bad ``obs`` (the returned strobe)."""
        return error_flags(m, self.learner, self.learner_cfg, self.clear, self.error,
                           self.osc_cfg.valid & ~osc_ok)

    def _snoop_config(self, m):
        """The stride length in ticks and whether the algorithm acts first, snooped from
        the configuration the cores take."""
        ticks_half = Signal(TICK_BITS - 1)
        with m.If(self.osc.cfg.valid & self.osc.cfg.ready):
            m.d.sync += ticks_half.eq(self.osc_cfg.payload.ticks_half)
        return ticks_half, snoop_algorithm(m, self.learner_cfg)

    # --- from the sample to the IK's input ---------------------------------------------------
    # The glue is shared with the push controller (hdl/gait_ik.py): registered stages that
    # run freely from (sample, side); the IK input is valid once every stage has settled
    # (``prep == prep_done``).
    def _leg_target(self, m, sample, side):
        return leg_target(m, sample, side, self._ik_cfg)

    def _yaw_to_angle(self, m, fyaw):
        return yaw_to_angle(m, fyaw, self._ik_cfg)

    # --- the control tick ------------------------------------------------------------------
    def _decide(self, m, ep, exp, resp, phi, ticks_half, act_first, bad_obs):
        """FSM states from taking ``obs`` to the oscillator's phi (:func:`.episode.
        decision_states`), then TICK."""
        decision_states(m, obs=self.obs, n_states=self._lc.n_states, learner=self.learner,
                        ep=ep, exp=exp, resp=resp, phi=phi, rom=phi_rom(self._actions),
                        ticks_half=ticks_half, act_first=act_first, bad_obs=bad_obs)

    def _sample_and_solve(self, m, resp, sample, side, prep, prep_done):
        """FSM states from the oscillator's tick to ``cmd``: take the sample, solve the left
        leg then the right, collect the goals, respond."""
        osc, ik = self.osc, self.ik
        with m.State("TICK"):
            m.d.comb += osc.tick.eq(1)
            m.next = "SAMPLE"

        with m.State("SAMPLE"):
            m.d.comb += osc.o.ready.eq(1)
            with m.If(osc.o.valid):
                m.d.sync += [sample.eq(osc.o.payload), side.eq(0), prep.eq(0),
                             resp.unreachable.eq(0), resp.walking.eq(1)]
                m.next = "IK_LEFT"

        with m.State("IK_LEFT"):
            m.d.comb += ik.i.valid.eq(prep == prep_done)
            with m.If(ik.i.valid & ik.i.ready):
                m.d.sync += [side.eq(1), prep.eq(0)]
                m.next = "IK_RIGHT"

        with m.State("IK_RIGHT"):
            m.d.comb += ik.i.valid.eq(prep == prep_done)
            with m.If(ik.i.valid & ik.i.ready):
                m.next = "IK_COLLECT_LEFT"

        for name, base, nxt in (("IK_COLLECT_LEFT", 0, "IK_COLLECT_RIGHT"),
                                ("IK_COLLECT_RIGHT", 6, "RESPOND")):
            with m.State(name):
                m.d.comb += ik.o.ready.eq(1)
                with m.If(ik.o.valid):
                    goals = ik.o.payload.goals
                    m.d.sync += [resp.goals[base + k].eq(getattr(goals, j))
                                 for k, j in enumerate(JOINTS)]
                    with m.If(ik.o.payload.unreachable):
                        m.d.sync += resp.unreachable.eq(1)
                    m.next = nxt

        with m.State("RESPOND"):
            m.d.comb += self.cmd.valid.eq(1)
            with m.If(self.cmd.ready):
                m.next = "IDLE"


def default_core() -> Controller:
    """The deployable configuration: the IK on the iterative CORDIC and square root (a
    fraction of the pipelined one's area; 635 clocks per 12-joint update is nothing at a
    100 Hz tick).  Simulation in the loop uses ``ik_arch="pipelined"`` for speed; the two
    are bit-identical (tests/test_ik_hdl.py)."""
    return Controller(ik_arch="iterative")


#: States of the heading-state controller's table: paper 000's 60 cells times the three
#: heading bins of ``gaitcore train --state cell-heading``'s default edges (-8, +8 degrees,
#: ``sim/platform/heading.py``); tests/test_heading_state.py holds the two equal.
HEADING_STATES = 180


def heading_core() -> Controller:
    """The deployable controller with issue 19's extended state (the cell and the camera's
    heading bin, 180 states), as :func:`default_core` otherwise."""
    return Controller(ik_arch="iterative", learner_config=LearnerConfig(n_states=HEADING_STATES))
