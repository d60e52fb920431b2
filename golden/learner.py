"""Reinforcement learner of paper 000 (eq. 19-21) and paper 003: definitions and float model.

This module holds what the float model, the bit-true model
(:mod:`gaitcore.golden.learner_bittrue`) and the core (:mod:`gaitcore.hdl.learner`) share:
the fixed-point formats, the algorithm and event codes, the action table, the table
configuration, the run-time parameters and the experience record.  Below them is the float
model, which runs the same algorithms in float64 from the same (quantised) parameters and
the same LFSR draws, so that both models take the same actions.

Algorithms (``Algorithm``): one-step Q-learning (eq. 19), SARSA, Watkins Q(lambda) and
SARSA(lambda).  The trace variants keep eligibility traces either exactly over all pairs
(float model, ``traces="exact"``) or in a bounded move-to-front list of the most recently
visited pairs, the structure the hardware has (``traces="list"``).

Events (``Kind``): the reward of eq. 21 is computed by the learner from the event and its
episode timer, so that the caller only reports what happened: ``NORMAL`` (r = 0),
``TARGET`` (r = 60 / t, terminal), ``DANGER`` (r = -1, terminal); ``GIVEN`` takes the reward
code and terminal flag from the record, for other tasks (paper 003).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from gaitcore.golden import lfsr
from gaitcore.golden.fixedpoint import Fixed, ceil_log2, register

__all__ = [
    "Reg", "ERR_STATE", "ERR_ACTION", "ERR_CONFIG", "Q_FMT", "REWARD_FMT", "PARAM_FMT", "TRACE_FMT", "TIMER_FMT", "TD_TARGET_FMT",
    "TD_ERROR_FMT", "PARAM_ONE", "tie_order", "greedy_policy", "Algorithm",
    "TraceMode", "Kind", "LearnerConfig", "LearnerParams", "Experience", "greedy_action", "target_reward_float",
    "LearnerFloat", "check_experience", "step_error_bound", "run_error_bound",
]

class Reg(IntEnum):
    """Register addresses of the learner core (``cfg.payload.addr``; the controller's
    ``learner_cfg``): one map for the core, the controller models and the benches."""
    ALPHA = 0
    GAMMA = 1
    LAMBDA = 2
    EPSILON = 3
    ALGORITHM = 4
    TRACE_MODE = 5
    SEED = 6
    ERROR_CLEAR = 7


#: Sticky error flag bits of the learner core (its ``error`` output).
ERR_STATE = 1
ERR_ACTION = 2
ERR_CONFIG = 4

Q_FMT = register(Fixed(True, 8, 16, name="learner_q", unit="reward",
                       meaning="action value Q(s, a), one entry of the Q-table"))
REWARD_FMT = register(Fixed(True, 8, 16, name="learner_reward", unit="reward",
                            meaning="reward r of eq. 21 (60/t at target, -1 at danger)"))
PARAM_FMT = register(Fixed(False, 1, 16, name="learner_param", unit="1",
                           meaning="alpha, gamma, lambda, epsilon: fractions in [0, 1]"))
TRACE_FMT = register(Fixed(False, 5, 16, name="learner_trace", unit="1",
                           meaning="eligibility trace e(s, a) (saturates at 32)"))
TIMER_FMT = register(Fixed(False, 16, 0, name="learner_timer", unit="tick",
                           meaning="episode timer: ticks since the episode began"))
TD_TARGET_FMT = register(Fixed(True, 9, 16, name="learner_td_target", unit="reward",
                               meaning="TD target r + gamma * Q(s', a'), exact"))
TD_ERROR_FMT = register(Fixed(True, 10, 16, name="learner_td_error", unit="reward",
                              meaning="TD error delta and alpha * delta, exact/rounded"))

#: The code of 1.0 in :data:`PARAM_FMT`; parameter codes lie in ``[0, PARAM_ONE]``.
PARAM_ONE = 1 << PARAM_FMT.frac_bits


def tie_order(n_actions: int) -> tuple[int, ...]:
    """Preference among equal Q values: the middle action first, then outwards, the upper
    neighbour before the lower.  For Table 5 that is phi = 0, +1, -1, +2, -2, +4, -4, +7,
    -7: the smallest turn wins a tie, a left turn before a right one."""
    mid = n_actions // 2
    return tuple(sorted(range(n_actions), key=lambda i: (abs(i - mid), -i)))


class Algorithm(IntEnum):
    Q = 0
    SARSA = 1
    WATKINS = 2
    SARSA_LAMBDA = 3

    @property
    def uses_traces(self) -> bool:
        return self in (Algorithm.WATKINS, Algorithm.SARSA_LAMBDA)

    @property
    def bootstraps_on_max(self) -> bool:
        return self in (Algorithm.Q, Algorithm.WATKINS)


class TraceMode(IntEnum):
    REPLACING = 0
    ACCUMULATING = 1


class Kind(IntEnum):
    NORMAL = 0
    TARGET = 1
    DANGER = 2
    GIVEN = 3


@dataclass(frozen=True)
class LearnerConfig:
    """Size of the learner (fixed at elaboration in hardware).

    Parameters
    ----------
    n_states : int
        Rows of the Q-table, 1..4096 (default 60, the field of paper 000).
    n_actions : int
        Columns, 2..16 (default 9, Table 5).  A row is one memory word of
        ``n_actions * 24`` bits.
    max_traces : int
        Length of the trace list, 1..64.
    tick_hz : int
        Episode-timer ticks per second, 1..10000: ``t = ticks / tick_hz`` in eq. 21.
    """

    n_states: int = 60
    n_actions: int = 9
    max_traces: int = 16
    tick_hz: int = 100

    def __post_init__(self):
        for name, lo, hi in (("n_states", 1, 4096), ("n_actions", 2, 16),
                             ("max_traces", 1, 64), ("tick_hz", 1, 10000)):
            try:
                v = operator.index(getattr(self, name))
            except TypeError:
                raise TypeError(f"{name} must be an integer, got "
                                f"{getattr(self, name)!r}") from None
            if not lo <= v <= hi:
                raise ValueError(f"{name} must be in [{lo}, {hi}], got {v}")

    @property
    def state_bits(self) -> int:
        return max(1, ceil_log2(self.n_states))

    @property
    def action_bits(self) -> int:
        return ceil_log2(self.n_actions)

    @property
    def reward_numerator(self) -> int:
        """``60 * tick_hz`` in reward-format LSBs: r = numerator / ticks."""
        return (60 * self.tick_hz) << REWARD_FMT.frac_bits

    def check_state(self, s, what: str = "s") -> int:
        s = operator.index(s)
        if not 0 <= s < self.n_states:
            raise ValueError(f"{what} must be a state index in [0, {self.n_states - 1}], "
                             f"got {s}")
        return s

    def check_action(self, a, what: str = "a") -> int:
        a = operator.index(a)
        if not 0 <= a < self.n_actions:
            raise ValueError(f"{what} must be an action index in [0, {self.n_actions - 1}], "
                             f"got {a}")
        return a


@dataclass(frozen=True)
class LearnerParams:
    """Run-time parameters (registers in hardware).

    ``alpha``, ``gamma``, ``lam`` and ``epsilon`` are fractions in [0, 1], quantised to
    :data:`PARAM_FMT`; both models use the quantised values.
    """

    alpha: float = 0.1
    gamma: float = 0.9
    lam: float = 0.0
    epsilon: float = 0.1
    algorithm: Algorithm = Algorithm.Q
    trace_mode: TraceMode = TraceMode.REPLACING

    def __post_init__(self):
        for name in ("alpha", "gamma", "lam", "epsilon"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)
                    and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} must be a number in [0, 1], got {v!r}")
        object.__setattr__(self, "algorithm", Algorithm(self.algorithm))
        object.__setattr__(self, "trace_mode", TraceMode(self.trace_mode))

    def codes(self) -> dict[str, int]:
        """Register codes of the four fractions."""
        return {name: PARAM_FMT.to_int(getattr(self, name))
                for name in ("alpha", "gamma", "lam", "epsilon")}

    def quantised(self) -> dict[str, float]:
        return {k: PARAM_FMT.to_float(c) for k, c in self.codes().items()}


class Experience(NamedTuple):
    """One transition as the learner receives it.

    ``ticks`` timer ticks elapse before the experience arrives.  ``r`` (a
    :data:`REWARD_FMT` code) and ``terminal`` only count for ``Kind.GIVEN``.  ``a_next`` is
    the action taken in ``s_next`` (SARSA, and Watkins' greedy test); ignored at terminals.
    """

    s: int
    a: int
    kind: Kind = Kind.NORMAL
    s_next: int = 0
    a_next: int = 0
    r: int = 0
    terminal: bool = False
    ticks: int = 0

    def is_terminal(self) -> bool:
        return self.kind in (Kind.TARGET, Kind.DANGER) or (
            self.kind == Kind.GIVEN and bool(self.terminal))


def check_experience(cfg: LearnerConfig, x: Experience) -> None:
    """Refuse out-of-range indices and codes with a clear error."""
    cfg.check_state(x.s, "s")
    cfg.check_action(x.a, "a")
    cfg.check_state(x.s_next, "s_next")
    cfg.check_action(x.a_next, "a_next")
    Kind(x.kind)
    REWARD_FMT.check_code(x.r, "r")
    if operator.index(x.ticks) < 0:
        raise ValueError(f"ticks must be >= 0, got {x.ticks}")


def greedy_action(row) -> int:
    """Tie rule: among the maximal entries, the first in :func:`tie_order`."""
    order = tie_order(len(row))
    return order[int(np.argmax(np.asarray(row)[list(order)]))]


def greedy_policy(q) -> np.ndarray:
    """Greedy action of every row of a table, with the tie rule of :func:`greedy_action`."""
    q = np.asarray(q)
    order = np.array(tie_order(q.shape[1]))
    return order[np.argmax(q[:, order], axis=1)]


def target_reward_float(ticks: int, tick_hz: int) -> float:
    """Eq. 21 at the target: 60 / t with t = ticks / tick_hz seconds."""
    if ticks <= 0:
        raise ValueError(f"the episode time t must be > 0 (eq. 21), got {ticks} ticks")
    return 60.0 * tick_hz / ticks


class LearnerFloat:
    """Float64 model of the learner.

    Parameters
    ----------
    config : LearnerConfig
    params : LearnerParams
        Used at their quantised values.
    seed : int
        LFSR seed (nonzero); the action draws are those of the bit-true model.
    traces : {"list", "exact"}
        ``"list"``: the bounded move-to-front list of the hardware (``config.max_traces``
        pairs; a pair whose trace decays below half a trace LSB is dropped from the tail);
        ``"exact"``: a trace for every pair.

    Attributes
    ----------
    q : ndarray, float64, shape (n_states, n_actions)
    timer : int
        Episode timer in ticks (the reward of eq. 21 uses it, no rounding).
    """

    def __init__(self, config: LearnerConfig = LearnerConfig(),
                 params: LearnerParams = LearnerParams(), seed: int = lfsr.LFSR_DEFAULT_SEED,
                 traces: str = "list"):
        if traces not in ("list", "exact"):
            raise ValueError(f"traces must be 'list' or 'exact', got {traces!r}")
        self.config = config
        self.traces = traces
        self.lfsr = lfsr.check_seed(seed)
        self.set_params(params)
        self.clear()

    def set_params(self, params: LearnerParams) -> None:
        self.params = params
        p = params.quantised()
        self.alpha, self.gamma, self.lam = p["alpha"], p["gamma"], p["lam"]
        self.epsilon_code = params.codes()["epsilon"]

    def clear(self) -> None:
        """Empty the table and the traces; restart the episode timer."""
        c = self.config
        self.q = np.zeros((c.n_states, c.n_actions))
        self.e = np.zeros((c.n_states, c.n_actions))
        self.trace_list: list[list] = []
        self.timer = 0

    def tick(self, n: int = 1) -> None:
        self.timer += operator.index(n)

    def restart_timer(self) -> None:
        """An episode begins: the timer to 0 and no traces (a timed-out episode's ticks
        and pairs do not carry into the next)."""
        self.timer = 0
        self.trace_list = []
        self.e = np.zeros_like(self.e)

    def act(self, s: int) -> tuple[int, bool]:
        """Epsilon-greedy action for state ``s``: ``(a, explored)``."""
        s = self.config.check_state(s)
        self.lfsr = lfsr.lfsr_draw(self.lfsr)
        u, v = lfsr.split_draw(self.lfsr)
        if u < self.epsilon_code:
            return lfsr.random_action(v, self.config.n_actions), True
        return greedy_action(self.q[s]), False

    def reward(self, x: Experience) -> float:
        if x.kind == Kind.TARGET:
            return target_reward_float(self.timer, self.config.tick_hz)
        if x.kind == Kind.DANGER:
            return -1.0
        if x.kind == Kind.GIVEN:
            return REWARD_FMT.to_float(x.r)
        return 0.0

    def update(self, x: Experience) -> None:
        check_experience(self.config, x)
        self.tick(x.ticks)
        alg = self.params.algorithm
        r = self.reward(x)
        term = x.is_terminal()
        if term:
            self.timer = 0
        row_n = self.q[x.s_next]
        q_next = row_n[x.a_next]
        greedy_next = q_next == row_n.max()
        boot = row_n.max() if alg.bootstraps_on_max else q_next
        target = r if term else r + self.gamma * boot
        delta = target - self.q[x.s, x.a]
        if not alg.uses_traces:
            self.q[x.s, x.a] += self.alpha * delta
            return
        cut = term or (alg == Algorithm.WATKINS and not greedy_next)
        accumulate = self.params.trace_mode == TraceMode.ACCUMULATING
        gl = self.gamma * self.lam
        if self.traces == "exact":
            self.e[x.s, x.a] = self.e[x.s, x.a] + 1.0 if accumulate else 1.0
            self.q += self.alpha * delta * self.e
            self.e = np.zeros_like(self.e) if cut else self.e * gl
            return
        self._list_visit(x.s, x.a, accumulate)
        for entry in self.trace_list:
            self.q[entry[0], entry[1]] += self.alpha * delta * entry[2]
            entry[2] *= gl
        if cut:
            self.trace_list = []
        else:
            half_lsb = TRACE_FMT.lsb / 2
            while self.trace_list and self.trace_list[-1][2] < half_lsb:
                self.trace_list.pop()

    def _list_visit(self, s: int, a: int, accumulate: bool) -> None:
        for i, entry in enumerate(self.trace_list):
            if entry[0] == s and entry[1] == a:
                e_old = self.trace_list.pop(i)[2]
                break
        else:
            e_old = 0.0
            del self.trace_list[self.config.max_traces - 1:]
        self.trace_list.insert(0, [s, a, e_old + 1.0 if accumulate else 1.0])

    def greedy_policy(self) -> np.ndarray:
        return greedy_policy(self.q)


def step_error_bound(params: LearnerParams, e_max: float = 1.0) -> dict[str, float]:
    """Largest difference one update can open between the bit-true and the float model.

    Both start from the same table and traces.  In LSBs of :data:`Q_FMT` the bit-true
    update differs by at most: 1/2 for the rounded 60/t, 1/2 for ``rs(gamma * b)``, so 1
    in the TD target and the TD error; ``alpha + 1/2`` in ``ad = rs(alpha * delta)``; and
    ``(alpha + 1/2) * e + 1/2`` in ``rs(ad * e)``, for a trace ``e`` (1 without traces).
    A trace differs by at most ``e / 2 + 1/2`` trace LSBs after its decay (``gl`` is
    rounded to half a parameter LSB, the product to half a trace LSB).  Saturation only
    shrinks differences, as long as the float model stays within the rails too.

    Returns ``{"q": ..., "trace": ...}`` in float units.
    """
    alpha = params.quantised()["alpha"]
    e = e_max if params.algorithm.uses_traces else 1.0
    return {"q": ((alpha + 0.5) * e + 0.5) * Q_FMT.lsb,
            "trace": (e / 2 + 0.5) * TRACE_FMT.lsb}


def run_error_bound(params: LearnerParams, n_updates: int) -> float:
    """Bound on ``max |Q_bittrue - Q_float|`` after ``n_updates`` one-step updates.

    For Q-learning and SARSA (no traces), with ``E`` the bound before an update, the
    updated entry differs by at most ``(1 - alpha) E + alpha (1 + gamma E) + 1/2`` LSBs
    (``max`` and the picked ``Q(s', a')`` are 1-Lipschitz in the table), so
    ``E_n = c (1 - rho**n) / (1 - rho)`` with ``rho = 1 - alpha (1 - gamma)`` and
    ``c = alpha + 1/2``; the limit ``c / (alpha (1 - gamma))`` holds for every ``n``.
    Valid while neither model saturates.  The trace algorithms have no such contraction
    (an update moves many entries by their traces); for them only :func:`step_error_bound`
    is a proven bound.
    """
    if params.algorithm.uses_traces:
        raise ValueError("run_error_bound covers Q-learning and SARSA only; use "
                         "step_error_bound for the trace algorithms")
    n = operator.index(n_updates)
    if n < 0:
        raise ValueError(f"n_updates must be >= 0, got {n}")
    q = params.quantised()
    alpha, gamma = q["alpha"], q["gamma"]
    c = alpha + 0.5
    rho = 1.0 - alpha * (1.0 - gamma)
    lsbs = c * n if rho == 1.0 else c * (1.0 - rho ** n) / (1.0 - rho)
    return lsbs * Q_FMT.lsb
