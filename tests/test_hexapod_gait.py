"""The tripod gait (golden/hexapod/gait.py): Table 5's phases, the duty factor, eq. 1's swing
height, continuity, the walk from rest, and that every target is in reach of the legs."""

import math

import numpy as np
import pytest

from gaitcore.golden.hexapod.gait import (DEFAULT_GAIT, TRIPOD_TABLE, TripodGait, foot_offsets,
                                          in_stance, leg_phase, leg_targets)
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD as G
from gaitcore.golden.hexapod.ik import leg_ik
from gaitcore.sim.hexapod.joints import JOINT_RANGES


def _grid(gait, cycles=4, n=4000):
    # Sample times that avoid the phase boundaries themselves.
    return (np.arange(cycles * n) + 0.5) * gait.period / n


def test_table_5_phases():
    g = DEFAULT_GAIT
    t = _grid(g)
    st = in_stance(g, t)
    first_half = (t % g.period) < g.period / 2
    np.testing.assert_array_equal(st[first_half], np.broadcast_to(
        np.array(TRIPOD_TABLE[0], bool), st[first_half].shape))
    np.testing.assert_array_equal(st[~first_half], np.broadcast_to(
        np.array(TRIPOD_TABLE[1], bool), st[~first_half].shape))
    # Always exactly one tripod on the ground at beta = 1/2.
    assert np.all(st.sum(axis=1) == 3)


@pytest.mark.parametrize("beta", [0.5, 0.6, 0.75, 0.9])
def test_duty_factor(beta):
    g = TripodGait(duty=beta)
    st = in_stance(g, _grid(g))
    np.testing.assert_allclose(st.mean(axis=0), beta, atol=1e-3)
    # Each tripod is on the ground together; at least three feet always are.
    assert np.all(st[:, 0] == st[:, 2]) and np.all(st[:, 2] == st[:, 4])
    assert np.all(st[:, 1] == st[:, 3]) and np.all(st[:, 3] == st[:, 5])
    assert np.all(st.sum(axis=1) >= 3)


@pytest.mark.parametrize("gait", [DEFAULT_GAIT, TripodGait(clearance=0.08, duty=0.6)])
def test_swing_height_is_eq_1(gait):
    t = _grid(gait)
    off = foot_offsets(gait, t, from_rest=False)
    phi = leg_phase(gait, t)
    swing = phi >= gait.duty
    u = (phi - gait.duty) / (1 - gait.duty)
    # y(t) = F_C sin(pi t / t_T), t since lift-off.
    t_since = u * gait.transfer_time
    np.testing.assert_allclose(off[..., 2][swing],
                               gait.clearance * np.sin(np.pi * t_since / gait.transfer_time)[swing],
                               atol=1e-15)
    assert np.all(off[..., 2][~swing] == 0)
    assert off[..., 2].max() == pytest.approx(gait.clearance, rel=1e-6)
    # The peak is at mid-swing.
    k = np.argmax(off[:, 0, 2])
    assert u[k, 0] == pytest.approx(0.5, abs=1e-3)


def test_stance_moves_the_body_at_v_r():
    g = DEFAULT_GAIT
    assert g.speed == pytest.approx(0.4)                      # V_R = L_S / T, Table 11
    t = _grid(g)
    off = foot_offsets(g, t, from_rest=False)
    st = in_stance(g, t)
    v = np.gradient(off[..., 0], t, axis=0)
    inner = st & np.roll(st, 1, axis=0) & np.roll(st, -1, axis=0)
    np.testing.assert_allclose(v[inner], -g.speed, rtol=1e-9)


@pytest.mark.parametrize("gait", [DEFAULT_GAIT, TripodGait(duty=0.7, stride=0.15)])
def test_foot_position_and_horizontal_speed_are_continuous(gait):
    dt = 1e-5
    t = np.arange(0, 3 * gait.period, dt)
    off = foot_offsets(gait, t)
    step = np.abs(np.diff(off, axis=0))
    # No jump: the largest step is what the largest speed (< 2 L_S / t_T + V_R) allows.
    vmax = 2 * gait.stride / gait.transfer_time + gait.speed
    assert step.max() < vmax * dt * 1.01
    # Nor has the horizontal speed, after the start (bounded second difference: the cycloid's
    # acceleration, plus the start's fade of at most stroke/2 * (2 pi / T)^2 / 2).
    acc = np.abs(np.diff(off[..., 0], 2, axis=0)) / dt ** 2
    a_max = (gait.stride * 2 * math.pi / gait.transfer_time ** 2
             + gait.stroke / 2 * (2 * math.pi / gait.period) ** 2 / 2)
    assert acc.max() < a_max * 1.01


def test_the_swing_foot_lifts_and_lands_at_rest_over_the_ground():
    g = DEFAULT_GAIT
    eps = 1e-6
    for t0 in (g.support_time, g.period):        # lift-off and touch-down of legs 1, 3, 5
        off = foot_offsets(g, np.array([t0 - eps, t0 + eps]) + g.period, from_rest=False)
        v_ground = (off[1, 0, 0] - off[0, 0, 0]) / (2 * eps) + g.speed
        assert v_ground == pytest.approx(0.0, abs=1e-5)


def test_walk_from_rest():
    g = DEFAULT_GAIT
    assert np.all(foot_offsets(g, 0.0) == 0)
    t = np.linspace(g.period / 2, 3 * g.period, 777)
    np.testing.assert_allclose(foot_offsets(g, t), foot_offsets(g, t, from_rest=False),
                               atol=1e-15)
    # The first half-cycle is a half step: legs 1, 3, 5 end at the back of their stroke.
    half = foot_offsets(g, g.period / 2 - 1e-9)
    np.testing.assert_allclose(half[[0, 2, 4], 0], -g.stroke / 2, atol=1e-9)
    np.testing.assert_allclose(half[[1, 3, 5], 0], g.stroke / 2, atol=1e-9)
    with pytest.raises(ValueError, match="t must be >= 0"):
        foot_offsets(g, -0.1)


def test_periodic():
    g = DEFAULT_GAIT
    t = np.linspace(0, g.period, 501)
    np.testing.assert_allclose(foot_offsets(g, t + 3 * g.period, from_rest=False),
                               foot_offsets(g, t, from_rest=False), atol=1e-12)


@pytest.mark.parametrize("gait", [DEFAULT_GAIT, TripodGait(duty=0.6)])
def test_every_target_is_in_reach_and_in_the_joint_ranges(gait):
    t = np.arange(0, 3 * gait.period, 1e-3)
    q, unreachable = leg_ik(leg_targets(gait, t, G))
    assert not unreachable.any()
    for k, kind in enumerate(("coxa", "femur", "tibia")):
        lo, hi = JOINT_RANGES[kind]
        assert lo < q[..., k].min() and q[..., k].max() < hi, kind


def test_leg_targets_turn_forward_into_each_leg_frame():
    g = DEFAULT_GAIT
    t = 0.4
    off = foot_offsets(g, t)
    tg = leg_targets(g, t, G)
    for j, leg in enumerate(range(1, 7)):
        sign = 1.0 if leg <= 3 else -1.0
        np.testing.assert_allclose(tg[j], np.array(G.neutral_foot(leg))
                                   + [0.0, sign * off[j, 0], off[j, 2]], atol=1e-15)


@pytest.mark.parametrize("kw, name", [({"duty": 0.4}, "duty"), ({"period": 0.0}, "period"),
                                      ({"clearance": -0.1}, "clearance"),
                                      ({"stride": float("nan")}, "stride")])
def test_bad_gait_parameters_are_refused(kw, name):
    with pytest.raises(ValueError, match=f"TripodGait.{name} must be in"):
        TripodGait(**kw)
