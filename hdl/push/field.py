"""The field walk's controller as one core: paper 000's turning learner over paper 002's push
controller, bit for bit :class:`gaitcore.golden.push_field.BitTrueFieldController`.

One ``obs`` transaction per control tick in (the platform's cell state and event, the torso
IMU's words, the feet's lead, fell), one ``cmd`` out, with the model's sequence:

1. the turning learner's part (:func:`gaitcore.hdl.episode.decision_states`, the straight
   walk's controller's): a walking tick counts on the learner's episode timer; a terminal
   event (``TARGET``, ``DANGER``) sends the last decision's experience (eq. 21's reward)
   and ends the episode; at a gait cycle's first tick the learner decides and
   ``phi = actions[a]`` goes to the push controller's ``phi`` input;
2. the push controller (:class:`gaitcore.hdl.push.PushController`, with ``phi_input``)
   takes the tick's sensor words: pitch estimate, the balance map's query, at a step start
   the stride ``A_p = S_cmd + B_p(x)`` and phi latched, the lateral reflex when built with
   it, the gait and the IK;
3. ``cmd``: the twelve goals, the decision's words and the push controller's.

An episode that ends in a fall (a terminal event with ``fell``) gives the push controller
the fall after the terminal experience: its falling step ends there (learnt when
``learn_falling_step``), and the goals are held.  ``fell`` counts only with a terminal
event (a normal tick's is ignored, as the model's).  At the target line or a danger cell
without a fall the push controller is not ticked: its open step has no end and the next
``start`` drops its states (as the model's ``drop_step`` and ``reset()``).  The Q-table
and the balance map both carry over between episodes; ``start`` restarts the learner's
episode timer, the pitch estimator, the gait and the reflex.

Every input word is defined: an ``obs`` out of range (state >= ``n_states``, event 3) is
consumed, changes nothing and answers the held words with ``started``, ``closed``,
``decided`` 0, setting ``ControllerError.OBS`` in ``error``; an ``obs`` after the episode's
end answers the held words with ``walking`` 0.  ``osc_cfg`` goes to the push controller
(which refuses an image it cannot run: ``osc_cfg_error``); ``learner_cfg``, ``load``,
``dump_req``/``dump`` (the Q-table) and ``clear`` are the learner's, as on the straight
walk's controller; ``map_dump_req``/``map_dump`` read the balance map.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.controller import OBS_EVENT_BITS, obs_state_bits
from gaitcore.golden.gait_bittrue import PHI
from gaitcore.golden.learner import LearnerConfig
from gaitcore.golden.shared.actions import ACTION_PHI, check_actions

from ..episode import (ERROR_BITS, LEARNER_PORTS, Episode, decision_docs, decision_states,
                       error_flags, forwarded_docs, phi_rom, snoop_algorithm, start_episode)
from ..fixed import shape
from ..learner import Learner
from .controller import CMD_LAYOUT, PushController

__all__ = ["FieldController", "field_obs_layout", "field_cmd_layout", "PUSH_WORDS"]

#: The push controller's cmd words a field cmd carries besides the goals and walking.
PUSH_WORDS = ("pitch", "rate", "b", "stride", "started", "closed")


def field_obs_layout(config: LearnerConfig, push_obs) -> data.StructLayout:
    """The field core's ``obs``: the cell state and the event, then the push controller's
    ``obs`` fields (``push_obs``, with or without the roll axis's words)."""
    return data.StructLayout({"state": unsigned(obs_state_bits(config)),
                              "event": unsigned(OBS_EVENT_BITS),
                              **{name: f.shape for name, f in push_obs}})


def field_cmd_layout(config: LearnerConfig) -> data.StructLayout:
    push = dict(iter(CMD_LAYOUT))
    return data.StructLayout({
        "goals": push["goals"].shape,
        "walking": unsigned(1),
        "decided": unsigned(1),
        "state": unsigned(config.state_bits),
        "action": unsigned(config.action_bits),
        "explored": unsigned(1),
        "unreachable": unsigned(1),
        **{name: push[name].shape for name in PUSH_WORDS},
    })


class FieldController(wiring.Component):
    """Turning learner -> push controller, one control tick per transaction.

    Parameters
    ----------
    push : PushController
        The push controller, built with ``phi_input=True`` (and the lateral reflex when
        wanted): :meth:`PushController.from_settings`.
    learner_config : LearnerConfig
        The turning learner's table (paper 000's 60 x 9 by default); ``n_actions`` must be
        ``len(actions)``.
    actions : tuple of int
        phi (degrees) of each action (paper 000's ``ACTION_PHI`` by default; a trimmed
        table: :func:`~gaitcore.golden.shared.actions.check_actions`).

    Members
    -------
    obs : In(stream.Signature(field_obs_layout))
        ``state`` (the cell, 0..``n_states - 1``), ``event`` (0 normal, 1 target,
        2 danger or fall), then the push controller's words (``gyro``, ``ax``, ``az``,
        with the reflex ``gyro_x``, ``ay``, ``az_roll``; ``lead``, ``fell``).
    cmd : Out(stream.Signature(field_cmd_layout))
        Twelve goals, ``walking``, ``decided`` with ``state``, ``action``, ``explored``,
        ``unreachable`` (0: the push controller's IK saturates), and the push
        controller's ``pitch``, ``rate``, ``b``, ``stride``, ``started``, ``closed``.
    start, clear : In(1)
        Strobes: an episode starts; the Q-table and traces empty (the learner's clear).
    turning : In(1)
        Held by the host: 1, the decisions' phi reaches the gait; 0, the gait's phi stays
        0 while the learner decides and learns as ever (the model's ``turning``).
    osc_cfg, learn, learn_falling_step, s_cmd, limit, lift
        The push controller's (:class:`PushController`).
    learner_cfg, load, dump_req, dump
        The learner's configuration and Q-table ports.
    map_dump_req, map_dump
        The balance map's read-out (the push controller's ``dump_req``/``dump``).
    walking, error, learning, osc_cfg_error, n_fields, refused, dropped : Out
        ``error``: sticky, the learner's flags (1 state, 2 action, 4 config value) and 8
        bad ``obs``; the rest the push controller's.
    """

    def __init__(self, push: PushController, learner_config: LearnerConfig = LearnerConfig(),
                 actions=ACTION_PHI):
        if not isinstance(push, PushController) or "phi" not in push.signature.members:
            raise ValueError("push must be a PushController built with phi_input=True")
        self._actions = check_actions(actions, "actions")
        if learner_config.n_actions != len(self._actions):
            raise ValueError(f"learner_config.n_actions must be {len(self._actions)} (one per "
                             f"action), got {learner_config.n_actions}")
        self._lc = learner_config
        self.push = push
        self.learner = Learner(learner_config, arch="sequential")
        pm = push.signature.members
        super().__init__({
            "obs": In(stream.Signature(field_obs_layout(learner_config,
                                                        pm["obs"].signature.members[
                                                            "payload"].shape))),
            "cmd": Out(stream.Signature(field_cmd_layout(learner_config))),
            "start": In(1),
            "clear": In(1),
            "turning": In(1),
            "osc_cfg": pm["osc_cfg"],
            "learn": In(1),
            "learn_falling_step": In(1),
            "s_cmd": In(pm["s_cmd"].shape),
            "limit": In(pm["limit"].shape),
            "lift": In(pm["lift"].shape),
            "learner_cfg": In(self.learner.cfg.signature.flip()),
            "load": In(self.learner.load.signature.flip()),
            "dump_req": In(self.learner.dump_req.signature.flip()),
            "dump": Out(self.learner.dump.signature),
            "map_dump_req": pm["dump_req"],
            "map_dump": pm["dump"],
            "walking": Out(1),
            "error": Out(ERROR_BITS),
            "learning": Out(1),
            "osc_cfg_error": Out(1),
            "n_fields": Out(pm["n_fields"].shape),
            "refused": Out(pm["refused"].shape),
            "dropped": Out(pm["dropped"].shape),
        })

    @property
    def latency(self) -> str:
        return (f"per tick, obs to cmd: a few FSM clocks, at a gait cycle's first tick the "
                f"learner's experience ({self.learner.latency}) and its action, then the push "
                f"controller's tick ({self.push.latency})")

    @property
    def interval(self) -> str:
        return "one obs per tick: the next is taken the clock after cmd is taken"

    def port_docs(self) -> dict:
        push = self.push.port_docs()
        docs = {}
        for key, doc in push.items():
            if key.startswith("obs.payload.") or key.startswith("osc_cfg") or key in (
                    "learn", "learn_falling_step", "s_cmd", "limit", "lift", "learning",
                    "osc_cfg_error", "n_fields", "refused", "dropped"):
                docs[key] = doc
            elif key.startswith("dump"):
                docs["map_" + key] = doc
            elif key.startswith("cmd.payload.") and key[12:].split(".")[0] in (
                    "goals", *PUSH_WORDS):
                docs[key] = doc
        docs |= forwarded_docs((ours, self.learner, theirs) for ours, theirs in LEARNER_PORTS)
        n = self._lc.n_states
        return docs | {
            "start": {"format": None, "unit": "",
                      "meaning": "strobe: an episode starts (timer, estimator, gait restart)"},
            "clear": {"format": None, "unit": "",
                      "meaning": "strobe: empty the Q-table and traces, restart the timer"},
            "turning": {"format": None, "unit": "flag",
                        "meaning": "0: phi 0 at the gait (the learner decides unheard)"},
            "walking": {"format": None, "unit": "", "meaning": "the episode goes on"},
            "error": {"format": None, "unit": "flags",
                      "meaning": "sticky: 1 bad state, 2 bad action, 4 bad learner_cfg "
                                 "value (the learner's), 8 bad obs; clear or learner_cfg "
                                 "ERROR_CLEAR clears"},
            "obs.payload.state": {"format": None, "unit": "state",
                                  "meaning": f"the robot's cell state (0..{n - 1}); beyond: "
                                             f"ignored, error 8"},
            "obs.payload.event": {"format": None, "unit": "",
                                  "meaning": "0 normal, 1 target, 2 danger (or fall); "
                                             "3: ignored, error 8"},
            **decision_docs(self._actions),
            "cmd.payload.unreachable": {"format": None, "unit": "",
                                        "meaning": "0 (the push controller's IK saturates)"},
        }

    def elaborate(self, platform):
        m = Module()
        m.submodules.push = push = self.push
        m.submodules.learner = learner = self.learner

        wiring.connect(m, wiring.flipped(self.osc_cfg), push.osc_cfg)
        wiring.connect(m, wiring.flipped(self.map_dump_req), push.dump_req)
        wiring.connect(m, push.dump, wiring.flipped(self.map_dump))
        wiring.connect(m, wiring.flipped(self.learner_cfg), learner.cfg)
        wiring.connect(m, wiring.flipped(self.load), learner.load)
        wiring.connect(m, wiring.flipped(self.dump_req), learner.dump_req)
        wiring.connect(m, wiring.flipped(self.dump), learner.dump)
        m.d.comb += [
            push.start.eq(self.start), push.learn.eq(self.learn),
            push.learn_falling_step.eq(self.learn_falling_step), push.s_cmd.eq(self.s_cmd),
            push.limit.eq(self.limit), push.lift.eq(self.lift),
            self.learning.eq(push.learning), self.osc_cfg_error.eq(push.osc_cfg_error),
            self.n_fields.eq(push.n_fields), self.refused.eq(push.refused),
            self.dropped.eq(push.dropped),
            learner.clear.eq(self.clear), learner.restart.eq(self.start),
        ]
        bad_obs = error_flags(m, learner, self.learner_cfg, self.clear, self.error)

        # the gait's phase length, from the image the oscillator takes
        ticks_half = Signal(len(self.osc_cfg.payload.ticks_half))
        with m.If(push.osc.cfg.valid & push.osc.cfg.ready):
            m.d.sync += ticks_half.eq(self.osc_cfg.payload.ticks_half)
        act_first = snoop_algorithm(m, self.learner_cfg)

        ep = Episode.create(self._lc)
        m.d.comb += self.walking.eq(ep.walking)
        start_episode(m, self.start, ep, ticks_half)

        phi = Signal(shape(PHI))
        m.d.comb += push.phi.eq(Mux(self.turning, phi, 0))
        resp = Signal(self.cmd.payload.shape())
        m.d.comb += self.cmd.payload.eq(resp)
        exp = Signal(learner.exp.payload.shape())

        # the tick's sensor words, and whether the push controller is given the fall
        sensed = Signal(push.obs.payload.shape(), name="sensed")
        falling = Signal(name="falling")
        names = [name for name, _ in push.obs.payload.shape()]
        m.d.comb += [getattr(push.obs.payload, n).eq(getattr(sensed, n))
                     for n in names if n != "fell"]
        m.d.comb += push.obs.payload.fell.eq(falling)
        take = [*(getattr(sensed, n).eq(getattr(self.obs.payload, n)) for n in names),
                falling.eq(0), resp.started.eq(0), resp.closed.eq(0)]

        with m.FSM(name="field"):
            decision_states(m, obs=self.obs, n_states=self._lc.n_states, learner=learner,
                            ep=ep, exp=exp, resp=resp, phi=phi, rom=phi_rom(self._actions),
                            ticks_half=ticks_half, act_first=act_first, bad_obs=bad_obs,
                            take=take, tick_state="PUSH", terminal_next="FALL_CHECK")

            with m.State("FALL_CHECK"):
                # a fall ends the push controller's step (its learning before the cmd)
                with m.If(sensed.fell & push.walking):
                    m.d.sync += falling.eq(1)
                    m.next = "PUSH"
                with m.Else():
                    m.next = "RESPOND"

            with m.State("PUSH"):
                m.d.comb += push.obs.valid.eq(1)
                with m.If(push.obs.ready):
                    m.next = "PUSH_WAIT"

            with m.State("PUSH_WAIT"):
                m.d.comb += push.cmd.ready.eq(1)
                with m.If(push.cmd.valid):
                    got = push.cmd.payload
                    m.d.sync += [getattr(resp, n).eq(getattr(got, n)) for n in PUSH_WORDS]
                    with m.If(~falling):
                        m.d.sync += [resp.goals.eq(got.goals), resp.walking.eq(1),
                                     resp.unreachable.eq(0)]
                    m.next = "RESPOND"

            with m.State("RESPOND"):
                m.d.comb += self.cmd.valid.eq(1)
                with m.If(self.cmd.ready):
                    m.next = "IDLE"
        return m
