"""Paper 003's distributed learner (golden/hexapod/learning.py), the leg motion, the static
stability and the leg level on the MuJoCo hexapod (sim/hexapod/legs.py)."""

import numpy as np
import pytest

from gaitcore.cosim.verify.learner import expected, param_ops, run_amaranth
from gaitcore.hdl.learner import ARCHS
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait, foot_offsets
from gaitcore.golden.hexapod.leg_motion import foot_offset
from gaitcore.golden.hexapod.learning import (
    ALL_GROUND, LEG_PARAMS, PENALTY, PROTRACTION, REST, RETRACTION, REWARD, LegLearners,
    LegMemory, RetractionLimits, configuration, leg_reward, leg_rewards, leg_seeds,
    next_memory)
from gaitcore.golden.hexapod.stability import (neutral_feet_xy, stable_configurations,
                                               support_margin)
from gaitcore.golden.learner import Q_FMT, Algorithm, LearnerConfig, LearnerParams, TraceMode
from gaitcore.sim.hexapod.legs import (TRIPOD_ACTIONS, LegEpisodeConfig, LegPlant,
                                       run_iterations, tripod_policy)

P, R = PROTRACTION, RETRACTION


# -- Table 10, case by case ------------------------------------------------------------

def test_a_protraction_without_fall_earns_ten():
    assert leg_reward(P, REST, fell=False, all_ground=False) == REWARD == 10.0
    assert leg_reward(P, LegMemory(R, 1), fell=False, all_ground=False) == 10.0


def test_a_fall_after_a_protraction_costs_one():
    assert leg_reward(P, LegMemory(R, 1), fell=True, all_ground=False) == PENALTY == -1.0


def test_a_retracting_leg_is_not_responsible_for_a_fall():
    assert leg_reward(R, LegMemory(P, 0), fell=True, all_ground=False) == 10.0


def test_a_protraction_repeated_twice_in_a_row_costs_one():
    assert leg_reward(P, LegMemory(P, 0), fell=False, all_ground=False) == -1.0


def test_a_retraction_too_long_costs_one():
    lim = RetractionLimits(1, 2)
    assert leg_reward(R, LegMemory(R, 1), fell=False, all_ground=False, limits=lim) == 10.0
    assert leg_reward(R, LegMemory(R, 2), fell=False, all_ground=False, limits=lim) == -1.0
    # the default: a stance of one iteration
    assert leg_reward(R, LegMemory(R, 1), fell=False, all_ground=False) == -1.0


def test_a_retraction_too_short_costs_its_protraction_one():
    lim = RetractionLimits(2, 3)
    assert leg_reward(P, LegMemory(R, 1), fell=False, all_ground=False, limits=lim) == -1.0
    assert leg_reward(P, LegMemory(R, 2), fell=False, all_ground=False, limits=lim) == 10.0


def test_a_retraction_past_its_minimum_earns_ten_and_before_it_nothing():
    lim = RetractionLimits(2, 3)
    assert leg_reward(R, LegMemory(P, 0), fell=False, all_ground=False, limits=lim) == 0.0
    assert leg_reward(R, LegMemory(R, 1), fell=False, all_ground=False, limits=lim) == 10.0


def test_all_legs_on_the_ground_costs_every_leg_one():
    assert leg_rewards((R,) * 6, [REST] * 6, fell=False) == (-1.0,) * 6
    assert leg_rewards((R,) * 5 + (P,), [REST] * 6, fell=False) == (10.0,) * 6


def test_a_penalty_wins_over_a_reward():
    # repeated and fell: still -1, once
    assert leg_reward(P, LegMemory(P, 0), fell=True, all_ground=False) == -1.0


def test_memory_counts_the_retraction():
    m = next_memory(R, REST)
    assert m == LegMemory(R, 1)
    assert next_memory(R, m) == LegMemory(R, 2)
    assert next_memory(P, m) == LegMemory(P, 0)


@pytest.mark.parametrize("call, match", [
    (lambda: leg_reward(2, REST, fell=False, all_ground=False), "action"),
    (lambda: leg_reward(P, LegMemory(R, -1), fell=False, all_ground=False), "retraction_run"),
    (lambda: RetractionLimits(0, 1), "min_iterations"),
    (lambda: RetractionLimits(3, 2), "max_iterations"),
    (lambda: configuration([True] * 5), "on_ground"),
    (lambda: leg_rewards((P,) * 5, [REST] * 6, fell=False), "actions"),
    (lambda: leg_seeds(-1), "seed"),
    (lambda: LegLearners(LearnerParams(), config=LearnerConfig(n_states=60, n_actions=2)),
     "n_states"),
    (lambda: LegEpisodeConfig(fall_tilt=0.0), "fall_tilt"),
    (lambda: LegEpisodeConfig(ctrl_dt=0.003), "ctrl_dt"),
    (lambda: LegEpisodeConfig(min_margin=1.0), "min_margin"),
])
def test_bad_input_is_refused_naming_it(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_configuration_word():
    assert configuration([True] * 6) == ALL_GROUND == 63
    assert configuration([bool(x) for x in TRIPOD_ACTIONS[0]]) == 0b010101
    assert configuration([False] * 6) == 0


def test_leg_seeds_are_distinct_nonzero_and_reproducible():
    s = leg_seeds(7)
    assert len(set(s)) == 6 and all(0 < x < 2 ** 32 for x in s)
    assert s == leg_seeds(7) != leg_seeds(8)


# -- traces and updates against a hand computation ----------------------------------------

HAND = LearnerParams(alpha=0.5, gamma=0.5, lam=0.5, epsilon=0.0,
                     trace_mode=TraceMode.ACCUMULATING)


def _hand_case(learners):
    """Three iterations, every leg the same: from 63, rewards -1, -1, +10.

    By hand (alpha = gamma = lambda = 1/2, accumulating traces, epsilon 0, ties to
    retraction): 1) a = R, a' = R (tie); delta = -1; e(63,R) = 1; Q(63,R) = -0.5;
    e(63,R) = 0.25.  2) a' = P (0 > -0.5); delta = -1 + 0.5 * 0 + 0.5 = -0.5;
    e(63,R) = 1.25; Q(63,R) = -0.5 - 0.3125 = -0.8125; e(63,R) = 0.3125.  3) s' = 42,
    a' = R (tie); delta = 10 - Q(63,P) = 10; e(63,P) = 1; Q(63,P) = 5;
    Q(63,R) = -0.8125 + 5 * 0.3125 = 0.75.  Watkins is the same here (every a' greedy, and
    max Q(s', .) = Q(s', a') at each step).
    """
    assert learners.begin(63) == (R,) * 6
    assert learners.observe([-1.0] * 6, 63, False) == (R,) * 6
    assert learners.observe([-1.0] * 6, 63, False) == (P,) * 6
    assert learners.observe([10.0] * 6, 42, False) == (R,) * 6
    return learners.q_float()


@pytest.mark.parametrize("algorithm", [Algorithm.SARSA_LAMBDA, Algorithm.WATKINS])
@pytest.mark.parametrize("bit_true, traces", [(True, "list"), (False, "list"),
                                              (False, "exact")])
def test_traces_and_updates_equal_the_hand_computation(algorithm, bit_true, traces):
    params = LearnerParams(**{**HAND.__dict__, "algorithm": algorithm})
    q = _hand_case(LegLearners(params, seed=1, bit_true=bit_true, traces=traces))
    want = np.zeros((64, 2))
    want[63, P], want[63, R] = 5.0, 0.75
    for j in range(6):
        np.testing.assert_array_equal(q[j], want)


def test_watkins_cuts_the_traces_after_an_exploratory_action_and_sarsa_does_not():
    """epsilon = 1: every action random; after each iteration a Watkins agent whose next
    action is not greedy holds no traces, a SARSA(lambda) agent always holds some."""
    cut_seen = 0
    for algorithm in (Algorithm.WATKINS, Algorithm.SARSA_LAMBDA):
        params = LearnerParams(alpha=0.5, gamma=0.9, lam=0.9, epsilon=1.0, algorithm=algorithm,
                               trace_mode=TraceMode.ACCUMULATING)
        ll = LegLearners(params, seed=3)
        ll.begin(63)
        rng = np.random.default_rng(0)
        for _ in range(50):
            s_next = int(rng.integers(0, 64))
            rows = [ag.q[s_next].copy() for ag in ll.agents]   # as the update reads them
            nxt = ll.observe(rng.choice([-1.0, 10.0], 6).tolist(), s_next, False)
            for ag, a, row in zip(ll.agents, nxt, rows):
                if algorithm == Algorithm.WATKINS and row[a] < row.max():
                    assert ag.trace_list == []
                    cut_seen += 1
                if algorithm == Algorithm.SARSA_LAMBDA:
                    assert ag.trace_list
    assert cut_seen > 10


def test_a_fall_is_terminal_no_bootstrap_and_no_traces():
    params = LearnerParams(alpha=0.5, gamma=0.5, lam=0.5, epsilon=0.0,
                           algorithm=Algorithm.SARSA_LAMBDA, trace_mode=TraceMode.ACCUMULATING)
    ll = LegLearners(params, seed=1)
    ll.begin(63)
    ll.observe([10.0] * 6, 63, False)        # Q(63,R) = 5, e = 0.25 (a' = R, the greedy)
    ll.observe([-1.0] * 6, 63, True)         # terminal: delta = -1 - 5, e(63,R) = 1.25
    q = ll.q_float()
    assert q[0, 63, R] == pytest.approx(5.0 + 0.5 * (-6.0) * 1.25)
    assert all(ag.trace_list == [] for ag in ll.agents)


# -- float against bit-true -------------------------------------------------------------

#: Our stated bound on max |Q_bittrue - Q_float| over the 3,000-iteration stream below,
#: in Q LSBs (measured: a few; docs/hexapod.md).
RUN_BOUND_LSB = 64


@pytest.mark.parametrize("algorithm", [Algorithm.WATKINS, Algorithm.SARSA_LAMBDA])
def test_float_and_bit_true_agree_within_the_bound_and_act_alike(algorithm):
    params = LearnerParams(**{**LEG_PARAMS.__dict__, "alpha": 0.05, "algorithm": algorithm})
    bt = LegLearners(params, seed=11, bit_true=True)
    fl = LegLearners(params, seed=11, bit_true=False, traces="list")
    assert bt.begin(63) == fl.begin(63)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(3000):
        r = rng.choice([-1.0, 0.0, 10.0], 6).tolist()
        s, fell = int(rng.integers(0, 64)), bool(rng.random() < 0.05)
        assert bt.observe(r, s, fell) == fl.observe(r, s, fell)
        worst = max(worst, float(np.abs(bt.q_float() - fl.q_float()).max()))
    assert 0 < worst <= RUN_BOUND_LSB * Q_FMT.lsb
    assert np.abs(bt.q_float()).max() > 10      # the values grew: the test compared something


# -- leg motion --------------------------------------------------------------------------

def test_alternating_legs_follow_the_tripod_gait_periodic_path():
    g = DEFAULT_GAIT
    half = g.stroke / 2
    dx0 = np.where(np.array(TRIPOD_ACTIONS[0]) == R, half, -half)   # T1 starts: 1,3,5 land
    for it in range(2):
        pro = np.array(TRIPOD_ACTIONS[it]) == P
        for u in np.linspace(0, 1, 11):
            dx, dz = foot_offset(g, pro, dx0, u)
            want = foot_offsets(g, (it + u) * g.transfer_time, from_rest=False)
            np.testing.assert_allclose(dx, want[:, 0], atol=1e-12)
            np.testing.assert_allclose(dz, want[:, 2], atol=1e-12)
        dx0, _ = foot_offset(g, pro, dx0, 1.0)


def test_stance_holds_at_the_rear_and_swing_ends_at_the_front():
    g = TripodGait()
    dx, dz = foot_offset(g, [False, True], [-g.stroke / 2, 0.0], 1.0)
    np.testing.assert_allclose(dx, [-g.stroke / 2, g.stroke / 2])
    _, dz = foot_offset(g, [True], [0.0], 0.5)
    assert dz[0] == pytest.approx(g.clearance)
    with pytest.raises(ValueError, match="dx0"):
        foot_offset(g, [True], [1.0], 0.5)
    with pytest.raises(ValueError, match="u must"):
        foot_offset(g, [True], [0.0], 1.5)


# -- static stability -------------------------------------------------------------------

def test_support_margin_by_hand():
    square = [(1, 1), (-1, 1), (-1, -1), (1, -1)]
    assert support_margin(square, (0, 0)) == pytest.approx(1.0)
    assert support_margin(square, (0.5, 0)) == pytest.approx(0.5)
    assert support_margin(square, (3, 1)) == pytest.approx(-2.0)
    assert support_margin([(0, 0), (2, 0)], (1, 1)) == pytest.approx(-1.0)
    assert support_margin([], (0, 0)) == -np.inf


def test_eighteen_of_64_configurations_are_stable_as_the_paper_counts():
    st = stable_configurations()
    assert len(st) == 18
    assert 0b010101 in st and 0b101010 in st and ALL_GROUND in st
    assert 0b111000 not in st      # the right side (legs 1-3) all lifted
    # alternating, each set of legs stands while the other swings: only the two tripods
    # have both halves stable, so the tripod is the agents' joint optimum (docs)
    assert [s for s in st if ALL_GROUND - s in st] == [0b010101, 0b101010]
    # the diagonal (legs 3, 4) passes through the centre: marginal, not stable
    feet = neutral_feet_xy()
    assert support_margin(feet[[2, 3]], (0, 0)) == pytest.approx(0.0, abs=1e-12)


# -- the leg level on MuJoCo -------------------------------------------------------------

@pytest.fixture(scope="module")
def plant():
    return LegPlant()


def test_mujoco_falls_are_exactly_the_unstable_configurations(plant):
    stable = set(stable_configurations())
    for s in range(64):
        acts = tuple(R if s >> j & 1 else P for j in range(6))
        plant.reset()
        it = plant.step(acts)
        assert it.fell == (s not in stable), s
        if it.fell:
            assert it.rewards == tuple(-1.0 if a == P else 10.0 for a in acts)
            assert it.state == ALL_GROUND and plant.memories == [REST] * 6


def test_the_tripod_reference_walks_without_fall_at_about_v_r(plant):
    plant.reset()
    rec = run_iterations(plant, 40, policy=tripod_policy)
    assert not rec.fell.any()
    assert rec.rewards.min() == rec.rewards.max() == 10.0
    speed = rec.poses[-1, 0] / (40 * DEFAULT_GAIT.transfer_time)
    assert 0.9 * DEFAULT_GAIT.speed < speed < 1.15 * DEFAULT_GAIT.speed


def test_closed_loop_bit_true_learning_is_deterministic(plant):
    runs = []
    for _ in range(2):
        plant.reset()
        ll = LegLearners(LEG_PARAMS, seed=4)
        rec = run_iterations(plant, 60, ll)
        runs.append((rec.actions, rec.poses, ll.tables))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    np.testing.assert_array_equal(runs[0][2], runs[1][2])


def test_the_legs_learn_to_walk_better_than_the_baselines(plant):
    """1,000 iterations of Watkins Q(lambda), bit-true, seed 0; then 40 greedy iterations
    against two measured baselines: the untrained learners (greedy on zeros: every leg
    stays down, -1 a leg) and legs choosing at random."""
    n_eval = 40
    plant.reset()
    untrained = run_iterations(plant, n_eval, LegLearners(LEG_PARAMS, seed=0), learn=False)
    rng = np.random.default_rng(0)
    plant.reset()
    rand = run_iterations(plant, n_eval, policy=lambda k, s: tuple(rng.integers(0, 2, 6)))
    plant.reset()
    ll = LegLearners(LEG_PARAMS, seed=0)
    train = run_iterations(plant, 1000, ll)
    plant.reset()
    learned = run_iterations(plant, n_eval, ll, learn=False)
    r_untrained, r_rand, r_learned = (x.rewards.mean() for x in (untrained, rand, learned))
    assert r_untrained == -1.0
    assert r_learned > r_rand + 3.0, (r_learned, r_rand)
    assert learned.fell.sum() < rand.fell.sum()
    assert learned.poses[-1, 0] > rand.poses[-1, 0] + 1.0      # it walks forward (m)
    first, last = train.rewards[:200].mean(), train.rewards[-200:].mean()
    assert last > first + 1.0, (first, last)


def test_without_the_support_test_lifting_all_six_legs_is_no_physical_fall():
    """Why the fall is the support polygon's: our robot sinks by the clearance but neither
    tips nor drops within an iteration with every leg in the air."""
    plant = LegPlant(config=LegEpisodeConfig(min_margin=-np.inf))
    it = plant.step((P,) * 6)
    assert not it.fell and it.ticks == plant.ticks_per_iteration
    assert LegPlant().step((P,) * 6).fell


@pytest.mark.parametrize("corner", [1, 3, 4, 6])
def test_the_middle_legs_trap_no_single_corner_leg_escapes_it(plant, corner):
    """The cycle some seeds learn (docs/hexapod.md): the middle legs swing from standing
    (state 45), then the four corners swing and the robot falls.  One corner leg retracting
    instead still falls and earns -1 for a retraction too long."""
    plant.reset()
    assert plant.step((R, P, R, R, P, R)).state == 0b101101 == 45
    acts = [P, R, P, P, R, P]
    acts[corner - 1] = R
    it = plant.step(acts)
    assert it.fell and it.rewards[corner - 1] == -1.0


class _Recorder:
    """One agent's calls, as the learner core's scenario operations."""

    def __init__(self, inner):
        self.inner, self.ops = inner, []

    def act(self, s):
        self.ops.append(("act", int(s)))
        return self.inner.act(s)

    def update(self, x):
        self.ops.append(("exp", x))
        self.inner.update(x)

    def restart_timer(self):
        self.ops.append(("restart",))
        self.inner.restart_timer()

    def __getattr__(self, name):
        return getattr(self.inner, name)


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("algorithm", [Algorithm.WATKINS, Algorithm.SARSA_LAMBDA])
def test_the_learner_core_computes_the_bit_true_agents_of_a_mujoco_run(plant, algorithm,
                                                                       arch):
    """Legs 1 and 2's calls in 120 iterations of closed-loop learning, replayed into the
    Amaranth learner core (hdl/learner, both architectures, 64 states, 2 actions): every
    action and the final table equal the bit-true agent's."""
    params = LearnerParams(**{**LEG_PARAMS.__dict__, "algorithm": algorithm})
    ll = LegLearners(params, seed=2)
    ll.agents = [_Recorder(ag) for ag in ll.agents]
    plant.reset()
    rec = run_iterations(plant, 120, ll)
    assert rec.fell.any() and (rec.rewards == 10.0).any()
    for j in (0, 1):
        ops = param_ops(params, seed=ll.seeds[j]) + ll.agents[j].ops
        answers, table, _ = expected(ll.config, ops)
        np.testing.assert_array_equal(table, ll.agents[j].q)
        out = run_amaranth(ll.config, ops, arch=arch)
        assert out.answers == answers
        np.testing.assert_array_equal(out.table, table)
