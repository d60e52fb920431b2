"""The Gymnasium environment gaitcore/StraightWalk-v0."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gaitcore  # noqa: F401  (registers the id)
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.sim.humanoid.env import StraightWalkEnv
from gaitcore.sim.platform.field import DEFAULT_FIELD, FieldConfig, Region
from gaitcore.sim.platform.gantry import PlatformState


@pytest.fixture(scope="module")
def env():
    e = StraightWalkEnv()
    yield e
    e.close()


def _run(env, actions, seed):
    obs, info = env.reset(seed=seed)
    trace = [(int(obs), info["torso_xy"])]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        trace.append((int(obs), info["torso_xy"], r, term, trunc))
        if term or trunc:
            break
    return trace, info


def test_registered_with_the_paper_spaces():
    e = gym.make("gaitcore/StraightWalk-v0")
    try:
        assert e.observation_space == gym.spaces.Discrete(60)
        assert e.action_space == gym.spaces.Discrete(9)
    finally:
        e.close()
    assert ACTION_PHI == (-7, -4, -2, -1, 0, 1, 2, 4, 7)


def test_passes_gymnasium_check_env():
    e = gym.make("gaitcore/StraightWalk-v0", render_mode="rgb_array", render_size=(96, 128))
    try:
        check_env(e.unwrapped)
        frame = e.unwrapped.render()
        assert frame.shape == (96, 128, 3) and frame.dtype == np.uint8
    finally:
        e.close()


def test_reset_starts_in_state_25(env):
    obs, info = env.reset(seed=0)
    assert obs == DEFAULT_FIELD.start_state - 1 == 24
    assert info["state"] == 25 and info["region"] == "normal" and info["t"] == 0.0


def test_observation_is_the_state_of_the_sensor_reading(env):
    env.reset(seed=2)
    for _ in range(4):
        obs, r, term, trunc, info = env.step(4)
        s = DEFAULT_FIELD.state(*env.platform.reading)
        assert obs + 1 == s == info["state"]
        # The reading is the torso position up to sensor noise and a frame's motion.
        assert np.allclose(env.platform.reading, info["torso_xy"], atol=0.03)
        assert r == 0.0 and not term


def test_one_step_is_one_stride(env):
    env.reset(seed=1)
    t_first = env.step(4)[4]["t"]
    t_second = env.step(4)[4]["t"]
    # A gait cycle is two phases of T; the first step also walks the start mode (2 x T/2).
    T = env.gait.period
    assert t_second - t_first == pytest.approx(2 * T, abs=0.011)
    assert t_first == pytest.approx(2 * T + T, abs=0.011)


def test_actions_turn_the_robot_the_way_phi_says(env):
    yaw = {}
    for action in (0, 4, 8):                       # phi = -7, 0, +7
        env.reset(seed=5)
        for _ in range(6):
            info = env.step(action)[4]
        yaw[ACTION_PHI[action]] = info["torso_yaw"]
    # Turning left (phi > 0) raises the heading, turning right lowers it, by several degrees.
    assert yaw[7] - yaw[0] > np.radians(10)
    assert yaw[0] - yaw[-7] > np.radians(10)


def test_same_seed_same_episode():
    a, b = StraightWalkEnv(), StraightWalkEnv()
    try:
        actions = [4, 8, 0, 3, 5]
        assert _run(a, actions, seed=7)[0] == _run(b, actions, seed=7)[0]
        assert _run(a, actions, seed=8)[0] != _run(b, actions, seed=7)[0]
    finally:
        a.close()
        b.close()


def test_turning_left_hard_ends_in_danger_with_reward_minus_one(env):
    trace, info = _run(env, [8] * 40, seed=3)        # phi = +7 every stride
    obs, xy, r, term, trunc = trace[-1]
    assert term and not trunc and r == -1.0
    assert info["end_reason"] == "danger" and info["region"] == "danger"
    assert DEFAULT_FIELD.region(*env.platform.reading) == Region.DANGER
    assert 0 <= obs < 60
    # Turning left, it left the field on the +y side.
    assert xy[1] > DEFAULT_FIELD.start[1]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(4)


def test_reaching_the_target_pays_60_over_t():
    near = FieldConfig(target_line_x=0.51, target_y=(0.0, 1.19))
    e = StraightWalkEnv(field=near)
    try:
        trace, info = _run(e, [4] * 20, seed=0)
        obs, xy, r, term, trunc = trace[-1]
        assert term and info["end_reason"] == "target"
        assert xy[0] == pytest.approx(0.51, abs=0.05)
        assert r == pytest.approx(60.0 / info["t"])
        assert 2.0 < info["t"] < 10.0
        assert all(step[2] == 0.0 for step in trace[1:-1])
    finally:
        e.close()


def test_a_fall_ends_the_episode(env):
    env.reset(seed=4)
    robot_act = np.setdiff1d(np.arange(env.model.nu), env.handles.gantry_act)
    saved = env.model.actuator_gainprm[robot_act, 0].copy(), \
        env.model.actuator_biasprm[robot_act].copy()
    env.model.actuator_gainprm[robot_act, 0] = 0.0
    env.model.actuator_biasprm[robot_act] = 0.0
    try:
        obs, r, term, trunc, info = env.step(4)
    finally:
        env.model.actuator_gainprm[robot_act, 0], env.model.actuator_biasprm[robot_act] = saved
    assert term and info["end_reason"] == "fall" and info["fell"]
    assert r == env.fall_reward == 0.0
    assert env.platform.state is PlatformState.END


def test_truncated_after_max_strides():
    e = StraightWalkEnv(max_strides=2)
    try:
        e.reset(seed=0)
        assert e.step(4)[2:4] == (False, False)
        _, _, term, trunc, _ = e.step(4)
        assert (term, trunc) == (False, True)
    finally:
        e.close()


@pytest.mark.parametrize("kwargs, words", [
    (dict(reset_mode="teleport"), "reset_mode"),
    (dict(max_strides=0), "max_strides"),
    (dict(tracking="sonar"), "tracking mode"),
    (dict(render_mode="human"), "render_mode"),
    (dict(fall_reward=float("nan")), "fall_reward"),
])
def test_bad_arguments_are_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        StraightWalkEnv(**kwargs)


@pytest.mark.parametrize("action", [9, -1, 2.5, "0"])
def test_bad_action_is_refused(env, action):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


@pytest.mark.slow
def test_platform_reset_carries_the_robot_back():
    e = StraightWalkEnv(reset_mode="platform")
    try:
        _run(e, [8] * 40, seed=0)
        obs, info = e.reset(seed=1)
        assert obs == 24
        assert np.hypot(*(np.array(info["torso_xy"]) - DEFAULT_FIELD.start)) < 0.03
        kinds = [(ev.source, ev.target) for ev in e.platform.events]
        S = PlatformState
        assert kinds[-4:] == [(S.OPERATION, S.END), (S.END, S.RETURN), (S.RETURN, S.START),
                              (S.START, S.OPERATION)]
        trace, _ = _run(e, [4] * 3, seed=None)
        assert len(trace) == 4
    finally:
        e.close()
