"""The hexapod's MJCF (sim/hexapod/robot.py): actuators and ranges, the geometry the IK
assumes, self-collision with adjacent links excluded, the standing pose, mechanism error."""

import math

import mujoco
import numpy as np
import pytest

from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD as G
from gaitcore.golden.hexapod.geometry import LEG_JOINT_KINDS, LEGS
from gaitcore.golden.hexapod.ik import leg_fk, leg_to_body
from gaitcore.sim.hexapod.instances import load_instance, perfect_instance
from gaitcore.sim.hexapod.joints import JOINTS, SERVO, joint_name, joint_range
from gaitcore.sim.hexapod.robot import (DEFAULT_MASSES, HexapodServos, HexapodView,
                                        build_hexapod_mjcf, home_joint_angles, link_name)
from gaitcore.sim.hexapod.walker import hexapod_model
from gaitcore.sim.humanoid.robot import SIM_DT


@pytest.fixture(scope="module")
def model():
    return hexapod_model()


def _name(m, kind, i):
    return mujoco.mj_id2name(m, kind, i)


def _leg_of_geom(m, g):
    name = _name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
    return int(name[3]) if name.startswith("leg") else None


def test_actuators_joints_and_ranges(model):
    m = model
    assert m.nu == 18
    assert [_name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)] == list(JOINTS)
    for i, j in enumerate(JOINTS):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        assert m.actuator_trnid[i, 0] == jid
        assert m.jnt_limited[jid] and m.actuator_ctrllimited[i]
        # Radians, unconverted (compiler angle="radian").
        np.testing.assert_allclose(m.jnt_range[jid], joint_range(j))
        np.testing.assert_allclose(m.actuator_ctrlrange[i], joint_range(j))
        assert m.actuator_gainprm[i, 0] == pytest.approx(SERVO.kp)
        np.testing.assert_allclose(m.actuator_forcerange[i], [-SERVO.stall_torque,
                                                              SERVO.stall_torque])
    assert m.opt.timestep == SIM_DT
    assert m.njnt == 19                         # free joint + 18, no play on the perfect robot
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert sum(m.body_mass) == pytest.approx(DEFAULT_MASSES.total)
    assert 'angle="radian"' in build_hexapod_mjcf()


def test_the_model_is_the_chain_the_ik_solves(model):
    m = model
    d = mujoco.MjData(m)
    view = HexapodView(m)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = np.array([rng.uniform(*joint_range(j)) for j in JOINTS])
        view.set_pose(d, q, x=0.3, y=-0.2, yaw=0.7, z=0.5)
        mujoco.mj_forward(m, d)
        R = d.xmat[view.torso_id].reshape(3, 3)
        feet_body = (view.foot_pos(d) - d.xpos[view.torso_id]) @ R
        for k, leg in enumerate(LEGS):
            want = leg_to_body(leg_fk(q[3 * k:3 * k + 3]), leg)
            np.testing.assert_allclose(feet_body[k], want, atol=1e-12)


def test_adjacent_legs_collide(model):
    m = model
    d = mujoco.MjData(m)
    view = HexapodView(m)
    q = np.array([home_joint_angles()[j] for j in JOINTS])
    # Leg 1 (right front) swings back, leg 2 (right middle) forward: the legs cross.
    q[JOINTS.index(joint_name(1, "coxa"))] = -1.0
    q[JOINTS.index(joint_name(2, "coxa"))] = 1.0
    view.set_pose(d, q, z=0.5)
    mujoco.mj_forward(m, d)
    pairs = {tuple(sorted((_leg_of_geom(m, c.geom1), _leg_of_geom(m, c.geom2))))
             for c in d.contact[:d.ncon]}
    assert (1, 2) in pairs


def test_adjacent_links_are_excluded(model):
    m = model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[2] = 0.5                                    # in the air: no floor contact
    mujoco.mj_forward(m, d)
    assert d.ncon == 0
    excluded = set()
    for sig in m.exclude_signature:
        excluded.add(frozenset((int(sig) >> 16, int(sig) & 0xFFFF)))
    for leg in LEGS:
        names = ["torso"] + [link_name(leg, k) for k in LEG_JOINT_KINDS]
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
        for a, b in zip(ids, ids[1:]):
            assert frozenset((a, b)) in excluded
        # The links overlap at their joints (so they would touch if not excluded).
        for k1, k2 in (("coxa", "femur"), ("femur", "tibia")):
            g1 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"leg{leg}_{k1}")
            g2 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"leg{leg}_{k2}")
            assert mujoco.mj_geomDistance(m, d, g1, g2, 0.1, None) < 0
    assert m.nexclude == 18


def test_standing_pose_touches_the_floor_without_penetration(model):
    m = model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    view = HexapodView(m)
    np.testing.assert_allclose(view.foot_pos(d)[:, 2], G.foot_radius, atol=1e-12)
    assert all(c.dist > -1e-9 for c in d.contact[:d.ncon])
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "body")
    assert mujoco.mj_geomDistance(m, d, floor, body, 1.0, None) > 0.1


def test_stands_for_two_seconds(model):
    m = model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    view = HexapodView(m)
    mujoco.mj_forward(m, d)
    feet0 = view.foot_pos(d)
    for _ in range(round(2.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert view.torso_pos(d)[2] == pytest.approx(G.body_height, abs=0.005)
    assert view.torso_up(d) > math.cos(0.01)
    # The servos give under the load (0.38 N m on a femur at kp = 30 N m/rad: 0.013 rad,
    # 2.4 mm at the foot); the feet stay where they are to within that.
    assert np.abs(view.foot_pos(d)[:, :2] - feet0[:, :2]).max() < 0.004
    assert np.linalg.norm(d.qvel[:6]) < 1e-3


def test_mechanism_error_goes_into_the_model():
    inst = load_instance("default")
    m = hexapod_model(inst)
    assert m.njnt == 19 + 18                            # a play joint per servo joint
    for j in JOINTS:
        play = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{j}_play")
        assert m.jnt_range[play][1] == pytest.approx(inst.backlash[j] / 2, rel=1e-5)  # 6 digits
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, j)
        assert m.actuator_gainprm[a, 0] == pytest.approx(SERVO.kp * inst.kp_scale[j], rel=1e-5)
    assert inst.kp_scale["right_leg1_coxa"] == 0.9 and inst.kp_scale["left_leg4_coxa"] == 1.0
    servos = HexapodServos(inst)
    q = np.array([home_joint_angles()[j] for j in JOINTS])
    np.testing.assert_allclose(servos.ctrl(q), q + [inst.offsets[j] for j in JOINTS])
    assert load_instance("default").offsets == inst.offsets           # same seed, same robot
    assert load_instance("default", seed=4).offsets != inst.offsets
    with pytest.raises(ValueError, match="shipped"):
        load_instance("no_such_robot")
    assert perfect_instance().offsets[JOINTS[0]] == 0.0
