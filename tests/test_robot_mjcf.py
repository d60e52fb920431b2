"""The humanoid's MJCF as Menagerie models are: the legs collide with each other, qpos0 stands
on the floor, every actuator has its servo's control range, and the shipped file is the
nominal robot with an instance's mechanism error applied at load."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from gaitcore.sim.humanoid.instances import default_instance, load_instance, perfect_instance
from gaitcore.sim.humanoid.joints import JOINTS, LEG_JOINTS, SIDES, joint_kind, servo_bank
from gaitcore.sim.humanoid.robot import (ASSET_PATH, RobotView, add_floor, apply_instance,
                                         build_robot_mjcf, home_joint_angles,
                                         nominal_robot_mjcf)
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, WalkerConfig, robot_alone
from gaitcore.sim.servo import MX28, MX64

TICK = 2 * math.pi / 4096
LEG_GEOMS = {side: {f"{side}_thigh", f"{side}_calf", f"{side}_sole"} for side in SIDES}


def _on_floor(instance):
    m = mujoco.MjModel.from_xml_string(add_floor(build_robot_mjcf(instance)))
    return m, mujoco.MjData(m)


def _contacts(m, d):
    return [(m.geom(c.geom1).name, m.geom(c.geom2).name, c.dist) for c in d.contact[:d.ncon]]


def _in_the_air(m, d, **angles):
    pose = {j: 0.0 for j in JOINTS} | angles
    RobotView(m).set_pose(d, pose, z=1.0)
    mujoco.mj_forward(m, d)
    return _contacts(m, d)


# --- self-collision --------------------------------------------------------------------------
def test_crossed_legs_touch_each_other():
    m, d = _on_floor(perfect_instance())
    assert _in_the_air(m, d) == []                        # straight legs, clear of the floor
    assert _in_the_air(m, d, **home_joint_angles()) == []
    # Hip rolls towards each other: the knees meet (thighs and calves cross).
    touching = _in_the_air(m, d, left_hip_roll=-0.3, right_hip_roll=0.3)
    pairs = {frozenset(p[:2]) for p in touching}
    assert frozenset({"left_thigh", "right_thigh"}) in pairs
    assert all(dist < 0 for *_, dist in touching)
    for a, b in pairs:
        assert {a, b} & LEG_GEOMS["left"] and {a, b} & LEG_GEOMS["right"]
    # A knee swung across, into the other shin.
    touching = _in_the_air(m, d, left_hip_roll=-0.5, left_hip_yaw=0.3, right_hip_roll=0.1)
    assert frozenset({"left_calf", "right_calf"}) in {frozenset(p[:2]) for p in touching}
    # Toes turned in: the soles overlap and pass through each other (the gait swings them
    # past each other overlapping, docs/robot.md).
    overlap = np.zeros(6)
    assert _in_the_air(m, d, left_hip_yaw=-0.5, right_hip_yaw=0.5) == []
    assert mujoco.mj_geomDistance(m, d, m.geom("left_sole").id, m.geom("right_sole").id,
                                  0.01, overlap) < 0


@pytest.mark.parametrize("phis", [[0.0] * 10, [10.0] * 5 + [-10.0] * 5],
                         ids=["straight", "turning"])
def test_the_walk_swings_the_soles_through_each_other_and_nothing_else(phis):
    """Why the soles may not collide: the shipped gait overlaps them (by 9.3 mm straight
    and 13.1 mm turning, measured); the thighs and calves stay clear of the other leg (by
    14.8 and 15.0 mm), so their contacts never change the walk."""
    inst = default_instance()
    m, d = robot_alone(inst)
    w = Walker(m, d, inst, WALK_GAIT, WalkerConfig(), seed=0)
    ids = {side: [m.geom(g).id for g in sorted(LEG_GEOMS[side])] for side in SIDES}
    sole = (m.geom("left_sole").id, m.geom("right_sole").id)
    floor = m.geom("floor").id
    closest = {"soles": 1.0, "other": 1.0}
    unused = np.zeros(6)
    for phi in phis:
        for _ in range(round(2 * WALK_GAIT.period / WalkerConfig().ctrl_dt)):
            w.tick(phi)
            assert all(floor in (c.geom1, c.geom2) for c in d.contact[:d.ncon])
            for a in ids["left"]:
                for b in ids["right"]:
                    dist = mujoco.mj_geomDistance(m, d, a, b, 0.05, unused)
                    key = "soles" if (a, b) == sole else "other"
                    closest[key] = min(closest[key], dist)
    assert not w.fallen()
    assert closest["soles"] < -0.005
    assert closest["other"] > 0.010


def test_colliding_soles_would_stop_the_walk():
    """The reason for the one <exclude>: with the soles colliding, the shipped gait trips
    over its own feet (5 cm in 6 strides instead of 38 cm, measured)."""
    inst = default_instance()
    xml = add_floor(build_robot_mjcf(inst, stand_height=WALK_GAIT.height))
    exclude = '<exclude body1="left_foot" body2="right_foot" />'
    assert exclude in xml
    walked = {}
    for soles, doc in (("pass", xml), ("collide", xml.replace(exclude, ""))):
        m = mujoco.MjModel.from_xml_string(doc)
        d = mujoco.MjData(m)
        w = Walker(m, d, inst, WALK_GAIT, WalkerConfig(), seed=0)
        x0 = w.view.torso_pos(d)[0]
        for _ in range(6):
            w.stride(0.0)
        walked[soles] = w.view.torso_pos(d)[0] - x0
    assert walked["pass"] > 0.3
    assert walked["collide"] < 0.5 * walked["pass"]


def test_what_collides_with_what():
    """Every pair of geoms the model lets collide (contype/conaffinity, parent-child filter,
    excludes): the floor with every robot geom that collides at all, and each leg's thigh,
    calf and sole with the other leg's, except sole with sole; nothing else of the robot
    with itself."""
    m, _ = _on_floor(default_instance())
    floor = m.geom("floor").id
    excluded = {frozenset((int(s) >> 16, int(s) & 0xFFFF)) for s in m.exclude_signature}

    def collide(g1, g2):
        b1, b2 = m.geom_bodyid[g1], m.geom_bodyid[g2]
        w1, w2 = m.body_weldid[b1], m.body_weldid[b2]
        if w1 == w2 or frozenset((b1, b2)) in excluded:
            return False
        p1, p2 = m.body_weldid[m.body_parentid[w1]], m.body_weldid[m.body_parentid[w2]]
        if w1 and w2 and (w1 == p2 or w2 == p1):
            return False                                  # MuJoCo's parent-child filter
        return bool((m.geom_contype[g1] & m.geom_conaffinity[g2])
                    or (m.geom_contype[g2] & m.geom_conaffinity[g1]))

    pairs = {frozenset((m.geom(a).name, m.geom(b).name))
             for a in range(m.ngeom) for b in range(a + 1, m.ngeom) if collide(a, b)}
    solid = {m.geom(g).name for g in range(m.ngeom)
             if g != floor and (m.geom_contype[g] or m.geom_conaffinity[g])}
    assert solid >= {"pelvis", "chest", "head"} | LEG_GEOMS["left"] | LEG_GEOMS["right"]
    expected = {frozenset(("floor", g)) for g in solid}
    expected |= {frozenset((a, b)) for a in LEG_GEOMS["left"] for b in LEG_GEOMS["right"]}
    expected.remove(frozenset(("left_sole", "right_sole")))
    assert pairs == expected


# --- qpos0 -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["perfect", "default"])
def test_qpos0_stands_on_the_floor_and_home_control_holds_it(name):
    inst = load_instance(name)
    m, d = _on_floor(inst)
    v = RobotView(m)
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    for side in SIDES:                                     # the soles just touch the floor
        assert d.site_xpos[m.site(f"{side}_sole").id][2] == pytest.approx(0.0, abs=1e-9)
    assert all(c[2] >= -1e-3 for c in _contacts(m, d))
    mujoco.mj_step(m, d, nstep=5)                          # 10 ms: it settles onto them
    contacts = _contacts(m, d)
    assert len(contacts) >= 8                              # four corners under each sole
    assert {frozenset(c[:2]) for c in contacts} == {frozenset(("floor", f"{s}_sole"))
                                                    for s in SIDES}
    assert min(c[2] for c in contacts) >= -1e-3
    # The home keyframe's controls, 2 s: the robot bends its knees into the home pose and
    # stands there.
    home = m.key("home")
    d.ctrl[:] = home.ctrl
    lowest = 1.0
    for _ in range(round(2.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
        lowest = min(lowest, v.torso_pos(d)[2])
    assert v.torso_up(d) > 0.99
    assert v.torso_pos(d)[2] == pytest.approx(home.qpos[2], abs=0.005)
    assert lowest > home.qpos[2] - 0.01
    # Where it was set down: the sudden knee bend only shuffles the feet back about 1 cm.
    assert np.hypot(*v.torso_pos(d)[:2]) < 0.02


# --- control ranges --------------------------------------------------------------------------
def test_servo_ranges_are_the_goal_range():
    bank = servo_bank(perfect_instance())
    rng = bank.servo_ranges
    for j, (lo, hi) in zip(JOINTS, rng):
        mirrored = j.startswith("right_") and joint_kind(j) in ("hip_yaw", "hip_roll",
                                                                "ankle_roll")
        # goals 0 .. 4095 about centre 2048: -2048 .. +2047 ticks, mirrored on some joints
        expect = (-2047 * TICK, 2048 * TICK) if mirrored else (-2048 * TICK, 2047 * TICK)
        assert (lo, hi) == pytest.approx(expect, abs=1e-12), j


@pytest.mark.parametrize("name", ["perfect", "default", "seed2"])
def test_ctrlrange_is_the_servo_range_and_clamps_no_command(name):
    inst = load_instance(name)
    m, _ = _on_floor(inst)
    bank = servo_bank(inst)
    want = bank.servo_ranges + np.array([inst.offsets[j] for j in JOINTS])[:, None]
    got = np.array([m.actuator(j).ctrlrange for j in JOINTS])
    assert all(m.actuator(j).ctrllimited[0] == 1 for j in JOINTS)
    assert np.all(got[:, 0] <= want[:, 0]) and np.all(got[:, 1] >= want[:, 1])
    np.testing.assert_allclose(got, want, atol=2.1e-5)     # written to 10 microradians
    # Every control the servos can be sent lies inside: the range never clamps one.
    for g in (0, 2048, 4095):
        ctrl = bank.ctrl(np.full(len(JOINTS), g))
        assert np.all((got[:, 0] <= ctrl) & (ctrl <= got[:, 1]))


# --- nominal file, instance at load ----------------------------------------------------------
def _mirror(j: str) -> str:
    return "right_" + j[5:] if j.startswith("left_") else j


def test_shipped_robot_is_nominal_and_symmetric():
    assert ASSET_PATH.read_text() == nominal_robot_mjcf()
    m = mujoco.MjModel.from_xml_path(str(ASSET_PATH))
    assert not any(m.joint(i).name.endswith("_play") for i in range(m.njnt))
    home = m.key("home")
    for j in JOINTS:
        servo = MX64 if j in LEG_JOINTS else MX28
        a, jt = m.actuator(j), m.joint(j)
        assert a.gainprm[0] == servo.kp and a.biasprm[1] == -servo.kp
        assert jt.frictionloss[0] == servo.frictionloss
        if j.startswith("left_"):
            r = _mirror(j)
            for field in ("frictionloss", "damping", "armature"):
                assert getattr(jt, field)[0] == getattr(m.joint(r), field)[0], (j, field)
            assert a.gainprm[0] == m.actuator(r).gainprm[0]
            assert tuple(a.forcerange) == tuple(m.actuator(r).forcerange)
            if j in LEG_JOINTS:
                assert home.ctrl[a.id] == home.ctrl[m.actuator(r).id]
    for g in ("thigh", "calf", "sole"):
        left, right = m.geom(f"left_{g}"), m.geom(f"right_{g}")
        assert tuple(left.size) == tuple(right.size)
        assert left.pos[1] == -right.pos[1]
    assert m.body("left_hip_yaw_link").pos[1] == -m.body("right_hip_yaw_link").pos[1]


@pytest.mark.parametrize("name", ["default", "seed1"])
def test_instance_applies_its_error_at_load(name):
    inst = load_instance(name)
    xml = apply_instance(ASSET_PATH.read_text(), inst)
    assert xml == build_robot_mjcf(inst)
    m = mujoco.MjModel.from_xml_string(xml)
    nominal = mujoco.MjModel.from_xml_path(str(ASSET_PATH))
    for j in JOINTS:
        servo = MX64 if j in LEG_JOINTS else MX28
        a = m.actuator(j)
        assert a.gainprm[0] == pytest.approx(servo.kp * inst.kp_scale[j], rel=1e-6)
        assert a.biasprm[1] == -a.gainprm[0]
        assert m.joint(j).frictionloss[0] == pytest.approx(
            servo.frictionloss * inst.friction_scale[j], rel=1e-6)
        b = inst.backlash[j]
        if b > 0:
            play = m.joint(f"{j}_play")
            assert play.qposadr[0] == m.joint(j).qposadr[0] + 1
            assert tuple(play.range) == pytest.approx((-b / 2, b / 2), rel=1e-5)
            assert play.dofadr[0] == m.joint(j).dofadr[0] + 1
        q = m.key("home").qpos[m.joint(j).qposadr[0]]
        q0 = nominal.key("home").qpos[nominal.joint(j).qposadr[0]]
        assert q == pytest.approx(q0 + inst.offsets[j], abs=1e-5)
        assert m.key("home").ctrl[a.id] == pytest.approx(
            nominal.key("home").ctrl[nominal.actuator(j).id] + inst.offsets[j], abs=1e-5)
    # The shipped default robot's asymmetry comes from its TOML, not from the file.
    default = default_instance()
    assert {default.kp_scale[j] for j in LEG_JOINTS if j.startswith("right_")} == {0.9}
    assert {default.friction_scale[j] for j in LEG_JOINTS if j.startswith("right_")} == {1.25}


def test_apply_instance_is_the_identity_for_the_perfect_robot_and_refuses_twice():
    nominal = ASSET_PATH.read_text()
    assert apply_instance(nominal, perfect_instance()) == nominal
    once = apply_instance(nominal, default_instance())
    with pytest.raises(ValueError, match="no play joint 'left_hip_yaw_play'"):
        apply_instance(once, default_instance())
    with pytest.raises(ValueError, match="default class 'play'"):
        apply_instance(nominal.replace('class="play"', 'class="slack"'), default_instance())
    with pytest.raises(ValueError, match="robot_xml is not valid XML"):
        apply_instance("<mujoco>", default_instance())
