"""The MuJoCo humanoid: structure, geometry shared with the IK, servos, assets."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.golden.ik import GAIT_WORKSPACE, foot_rotation, leg_ik
from gaitcore.golden.shared.geometry import DEFAULT_LEG, LegGeometry
from gaitcore.sim.humanoid.instances import default_instance, mechanism, perfect_instance
from gaitcore.sim.humanoid.joints import JOINTS, LEG_JOINTS, joint_range, servo_bank, servo_of
from gaitcore.sim.humanoid.robot import (ASSET_PATH, RobotView, add_floor, build_robot_mjcf,
                                         home_joint_angles, nominal_robot_mjcf)
from gaitcore.sim.servo import MX28, MX64


def _model(instance=None, geometry=DEFAULT_LEG, xml_edit=None):
    xml = build_robot_mjcf(instance or perfect_instance(), geometry=geometry)
    if xml_edit:
        xml = xml_edit(xml)
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


def _fixed_torso(xml: str) -> str:
    """The robot bolted to the world, in zero gravity: for servo and joint tests."""
    xml = xml.replace('<freejoint name="root" />', "")
    xml = xml.replace('<option timestep="0.002"', '<option timestep="0.002" gravity="0 0 0"')
    return xml.replace('<key name="home"', '<key name="unused"').split("<keyframe>")[0] + \
        "</mujoco>\n"


_MODEL = _model()


@pytest.fixture(scope="module")
def perfect():
    return _model()


def test_joints_actuators_and_names(perfect):
    m, _ = perfect
    assert len(JOINTS) == 23 and len(set(JOINTS)) == 23
    hinge = [m.joint(i).name for i in range(m.njnt)
             if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert sorted(hinge) == sorted(JOINTS)          # perfect robot: no play joints
    assert m.nu == 23 and [m.actuator(i).name for i in range(m.nu)] == list(JOINTS)
    groups = {"head": 2, "shoulder": 4, "upper_arm": 2, "elbow": 2, "waist": 1}
    for prefix, n in groups.items():
        assert sum(prefix in j for j in JOINTS) == n
    assert len(LEG_JOINTS) == 12
    assert m.body(1).name == "torso" and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    for site in ("head_marker", "imu", "left_sole", "right_sole"):
        assert m.site(site).id >= 0
    assert m.key("home").id == 0


def test_mass_and_height(perfect):
    m, d = perfect
    assert m.body_subtreemass[m.body("torso").id] == pytest.approx(5.0, abs=0.05)
    v = RobotView(m)
    v.set_pose(d, {j: 0.0 for j in JOINTS}, z=1.0)
    mujoco.mj_kinematics(m, d)
    sole = d.site_xpos[m.site("left_sole").id][2]
    top = v.head_marker_pos(d)[2] + m.geom("head_marker").size[0]
    assert 0.54 <= top - sole <= 0.58        # about 56 cm with straight legs


def test_leg_geometry_comes_from_legeometry():
    geo = LegGeometry(thigh=0.12, calf=0.10, hip_spacing=0.08, ankle_to_sole=0.025,
                      sole_length=0.12, sole_width=0.07)
    xml = build_robot_mjcf(perfect_instance(), geometry=geo, stand_height=0.18)
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.body("left_hip_yaw_link").pos[1] == pytest.approx(geo.hip_spacing / 2)
    assert m.body("right_hip_yaw_link").pos[1] == pytest.approx(-geo.hip_spacing / 2)
    assert m.body("left_calf").pos[2] == pytest.approx(-geo.thigh)
    assert m.body("left_ankle_link").pos[2] == pytest.approx(-geo.calf)
    assert m.site("left_sole").pos[2] == pytest.approx(-geo.ankle_to_sole)
    size = m.geom("left_sole").size
    assert 2 * size[0] == pytest.approx(geo.sole_length)
    assert 2 * size[1] == pytest.approx(geo.sole_width)


@settings(max_examples=30, deadline=None)
@given(fx=st.floats(0, 1), fy=st.floats(0, 1), fz=st.floats(0, 1), fyaw=st.floats(0, 1),
       side=st.sampled_from(["left", "right"]))
def test_mujoco_leg_is_the_ik_chain(fx, fy, fz, fyaw, side):
    """IK angles set on the MuJoCo joints put the ankle exactly on the IK target, foot as
    the IK says: the IK's angles drive the robot unchanged."""
    m, d = _MODEL
    lo = {k: v[0] for k, v in GAIT_WORKSPACE.items()}
    hi = {k: v[1] for k, v in GAIT_WORKSPACE.items()}
    L = np.array([lo["Lx"] + fx * (hi["Lx"] - lo["Lx"]), lo["Ly"] + fy * (hi["Ly"] - lo["Ly"]),
                  lo["Lz"] + fz * (hi["Lz"] - lo["Lz"])])
    yaw = lo["yaw"] + fyaw * (hi["yaw"] - lo["yaw"])
    angles, unreachable = leg_ik(L, yaw)
    assert not unreachable
    pose = {j: 0.0 for j in JOINTS}
    for j, a in zip(LEG_JOINTS[:6], angles):
        pose[j.replace("left", side)] = float(a)
    v = RobotView(m)
    v.set_pose(d, pose, z=1.0)
    mujoco.mj_kinematics(m, d)
    hip = d.xpos[m.body(f"{side}_hip_yaw_link").id]
    ankle = d.site_xpos[m.site(f"{side}_ankle").id]
    rel = ankle - hip
    np.testing.assert_allclose([rel[0], rel[1], -rel[2]], L, atol=1e-9)
    np.testing.assert_allclose(d.xmat[m.body(f"{side}_foot").id].reshape(3, 3),
                               foot_rotation(angles), atol=1e-9)


def test_servo_limits_and_passive_terms(perfect):
    m, _ = perfect
    for j in JOINTS:
        servo = servo_of(j)
        assert servo is (MX64 if j in LEG_JOINTS else MX28)
        a = m.actuator(j)
        assert tuple(a.forcerange) == (-servo.stall_torque, servo.stall_torque)
        jt = m.joint(j)
        assert jt.damping[0] == pytest.approx(servo.damping, rel=1e-5)
        assert jt.armature[0] == pytest.approx(servo.armature)
        assert jt.frictionloss[0] == pytest.approx(servo.frictionloss)
        assert tuple(jt.range) == pytest.approx(joint_range(j))
    assert MX64.stall_torque == 6.0 and MX64.no_load_speed_rpm == 63.0
    assert MX28.stall_torque == 2.5 and MX28.no_load_speed_rpm == 55.0


@pytest.mark.parametrize("joint", ["left_knee", "right_elbow"])
def test_servo_speed_saturates_at_no_load_speed(joint):
    """A large step: the joint accelerates at full torque and levels off near the no-load
    speed, never above it."""
    m, d = _model(xml_edit=_fixed_torso)
    v = RobotView(m)
    lo, hi = joint_range(joint)
    start, goal = (lo + 0.1, hi - 0.1) if joint == "left_knee" else (hi - 0.1, lo + 0.1)
    pose = {j: 0.0 for j in JOINTS}
    pose[joint] = start
    v.set_pose(d, pose)
    ctrl = np.array([pose[j] for j in JOINTS])
    ctrl[JOINTS.index(joint)] = goal
    v.set_ctrl(d, ctrl)
    dof = m.joint(joint).dofadr[0]
    peak = 0.0
    for _ in range(400):
        mujoco.mj_step(m, d)
        peak = max(peak, abs(d.qvel[dof]))
    top = servo_of(joint).no_load_speed
    # Within 2 %: the other joints of the chain give a little as the link decelerates.
    assert 0.8 * top < peak <= 1.02 * top


def test_servo_bank_maps_goals_as_the_ik_does():
    inst = default_instance()
    bank = servo_bank(inst)
    rng = np.random.default_rng(3)
    rng_lo = np.maximum([joint_range(j)[0] for j in JOINTS], -0.5)
    rng_hi = np.minimum([joint_range(j)[1] for j in JOINTS], 0.5)
    angles = rng.uniform(rng_lo, rng_hi, (50, 23))
    goals = bank.goals(angles)
    assert goals.dtype == np.int64
    tick = 2 * math.pi / 4096
    np.testing.assert_allclose(bank.commanded_angles(goals), angles, atol=tick / 2 + 1e-12)
    off = np.array([inst.offsets[j] for j in JOINTS])
    np.testing.assert_allclose(bank.ctrl(goals), bank.commanded_angles(goals) + off)
    # The IK's servo map mirrors yaw and roll on the right leg: a mirrored pose commands the
    # same goals on both legs.
    left = [JOINTS.index(j) for j in LEG_JOINTS[:6]]
    right = [JOINTS.index(j) for j in LEG_JOINTS[6:]]
    mirror = np.array([-1, -1, 1, 1, 1, -1])
    a = np.zeros(23)
    a[left] = [0.1, 0.05, 0.4, 0.8, 0.4, 0.05]
    a[right] = a[left] * mirror
    g = bank.goals(a)
    np.testing.assert_array_equal(g[left], g[right])
    # The servo's angle limits: a goal past the joint range stops at the range.
    knee = JOINTS.index("left_knee")
    a = np.zeros(23)
    a[knee] = -0.3
    assert bank.commanded_angles(bank.goals(a))[knee] == joint_range("left_knee")[0]
    with pytest.raises(ValueError, match=r"goals must lie in \[0, 4095\]"):
        bank.ctrl(np.full(23, 4096))


def test_home_keyframe_stands(perfect):
    m = mujoco.MjModel.from_xml_string(add_floor(build_robot_mjcf(default_instance())))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    for side in ("left", "right"):
        assert abs(d.site_xpos[m.site(f"{side}_sole").id][2]) < 0.004
    mujoco.mj_step(m, d, nstep=500)
    v = RobotView(m)
    assert v.torso_up(d) > 0.99 and v.torso_pos(d)[2] > 0.2
    home = home_joint_angles()
    assert home["left_knee"] == pytest.approx(2 * home["left_hip_pitch"])


def test_committed_assets_match_the_generator():
    assert ASSET_PATH.read_text() == nominal_robot_mjcf(), \
        "sim/humanoid/assets/robot.xml is stale: run python -m gaitcore.sim.humanoid.robot"
    scene = mujoco.MjModel.from_xml_path(str(ASSET_PATH.with_name("scene.xml")))
    alone = mujoco.MjModel.from_xml_string(add_floor(nominal_robot_mjcf()))
    assert (scene.nq, scene.nv, scene.nu, scene.ngeom) == (alone.nq, alone.nv, alone.nu,
                                                          alone.ngeom)


def test_view_works_with_a_prefix():
    parent = mujoco.MjSpec()
    parent.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    child = mujoco.MjSpec.from_string(build_robot_mjcf(default_instance()))
    parent.worldbody.add_frame().attach_body(child.body("torso"), "r_", "")
    m = parent.compile()
    d = mujoco.MjData(m)
    v = RobotView(m, "r_")
    v.set_pose(d, home_joint_angles(), x=1.0, y=2.0)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(v.torso_pos(d)[:2], [1.0, 2.0])
    with pytest.raises(ValueError, match="prefix"):
        RobotView(m, "wrong_")


def test_backlash_adds_play_joints_with_their_range():
    inst = mechanism(name="t", leg_backlash=0.02).instance(0)
    m, _ = _model(inst)
    for j in LEG_JOINTS:
        play = m.joint(f"{j}_play")
        assert tuple(play.range) == pytest.approx((-0.01, 0.01))
        np.testing.assert_array_equal(m.jnt_axis[play.id], m.jnt_axis[m.joint(j).id])
        np.testing.assert_array_equal(m.jnt_pos[play.id], m.jnt_pos[m.joint(j).id])
    assert m.nu == 23
