"""Paper 003's distributed learner (Algorithms 1-2, eq. 3-8, Table 10): one agent per leg.

Each leg ``j`` (1-6) is an agent with its own Q-table ``Q^j`` (Sect. 3.2.4): six instances
of the project's learner, :class:`~gaitcore.golden.learner.LearnerFloat` or
:class:`~gaitcore.golden.learner_bittrue.LearnerBitTrue` (what the core ``hdl/learner``
computes bit for bit), each configured with 64 states and 2 actions and fed the rewards
below as ``Kind.GIVEN`` codes.  Nothing of the learning rule is repeated here; this module
holds what paper 003 adds on top of it (our reading, docs/hexapod.md "Learning"):

* **state** (Sect. 3.2.4: each agent decides on the binary air/ground state of the legs):
  the six legs' configuration during the iteration just ended, bit ``j - 1`` = 1 where leg
  ``j`` was on the ground (Table 5's coding), so ``s`` in ``0..63``.  Every agent sees the
  same word, its own leg included: without its own bit a leg could not tell a protraction
  from a repeated one, which Table 10 penalises.  After a reset all legs stand: ``s = 63``.
* **actions**: :data:`RETRACTION` (code 1: the leg stays on the ground and pushes back, its
  Table 5 code) and :data:`PROTRACTION` (code 0: the leg swings forward through the air).
  The learner's tie rule prefers code 1, so an untrained leg stays on the ground.
* **rewards** of Table 10 (:func:`leg_reward`), a penalty winning over a reward.
* **Algorithms** (:class:`~gaitcore.golden.learner.Algorithm`): ``WATKINS`` is Algorithm 1
  with eq. 6-8's traces (Watkins Q(lambda): traces cut when the next action is not greedy),
  ``SARSA_LAMBDA`` Algorithm 2 with them; accumulating traces (``e <- gamma lambda e + 1``)
  by default, as eq. 6 writes them.  One-step ``Q`` and ``SARSA`` run too.
* a **fall** is terminal for every agent (the robot is reset, Algorithms 1-2 line 9-10, so
  no next state follows from the action): no bootstrap, traces cut.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from gaitcore.golden import lfsr
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.learner import (REWARD_FMT, Algorithm, Experience, Kind, LearnerConfig,
                                     LearnerFloat, LearnerParams, TraceMode)
from gaitcore.golden.learner_bittrue import LearnerBitTrue

__all__ = ["PROTRACTION", "RETRACTION", "N_STATES", "N_ACTIONS", "ALL_GROUND", "REWARD",
           "PENALTY", "RetractionLimits", "LegMemory", "REST", "configuration", "leg_reward",
           "leg_rewards", "next_memory", "leg_seeds", "LEG_CONFIG", "LEG_PARAMS", "LegLearners"]

#: Action codes (Table 5's leg codes: 0 in the air, 1 on the ground).
PROTRACTION = 0
RETRACTION = 1
N_ACTIONS = 2
#: Air/ground configurations of six legs.
N_STATES = 1 << len(LEGS)
#: Every leg on the ground (the rest pose; the state after a reset).
ALL_GROUND = N_STATES - 1
#: Table 10.
REWARD = 10.0
PENALTY = -1.0

#: Each agent's learner: 64 states, 2 actions; the trace list of the core's default length.
LEG_CONFIG = LearnerConfig(n_states=N_STATES, n_actions=N_ACTIONS, max_traces=16, tick_hz=100)
#: Our default settings: Algorithm 1 (Watkins Q(lambda)) with eq. 6's accumulating traces,
#: gamma and lambda of the paper's best sets (Tables 12-13: 0.9, 0.9); alpha 0.2 and
#: epsilon 0.2 (never given) chosen by measurement (docs/hexapod.md, "Learning").
LEG_PARAMS = LearnerParams(alpha=0.2, gamma=0.9, lam=0.9, epsilon=0.2,
                           algorithm=Algorithm.WATKINS, trace_mode=TraceMode.ACCUMULATING)


@dataclass(frozen=True)
class RetractionLimits:
    """Shortest and longest retraction (stance), in iterations (Table 10's "minimum
    duration", "too long or too short"; the paper gives neither number).

    Our default is 1 and 1: an iteration lasts the transfer time ``t_T`` and with Table
    11's duty factor 0.5 the support time ``t_S`` equals it, so the tripod's stance is one
    iteration; a longer one leaves the foot at the rear end of its stroke (docs/hexapod.md).

    Parameters
    ----------
    min_iterations : int
        1..8.
    max_iterations : int
        ``min_iterations``..8.
    """

    min_iterations: int = 1
    max_iterations: int = 1

    def __post_init__(self):
        for name, lo in (("min_iterations", 1), ("max_iterations", self.min_iterations)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= 8:
                raise ValueError(f"RetractionLimits.{name} must be an integer in [{lo}, 8], "
                                 f"got {v!r}")


class LegMemory(NamedTuple):
    """What a leg remembers of itself: its last action and how many iterations its current
    retraction has lasted (0 after a protraction or a reset)."""

    last_action: int
    retraction_run: int


#: A leg standing after a reset: on the ground, no retraction under way (standing still is
#: a rest, not a stance, so the first protraction is not "repeated" and the first
#: retraction starts its count at one).
REST = LegMemory(RETRACTION, 0)


def configuration(on_ground: Sequence[bool]) -> int:
    """State word of six air/ground flags (legs 1-6): bit ``j - 1`` set where leg ``j`` is
    on the ground."""
    flags = list(on_ground)
    if len(flags) != len(LEGS):
        raise ValueError(f"on_ground must hold {len(LEGS)} flags (legs 1-6), got {len(flags)}")
    return sum(1 << j for j, g in enumerate(flags) if g)


def _check_action(a, what: str = "action") -> int:
    a = operator.index(a)
    if a not in (PROTRACTION, RETRACTION):
        raise ValueError(f"{what} must be PROTRACTION ({PROTRACTION}) or RETRACTION "
                         f"({RETRACTION}), got {a}")
    return a


def leg_reward(action: int, memory: LegMemory, *, fell: bool, all_ground: bool,
               limits: RetractionLimits = RetractionLimits()) -> float:
    """Table 10 for one leg after one iteration.

    Protraction: -1 if the robot fell during it (a protracting leg is one of "the legs
    responsible"), if the leg's last action was a protraction too ("repeated twice in a
    row"), or if it ended a retraction shorter than the minimum ("too short"); else +10
    ("occurs normally").  Retraction: -1 if every leg was on the ground, or if the
    retraction has now lasted longer than the maximum ("too long"); +10 if it has lasted at
    least the minimum; else 0 (a retraction still under way is neither).  A retracting leg
    is not responsible for a fall.
    """
    action = _check_action(action)
    last = _check_action(memory.last_action, "memory.last_action")
    run = operator.index(memory.retraction_run)
    if run < 0:
        raise ValueError(f"memory.retraction_run must be >= 0, got {run}")
    if action == PROTRACTION:
        too_short = 0 < run < limits.min_iterations
        if fell or last == PROTRACTION or too_short:
            return PENALTY
        return REWARD
    run += 1
    if all_ground or run > limits.max_iterations:
        return PENALTY
    return REWARD if run >= limits.min_iterations else 0.0


def next_memory(action: int, memory: LegMemory) -> LegMemory:
    """A leg's memory after it took ``action``."""
    action = _check_action(action)
    if action == PROTRACTION:
        return LegMemory(PROTRACTION, 0)
    return LegMemory(RETRACTION, operator.index(memory.retraction_run) + 1)


def leg_rewards(actions: Sequence[int], memories: Sequence[LegMemory], *, fell: bool,
                limits: RetractionLimits = RetractionLimits()) -> tuple[float, ...]:
    """Table 10 for all six legs after one iteration (the all-on-the-ground case from the
    actions themselves)."""
    if len(actions) != len(LEGS) or len(memories) != len(LEGS):
        raise ValueError(f"actions and memories must hold {len(LEGS)} entries (legs 1-6), "
                         f"got {len(actions)} and {len(memories)}")
    all_ground = all(_check_action(a) == RETRACTION for a in actions)
    return tuple(leg_reward(a, m, fell=fell, all_ground=all_ground, limits=limits)
                 for a, m in zip(actions, memories))


def leg_seeds(seed: int) -> tuple[int, ...]:
    """Six distinct nonzero 32-bit LFSR seeds, one per leg, from one run seed (numpy's
    SeedSequence; consecutive draws of one LFSR would give the legs shifted copies of one
    stream).  They are register values the core is loaded with, not something it derives."""
    seed = operator.index(seed)
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    words = np.random.SeedSequence(seed).generate_state(len(LEGS), dtype=np.uint32)
    return tuple(int(w) or lfsr.LFSR_DEFAULT_SEED for w in words)


class LegLearners:
    """The six agents of the distributed learner, float or bit-true.

    One iteration's protocol, Algorithms 1 and 2 with the learner's order (one-step
    Q-learning updates, then acts; the other three act first, as their update needs the
    next action): :meth:`begin` gives the first actions in the start state;
    :meth:`observe` takes the iteration's six rewards, the state now and whether the robot
    fell (then the state is the one after the reset), updates every agent and returns its
    next actions.

    Parameters
    ----------
    params : LearnerParams
        Shared by the six agents (alpha, gamma, lambda, epsilon, algorithm, trace mode).
    seed : int
        Run seed; each leg's LFSR gets its own seed from :func:`leg_seeds`.
    bit_true : bool
        True: :class:`LearnerBitTrue` (the core's arithmetic); False: :class:`LearnerFloat`.
    traces : {"list", "exact"}
        Float model only: the hardware's bounded trace list or exact traces.
    config : LearnerConfig
        Must have 64 states and 2 actions.
    """

    def __init__(self, params: LearnerParams = LEG_PARAMS, seed: int = 0, *,
                 bit_true: bool = True, traces: str = "list",
                 config: LearnerConfig = LEG_CONFIG):
        if not isinstance(params, LearnerParams):
            raise ValueError(f"params must be a LearnerParams, got {params!r}")
        if (config.n_states, config.n_actions) != (N_STATES, N_ACTIONS):
            raise ValueError(f"config must have n_states {N_STATES} and n_actions "
                             f"{N_ACTIONS}, got {config.n_states} and {config.n_actions}")
        self.params, self.config, self.bit_true = params, config, bool(bit_true)
        self.seeds = leg_seeds(seed)
        if self.bit_true:
            self.agents = [LearnerBitTrue(config, params, s) for s in self.seeds]
        else:
            self.agents = [LearnerFloat(config, params, s, traces=traces) for s in self.seeds]
        self.state: int | None = None
        self.actions: tuple[int, ...] | None = None

    @property
    def tables(self) -> np.ndarray:
        """The six Q-tables, shape (6, 64, 2): codes (bit-true) or floats."""
        return np.stack([ag.q for ag in self.agents])

    def q_float(self) -> np.ndarray:
        """The six Q-tables in reward units."""
        t = self.tables
        return REWARD_FMT.to_float(t) if self.bit_true else t

    def greedy(self, state: int) -> tuple[int, ...]:
        """Each leg's greedy action in ``state`` (no exploration, no LFSR draw)."""
        s = self.config.check_state(state, "state")
        return tuple(int(ag.greedy_policy()[s]) for ag in self.agents)

    @staticmethod
    def _reward_code(r) -> int:
        if not (isinstance(r, (int, float, np.floating)) and np.isfinite(r)
                and REWARD_FMT.min_value <= r <= REWARD_FMT.max_value):
            raise ValueError(f"a reward must be a number in [{REWARD_FMT.min_value}, "
                             f"{REWARD_FMT.max_value}], got {r!r}")
        return int(REWARD_FMT.to_int(float(r)))

    def _act(self, s: int) -> tuple[int, ...]:
        return tuple(ag.act(s)[0] for ag in self.agents)

    def begin(self, state: int = ALL_GROUND) -> tuple[int, ...]:
        """An episode begins in ``state``: traces emptied, first actions chosen."""
        s = self.config.check_state(state, "state")
        for ag in self.agents:
            ag.restart_timer()
        self.state, self.actions = s, self._act(s)
        return self.actions

    def observe(self, rewards: Sequence[float], state: int, fell: bool) -> tuple[int, ...]:
        """Learn from one iteration and choose the next actions."""
        if self.actions is None:
            raise RuntimeError("call begin() before observe()")
        if len(rewards) != len(LEGS):
            raise ValueError(f"rewards must hold {len(LEGS)} values (legs 1-6), "
                             f"got {len(rewards)}")
        s_next = self.config.check_state(state, "state")
        codes = [self._reward_code(r) for r in rewards]
        fell = bool(fell)
        update_first = self.params.algorithm == Algorithm.Q
        nxt = None if update_first else self._act(s_next)
        for j, ag in enumerate(self.agents):
            ag.update(Experience(self.state, self.actions[j], Kind.GIVEN, s_next,
                                 0 if nxt is None else nxt[j], codes[j], fell))
        if nxt is None:
            nxt = self._act(s_next)
        self.state, self.actions = s_next, nxt
        return nxt
