"""The hexapod's leg IK (golden/hexapod/ik.py) against its forward kinematics and against
the law of cosines, the leg frames, and the reach facts of our reading (docs/hexapod.md)."""

import math

import numpy as np
import pytest

from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD as G
from gaitcore.golden.hexapod.geometry import LEFT_LEGS, LEGS, RIGHT_LEGS, HexapodGeometry
from gaitcore.golden.hexapod.ik import body_to_leg, leg_fk, leg_ik, leg_to_body
from gaitcore.sim.hexapod.joints import JOINT_RANGES


def _knee_up_angles(rng, n):
    """Random joint angles in the joint ranges, knee up, foot outside the coxa axis."""
    lo = [JOINT_RANGES[k][0] for k in ("coxa", "femur", "tibia")]
    hi = [JOINT_RANGES[k][1] for k in ("coxa", "femur", "tibia")]
    q = rng.uniform(lo, hi, (n, 3))
    q[:, 2] = np.clip(q[:, 2], 1e-3, None)
    radial = G.coxa + G.femur * np.cos(q[:, 1]) + G.tibia * np.cos(q[:, 1] - q[:, 2])
    return q[radial > 1e-3]


def test_fk_ik_fk_round_trip_on_random_angles():
    q = _knee_up_angles(np.random.default_rng(1), 100_000)
    p = leg_fk(q)
    q2, unreachable = leg_ik(p)
    assert not unreachable.any()
    np.testing.assert_allclose(q2, q, atol=1e-9)
    np.testing.assert_allclose(leg_fk(q2), p, atol=1e-12)


def test_ik_reaches_random_reachable_targets():
    rng = np.random.default_rng(2)
    n = 100_000
    # Targets drawn in the leg's workspace: distance from the femur joint strictly inside
    # (L_t - L_f, L_f + L_t), any direction in the leg plane, any coxa angle.
    d = rng.uniform(G.min_reach + 1e-6, G.reach - 1e-6, n)
    elev = rng.uniform(-math.pi / 2, math.pi / 2, n)
    coxa = rng.uniform(-1.0, 1.0, n)
    rho = G.coxa + d * np.cos(elev)
    p = np.stack([rho * np.cos(coxa), rho * np.sin(coxa), d * np.sin(elev)], axis=-1)
    q, unreachable = leg_ik(p)
    assert not unreachable.any()
    np.testing.assert_allclose(leg_fk(q), p, atol=1e-12)
    assert np.all((q[:, 2] >= 0) & (q[:, 2] <= math.pi))          # knee up


def test_ik_matches_the_law_of_cosines():
    p = np.array([0.17, 0.04, -0.12])
    q, _ = leg_ik(p)
    rho = math.hypot(p[0], p[1])
    r, h = rho - G.coxa, -p[2]
    d = math.hypot(r, h)
    alpha = math.acos((G.femur ** 2 + d ** 2 - G.tibia ** 2) / (2 * G.femur * d))
    knee = math.acos((G.femur ** 2 + G.tibia ** 2 - d ** 2) / (2 * G.femur * G.tibia))
    assert q[0] == pytest.approx(math.atan2(p[1], p[0]), abs=1e-14)
    assert q[1] == pytest.approx(alpha - math.atan2(h, r), abs=1e-12)
    assert q[2] == pytest.approx(math.pi - knee, abs=1e-12)


@pytest.mark.parametrize("p", [(0.5, 0.1, -0.2), (0.06, 0.0, -0.01), (0.0, 0.0, -0.05)])
def test_unreachable_target_is_flagged_and_aimed_at(p):
    q, unreachable = leg_ik(np.array(p))
    assert unreachable
    foot = leg_fk(q)
    femur_joint = G.coxa * np.array([math.cos(q[0]), math.sin(q[0]), 0.0])
    got, want = foot - femur_joint, np.array(p) - femur_joint
    d = np.linalg.norm(want)
    limit = G.reach if d > G.reach else G.min_reach
    assert np.linalg.norm(got) == pytest.approx(limit, abs=1e-12)
    np.testing.assert_allclose(got / limit, want / d, atol=1e-9)


def test_ik_refuses_bad_input():
    with pytest.raises(ValueError, match="foot must have shape"):
        leg_ik([0.1, 0.2])
    with pytest.raises(ValueError, match="foot must be finite"):
        leg_ik([0.1, np.nan, 0.0])


def test_leg_numbering_and_frames():
    for leg in RIGHT_LEGS:
        assert G.side(leg) == "right" and G.mount(leg)[1] < 0
    for leg in LEFT_LEGS:
        assert G.side(leg) == "left" and G.mount(leg)[1] > 0
    # Front to back on both sides (Fig. 1).
    assert [G.mount(leg)[0] for leg in RIGHT_LEGS] == [G.leg_spacing, 0.0, -G.leg_spacing]
    assert [G.mount(leg)[0] for leg in LEFT_LEGS] == [G.leg_spacing, 0.0, -G.leg_spacing]
    rng = np.random.default_rng(3)
    p = rng.normal(size=(50, 3))
    for leg in LEGS:
        np.testing.assert_allclose(body_to_leg(leg_to_body(p, leg), leg), p, atol=1e-14)
        # The leg frame's +x points away from the body.
        out = leg_to_body(np.array([1.0, 0.0, 0.0]), leg) - leg_to_body(np.zeros(3), leg)
        assert np.sign(out[1]) == np.sign(G.mount(leg)[1])
    # Forward (+x of the body) is +y of the right legs' frames and -y of the left legs'.
    fwd = np.array([1.0, 0.0, 0.0])
    assert body_to_leg(fwd, 1)[1] - body_to_leg(np.zeros(3), 1)[1] == pytest.approx(1.0)
    assert body_to_leg(fwd, 4)[1] - body_to_leg(np.zeros(3), 4)[1] == pytest.approx(-1.0)


def test_standing_feet_are_on_the_tracks_of_s_p():
    feet = np.array([leg_to_body(np.array(G.neutral_foot(leg)), leg) for leg in LEGS])
    assert G.track_width == pytest.approx(0.6)          # Table 11's S_P as the track width
    np.testing.assert_allclose(np.abs(feet[:, 1]), 0.3, atol=1e-15)
    np.testing.assert_allclose(feet[:, 2], -(G.body_height - G.foot_radius), atol=1e-15)


def test_the_papers_body_height_is_out_of_reach():
    # Table 11's H_B = 0.4 m: the femur and tibia (0.3 m) cannot hold the body that high,
    # even with the foot straight below the femur joint.
    with pytest.raises(ValueError, match="reach only"):
        HexapodGeometry(body_height=0.4)
    with pytest.raises(ValueError, match="reach only"):
        HexapodGeometry(body_height=0.4, stance_reach=G.coxa)


def test_the_papers_foot_clearance_is_out_of_range_at_our_height():
    # F_C = 0.2 m lifts the foot centre to the coxa plane (body height 0.2 m): the tibia
    # would fold past its range (the knee bends to almost 180 degrees).
    peak = np.array([G.stance_reach, 0.0, -G.stand_depth + 0.2])
    q, unreachable = leg_ik(peak)
    assert unreachable or q[2] > JOINT_RANGES["tibia"][1]
