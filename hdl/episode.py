"""Paper 000's episode and decision sequence, shared by the controller tops that carry its
turning learner.

One control tick, from taking ``obs`` to the gait's phi (bit for bit
:class:`gaitcore.golden.controller.ControllerBase`'s sequence): the learner's episode timer
counts a walking tick; a terminal event (``TARGET``, ``DANGER``) sends the last decision's
experience and ends the episode; at a stride boundary (the episode's tick
``2 ticks_half``, then every ``4 ticks_half``) the learner decides: Q-learning sends the
experience, then asks for the action; the algorithms that need the next action in their
update (SARSA, Watkins' and naive Q(lambda), SARSA(lambda)) ask first.  The action's phi
comes from a ROM of the action table.

Used by :mod:`gaitcore.hdl.controller` (paper 000's straight walk: oscillator and IK after
the decision) and :mod:`gaitcore.hdl.push.field` (the field walk: paper 002's push
controller after it).  A top supplies its own states from ``tick_state`` on (the gait's
tick) and from ``terminal_next`` on (what follows an episode's end), and ``RESPOND``.
"""

from __future__ import annotations

from dataclasses import dataclass

from amaranth.hdl import Array, Const, Mux, Signal

from gaitcore.golden.controller import ControllerError, obs_state_bits
from gaitcore.golden.gait_bittrue import PHI, TICK_BITS
from gaitcore.golden.learner import Algorithm, Kind, LearnerConfig

from .fixed import shape
from .learner import Reg

__all__ = ["Episode", "ERROR_BITS", "error_flags", "snoop_algorithm", "phi_rom",
           "start_episode", "decision_states", "decision_docs", "forwarded_docs",
           "LEARNER_PORTS"]

#: Width of the ``error`` output (every :class:`ControllerError` flag).
ERROR_BITS = max(ControllerError).bit_length()


@dataclass(frozen=True)
class Episode:
    """What a controller keeps of the episode between ticks."""
    walking: Signal
    have_prev: Signal    # a decision was made this episode: its experience is due
    s_prev: Signal
    a_prev: Signal
    until: Signal        # ticks until the next stride boundary
    obs_s: Signal

    @classmethod
    def create(cls, lc: LearnerConfig) -> Episode:
        return cls(walking=Signal(name="walking"), have_prev=Signal(name="have_prev"),
                   s_prev=Signal(lc.state_bits, name="s_prev"),
                   a_prev=Signal(lc.action_bits, name="a_prev"),
                   until=Signal(TICK_BITS + 2, name="until"),
                   obs_s=Signal(obs_state_bits(lc), name="obs_s"))


def error_flags(m, learner, learner_cfg, clear, error, bad_osc=None):
    """The controller's sticky flags beside the learner's, on ``error``: set by a bad
    image (``bad_osc``, a comb strobe, or None) or a bad ``obs`` (the returned strobe,
    driven in IDLE), cleared with the learner's (``clear``, a ``learner_cfg`` write to
    ``ERROR_CLEAR``)."""
    own = Signal(ERROR_BITS, name="ctl_error")
    bad_obs = Signal(name="bad_obs")
    m.d.comb += error.eq(learner.error | own)
    with m.If(clear | (learner_cfg.valid & learner_cfg.ready
                       & (learner_cfg.payload.addr == Reg.ERROR_CLEAR))):
        m.d.sync += own.eq(0)
    with m.Else():
        osc = 0 if bad_osc is None else Mux(bad_osc, int(ControllerError.OSC_CONFIG), 0)
        m.d.sync += own.eq(own | Mux(bad_obs, int(ControllerError.OBS), 0) | osc)
    return bad_obs


def snoop_algorithm(m, learner_cfg):
    """Whether the algorithm the learner takes acts first (the order of action request
    and experience depends on it), snooped from its configuration writes."""
    act_first = Signal(name="act_first")
    with m.If(learner_cfg.valid & learner_cfg.ready
              & (learner_cfg.payload.addr == Reg.ALGORITHM)):
        alg = learner_cfg.payload.data
        with m.If(alg <= max(Algorithm)):
            m.d.sync += act_first.eq(alg != Algorithm.Q)
    return act_first


def decision_docs(actions) -> dict:
    """The port documentation of the decision's ``cmd`` words (``walking``, ``decided``,
    ``state``, ``action``, ``explored``) for a table of ``actions``."""
    return {
        "cmd.payload.walking": {"format": None, "unit": "",
                                "meaning": "1 while the episode goes on"},
        "cmd.payload.decided": {"format": None, "unit": "",
                                "meaning": "a decision was made at this tick"},
        "cmd.payload.state": {"format": None, "unit": "state",
                              "meaning": "state of the decision"},
        "cmd.payload.action": {"format": None, "unit": "action",
                               "meaning": f"action index; phi = {actions} deg"},
        "cmd.payload.explored": {"format": None, "unit": "",
                                 "meaning": "the action was an epsilon (random) one"},
    }


def forwarded_docs(forwards) -> dict:
    """The documentation of ports a top forwards from its sub-cores, under the top's
    names: ``forwards`` holds ``(ours, core, theirs)``, ``core``'s port ``theirs`` and its
    fields becoming ``ours``."""
    docs = {}
    for ours, core, theirs in forwards:
        for key, doc in core.port_docs().items():
            if key == theirs or key.startswith(theirs + "."):
                docs[ours + key[len(theirs):]] = doc
    return docs


#: The learner's configuration and table ports as the controller tops forward them:
#: (the top's name, the learner's).
LEARNER_PORTS = (("learner_cfg", "cfg"), ("load", "load"), ("dump_req", "dump_req"),
                 ("dump", "dump"))


def phi_rom(actions):
    """The action table's phi (degrees) as a ROM indexed by the action."""
    return Array(Const(PHI.to_int(float(p)), shape(PHI)) for p in actions)


def start_episode(m, start, ep: Episode, ticks_half) -> None:
    """The ``start`` strobe: the episode walks, no decision is due, the first stride
    boundary ``2 ticks_half`` ticks away."""
    with m.If(start):
        m.d.sync += [ep.walking.eq(1), ep.have_prev.eq(0), ep.until.eq(ticks_half << 1)]


def decision_states(m, *, obs, n_states, learner, ep: Episode, exp, resp, phi, rom,
                    ticks_half, act_first, bad_obs, take=(), tick_state="TICK",
                    terminal_next="RESPOND"):
    """FSM states from taking ``obs`` (a stream with ``state`` and ``event``) to phi: the
    terminal experience, or at a stride boundary the learner's experience and action (in
    the algorithm's order); every other walking tick goes straight to ``tick_state``.  An
    ``obs`` out of range (state >= ``n_states``, event 3) raises ``bad_obs`` and goes to
    ``RESPOND`` with the held words; an ``obs`` after the episode's end to ``RESPOND`` with
    ``walking`` 0.  ``take``: the top's own sync statements when an ``obs`` is taken (in
    range or not).  ``resp`` has ``walking``, ``decided``, ``explored``, ``state``, ``action``,
    ``unreachable``; ``exp`` is the learner's experience register."""
    m.d.comb += [
        # The experience is a register image (its constant fields stay registers at their
        # reset value, not constant logic).
        learner.exp.payload.eq(exp),
        learner.action_req.payload.s.eq(ep.obs_s),
    ]
    obs_ok = Signal(name="obs_ok")
    m.d.comb += obs_ok.eq((obs.payload.state < n_states) & (obs.payload.event <= Kind.DANGER))
    with m.State("IDLE"):
        m.d.comb += obs.ready.eq(1)
        with m.If(obs.valid):
            m.d.sync += list(take)
        with m.If(obs.valid & ~obs_ok):
            m.d.comb += bad_obs.eq(1)
            m.d.sync += [resp.walking.eq(ep.walking), resp.decided.eq(0),
                         resp.explored.eq(0), resp.state.eq(0), resp.action.eq(0),
                         resp.unreachable.eq(0)]
            m.next = "RESPOND"
        with m.Elif(obs.valid):
            m.d.sync += [ep.obs_s.eq(obs.payload.state),
                         exp.s.eq(ep.s_prev), exp.a.eq(ep.a_prev),
                         exp.s_next.eq(obs.payload.state),
                         exp.kind.eq(obs.payload.event),
                         exp.a_next.eq(0),
                         resp.decided.eq(0), resp.explored.eq(0),
                         resp.state.eq(0), resp.action.eq(0)]
            with m.If(~ep.walking):
                m.d.sync += resp.walking.eq(0)
                m.next = "RESPOND"
            with m.Else():
                m.d.comb += learner.tick.eq(1)
                with m.If(obs.payload.event != Kind.NORMAL):
                    m.next = "TERMINAL"
                with m.Elif(ep.until == 0):
                    m.d.sync += ep.until.eq((ticks_half << 2) - 1)
                    with m.If(act_first):
                        m.next = "ACT"
                    with m.Elif(ep.have_prev):
                        m.next = "LEARN"
                    with m.Else():
                        m.next = "ACT"
                with m.Else():
                    m.d.sync += ep.until.eq(ep.until - 1)
                    m.next = tick_state

    with m.State("TERMINAL"):
        with m.If(ep.have_prev):
            m.d.comb += learner.exp.valid.eq(1)
        with m.If(~ep.have_prev | learner.exp.ready):
            m.d.sync += [ep.walking.eq(0), resp.walking.eq(0), resp.unreachable.eq(0)]
            m.next = terminal_next

    with m.State("LEARN"):
        # The previous decision's experience, r = 0 (not terminal); a_next is the
        # action just chosen when the algorithm acts first, else 0.
        m.d.comb += learner.exp.valid.eq(1)
        with m.If(learner.exp.ready):
            with m.If(act_first):
                m.next = "SET_PHI"
            with m.Else():
                m.next = "ACT"

    with m.State("ACT"):
        m.d.comb += learner.action_req.valid.eq(1)
        with m.If(learner.action_req.ready):
            m.next = "ACT_WAIT"

    with m.State("ACT_WAIT"):
        m.d.comb += learner.action.ready.eq(1)
        with m.If(learner.action.valid):
            m.d.sync += [resp.action.eq(learner.action.payload.a),
                         resp.explored.eq(learner.action.payload.explored),
                         resp.decided.eq(1), resp.state.eq(ep.obs_s),
                         exp.a_next.eq(learner.action.payload.a)]
            with m.If(act_first & ep.have_prev):
                m.next = "LEARN"
            with m.Else():
                m.next = "SET_PHI"

    with m.State("SET_PHI"):
        m.d.sync += [phi.eq(rom[resp.action]), ep.have_prev.eq(1),
                     ep.s_prev.eq(ep.obs_s), ep.a_prev.eq(resp.action)]
        m.next = tick_state
