"""Open-loop walking: the walker drives the robot with the float gait and IK."""

from __future__ import annotations

import argparse
import json
import math

import mujoco
import numpy as np
import pytest

from gaitcore.golden.gait import FloatGait
from gaitcore.golden.ik import legs_from_gait
from gaitcore.golden.shared.servo import angle_to_goal
from gaitcore.sim.humanoid.drift import straight_walk
from gaitcore.sim.humanoid.instances import default_instance, perfect_instance
from gaitcore.sim.humanoid.joints import JOINTS, LEG_JOINTS
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, WalkerConfig, robot_alone, walk
from gaitcore.sim.platform.field import DEFAULT_FIELD


@pytest.fixture(scope="module")
def perfect_md():
    return robot_alone(perfect_instance())


@pytest.fixture(scope="module")
def default_md():
    return robot_alone(default_instance())


def test_perfect_robot_walks_forward_a_few_strides(perfect_md):
    r = walk(perfect_instance(), WALK_GAIT, [0.0] * 5, model_data=perfect_md)
    assert not r.fell and r.strides == 5
    # Five gait cycles plus the half steps of the start and end modes: at most 6 S^G on
    # the feet; slip costs some of it.
    advance = r.stride_xy[-1, 0] - r.stride_xy[0, 0]
    assert 3.5 * WALK_GAIT.stride < advance < 6 * WALK_GAIT.stride
    assert np.all(np.diff(r.stride_xy[:, 0]) > 0)            # every stride goes forward
    drift = r.smoothed_xy(2 * WALK_GAIT.ticks_gait)[:, 1] - r.torso[0, 1]
    assert np.abs(drift).max() < 0.02
    assert np.ptp(r.torso[:, 1]) > 0.02        # the sway is there, but averages out
    assert abs(r.yaw[-1]) < 0.05


def test_same_seed_same_trajectory_other_seed_other(default_md):
    inst = default_instance()
    a = walk(inst, WALK_GAIT, [0.0, 2.0], seed=4, model_data=default_md)
    b = walk(inst, WALK_GAIT, [0.0, 2.0], seed=4, model_data=default_md)
    c = walk(inst, WALK_GAIT, [0.0, 2.0], seed=5, model_data=default_md)
    np.testing.assert_array_equal(a.torso, b.torso)
    np.testing.assert_array_equal(a.yaw, b.yaw)
    assert not np.array_equal(a.torso, c.torso)
    # A fresh model gives the same walk as a reused one.
    d = walk(inst, WALK_GAIT, [0.0, 2.0], seed=4)
    np.testing.assert_array_equal(a.torso, d.torso)


def test_walker_sends_what_the_gait_and_ik_ask(perfect_md):
    """Tick by tick, the goals are the IK's goals for the gait sample of that tick."""
    model, data = perfect_md
    w = Walker(model, data, perfect_instance(), WALK_GAIT)
    w.reset()
    ref = FloatGait(WALK_GAIT)
    left = [JOINTS.index(j) for j in LEG_JOINTS[:6]]
    right = [JOINTS.index(j) for j in LEG_JOINTS[6:]]
    for k in range(2 * WALK_GAIT.ticks_half + 2 * WALK_GAIT.ticks_gait + 3):
        phi = 4.0 if k > 30 else 0.0
        ref.set_phi(phi)
        w.tick(phi)
        s = ref.tick()
        assert w.sample == s
        angles, _ = legs_from_gait(s.waist, s.left[:3], s.right[:3], s.left[3], s.right[3])
        np.testing.assert_array_equal(w.goals[left], angle_to_goal(angles[0], "L"))
        np.testing.assert_array_equal(w.goals[right], angle_to_goal(angles[1], "R"))
        np.testing.assert_array_equal(
            np.delete(w.goals, left + right), np.delete(w.home_goals, left + right))


def test_stride_api_and_turning(perfect_md):
    """stride(phi) walks whole gait cycles; +phi turns left, -phi right."""
    model, data = perfect_md
    yaw = {}
    for phi in (-7.0, 7.0):
        w = Walker(model, data, perfect_instance(), WALK_GAIT)
        w.reset()
        for _ in range(4):
            w.stride(phi)
        assert w.strides_done == 4 and not w.fallen()
        assert w.ticks == 2 * WALK_GAIT.ticks_half + 4 * 2 * WALK_GAIT.ticks_gait
        yaw[phi] = w.torso_yaw()
    assert yaw[7.0] > math.radians(8) and yaw[-7.0] < -math.radians(8)


def test_fall_detection(perfect_md):
    model, data = perfect_md
    w = Walker(model, data, perfect_instance(), WALK_GAIT)
    w.reset()
    assert not w.fallen()
    w.view.set_pose(data, dict(zip(JOINTS, w.servos.ctrl(w.home_goals))), yaw=0.0, z=0.1)
    mujoco.mj_forward(model, data)
    assert w.fallen()


def test_config_errors(perfect_md):
    model, data = perfect_md
    with pytest.raises(ValueError, match=r"sim_dt .* must equal the model's timestep"):
        Walker(model, data, perfect_instance(), WALK_GAIT, WalkerConfig(sim_dt=0.001))
    with pytest.raises(ValueError, match=r"ctrl_dt .* must equal the gait's control tick"):
        Walker(model, data, perfect_instance(), WALK_GAIT.replace(tick_rate=50.0))
    with pytest.raises(ValueError, match="whole multiple"):
        WalkerConfig(ctrl_dt=0.01, sim_dt=0.003)
    with pytest.raises(ValueError, match=r"goal_noise_ticks must be an integer in \[0, 20\]"):
        WalkerConfig(goal_noise_ticks=-1)
    with pytest.raises(ValueError, match="seed must be None or an integer >= 0"):
        Walker(model, data, perfect_instance(), WALK_GAIT, seed=-3)
    assert WalkerConfig().n_substeps == 5


@pytest.mark.slow
def test_default_robot_drifts_but_walks_in_20_seeded_runs(default_md):
    """Issue 6 item 3: > 17 cm sideways before the target line, yet >= 150 cm without a
    fall, in >= 95 % of 20 seeded runs."""
    inst = default_instance()
    runs = [straight_walk(inst, seed=s, model_data=default_md) for s in range(20)]
    walked = [not r.fell and r.distance >= 1.5 for r in runs]
    drifted = [r.max_lateral > DEFAULT_FIELD.cell for r in runs]
    assert np.mean(walked) >= 0.95
    assert np.mean(drifted) >= 0.95


@pytest.mark.slow
@pytest.mark.parametrize("seed", [None, 0, 1, 2])
def test_perfect_robot_walks_straight(perfect_md, seed):
    """Within 5 cm of the straight line over 150 cm."""
    r = straight_walk(perfect_instance(), seed=seed, model_data=perfect_md)
    assert not r.fell and r.distance >= 1.5
    xy = r.result.smoothed_xy(2 * WALK_GAIT.ticks_gait)
    path = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    first = xy[path <= 1.5]
    assert np.abs(first[:, 1] - DEFAULT_FIELD.start[1]).max() < 0.05


def test_walk_command_writes_figures_and_refuses_bad_input(tmp_path, capsys):
    from gaitcore.cli import main

    out = tmp_path / "walk"
    assert main(["drift", "--out", str(out), "--robot", "perfect", "--runs", "1",
                 "--max-strides", "3"]) == 0
    data = json.loads((out / "walk.json").read_text())
    run = data["runs"][0]
    assert run["robot"] == "perfect" and run["strides"] == 3 and not run["fell"]
    assert 0.1 < run["distance_m"] < 0.35
    assert (out / "drift.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "walk.csv").read_text().splitlines()[0].startswith("robot,seed,fell")
    assert main(["drift", "--out", str(out), "--runs", "0"]) == 2
    assert "--runs must be an integer in 1..200" in capsys.readouterr().err
    assert main(["drift", "--out", str(out), "--robot", "no_such"]) == 2


def test_sim_bench_reports_its_figures():
    from gaitcore.cosim.bench import sim as bench_sim

    figures = bench_sim.run(argparse.Namespace(quick=True, strides=25, robot="perfect"))
    assert figures["strides"] == 4 and not figures["fell"]
    assert figures["platform_state_at_end"] == "operation"
    assert figures["sim_seconds"] == pytest.approx(
        4 * 2 * WALK_GAIT.ticks_gait * 0.01 + 2 * WALK_GAIT.ticks_half * 0.01)
    for key in ("realtime_factor", "realtime_factor_wall", "robot_alone_realtime_factor"):
        assert figures[key] > 0


def test_finish_brings_the_feet_together(perfect_md):
    model, data = perfect_md
    w = Walker(model, data, perfect_instance(), WALK_GAIT)
    w.reset()
    w.stride(0.0)
    w.stride(0.0)
    w.finish()
    assert w.done and not w.fallen()
    left = data.site_xpos[model.site("left_sole").id]
    right = data.site_xpos[model.site("right_sole").id]
    assert abs(left[0] - right[0]) < 0.02            # side by side again
    assert max(abs(left[2]), abs(right[2])) < 0.005   # both on the floor
