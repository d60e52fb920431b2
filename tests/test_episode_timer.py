"""The episode timer restarts when an episode begins (issue 7): an episode that ends by
timeout (the bridge simply stops it and begins the next) must not carry its ticks into the
next episode's 60/t.  On the bit-true controller and on the top-level core."""

import numpy as np
import pytest

from gaitcore.cosim.loop.hardware import run_in_amaranth
from gaitcore.golden.controller import BitTrueController, ControllerConfig, FloatController
from gaitcore.golden.fixedpoint import round_shift
from gaitcore.golden.learner import PARAM_FMT, Algorithm, Kind, LearnerParams
from gaitcore.golden.learner_bittrue import target_reward_code
from gaitcore.sim.humanoid.walker import WALK_GAIT

#: Greedy (epsilon 0) Q-learning on an all-zero table: the r = 0 updates change nothing and
#: every decision is the tie-order action, so the only nonzero entry the episodes leave is
#: the target's reward, and the actions do not depend on what came before.
CFG = ControllerConfig(gait=WALK_GAIT, learner=LearnerParams(
    alpha=0.5, gamma=0.9, epsilon=0.0, algorithm=Algorithm.Q))
#: Ticks of the timed-out episode (one decision) and of the one that reaches the target
#: (its last tick is the target).
TIMEOUT_TICKS = 4 * WALK_GAIT.ticks_half + 10
TARGET_TICKS = 2 * WALK_GAIT.ticks_half + 6


def episodes(seed, timeout_first):
    """States of the episodes to play: ``[(states, events), ...]``."""
    rng = np.random.default_rng(seed)
    timeout_states = rng.integers(0, 60, TIMEOUT_TICKS)
    states = rng.integers(0, 60, TARGET_TICKS)
    out = []
    if timeout_first:
        out.append((timeout_states, np.zeros(TIMEOUT_TICKS, dtype=int)))
    events = np.zeros(TARGET_TICKS, dtype=int)
    events[-1] = Kind.TARGET
    out.append((states, events))
    return out


def play_model(model, eps):
    outs = []
    for k, (states, events) in enumerate(eps):
        if k:
            model.begin_episode()
        outs += [model.tick(int(s), Kind(int(e))) for s, e in zip(states, events)]
    return outs


def target_entry(q):
    nz = np.argwhere(q != 0)
    assert len(nz) == 1, f"expected one nonzero entry, got {nz.tolist()}"
    return int(q[tuple(nz[0])])


def expected_entry():
    """Q(s, a) after the target: rs(alpha * 60/t) with t the second episode's ticks only."""
    alpha = PARAM_FMT.to_int(CFG.learner.alpha)
    return round_shift(alpha * target_reward_code(TARGET_TICKS, CFG.learner_config),
                       PARAM_FMT.frac_bits)


@pytest.mark.parametrize("model_cls", [BitTrueController, FloatController])
def test_model_timeout_then_target_equals_fresh_target(model_cls):
    after_timeout = model_cls(CFG)
    play_model(after_timeout, episodes(1, timeout_first=True))
    fresh = model_cls(CFG)
    play_model(fresh, episodes(1, timeout_first=False))
    np.testing.assert_array_equal(after_timeout.q_table, fresh.q_table)
    if model_cls is BitTrueController:
        assert target_entry(after_timeout.q_table) == expected_entry()
        # Carried over, the timer would have given a visibly smaller reward.
        assert target_reward_code(TIMEOUT_TICKS + TARGET_TICKS, CFG.learner_config) \
            < target_reward_code(TARGET_TICKS, CFG.learner_config)
    else:
        want = CFG.learner.alpha * 60.0 * CFG.learner_config.tick_hz / TARGET_TICKS
        assert np.isclose(after_timeout.q_table[after_timeout.q_table != 0], want).all()


def test_core_timeout_then_target_equals_model():
    eps = episodes(2, timeout_first=True)
    model = BitTrueController(CFG)
    want = play_model(model, eps)

    async def body(port):
        outs = []
        for states, events in eps:
            await port.begin_episode()
            outs += [await port.tick(int(s), Kind(int(e))) for s, e in zip(states, events)]
        return outs, await port.dump_table()

    got, q = run_in_amaranth(CFG, body)
    assert len(got) == len(want)
    # `start` restarts the learner's timer, the controller's episode state and the
    # oscillator's walk (from the rest pose, mid-walk too): every tick of both episodes
    # equals the model's.
    for k, (g, w) in enumerate(zip(got, want)):
        assert g[1:] == w[1:], k
        assert np.array_equal(g.goals, w.goals), k
    assert sum(w.decided for w in want) == 2    # one per episode
    np.testing.assert_array_equal(q, model.q_table)
    assert target_entry(q) == expected_entry()
