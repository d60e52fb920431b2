"""Bit-true model of the learner core: integer codes, the hardware's rounding and rails.

Step by step what :mod:`gaitcore.hdl.learner` computes (codes in the formats of
:mod:`gaitcore.golden.learner`; ``rs(x, 16)`` is :func:`round_shift`, round half up):

* reward: ``NORMAL`` 0, ``DANGER`` -1.0, ``GIVEN`` the record's code, ``TARGET``
  ``min(floor((2N + T) / 2T), rail)`` with ``N = 60 * tick_hz * 2**16`` and ``T`` the timer
  (the rail for ``T = 0``): 60/t rounded half up, as the restoring divider computes it.
* bootstrap ``b`` = ``max Q(s', .)`` (Q, Watkins) or ``Q(s', a')`` (SARSA variants);
  target ``y = r`` at a terminal, else ``r + rs(gamma * b, 16)``; ``delta = y - Q(s, a)``;
  ``ad = rs(alpha * delta, 16)``.
* Q-learning, SARSA: ``Q(s, a) <- sat(Q(s, a) + ad)``.
* trace algorithms: the pair moves to the front of the list (``e + 1`` saturated when
  accumulating, ``1`` when replacing; a new pair evicts the oldest when the list is full);
  then for every listed pair, front to back, ``Q <- sat(Q + rs(ad * e, 16))`` and
  ``e <- rs(gl * e, 16)`` with ``gl = rs(gamma * lambda, 16)``; then trailing zero traces
  leave the list, and the whole list empties at a terminal or, for Watkins, when ``a'`` is
  not greedy (``Q(s', a') < max Q(s', .)``).
* episode timer: counts ticks, saturates at its rail, restarts at each terminal (after
  its reward is taken), at a clear and when an episode begins (:meth:`restart_timer`,
  so an episode that ended by timeout leaves nothing in the next one's 60/t).
* an episode's beginning also empties the trace list: a timed-out episode ends with no
  terminal to cut its traces, and the robot is carried back, so the next episode's TD
  errors say nothing about its pairs.  At every episode boundary the learner's state is
  then the table and the LFSR alone, which is what a run resumes from.
"""

from __future__ import annotations

import operator

import numpy as np

from gaitcore.golden import lfsr
from gaitcore.golden.fixedpoint import round_shift
from gaitcore.golden.learner import (
    PARAM_FMT, PARAM_ONE, Q_FMT, REWARD_FMT, TIMER_FMT, TRACE_FMT, Algorithm, Experience,
    Kind, LearnerConfig, LearnerParams, TraceMode, check_experience, greedy_action,
    greedy_policy)

__all__ = ["target_reward_code", "LearnerBitTrue"]

_FRAC = PARAM_FMT.frac_bits


def target_reward_code(ticks: int, config: LearnerConfig) -> int:
    """Eq. 21 at the target in :data:`REWARD_FMT` codes, exactly as the divider rounds."""
    ticks = operator.index(ticks)
    if ticks <= 0:
        return REWARD_FMT.max_int
    n = config.reward_numerator
    return min((2 * n + ticks) // (2 * ticks), REWARD_FMT.max_int)


class LearnerBitTrue:
    """Integer model of the core, bit for bit.

    Parameters
    ----------
    config : LearnerConfig
    params : LearnerParams
    seed : int
        LFSR seed, nonzero 32-bit.

    Attributes
    ----------
    q : ndarray, int64, shape (n_states, n_actions)
        Q-table codes (:data:`Q_FMT`).
    trace_list : list of [s, a, e]
        Front = most recently visited; ``e`` in :data:`TRACE_FMT` codes.
    timer : int
    lfsr : int
    """

    def __init__(self, config: LearnerConfig = LearnerConfig(),
                 params: LearnerParams = LearnerParams(), seed: int = lfsr.LFSR_DEFAULT_SEED):
        self.config = config
        self.lfsr = lfsr.check_seed(seed)
        self.set_params(params)
        self.clear()

    def set_params(self, params: LearnerParams) -> None:
        self.params = params
        c = params.codes()
        self.alpha, self.gamma, self.lam, self.epsilon = (
            c["alpha"], c["gamma"], c["lam"], c["epsilon"])

    def clear(self) -> None:
        c = self.config
        self.q = np.zeros((c.n_states, c.n_actions), dtype=np.int64)
        self.trace_list: list[list[int]] = []
        self.timer = 0

    def tick(self, n: int = 1) -> None:
        self.timer = min(self.timer + operator.index(n), TIMER_FMT.max_int)

    def restart_timer(self) -> None:
        """An episode begins (the core's ``restart`` strobe): the timer to 0 and the trace
        list emptied (a timed-out episode's pairs earn nothing from the next one's TD
        errors)."""
        self.timer = 0
        self.trace_list = []

    def reseed(self, seed: int) -> None:
        self.lfsr = lfsr.check_seed(seed)

    def load_row(self, s: int, codes) -> None:
        s = self.config.check_state(s)
        codes = np.asarray(codes, dtype=np.int64)
        if codes.shape != (self.config.n_actions,):
            raise ValueError(f"a row must hold {self.config.n_actions} action values, "
                             f"got shape {codes.shape}")
        Q_FMT.check_code(codes, "Q-table row")
        self.q[s] = codes

    def load_table(self, table) -> None:
        table = np.asarray(table, dtype=np.int64)
        want = (self.config.n_states, self.config.n_actions)
        if table.shape != want:
            raise ValueError(f"a Q-table must have shape {want}, got {table.shape}")
        Q_FMT.check_code(table, "Q-table")
        self.q = table.copy()

    def act(self, s: int) -> tuple[int, bool]:
        """Epsilon-greedy action for ``s``: ``(a, explored)``; one LFSR draw."""
        s = self.config.check_state(s)
        self.lfsr = lfsr.lfsr_draw(self.lfsr)
        u, v = lfsr.split_draw(self.lfsr)
        if u < self.epsilon:
            return lfsr.random_action(v, self.config.n_actions), True
        return greedy_action(self.q[s]), False

    def reward(self, x: Experience) -> int:
        if x.kind == Kind.TARGET:
            return target_reward_code(self.timer, self.config)
        if x.kind == Kind.DANGER:
            return REWARD_FMT.to_int(-1.0)
        if x.kind == Kind.GIVEN:
            return int(x.r)
        return 0

    def update(self, x: Experience) -> None:
        check_experience(self.config, x)
        self.tick(x.ticks)
        alg = self.params.algorithm
        r = self.reward(x)
        term = x.is_terminal()
        if term:
            self.timer = 0
        row_n = self.q[x.s_next]
        m = int(row_n.max())
        q_next = int(row_n[x.a_next])
        boot = m if alg.bootstraps_on_max else q_next
        target = r if term else r + round_shift(self.gamma * boot, _FRAC)
        delta = target - int(self.q[x.s, x.a])
        ad = round_shift(self.alpha * delta, _FRAC)
        if not alg.uses_traces:
            self.q[x.s, x.a] = Q_FMT.saturate(int(self.q[x.s, x.a]) + ad)
            return
        self._list_visit(x.s, x.a)
        gl = round_shift(self.gamma * self.lam, _FRAC)
        last_nonzero = 0
        for j, entry in enumerate(self.trace_list):
            s, a, e = entry
            self.q[s, a] = Q_FMT.saturate(int(self.q[s, a]) + round_shift(ad * e, _FRAC))
            entry[2] = round_shift(gl * e, _FRAC)
            if entry[2]:
                last_nonzero = j + 1
        cut = term or (alg == Algorithm.WATKINS and q_next != m)
        del self.trace_list[0 if cut else last_nonzero:]

    def _list_visit(self, s: int, a: int) -> None:
        for i, entry in enumerate(self.trace_list):
            if entry[0] == s and entry[1] == a:
                e_old = self.trace_list.pop(i)[2]
                break
        else:
            e_old = 0
            del self.trace_list[self.config.max_traces - 1:]
        accumulate = self.params.trace_mode == TraceMode.ACCUMULATING
        e = TRACE_FMT.saturate(e_old + PARAM_ONE) if accumulate else PARAM_ONE
        self.trace_list.insert(0, [s, a, e])

    def greedy_policy(self) -> np.ndarray:
        return greedy_policy(self.q)
