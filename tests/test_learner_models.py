"""Learner models: LFSR, reward, tie rule, updates against hand-independent references,
float vs bit-true within the derived bounds, saturation at the rails, bad input."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.golden import lfsr
from gaitcore.golden.gridfield import (CELL_CM, START_CM, GridField, cell_of_state,
                                       record_learning_run, state_of_cell)
from gaitcore.golden.learner import (Q_FMT, REWARD_FMT, TRACE_FMT, Algorithm, Experience, Kind,
                                     LearnerConfig, LearnerFloat, LearnerParams, TraceMode,
                                     greedy_action, greedy_policy, run_error_bound,
                                     step_error_bound, target_reward_float, tie_order)
from gaitcore.golden.learner_bittrue import LearnerBitTrue, target_reward_code
from gaitcore.golden.shared.actions import ACTION_PHI

CFG = LearnerConfig()


# --- LFSR ------------------------------------------------------------------------------

def _compose(f: list[int], g: list[int]) -> list[int]:
    """The GF(2)-linear map ``f after g``, both given by the images of the 32 unit vectors."""
    out = []
    for image in g:
        v, k = 0, 0
        while image:
            if image & 1:
                v ^= f[k]
            image >>= 1
            k += 1
        out.append(v)
    return out


def _power(f: list[int], n: int) -> list[int]:
    result = [1 << k for k in range(32)]
    while n:
        if n & 1:
            result = _compose(f, result)
        f = _compose(f, f)
        n >>= 1
    return result


def test_lfsr_period_is_maximal():
    """The step map has order 2**32 - 1: every nonzero state lies on one cycle."""
    step = [lfsr.lfsr_step(1 << k) for k in range(32)]
    identity = [1 << k for k in range(32)]
    order = (1 << 32) - 1
    assert _power(step, order) == identity
    for prime in (3, 5, 17, 257, 65537):  # the prime factors of 2**32 - 1
        assert _power(step, order // prime) != identity


def test_lfsr_output_obeys_its_polynomial():
    """The bit shifted out follows the recurrence of x^32 + x^22 + x^2 + x + 1, read in
    the reversed (Galois) order: s[n+32] = s[n+31] + s[n+30] + s[n+10] + s[n]."""
    state, bits = lfsr.LFSR_DEFAULT_SEED, []
    for _ in range(300):
        bits.append(state & 1)
        state = lfsr.lfsr_step(state)
    for n in range(len(bits) - 32):
        assert bits[n + 32] == bits[n + 31] ^ bits[n + 30] ^ bits[n + 10] ^ bits[n]


def test_lfsr_draw_is_32_steps():
    state = 12345
    for _ in range(32):
        state = lfsr.lfsr_step(state)
    assert lfsr.lfsr_draw(12345) == state


def test_lfsr_draws_are_uniform_enough():
    state, us, acts = 1, [], []
    for _ in range(20000):
        state = lfsr.lfsr_draw(state)
        u, v = lfsr.split_draw(state)
        us.append(u)
        acts.append(lfsr.random_action(v, 9))
    counts = np.bincount(acts, minlength=9)
    assert counts.min() > 0.9 * 20000 / 9 and counts.max() < 1.1 * 20000 / 9
    assert abs(np.mean(us) / 65536 - 0.5) < 0.01


def test_lfsr_bad_seed():
    with pytest.raises(ValueError, match="seed must be in"):
        lfsr.check_seed(0)
    with pytest.raises(ValueError, match="seed must be in"):
        LearnerBitTrue(CFG, seed=1 << 32)


# --- reward, tie rule --------------------------------------------------------------------

@pytest.mark.parametrize("tick_hz", [1, 2, 100, 10000])
def test_target_reward_is_60_over_t_rounded_half_up(tick_hz):
    cfg = LearnerConfig(tick_hz=tick_hz)
    ticks = np.unique(np.concatenate([np.arange(1, 300), np.geomspace(300, 65535, 300)
                                      .astype(int)]))
    for t in ticks:
        exact = Fraction(60 * tick_hz, int(t)) * (1 << REWARD_FMT.frac_bits)
        want = min(math.floor(exact + Fraction(1, 2)), REWARD_FMT.max_int)
        assert target_reward_code(int(t), cfg) == want
        if want < REWARD_FMT.max_int:
            err = abs(REWARD_FMT.to_float(want) - target_reward_float(int(t), tick_hz))
            assert err <= REWARD_FMT.lsb / 2
    assert target_reward_code(0, cfg) == REWARD_FMT.max_int


def test_target_reward_needs_positive_time():
    with pytest.raises(ValueError, match="t must be > 0"):
        target_reward_float(0, 100)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(-3, 3), min_size=2, max_size=16))
def test_greedy_tie_rule_smallest_turn_first(row):
    a = greedy_action(row)
    assert row[a] == max(row)
    mid = len(row) // 2
    for k, v in enumerate(row):
        if v == row[a] and k != a:   # every other maximum is a larger turn, or the lower twin
            assert abs(k - mid) > abs(a - mid) or (abs(k - mid) == abs(a - mid) and k < a)
    assert greedy_policy(np.array([row]))[0] == a


def test_tie_order_of_table_5():
    assert [ACTION_PHI[i] for i in tie_order(9)] == [0, 1, -1, 2, -2, 4, -4, 7, -7]
    assert greedy_action([0.0] * 9) == ACTION_PHI.index(0)


def test_action_table_is_the_environments():
    env = pytest.importorskip("gaitcore.sim.humanoid.env")
    assert env.ACTION_PHI is ACTION_PHI


def test_epsilon_one_always_explores_zero_never():
    m = LearnerBitTrue(CFG, LearnerParams(epsilon=1.0))
    assert all(m.act(3)[1] for _ in range(200))
    m = LearnerBitTrue(CFG, LearnerParams(epsilon=0.0))
    m.q[3, 6] = 5
    assert all(m.act(3) == (6, False) for _ in range(200))


def test_float_and_bittrue_draw_the_same_actions():
    p = LearnerParams(epsilon=0.5)
    f, b = LearnerFloat(CFG, p, seed=99), LearnerBitTrue(CFG, p, seed=99)
    assert [f.act(s % 60)[1] for s in range(300)] == [b.act(s % 60)[1] for s in range(300)]


# --- updates against written-out equations -------------------------------------------------

def test_q_learning_update_is_eq_19():
    p = LearnerParams(alpha=0.5, gamma=0.5, algorithm=Algorithm.Q)
    m = LearnerFloat(CFG, p)
    m.q[7] = np.arange(9) * 0.1
    m.q[3, 2] = 0.4
    m.update(Experience(3, 2, Kind.GIVEN, 7, 0, r=REWARD_FMT.to_int(0.25)))
    assert m.q[3, 2] == pytest.approx(0.4 + 0.5 * (0.25 + 0.5 * 0.8 - 0.4))


def test_sarsa_bootstraps_on_the_taken_action():
    p = LearnerParams(alpha=1.0, gamma=0.5, algorithm=Algorithm.SARSA)
    m = LearnerBitTrue(CFG, p)
    m.q[7] = Q_FMT.to_int(np.arange(9) * 0.1)
    m.update(Experience(3, 2, Kind.NORMAL, 7, 3))
    assert Q_FMT.to_float(m.q[3, 2]) == pytest.approx(0.15, abs=Q_FMT.lsb)


def test_terminal_ignores_the_next_state_and_rewards_eq_21():
    p = LearnerParams(alpha=1.0, gamma=0.9)
    m = LearnerBitTrue(LearnerConfig(tick_hz=10), p)
    m.q[5] = Q_FMT.to_int(3.0)
    m.update(Experience(1, 1, Kind.DANGER, 5, 0, ticks=7))
    assert Q_FMT.to_float(m.q[1, 1]) == -1.0
    assert m.timer == 0
    m.update(Experience(2, 2, Kind.NORMAL, 5, 0, ticks=100))
    m.update(Experience(1, 4, Kind.TARGET, 5, 0, ticks=100))
    assert Q_FMT.to_float(m.q[1, 4]) == pytest.approx(60 / 20.0, abs=Q_FMT.lsb)


@pytest.mark.parametrize("model", [LearnerBitTrue, LearnerFloat])
def test_restart_timer_forgets_a_timed_out_episode(model):
    """A timed-out episode leaves no terminal to restart the timer; restart_timer() does,
    and touches nothing else."""
    m = model(LearnerConfig(tick_hz=10), LearnerParams(alpha=1.0, gamma=0.0))
    m.update(Experience(2, 2, Kind.NORMAL, 5, 0, ticks=300))
    q, seed = m.q.copy(), m.lfsr
    m.restart_timer()
    assert m.timer == 0 and np.array_equal(m.q, q) and m.lfsr == seed
    m.update(Experience(1, 4, Kind.TARGET, 5, 0, ticks=20))
    assert float(Q_FMT.to_float(m.q[1, 4]) if model is LearnerBitTrue else m.q[1, 4]) \
        == pytest.approx(60 / 2.0, abs=Q_FMT.lsb)


def _exact_sarsa_lambda(q, e, x, alpha, gamma, lam, accumulate):
    """Sutton and Barto's SARSA(lambda) on full arrays, written independently."""
    delta = x[2] + gamma * q[x[3], x[4]] - q[x[0], x[1]]
    e = e.copy()
    e[x[0], x[1]] = e[x[0], x[1]] + 1 if accumulate else 1
    return q + alpha * delta * e, gamma * lam * e


@pytest.mark.parametrize("mode", list(TraceMode))
def test_trace_list_equals_exact_traces_when_long_enough(mode):
    cfg = LearnerConfig(n_states=6, n_actions=3, max_traces=18)
    p = LearnerParams(alpha=0.25, gamma=0.9, lam=0.8, algorithm=Algorithm.SARSA_LAMBDA,
                      trace_mode=mode)
    qp = p.quantised()
    m = LearnerFloat(cfg, p, traces="list")
    q, e = np.zeros((6, 3)), np.zeros((6, 3))
    rng = np.random.default_rng(3)
    for _ in range(300):
        s, a, sn, an = (int(v) for v in rng.integers(0, [6, 3, 6, 3]))
        r = float(rng.normal())
        m.update(Experience(s, a, Kind.GIVEN, sn, an, r=REWARD_FMT.to_int(r)))
        q, e = _exact_sarsa_lambda(q, e, (s, a, REWARD_FMT.to_float(REWARD_FMT.to_int(r)),
                                          sn, an), qp["alpha"], qp["gamma"], qp["lam"],
                                   mode == TraceMode.ACCUMULATING)
    # Only traces below half a trace LSB were dropped from the list.
    assert np.abs(m.q - q).max() < 1e-3


def test_watkins_cuts_traces_after_exploration():
    p = LearnerParams(alpha=0.5, gamma=0.9, lam=0.9, algorithm=Algorithm.WATKINS)
    m = LearnerBitTrue(CFG, p)
    m.q[9, 4] = Q_FMT.to_int(1.0)
    m.update(Experience(1, 1, Kind.NORMAL, 9, 4))     # greedy next action: traces stay
    assert len(m.trace_list) == 1
    m.update(Experience(9, 4, Kind.NORMAL, 9, 0))     # a' = 0 is not greedy: cut
    assert m.trace_list == []
    assert m.q[1, 1] > 0


def test_accumulating_traces_saturate_at_their_rail():
    p = LearnerParams(alpha=0.0, gamma=1.0, lam=1.0, algorithm=Algorithm.SARSA_LAMBDA,
                      trace_mode=TraceMode.ACCUMULATING)
    m = LearnerBitTrue(CFG, p)
    for _ in range(40):
        m.update(Experience(2, 2, Kind.NORMAL, 2, 2))
    assert m.trace_list[0][2] == TRACE_FMT.max_int


# --- saturation: rails, never wrap ----------------------------------------------------------

@pytest.mark.parametrize("alg", list(Algorithm))
@pytest.mark.parametrize("sign", [1, -1])
def test_q_saturates_at_the_rails(alg, sign):
    p = LearnerParams(alpha=1.0, gamma=1.0, lam=1.0, algorithm=alg,
                      trace_mode=TraceMode.ACCUMULATING)
    m = LearnerBitTrue(CFG, p)
    r = REWARD_FMT.max_int if sign > 0 else REWARD_FMT.min_int
    seen = []
    for _ in range(12):
        m.update(Experience(4, 1, Kind.GIVEN, 4, 1, r=r))
        seen.append(int(m.q[4, 1]))
    rail = Q_FMT.max_int if sign > 0 else Q_FMT.min_int
    assert seen[-1] == rail
    assert all(sign * b >= sign * a for a, b in zip(seen, seen[1:]))  # monotone, no wrap


# --- float vs bit-true --------------------------------------------------------------------

def _shared_state(rng, cfg, p, n_traces):
    q = rng.integers(-(1 << 20), 1 << 20, (cfg.n_states, cfg.n_actions))
    pairs = rng.choice(cfg.n_states * cfg.n_actions, n_traces, replace=False)
    top = 3.0 if p.trace_mode == TraceMode.ACCUMULATING else 1.0
    tl = [[int(k // cfg.n_actions), int(k % cfg.n_actions),
           int(rng.integers(1, TRACE_FMT.to_int(top)))] for k in pairs]
    b, f = LearnerBitTrue(cfg, p), LearnerFloat(cfg, p)
    b.q = q.astype(np.int64)
    f.q = Q_FMT.to_float(q)
    b.trace_list = [list(t) for t in tl]
    f.trace_list = [[s, a, TRACE_FMT.to_float(e)] for s, a, e in tl]
    return b, f


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(list(Algorithm)),
       st.sampled_from(list(TraceMode)), st.floats(0, 1), st.floats(0, 1), st.floats(0, 1),
       st.integers(0, 16), st.sampled_from(list(Kind)))
def test_one_update_within_the_step_bound(seed, alg, mode, alpha, gamma, lam, n_tr, kind):
    cfg = LearnerConfig(n_states=8, n_actions=9, max_traces=16, tick_hz=100)
    p = LearnerParams(alpha=alpha, gamma=gamma, lam=lam, algorithm=alg, trace_mode=mode)
    rng = np.random.default_rng(seed)
    b, f = _shared_state(rng, cfg, p, n_tr)
    ticks = int(rng.integers(50, 5000))
    b.timer = f.timer = ticks
    x = Experience(int(rng.integers(8)), int(rng.integers(9)), kind, int(rng.integers(8)),
                   int(rng.integers(9)), r=int(rng.integers(-(1 << 20), 1 << 20)),
                   terminal=bool(rng.integers(2)))
    e_max = max([1.0] + [TRACE_FMT.to_float(t[2]) + 1 for t in b.trace_list])
    bound = step_error_bound(p, e_max)
    b.update(x)
    f.update(x)
    assert np.abs(Q_FMT.to_float(b.q) - f.q).max() <= bound["q"]
    fe = {(s, a): e for s, a, e in f.trace_list}
    for s, a, e in b.trace_list:
        if (s, a) in fe:
            assert abs(TRACE_FMT.to_float(e) - fe[(s, a)]) <= bound["trace"]


@pytest.mark.parametrize("alg", [Algorithm.Q, Algorithm.SARSA])
@pytest.mark.parametrize("alpha,gamma,n_states", [(0.1, 0.9, 10), (0.5, 0.99, 10),
                                                  (1.0, 1.0, 10), (0.3, 0.95, 180)])
def test_run_within_the_run_bound(alg, alpha, gamma, n_states):
    """Random experiences; 180 states: the straight walk's cell and three heading bins
    (issue 19), over the paper's 60, hit by fewer experiences each."""
    cfg = LearnerConfig(n_states=n_states, n_actions=9, tick_hz=100)
    p = LearnerParams(alpha=alpha, gamma=gamma, algorithm=alg)
    b, f = LearnerBitTrue(cfg, p), LearnerFloat(cfg, p)
    rng = np.random.default_rng(int(alpha * 100 + gamma * 10))
    worst = 0.0
    n = 3000
    for k in range(n):
        u = rng.random()
        kind = Kind.TARGET if u < 0.05 else Kind.DANGER if u < 0.1 else Kind.NORMAL
        x = Experience(int(rng.integers(n_states)), int(rng.integers(9)), kind,
                       int(rng.integers(n_states)), int(rng.integers(9)),
                       ticks=int(rng.integers(50, 400)))
        b.update(x)
        f.update(x)
        diff = np.abs(Q_FMT.to_float(b.q) - f.q).max()
        assert diff <= run_error_bound(p, k + 1)
        worst = max(worst, diff)
    assert np.abs(f.q).max() < Q_FMT.max_value  # the bound needs both inside the rails
    assert worst > 0  # the two models really differ: the bound is not vacuous


def test_run_bound_refuses_trace_algorithms():
    with pytest.raises(ValueError, match="Q-learning and SARSA only"):
        run_error_bound(LearnerParams(algorithm=Algorithm.WATKINS), 10)


# --- bad input ----------------------------------------------------------------------------

@pytest.mark.parametrize("field,value,match", [
    ("s", 60, "s must be a state index in \\[0, 59\\]"),
    ("a", 9, "a must be an action index in \\[0, 8\\]"),
    ("s_next", -1, "s_next must be a state index"),
    ("a_next", 12, "a_next must be an action index"),
    ("r", REWARD_FMT.max_int + 1, "r must be an integer code"),
])
def test_models_refuse_bad_experiences(field, value, match):
    x = Experience(1, 1, Kind.GIVEN, 2, 2)._replace(**{field: value})
    for model in (LearnerBitTrue(CFG), LearnerFloat(CFG)):
        with pytest.raises(ValueError, match=match):
            model.update(x)


@pytest.mark.parametrize("name", ["alpha", "gamma", "lam", "epsilon"])
@pytest.mark.parametrize("value", [-0.01, 1.01, float("nan")])
def test_params_outside_unit_interval_refused(name, value):
    with pytest.raises(ValueError, match=f"{name} must be a number in \\[0, 1\\]"):
        LearnerParams(**{name: value})


@pytest.mark.parametrize("kwargs,match", [
    ({"n_states": 0}, "n_states must be in \\[1, 4096\\]"),
    ({"n_actions": 17}, "n_actions must be in \\[2, 16\\]"),
    ({"max_traces": 0}, "max_traces must be in"),
    ({"tick_hz": 0}, "tick_hz must be in"),
])
def test_config_sizes_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LearnerConfig(**kwargs)


def test_table_that_does_not_fit_refused():
    m = LearnerBitTrue(CFG)
    with pytest.raises(ValueError, match="shape \\(60, 9\\)"):
        m.load_table(np.zeros((60, 8)))
    with pytest.raises(ValueError, match="Q-table must be an integer code"):
        m.load_table(np.full((60, 9), Q_FMT.max_int + 1))
    with pytest.raises(ValueError, match="row must hold 9"):
        m.load_row(0, [0] * 10)
    with pytest.raises(ValueError, match="s must be a state index"):
        m.act(60)


# --- the grid field -------------------------------------------------------------------------

def test_grid_numbering_and_regions():
    assert GridField.classify(*START_CM) == (Kind.NORMAL, 24)   # the paper's state 25
    assert state_of_cell(1, 1) == 0 and state_of_cell(12, 5) == 59
    assert cell_of_state(24) == (0, 2)
    for s in range(60):
        dx, dy = cell_of_state(s)
        x, y = (dx + 1.5) * CELL_CM, (dy + 1.5) * CELL_CM
        assert GridField.classify(x, y) == (Kind.NORMAL, s)
    assert GridField.classify(221.0, 59.5)[0] == Kind.TARGET
    assert GridField.classify(230.0, 33.9)[0] == Kind.DANGER
    assert GridField.classify(230.0, 85.0)[0] == Kind.DANGER
    assert GridField.classify(100.0, 10.0)[0] == Kind.DANGER
    assert GridField.classify(10.0, 59.5)[0] == Kind.DANGER


def test_grid_drift_defeats_walking_straight_and_learning_helps():
    """Straight ahead never reaches the target; a learner soon does."""
    field = GridField()
    rng = np.random.default_rng(0)
    for _ in range(20):
        field.reset(rng)
        kind, _ = Kind.NORMAL, None
        while kind == Kind.NORMAL:
            kind, _ = field.step(0)
        assert kind == Kind.DANGER
    p = LearnerParams(alpha=0.2, gamma=0.95, lam=0.8, epsilon=0.1,
                      algorithm=Algorithm.WATKINS)
    _, eps = record_learning_run(LearnerBitTrue(LearnerConfig(tick_hz=2), p), field, 300)
    late = [e.outcome == Kind.TARGET for e in eps[200:]]
    assert np.mean(late) > 0.5


def test_grid_bad_parameters():
    with pytest.raises(ValueError, match="stride_cm must be in"):
        GridField(stride_cm=20.0)
    with pytest.raises(ValueError, match="not an inner cell"):
        state_of_cell(0, 3)
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        record_learning_run(LearnerBitTrue(CFG), GridField(), 0)
