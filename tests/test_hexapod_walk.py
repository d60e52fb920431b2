"""The open-loop tripod walk (sim/hexapod/walker.py): the float gait and IK walk the hexapod
forward, straight, at the speed the gait's kinematics give; the path metrics."""

import math

import numpy as np
import pytest

from gaitcore.golden.hexapod.gait import DEFAULT_GAIT
from gaitcore.sim.hexapod.instances import load_instance
from gaitcore.sim.hexapod.walker import HexapodWalkConfig, walk
from gaitcore.sim.path import path_metrics
from gaitcore.sim.servo import ServoModel

V_R = DEFAULT_GAIT.speed


@pytest.fixture(scope="module")
def nominal():
    return walk(config=HexapodWalkConfig(duration=10.0))


def test_nominal_walk_goes_forward_straight_at_about_v_r(nominal):
    w = nominal
    assert not w.fell
    m = w.metrics
    assert m.duration == pytest.approx(9.5)
    # Feet that do not slip carry the body at V_R (test below); our servos' lag and sag add
    # a few per cent (measured 0.427 m/s, docs/hexapod.md), slip would take some away.
    assert 0.9 * V_R < m.forward_speed < 1.1 * V_R
    assert abs(m.lateral) < 0.03                         # m over 3.8 m
    assert abs(m.heading_change) < 0.02                  # rad
    assert w.torso[:, 2].min() > 0.15                    # walks, does not crawl
    # The centre of gravity rides with the body: legs move symmetrically about it.
    assert np.abs(w.cog[:, :2] - w.torso[:, :2]).max() < 0.02


def test_stiff_servos_walk_at_the_kinematic_speed():
    # With servos that track their goals closely (4 x the gain and torque, as damped) the
    # body moves as the stance feet's kinematics say: stroke beta L_S per support time,
    # V_R = L_S / T.  Our servos' lag lets each foot push on into the early swing, where the
    # body-frame cycloid still runs backward: the stroke grows and so does the speed.
    stiff = ServoModel("stiff", stall_torque=16.0, no_load_speed_rpm=150.0, kp=120.0,
                       armature=0.002, frictionloss=0.02)
    w = walk(config=HexapodWalkConfig(duration=5.0), servo=stiff)
    assert not w.fell
    assert w.metrics.forward_speed == pytest.approx(V_R, rel=0.03)


def test_mechanism_error_makes_the_walk_drift(nominal):
    w = walk(load_instance("default"), config=HexapodWalkConfig(duration=10.0))
    assert not w.fell
    assert 0.9 * V_R < w.metrics.forward_speed < 1.1 * V_R
    # The worn robot turns and drifts well beyond the nominal one: something to learn.
    assert abs(w.metrics.lateral) > 3 * abs(nominal.metrics.lateral) + 0.05
    assert abs(w.metrics.heading_change) > 0.03


def test_same_robot_same_walk():
    a = walk(load_instance("default"), config=HexapodWalkConfig(duration=1.0))
    b = walk(load_instance("default"), config=HexapodWalkConfig(duration=1.0))
    np.testing.assert_array_equal(a.torso, b.torso)
    np.testing.assert_array_equal(a.cog, b.cog)
    np.testing.assert_array_equal(a.feet, b.feet)


def test_walk_refuses_bad_settings():
    with pytest.raises(ValueError, match="at least two gait cycles"):
        walk(config=HexapodWalkConfig(duration=0.5))
    with pytest.raises(ValueError, match="ctrl_dt"):
        HexapodWalkConfig(ctrl_dt=0.003)


def test_path_metrics_in_the_start_frame():
    t = np.linspace(0, 4, 41)
    heading = 0.6
    fwd, lat = 0.3 * t, 0.02 * t ** 2
    c, s = math.cos(heading), math.sin(heading)
    xy = np.stack([1.0 + c * fwd - s * lat, -2.0 + s * fwd + c * lat], axis=-1)
    yaw = heading + 0.01 * t
    m = path_metrics(t, xy, yaw)
    assert m.forward == pytest.approx(1.2) and m.lateral == pytest.approx(0.32)
    assert m.heading_change == pytest.approx(0.04) and m.forward_speed == pytest.approx(0.3)
    # The heading is unwrapped across +-pi.
    m = path_metrics([0, 1, 2], [[0, 0], [1, 0], [2, 0]], [3.1, -3.1, -3.0])
    assert m.heading_change == pytest.approx(2 * math.pi - 6.1)
    with pytest.raises(ValueError, match="t must increase"):
        path_metrics([0, 0], [[0, 0], [1, 0]], [0, 0])
