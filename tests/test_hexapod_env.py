"""The leg level's environments: PettingZoo ParallelEnv (six legs) and the Gymnasium view."""

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import gaitcore
from gaitcore.golden.hexapod.learning import ALL_GROUND, PROTRACTION, RETRACTION
from gaitcore.sim.hexapod.env import AGENTS, HexapodLegsEnv, HexapodLegsParallelEnv
from gaitcore.sim.hexapod.legs import TRIPOD_ACTIONS

P, R = PROTRACTION, RETRACTION


def test_parallel_api_test_passes():
    parallel_api_test(HexapodLegsParallelEnv(max_iterations=30), num_cycles=300)


def test_parallel_seed_test_passes():
    parallel_seed_test(lambda: HexapodLegsParallelEnv(max_iterations=20))


def test_gymnasium_env_checker_passes_without_warnings():
    env = gym.make(gaitcore.HEXAPOD_LEGS_ENV_ID, max_iterations=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_registered_on_import_and_in_module_id_form():
    assert gaitcore.HEXAPOD_LEGS_ENV_ID in gaitcore.ENV_IDS
    code = ("import gymnasium as gym; e = gym.make('gaitcore:gaitcore/HexapodLegs-v0', "
            "max_iterations=3); print(type(e.unwrapped).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "HexapodLegsEnv"


def test_six_agents_see_the_configuration_and_earn_table_10():
    env = HexapodLegsParallelEnv(max_iterations=4)
    obs, _ = env.reset(seed=0)
    assert env.agents == list(AGENTS) == [f"leg{j}" for j in range(1, 7)]
    assert set(obs.values()) == {ALL_GROUND}
    for k in range(4):
        acts = dict(zip(AGENTS, TRIPOD_ACTIONS[k % 2]))
        obs, rew, term, trunc, info = env.step(acts)
        want = sum(1 << j for j, a in enumerate(TRIPOD_ACTIONS[k % 2]) if a == R)
        assert set(obs.values()) == {want}
        assert set(rew.values()) == {10.0}
        assert not any(term.values())
        assert all(trunc.values()) == (k == 3)
    assert env.agents == []


def test_a_fall_terminates_every_agent_and_penalises_the_lifted_legs():
    env = HexapodLegsParallelEnv()
    env.reset()
    acts = dict(zip(AGENTS, (P, P, P, R, R, R)))      # the right side lifts
    obs, rew, term, trunc, info = env.step(acts)
    assert all(term.values()) and not any(trunc.values())
    assert [rew[a] for a in AGENTS] == [-1.0] * 3 + [10.0] * 3
    assert set(obs.values()) == {0b111000}
    assert info["leg1"]["fell"] and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step(acts)


def test_the_joint_view_sums_the_legs_rewards():
    env = HexapodLegsEnv(max_iterations=10)
    obs, _ = env.reset(seed=1)
    assert obs == ALL_GROUND
    obs, r, term, trunc, info = env.step(np.array(TRIPOD_ACTIONS[0]))
    assert r == 60.0 and info["leg_rewards"] == (10.0,) * 6 and not term
    obs, r, term, trunc, info = env.step(np.array([P] * 6))
    assert term and r == -6.0


@pytest.mark.parametrize("make, match", [
    (lambda: HexapodLegsEnv(max_iterations=0), "max_iterations"),
    (lambda: HexapodLegsParallelEnv(render_mode="human"), "render_mode"),
])
def test_bad_settings_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_bad_actions_are_refused():
    env = HexapodLegsEnv()
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([2, 0, 0, 0, 0, 0]))
    penv = HexapodLegsParallelEnv()
    penv.reset()
    with pytest.raises(ValueError, match="missing"):
        penv.step({"leg1": 0})
