"""The steered gait's commands (golden/hexapod/steering.py) and the plants that walk them
(sim/hexapod/steered.py): the straight command is the tripod gait, feet stay continuous
and reachable under changing commands, and MuJoCo's body turns and translates as
commanded."""

import math

import numpy as np
import pytest

from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, foot_offsets
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, LEGS
from gaitcore.golden.hexapod.ik import body_to_leg, leg_ik, leg_to_body
from gaitcore.golden.hexapod.stability import neutral_feet_xy
from gaitcore.golden.hexapod.steering import (StepCommand, check_reachable, foot_strokes,
                                              max_foot_radius, steered_offsets,
                                              straight_command)
from gaitcore.sim.hexapod.joints import JOINT_RANGES
from gaitcore.sim.hexapod.legs import TRIPOD_ACTIONS
from gaitcore.sim.hexapod.steered import KinematicLegPlant, SteeredLegPlant

LAM = DEFAULT_GAIT.stroke


def _random_command(rng) -> StepCommand:
    """A reachable command: a turn, then a translation no longer than what it leaves."""
    turn = rng.uniform(-0.1, 0.1)
    length = rng.uniform(0.0, LAM - abs(turn) * max_foot_radius())
    phi = rng.uniform(-math.pi, math.pi)
    return StepCommand(length * math.cos(phi), length * math.sin(phi), turn)


def _tripod_walk(commands, n_u=25):
    """Feet offsets over iterations of Table 5's alternation under ``commands``."""
    p = np.zeros((6, 2))
    out = []
    for k, cmd in enumerate(commands):
        pro = np.array(TRIPOD_ACTIONS[k % 2]) == 0
        s = foot_strokes(cmd)
        for i in range(n_u + 1):
            q, dz = steered_offsets(DEFAULT_GAIT, pro, p, s, i / n_u)
            out.append((k, i, q, dz))
        p = q
    return out


def test_the_straight_command_is_the_tripod_gaits_periodic_path():
    """Alternating legs under the straight command follow gait.py's periodic foot path
    (an independent formula), once the first iteration from neutral is done."""
    walk = _tripod_walk([straight_command(DEFAULT_GAIT)] * 5)
    for k, i, q, dz in walk:
        if k == 0:
            continue
        t = (k + i / 25) * DEFAULT_GAIT.transfer_time
        ref = foot_offsets(DEFAULT_GAIT, t, from_rest=False)
        np.testing.assert_allclose(q[:, 0], ref[:, 0], atol=1e-12)
        np.testing.assert_allclose(q[:, 1], 0.0, atol=1e-15)
        np.testing.assert_allclose(dz, ref[:, 2], atol=1e-12)


def test_strokes_are_the_rigid_motion_of_the_command():
    """A foot fixed on the ground sees the body move by the command: the stroke of a
    point r is the translation plus turn x r (independently: rotate r by a tiny turn)."""
    cmd = StepCommand(0.03, -0.02, 0.05)
    r = neutral_feet_xy()
    eps = 1e-7
    c, s = math.cos(eps), math.sin(eps)
    rot = r @ np.array([[c, s], [-s, c]])           # rows rotated by +eps
    per_turn = (rot - r) / eps
    want = np.array([cmd.forward, cmd.lateral]) + cmd.turn * per_turn
    np.testing.assert_allclose(foot_strokes(cmd), want, atol=1e-8)


def test_feet_stay_continuous_under_changing_commands():
    rng = np.random.default_rng(4)
    commands = [_random_command(rng) for _ in range(20)]
    walk = _tripod_walk(commands, n_u=100)
    q = np.array([w[2] for w in walk])
    dz = np.array([w[3] for w in walk])
    # Consecutive samples 1/100 of an iteration apart: no jump anywhere, across the
    # command changes included (the iteration's last sample equals the next one's first).
    step = np.abs(np.diff(q, axis=0)).max()
    assert step < 0.008
    ends = [j for j, w in enumerate(walk) if w[1] == 100][:-1]
    for j in ends:
        np.testing.assert_array_equal(walk[j][2], walk[j + 1][2])
    assert dz.min() >= 0.0
    np.testing.assert_allclose(dz[[j for j, w in enumerate(walk) if w[1] in (0, 100)]], 0.0,
                               atol=1e-15)
    # Swing lands at the front of this command's stroke, stance ends at its rear.
    for k, cmd in enumerate(commands):
        last = [w for w in walk if w[0] == k][-1][2]
        s = foot_strokes(cmd)
        pro = np.array(TRIPOD_ACTIONS[k % 2]) == 0
        np.testing.assert_allclose(last[pro], s[pro] / 2, atol=1e-12)
        np.testing.assert_allclose(last[~pro], -s[~pro] / 2, atol=1e-12)


def test_feet_stay_reachable_within_the_joint_ranges():
    """Random command sequences and random leg actions: every foot target is reached by
    the IK (not flagged) inside every joint's range."""
    rng = np.random.default_rng(7)
    neutral = np.array([leg_to_body(np.array(DEFAULT_HEXAPOD.neutral_foot(leg)), leg)
                        for leg in LEGS])
    p = np.zeros((6, 2))
    lo = np.array([JOINT_RANGES[k][0] for k in ("coxa", "femur", "tibia")])
    hi = np.array([JOINT_RANGES[k][1] for k in ("coxa", "femur", "tibia")])
    worst = 0.0
    for k in range(120):
        pro = rng.random(6) < 0.5
        s = foot_strokes(_random_command(rng))
        for u in np.linspace(0.0, 1.0, 11):
            q, dz = steered_offsets(DEFAULT_GAIT, pro, p, s, u)
            body = neutral + np.c_[q, dz]
            targets = np.array([body_to_leg(body[j], leg) for j, leg in enumerate(LEGS)])
            angles, unreachable = leg_ik(targets)
            assert not np.any(unreachable)
            assert np.all(angles >= lo) and np.all(angles <= hi)
            worst = max(worst, float(np.abs(q).max()))
        p = q
    assert worst < LAM          # the feet stay within the stroke of neutral


def test_bad_commands_and_strokes_are_named():
    with pytest.raises(ValueError, match="StepCommand.turn"):
        StepCommand(turn=0.6)
    with pytest.raises(ValueError, match="StepCommand.forward"):
        StepCommand(forward=float("nan"))
    with pytest.raises(ValueError, match="at most the gait's stroke"):
        check_reachable(np.tile([LAM + 1e-3, 0.0], (6, 1)), DEFAULT_GAIT)
    with pytest.raises(ValueError, match=r"u must be in \[0, 1\]"):
        steered_offsets(DEFAULT_GAIT, [True] * 6, np.zeros((6, 2)), np.zeros((6, 2)), 1.5)
    with pytest.raises(ValueError, match="p0 must be"):
        steered_offsets(DEFAULT_GAIT, [True] * 6, np.zeros((5, 2)), np.zeros((6, 2)), 0.5)
    with pytest.raises(ValueError, match="actions must be 6 codes"):
        KinematicLegPlant().step((0, 1, 0))


def test_the_kinematic_body_moves_by_the_command_when_the_legs_alternate():
    pl = KinematicLegPlant()
    cmd = StepCommand(0.05, 0.03, 0.08)
    for k in range(6):
        before = pl.xy_yaw()
        it = pl.step(TRIPOD_ACTIONS[k % 2], foot_strokes(cmd))
        assert not it.fell
        if k:                    # after the first iteration from neutral: a full stroke
            assert it.xy_yaw[2] - before[2] == pytest.approx(cmd.turn, abs=1e-12)
            c, s = math.cos(before[2] + cmd.turn / 2), math.sin(before[2] + cmd.turn / 2)
            assert it.xy_yaw[0] - before[0] == pytest.approx(c * 0.05 - s * 0.03, abs=1e-12)
            assert it.xy_yaw[1] - before[1] == pytest.approx(s * 0.05 + c * 0.03, abs=1e-12)
    # Every leg up: the support polygon is gone, a fall; the robot stands where it was.
    pose = pl.xy_yaw()
    it = pl.step((0,) * 6, foot_strokes(cmd))
    assert it.fell and pl.xy_yaw() == pose and pl.state == 63


@pytest.mark.parametrize("cmd, check", [
    (StepCommand(0.0, 0.0, 0.1), "turn"),
    (StepCommand(0.0, LAM * 0.8, 0.0), "lateral"),
    (StepCommand(LAM * 0.6, 0.0, -0.06), "arc"),
])
def test_mujoco_turns_and_translates_as_commanded(cmd, check):
    """Ten iterations of the tripod under one command on the MuJoCo robot: the body's
    heading and position change as the kinematic model of the command says (the first
    iteration from neutral moves half a stroke), within 20 % of the commanded motion (the
    servos' lag lengthens the strokes: +17 % sideways, +7 % forward, docs/hexapod.md)."""
    pl = SteeredLegPlant()
    n = 10
    start = pl.xy_yaw()
    for k in range(n):
        it = pl.step(TRIPOD_ACTIONS[k % 2], foot_strokes(cmd))
        assert not it.fell
    ref = KinematicLegPlant()
    for k in range(n):
        ref.step(TRIPOD_ACTIONS[k % 2], foot_strokes(cmd))
    got = np.subtract(pl.xy_yaw(), start)
    want = np.array(ref.xy_yaw())
    moved = float(np.hypot(*want[:2]))
    assert abs(got[2] - want[2]) <= 0.2 * max(abs(want[2]), 0.1)
    assert float(np.hypot(*(got[:2] - want[:2]))) <= 0.2 * max(moved, 0.1)
    if check == "turn":
        assert got[2] > 0.8 and float(np.hypot(*got[:2])) < 0.05
    elif check == "lateral":
        assert got[1] > 0.6 and abs(got[0]) < 0.05 and abs(got[2]) < 0.03
    else:
        assert got[2] < -0.4 and got[0] > 0.4
