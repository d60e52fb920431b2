"""Mechanism error: instances from configs and seeds, TOML loading, and what each error does
to the joints in physics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from gaitcore.sim.humanoid.instances import (ROBOTS_DIR, default_instance, load_config,
                                             load_instance, mechanism, perfect_instance)
from gaitcore.sim.humanoid.joints import JOINTS, LEG_JOINTS, servo_bank
from gaitcore.sim.humanoid.robot import RobotView, build_robot_mjcf
from gaitcore.sim.servo import MX64


def _fixed(instance):
    """The instance's robot bolted to the world, in zero gravity."""
    xml = build_robot_mjcf(instance)
    xml = xml.replace('<freejoint name="root" />', "")
    xml = xml.replace('<option timestep="0.002"', '<option timestep="0.002" gravity="0 0 0"')
    xml = xml.split("<keyframe>")[0] + "</mujoco>\n"
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


def _hold(instance, joint, angle, torque=0.0, seconds=1.0):
    """Send a goal for ``angle`` on ``joint`` (0 elsewhere), push the link with ``torque``
    about the joint axis, and return the link angle once it has settled."""
    m, d = _fixed(instance)
    v = RobotView(m)
    bank = servo_bank(instance)
    target = np.zeros(len(JOINTS))
    target[JOINTS.index(joint)] = angle
    goals = bank.goals(target)
    ctrl = bank.ctrl(goals)
    v.set_pose(d, dict(zip(JOINTS, ctrl)))
    v.set_ctrl(d, ctrl)
    # A torque on the link about the joint axis is a generalised force on the servo joint
    # and on its play joint alike (both turn the link about the same axis).
    d.qfrc_applied[m.joint(joint).dofadr[0]] = torque
    if instance.backlash[joint] > 0:
        d.qfrc_applied[m.joint(f"{joint}_play").dofadr[0]] = torque
    mujoco.mj_step(m, d, nstep=round(seconds / m.opt.timestep))
    return v.joint_angle(d, joint), bank.commanded_angles(goals)[JOINTS.index(joint)]


def test_every_shipped_config_loads():
    names = sorted(p.stem for p in ROBOTS_DIR.glob("*.toml"))
    assert {"default", "perfect", "seed1", "seed2", "seed8"} <= set(names)
    for n in names:
        inst = load_instance(n)
        assert set(inst.offsets) == set(JOINTS)


def test_same_config_and_seed_same_robot_other_seed_other_robot():
    cfg = load_config("default")
    a, b, c = cfg.instance(11), cfg.instance(11), cfg.instance(12)
    assert a == b
    assert a.offsets != c.offsets and a.backlash != c.backlash
    assert default_instance() == cfg.instance(cfg.seed)


def test_draws_follow_the_config():
    cfg = mechanism(name="t", leg_offset_std=0.01, arm_offset_std=0.0,
                    offsets={"left_knee": 0.2}, leg_backlash=0.02, backlash_spread=0.5,
                    gain_left=0.8, gain_right=1.1, friction_left=2.0, friction_right=0.5)
    offs, plays = [], []
    for seed in range(40):
        inst = cfg.instance(seed)
        offs.append([inst.offsets[j] for j in LEG_JOINTS if j != "left_knee"])
        plays.append([inst.backlash[j] for j in LEG_JOINTS])
        assert inst.offsets["left_knee"] != 0.2 or cfg.leg_offset_std == 0
        for j in JOINTS:
            if j not in LEG_JOINTS:
                assert inst.offsets[j] == 0.0 and inst.backlash[j] == 0.0
            side = "left" if j.startswith("left_") else "right" if j.startswith("right_") else ""
            assert inst.kp_scale[j] == {"left": 0.8, "right": 1.1, "": 1.0}[side]
            assert inst.friction_scale[j] == {"left": 2.0, "right": 0.5, "": 1.0}[side]
    offs, plays = np.array(offs), np.array(plays)
    assert np.abs(offs).max() <= 0.03 + 1e-12          # clipped at 3 std
    assert 0.007 < offs.std() < 0.013
    assert plays.min() >= 0.01 - 1e-12 and plays.max() <= 0.03 + 1e-12
    mean_knee = np.mean([cfg.instance(s).offsets["left_knee"] for s in range(40)])
    assert mean_knee == pytest.approx(0.2, abs=0.005)   # fixed part plus zero-mean draws


def test_perfect_instance_has_no_error():
    inst = perfect_instance()
    assert all(v == 0.0 for v in inst.offsets.values())
    assert all(v == 0.0 for v in inst.backlash.values())
    assert all(v == 1.0 for v in inst.kp_scale.values())
    assert all(v == 1.0 for v in inst.friction_scale.values())
    assert load_instance("perfect") == mechanism(name="perfect").instance(0)


@pytest.mark.parametrize("text, match", [
    ('name = "x"\ncolour = 3\n', r"unknown key\(s\) colour at top level"),
    ('[backlash]\nleg = 0.01\n', r"unknown key\(s\) leg at \[backlash\]"),
    ('[asymmetry]\ngain_middle = 1.0\n', r"unknown key\(s\) gain_middle"),
    ('[calibration.offsets]\nleft_toe = 0.1\n', r"unknown joint 'left_toe'"),
    ('[backlash]\nlegs = -0.01\n', r"\[backlash\] legs must be a finite number >= 0"),
    ('[backlash]\nlegs = 0.5\n', r"\[backlash\] legs must be in \[0, 0.2\]"),
    ('[asymmetry]\ngain_right = 3.0\n', r"gain_right must be a number in \[0.5, 1.5\]"),
    ('seed = -1\n', r"seed must be an integer >= 0"),
    ('[calibration]\nleg_std = "big"\n', r"leg_std must be a finite number >= 0"),
    ('name = \n', r"not valid TOML"),
])
def test_bad_configs_are_refused(tmp_path, text, match):
    p = tmp_path / "robot.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_instance(p)


def test_unknown_shipped_name_is_refused():
    with pytest.raises(ValueError, match="shipped: .*default"):
        load_config("no_such_robot")


def test_calibration_offset_moves_the_link():
    """The servo believes it is at the goal; the link sits ``offset`` away."""
    inst = mechanism(name="t", offsets={"left_knee": 0.05}).instance(0)
    link, commanded = _hold(inst, "left_knee", 0.8)
    assert link - commanded == pytest.approx(0.05, abs=0.004)
    link0, commanded0 = _hold(perfect_instance(), "left_knee", 0.8)
    assert link0 - commanded0 == pytest.approx(0.0, abs=0.004)


def test_backlash_lets_the_link_give_by_half_the_play():
    """Pushed both ways, a joint with play b gives b more than one without (b/2 each way),
    on top of the servo's own compliance."""
    play = 0.03
    inst = mechanism(name="t", leg_backlash=play).instance(0)
    tau = 0.3
    with_play = [_hold(inst, "left_hip_roll", 0.1, torque=s * tau)[0] for s in (1, -1)]
    without = [_hold(perfect_instance(), "left_hip_roll", 0.1, torque=s * tau)[0]
               for s in (1, -1)]
    extra = (with_play[0] - with_play[1]) - (without[0] - without[1])
    assert extra == pytest.approx(play, rel=0.15)
    assert without[0] - without[1] == pytest.approx(2 * tau / MX64.kp, rel=0.3)


def test_gain_and_friction_asymmetry_reach_the_model():
    inst = mechanism(name="t", gain_right=0.9, friction_right=1.3).instance(0)
    m = mujoco.MjModel.from_xml_string(build_robot_mjcf(inst))
    for side, g, f in (("left", 1.0, 1.0), ("right", 0.9, 1.3)):
        a = m.actuator(f"{side}_knee")
        assert a.gainprm[0] == pytest.approx(MX64.kp * g)
        assert a.biasprm[1] == pytest.approx(-MX64.kp * g)
        assert m.joint(f"{side}_knee").frictionloss[0] == pytest.approx(MX64.frictionloss * f)


def test_weaker_gain_sags_more_under_load():
    inst = mechanism(name="t", gain_right=0.7).instance(0)
    tau = 1.0
    right, rc = _hold(inst, "right_hip_pitch", 0.2, torque=tau)
    left, lc = _hold(inst, "left_hip_pitch", 0.2, torque=tau)
    assert (right - rc) / (left - lc) == pytest.approx(1 / 0.7, rel=0.1)
