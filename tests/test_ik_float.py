"""IK float golden model against forward kinematics, the triangle geometry and the servo map."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.golden.ik import (GAIT_WORKSPACE, MIN_LZ, ankle_to_leg, foot_rotation,
                                forward_kinematics, leg_ik, legs_from_gait)
from gaitcore.golden.shared.geometry import DEFAULT_LEG, JOINTS, LegGeometry
from gaitcore.golden.shared.servo import DEFAULT_SERVO_MAP, ServoMap, angle_to_goal, goal_to_angle

TOL_M = 1e-4   # the round-trip bound, 0.1 mm


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


def workspace_grid(n=9):
    axes = [np.linspace(*GAIT_WORKSPACE[k], n) for k in ("Lx", "Ly", "Lz", "yaw")]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)
    return g[:, :3], g[:, 3]


def test_gait_workspace_is_reachable_and_round_trips():
    L, yaw = workspace_grid()
    angles, unreachable = leg_ik(L, yaw)
    assert not unreachable.any()
    assert np.abs(forward_kinematics(angles) - L).max() < TOL_M
    # The foot stays flat and turned by the hip yaw.
    assert np.abs(foot_rotation(angles) - _rz(yaw)).max() < 1e-9


def test_round_trip_random_points_of_full_reach():
    rng = np.random.default_rng(11)
    n = 50_000
    # Directions in the lower half-space, distances up to the full reach.
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 0.3
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    L = v * rng.uniform(0.02, DEFAULT_LEG.reach, (n, 1))
    yaw = rng.uniform(-math.pi, math.pi, n)
    angles, unreachable = leg_ik(L, yaw)
    # Lz below MIN_LZ is saturated (tests/test_ik_words.py); every other point is solved.
    solved = L[:, 2] >= MIN_LZ
    assert solved.mean() > 0.9
    assert np.array_equal(unreachable, ~solved)
    assert np.abs(forward_kinematics(angles[solved]) - L[solved]).max() < TOL_M


@settings(max_examples=300, deadline=None)
@given(lx=st.floats(-0.1, 0.1), ly=st.floats(-0.1, 0.1), lz=st.floats(0.05, 0.22),
       yaw=st.floats(-1.0, 1.0), thigh=st.floats(0.05, 0.2), calf=st.floats(0.05, 0.2))
def test_round_trip_property(lx, ly, lz, yaw, thigh, calf):
    geom = LegGeometry(thigh=thigh, calf=calf)
    L = np.array([lx, ly, lz])
    angles, unreachable = leg_ik(L, yaw, geom)
    r = np.linalg.norm(L)
    margin = 1e-9
    if geom.min_reach + margin < r < geom.reach - margin:
        assert not unreachable
        assert np.abs(forward_kinematics(angles, geom) - L).max() < TOL_M
    elif not (geom.min_reach - margin < r < geom.reach + margin):
        assert unreachable
        # Saturated along the target's direction onto the reach limit.
        limit = geom.reach if r > geom.reach else geom.min_reach
        want = L / r * limit
        assert np.abs(forward_kinematics(angles, geom) - want).max() < TOL_M


def test_pitch_matches_triangle_geometry():
    """Eq. 1-3 against the law of cosines, written independently of them."""
    L, yaw = workspace_grid(7)
    angles, _ = leg_ik(L, yaw)
    c, s = np.cos(yaw), np.sin(yaw)
    lx = c * L[:, 0] + s * L[:, 1]
    ly = -s * L[:, 0] + c * L[:, 1]
    lz = np.hypot(ly, L[:, 2])
    r = np.hypot(lx, lz)
    lt, lc = DEFAULT_LEG.thigh, DEFAULT_LEG.calf
    alpha = np.arccos((r**2 + lt**2 - lc**2) / (2 * lt * r))   # at the hip
    beta = np.arccos((r**2 + lc**2 - lt**2) / (2 * lc * r))    # at the ankle
    gamma = np.arctan2(lx, lz)
    want = np.stack([yaw, np.arctan2(ly, L[:, 2]), alpha + gamma, alpha + beta,
                     beta - gamma, np.arctan2(ly, L[:, 2])], -1)
    assert np.abs(angles - want).max() < 1e-9


def test_zero_pose_and_signs():
    reach = DEFAULT_LEG.reach
    angles, unreachable = leg_ik([0.0, 0.0, reach])
    assert not unreachable and np.abs(angles).max() < 1e-6
    idx = {j: k for k, j in enumerate(JOINTS)}
    # Foot forward: thigh swings forward, knee bends, ankle pitch keeps the foot flat.
    a, _ = leg_ik([0.05, 0.0, 0.18])
    assert a[idx["hip_pitch"]] > 0 and a[idx["knee"]] > 0
    # Foot to the left of the hip: positive hip roll, ankle roll equal to it (eq. 8).
    a, _ = leg_ik([0.0, 0.03, 0.18])
    assert a[idx["hip_roll"]] > 0 and a[idx["ankle_roll"]] == a[idx["hip_roll"]]
    # Crouching straight down: knee bends, ankle pitch equals hip pitch.
    a, _ = leg_ik([0.0, 0.0, 0.15])
    assert a[idx["knee"]] > 0
    assert a[idx["ankle_pitch"]] == pytest.approx(a[idx["hip_pitch"]])


def test_beyond_reach_saturates_and_flags():
    L = np.array([[0.0, 0.0, 0.3], [0.1, 0.05, 0.25], [0.0, 0.0, 0.2201]])
    angles, unreachable = leg_ik(L)
    assert unreachable.all()
    want = L / np.linalg.norm(L, axis=1, keepdims=True) * DEFAULT_LEG.reach
    assert np.abs(forward_kinematics(angles) - want).max() < 1e-9
    assert np.abs(angles[:, 3]).max() < 1e-6       # knee straight at the limit


def test_paper_roll_is_exact_without_lateral_offset_and_departs_with_it():
    L = np.array([[0.03, 0.0, 0.18], [0.03, 0.03, 0.18]])
    exact, _ = leg_ik(L)
    paper, _ = leg_ik(L, roll="paper")
    assert np.abs(paper[0] - exact[0]).max() < 1e-12
    err = np.abs(forward_kinematics(paper) - L).max(axis=1)
    assert err[1] > 1e-3           # millimetres off: Lz is not the in-plane leg length
    assert paper[1, 1] > exact[1, 1]   # asin(u) > atan(u)


def test_paper_roll_flags_asin_beyond_one():
    _, unreachable = leg_ik([0.0, 0.1, 0.09], roll="paper")
    assert unreachable


def test_ankle_to_leg_starting_points():
    dz = 0.19
    half = DEFAULT_LEG.hip_spacing / 2
    for side, dy in (("L", half), ("R", -half)):
        L = ankle_to_leg([0.0, 0.0, 0.0], [0.0, dy, -dz], side)
        assert np.allclose(L, [0.0, 0.0, dz])
    # Waist swaying left puts both ankles to the right of their hips.
    L = ankle_to_leg([0.01, 0.02, 0.0], [0.0, half, -dz], "L")
    assert np.allclose(L, [-0.01, -0.02, dz])
    angles, unreachable = legs_from_gait([0, 0, 0], [0, half, -dz], [0, -half, -dz])
    assert angles.shape == (2, 6) and unreachable.shape == (2,)
    assert np.allclose(angles[0], angles[1])


def test_goal_mapping():
    zero = np.zeros(6)
    assert (angle_to_goal(zero, "L") == 2048).all()
    quarter = np.full(6, math.pi / 2)
    assert (angle_to_goal(quarter, "L") == 3072).all()
    assert list(angle_to_goal(quarter, "R")) == [1024, 1024, 3072, 3072, 3072, 1024]
    # Round half up at exactly half a tick, then clipping at the rails.
    half_tick = math.pi / 4096
    assert (angle_to_goal(np.full(6, half_tick), "L") == 2049).all()
    assert (angle_to_goal(np.full(6, -half_tick), "L") == 2048).all()
    assert (angle_to_goal(np.full(6, 4.0), "L") == 4095).all()
    assert (angle_to_goal(np.full(6, -4.0), "L") == 0).all()
    rng = np.random.default_rng(3)
    a = rng.uniform(-3.0, 3.0, (1000, 6))
    for side in ("L", "R"):
        back = goal_to_angle(angle_to_goal(a, side), side)
        assert np.abs(back - a).max() <= math.pi / 4096 + 1e-12


def test_goal_mapping_mirrors():
    """A motion and its mirror image command the same goal positions on the two legs."""
    L = np.array([0.02, 0.015, 0.18])
    mirror = L * [1, -1, 1]
    left, _ = leg_ik(L, 0.1)
    right, _ = leg_ik(mirror, -0.1)
    assert (angle_to_goal(left, "L") == angle_to_goal(right, "R")).all()


def test_servo_map_offsets():
    m = ServoMap(signs=DEFAULT_SERVO_MAP.signs,
                 offsets={"L": (0, 0, 5, 0, 0, 0), "R": (0,) * 6})
    assert angle_to_goal(np.zeros(6), "L", m)[2] == 2053
    assert goal_to_angle(np.full(6, 2053), "L", m)[2] == 0.0


@pytest.mark.parametrize("kwargs, message", [
    (dict(L=[math.nan, 0.0, 0.1]), "L must be finite"),
    (dict(L=[0.0, math.inf, 0.1]), "L must be finite"),
    (dict(L=[0.0, 0.0, 0.1], yaw=math.nan), "yaw must be finite"),
    (dict(L=[0.0, 0.1]), r"shape \(\.\.\., 3\)"),
    (dict(L=[0.0, 0.0, 0.1], roll="asin"), "roll must be one of"),
    (dict(L=[0.0, 0.0, 0.1], geom=0.11), "geom must be a LegGeometry"),
])
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        leg_ik(**kwargs)


def test_bad_geometry_and_side():
    with pytest.raises(ValueError, match="thigh must be a finite length > 0"):
        LegGeometry(thigh=0.0)
    with pytest.raises(ValueError, match="calf must be a finite length > 0"):
        LegGeometry(calf=-0.1)
    with pytest.raises(ValueError, match="side must be one of"):
        angle_to_goal(np.zeros(6), "left")
    with pytest.raises(ValueError, match=r"goals must be in \[0, 4095\]"):
        goal_to_angle(np.full(6, 4096), "L")
    with pytest.raises(ValueError, match="must be \\+1 or -1"):
        ServoMap(signs={"L": (2,) * 6, "R": (1,) * 6}, offsets=DEFAULT_SERVO_MAP.offsets)


@pytest.mark.parametrize("yaw", [3.5, -3.5, math.pi, 7.0, -2 * math.pi + 0.1])
def test_yaw_wraps_like_the_cores_binary_angle(yaw):
    """The hip-yaw joint angle wraps to [-pi, pi): the float model, the bit-true model and
    the core agree on a yaw past half a turn (it was 4095, the clipped goal, against 234)."""
    from gaitcore.golden.ik_bittrue import (DEFAULT_IK, angle_codes_to_rad, ik_bittrue,
                                            quantize_inputs)
    L = np.array([0.01, -0.005, 0.19])
    angles, _ = leg_ik(L, yaw)
    want = math.remainder(yaw, 2 * math.pi)
    want = -math.pi if want == math.pi else want
    assert angles[0] == pytest.approx(want, abs=1e-12)
    assert -math.pi <= angles[0] < math.pi
    np.testing.assert_allclose(forward_kinematics(angles), L, atol=1e-9)
    codes = ik_bittrue(DEFAULT_IK, *quantize_inputs(DEFAULT_IK, L[None], yaw))
    bt = angle_codes_to_rad(DEFAULT_IK, codes["angles"])[0]
    assert abs(math.remainder(bt[0] - angles[0], 2 * math.pi)) < 1e-5
    assert abs(int(angle_to_goal(angles, "L")[0]) - int(codes["goals"][0][0])) <= 1
