"""Paper 002's pendulum push (sim/push.py): the swing against its closed forms and the
large-amplitude period series, in MuJoCo alone and into the standing humanoid's back."""

import math

import mujoco
import numpy as np
import pytest

from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import add_floor, build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker
from gaitcore.sim.push import PAPER_PENDULUM, Pendulum, PendulumPush, add_pendulum

EMPTY = ('<mujoco><option timestep="0.002"/><worldbody><geom name="floor" type="plane" '
         'size="0 0 0.05"/></worldbody></mujoco>')


def test_the_papers_pendulum_in_numbers():
    p = PAPER_PENDULUM      # 3 kg, 1.6 m, released 0.75 m behind
    assert math.degrees(p.release_angle) == pytest.approx(27.95, abs=0.01)
    assert p.drop == pytest.approx(0.1867, abs=1e-4)
    # ../shared/SPEC.md: about 1.84-1.91 m/s and 5.5-5.7 N s (a point mass gives 1.914)
    assert 1.84 <= p.bottom_speed <= 1.915
    assert 5.5 <= p.momentum <= 5.75
    # the momentum is about 0.5 m/s of velocity change for the paper's 8 kg robot
    assert p.momentum / 8.0 == pytest.approx(0.72, abs=0.01)


def test_the_quarter_swing_follows_the_large_amplitude_series():
    p = PAPER_PENDULUM
    small = math.pi / 2 * math.sqrt(p.inertia / (p.mass * 9.81 * p.length))
    t0 = p.release_angle
    series = 1 + t0 ** 2 / 16 + 11 * t0 ** 4 / 3072
    assert p.quarter_swing() / small == pytest.approx(series, abs=2e-4)


def test_in_mujoco_the_sphere_arrives_on_time_at_its_speed():
    p = PAPER_PENDULUM
    m = mujoco.MjModel.from_xml_string(add_pendulum(EMPTY, p, (0.0, 0.0, 0.4)))
    d = mujoco.MjData(m)
    push = PendulumPush.hitting_at(m, p, 1.0)
    arrival = None
    while d.time < 1.2 and arrival is None:
        push.hold(d)
        mujoco.mj_step(m, d)
        if push.angle(d) <= 0:
            arrival = d.time, push.ball_velocity(m, d)
    t, v = arrival
    assert abs(t - 1.0) <= 2 * m.opt.timestep
    assert v[0] == pytest.approx(p.bottom_speed, rel=2e-3) and abs(v[2]) < 0.01


def test_the_scaled_push_moves_the_standing_humanoid_by_half_a_metre_a_second():
    """Same geometry, the mass scaled by our robot's mass (5 kg against the paper's 8):
    the robot's centre of mass gains about 0.5 m/s, and standing still it falls, as the
    paper's robot does after its first push."""
    inst = default_instance()
    xml = add_floor(build_robot_mjcf(inst, stand_height=WALK_GAIT.height))
    m0 = mujoco.MjModel.from_xml_string(xml)
    p = PAPER_PENDULUM.scaled_to(float(np.sum(m0.body_mass)))
    assert p.mass == pytest.approx(3.0 * 5.0 / 8.0)
    d0 = mujoco.MjData(m0)
    Walker(m0, d0, inst, WALK_GAIT).reset()
    chest = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_GEOM, "chest")
    back = d0.geom_xpos[chest] - np.array([m0.geom_size[chest][0], 0, 0])
    m = mujoco.MjModel.from_xml_string(add_pendulum(xml, p, back))
    d = mujoco.MjData(m)
    w = Walker(m, d, inst, WALK_GAIT)
    push = PendulumPush.hitting_at(m, p, 2.0)
    w.reset()
    vx, fell = [], False
    while d.time < 3.5 and not fell:
        push.hold(d)
        w.hold_home()
        mujoco.mj_subtreeVel(m, d)
        vx.append((d.time, d.subtree_linvel[w.view.torso_id][0]))
        fell = w.fallen()
    vx = np.array(vx)
    before = vx[vx[:, 0] < 1.95, 1]
    after = vx[(vx[:, 0] > 1.95) & (vx[:, 0] < 2.15), 1]
    assert abs(before[-1]) < 0.01
    assert 0.4 < after.max() < 0.6          # measured 0.487 m/s
    assert fell


@pytest.mark.parametrize("kwargs, name", [
    ({"length": 0.0}, "length"), ({"mass": -1.0}, "mass"), ({"radius": 2.0}, "radius"),
    ({"release_behind": 1.7}, "release_behind"),
])
def test_bad_pendulums_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Pendulum(**kwargs)
    with pytest.raises(ValueError, match="robot_mass"):
        PAPER_PENDULUM.scaled_to(0.0)
