"""The platform controller: following (eq. 11-13), the state cycle, the rope catching falls.

Scripted tests move a stand-in body (no walking) so that they check the platform alone;
the walking tests put part A's robot and walker under it.
"""

import logging

import mujoco
import numpy as np
import pytest

from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker
from gaitcore.sim.platform.field import DEFAULT_FIELD
from gaitcore.sim.platform.gantry import Platform, PlatformConfig, PlatformState
from gaitcore.sim.platform.scene import build_scene_mjcf, standin_robot_mjcf
from gaitcore.sim.platform.tracking import IdealTracker

CTRL_DT, N_SUB = 0.01, 5
S = PlatformState


def _standin(**platform_kwargs):
    model = mujoco.MjModel.from_xml_string(build_scene_mjcf(standin_robot_mjcf()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    p = Platform(model, data, **platform_kwargs)
    return model, data, p


def _place(data, h, x, y):
    data.qpos[h.root_qpos:h.root_qpos + 3] = (x, y, 0.0)
    data.qpos[h.root_qpos + 3:h.root_qpos + 7] = (1, 0, 0, 0)
    data.qvel[h.root_dof:h.root_dof + 6] = 0.0


def _start_operation(model, data, p, xy=DEFAULT_FIELD.start):
    h = p.handles
    _place(data, h, *xy)
    mujoco.mj_forward(model, data)
    mk = h.marker_pos(data)
    h.set_gantry(data, mk[0], mk[1], mk[2] + 0.275)
    mujoco.mj_forward(model, data)
    p.begin_operation()


def _scripted_walk(model, data, p, path, seconds):
    """Move the stand-in along path(t) -> (x, y) kinematically; record pixel errors."""
    errs = []
    while data.time < seconds and p.state is S.OPERATION:
        for _ in range(N_SUB):
            _place(data, p.handles, *path(data.time))
            mujoco.mj_step(model, data)
        p.update()
        m = p.measurement
        if m.found:
            errs.append((m.x_err, m.y_err))
    return np.array(errs)


def _walk_path(t):
    # 7 cm/s forward, a 2 cm sway at the gait-cycle rate and a sideways drift.
    return 0.255 + 0.07 * t, 0.595 + 0.02 * np.sin(2 * np.pi * t / 0.88) - 0.04 * t


def test_gantry_follows_a_scripted_walk_within_ten_percent():
    model, data, p = _standin()
    _start_operation(model, data, p)
    errs = _scripted_walk(model, data, p, _walk_path, 6.0)
    assert len(errs) > 150                       # ~30 frames a second
    assert np.max(np.abs(errs[:, 0])) <= 0.1 * p.tracker.camera.width
    assert np.max(np.abs(errs[:, 1])) <= 0.1 * p.tracker.camera.height
    # The camera moved with the robot (it did not just keep it in a wide view).
    assert p.handles.gantry_pos(data)[0] == pytest.approx(_walk_path(data.time)[0], abs=0.03)
    p.close()


def test_without_derivative_and_with_a_weak_gain_it_lags_more():
    """The gains matter: the error shrinks with the proportional gain (eq. 11-12)."""
    worst = []
    for kp in (0.01, 0.05):
        model, data, p = _standin(config=PlatformConfig(kp=kp, kd=0.0))
        _start_operation(model, data, p)
        errs = _scripted_walk(model, data, p, _walk_path, 4.0)
        worst.append(np.max(np.abs(errs[:, 1])))
        p.close()
    assert worst[1] < 0.5 * worst[0]


def test_eq13_keeps_the_marker_area_in_its_band():
    model, data, p = _standin()
    _start_operation(model, data, p)
    h = p.handles
    # Camera far too close: eq. 13 must raise it at omega_c until the area is <= area_max.
    h.set_gantry(data, *h.gantry_pos(data)[:2], h.marker_pos(data)[2] + 0.18)
    z0 = h.gantry_pos(data)[2]
    while data.time < 1.0:
        mujoco.mj_step(model, data, nstep=N_SUB)
        p.update()
    assert p.area_min <= p.measurement.area <= p.area_max
    assert h.gantry_pos(data)[2] > z0 + 0.05
    rise_rate = (h.gantry_pos(data)[2] - z0) / 1.0
    assert rise_rate <= p.config.omega_c * 1.05


@pytest.mark.parametrize("tracking", ["ideal", pytest.param("camera", marks=pytest.mark.slow)])
def test_full_cycle_operation_end_return_start(caplog, tracking):
    caplog.set_level(logging.INFO, logger="gaitcore.sim.platform.gantry")
    model, data, p = _standin(tracking=tracking)
    _start_operation(model, data, p)
    _scripted_walk(model, data, p, _walk_path, 30.0)    # drifts into the danger ring
    assert p.state is S.END and p.end_reason == "danger"
    tension_seen = 0.0
    while p.state is not S.OPERATION and data.time < 60.0:
        mujoco.mj_step(model, data, nstep=N_SUB)
        p.update()
        if p.state is S.RETURN:
            tension_seen = max(tension_seen, p.handles.rope_tension(data))
    steps = [(e.source, e.target, e.reason) for e in p.events]
    assert [(a, b) for a, b, _ in steps] == [
        (None, S.OPERATION), (S.OPERATION, S.END), (S.END, S.RETURN),
        (S.RETURN, S.START), (S.START, S.OPERATION)]
    assert [r for _, _, r in steps][1] == "danger"
    # Hanging on the way back, the rope carried the robot's weight ...
    weight = model.body_subtreemass[p.handles.torso] * 9.81
    assert tension_seen > 0.8 * weight
    # ... and the robot was set down standing on the start cell, the rope slack again.
    xy = data.xpos[p.handles.torso][:2]
    assert np.hypot(*(xy - DEFAULT_FIELD.start)) < 0.02
    assert DEFAULT_FIELD.state(*xy) == DEFAULT_FIELD.start_state
    assert p.handles.rope_slack(data) > 0.02 and p.handles.rope_tension(data) == 0.0
    times = [e.time for e in p.events]
    assert times == sorted(times)
    text = caplog.text
    assert "operation -> end (danger)" in text and "start -> operation" in text
    p.close()


def _fall_marker_low(with_rope):
    model, data, p = _standin()
    _start_operation(model, data, p)
    h = p.handles
    if not with_rope:
        model.tendon_range[h.ropes, 1] = 10.0
    # Tip the stand-in over and let it go.
    data.qvel[h.root_dof + 3] = 2.0
    low = np.inf
    while data.time < 2.0:
        mujoco.mj_step(model, data, nstep=N_SUB)
        p.update(fallen=data.xmat[h.torso][8] < np.cos(0.8))    # tilted past 0.8 rad
        low = min(low, h.marker_pos(data)[2])
    p.close()
    return low, p


def test_rope_catches_a_fall():
    caught, p = _fall_marker_low(with_rope=True)
    dropped, _ = _fall_marker_low(with_rope=False)
    assert dropped < 0.1                 # without the rope the head hits the floor
    assert caught > 0.35                 # with it, the head stops a little below its height
    assert p.events[1].reason == "fall"


# -- with the real robot walking ----------------------------------------------------------

def _robot(tracking):
    inst = default_instance()
    gp = WALK_GAIT
    model = mujoco.MjModel.from_xml_string(build_scene_mjcf(build_robot_mjcf(
        inst, stand_height=gp.height)))
    data = mujoco.MjData(model)
    w = Walker(model, data, inst, gp, seed=0)
    p = Platform(model, data, tracking=tracking)
    w.reset(*DEFAULT_FIELD.start, 0.0)
    mk = p.handles.marker_pos(data)
    p.handles.set_gantry(data, mk[0], mk[1], mk[2] + 0.275)
    mujoco.mj_forward(model, data)
    p.begin_operation()
    return model, data, w, p


def _walk_under_platform(tracking, seconds, compare_ideal=False):
    model, data, w, p = _robot(tracking)
    ideal = IdealTracker(model, handles=p.handles) if compare_ideal else None
    errs, diffs, tension, slack = [], [], 0.0, np.inf
    last = None
    while w.time < seconds and p.state is S.OPERATION:
        w.tick(0.0)
        p.update(fallen=w.fallen())
        m = p.measurement
        tension = max(tension, p.handles.rope_tension(data))
        slack = min(slack, p.handles.rope_slack(data))
        if m is not last and m.found:
            errs.append((m.x_err, m.y_err))
            if ideal is not None:
                i = ideal.measure(data)
                diffs.append((m.x_err - i.x_err, m.y_err - i.y_err))
        last = m
    p.close()
    return np.array(errs), np.array(diffs), tension, slack, w, p


def test_ideal_tracking_keeps_the_walking_robot_centred_and_the_rope_slack():
    errs, _, tension, slack, w, p = _walk_under_platform("ideal", 15.0)
    assert w.time >= 15.0 - 1e-9 and not w.fallen()
    assert w.torso_xy()[0] > DEFAULT_FIELD.start[0] + 0.6      # it walked under the gantry
    assert np.max(np.abs(errs[:, 0])) <= 0.1 * p.tracker.camera.width
    assert np.max(np.abs(errs[:, 1])) <= 0.1 * p.tracker.camera.height
    assert tension == 0.0 and slack > 0.02


def test_camera_tracking_keeps_the_walking_robot_centred():
    errs, diffs, tension, _, w, p = _walk_under_platform("camera", 5.0, compare_ideal=True)
    assert len(errs) >= 140
    assert np.max(np.abs(errs[:, 0])) <= 0.1 * p.tracker.camera.width
    assert np.max(np.abs(errs[:, 1])) <= 0.1 * p.tracker.camera.height
    # What the camera sees is what the projection says, to about a pixel.
    assert np.max(np.abs(diffs)) < 1.5
    assert tension == 0.0


def _limp_robot_marker_low(with_rope):
    model, data, w, p = _robot("ideal")
    if not with_rope:
        model.tendon_range[p.handles.ropes, 1] = 10.0
    robot_act = np.setdiff1d(np.arange(model.nu), p.handles.gantry_act)
    model.actuator_gainprm[robot_act, 0] = 0.0
    model.actuator_biasprm[robot_act, :] = 0.0
    low, fallen_seen = np.inf, False
    while data.time < 3.0:
        mujoco.mj_step(model, data, nstep=N_SUB)
        fallen_seen |= w.fallen()
        p.update(fallen=w.fallen())
        low = min(low, p.handles.marker_pos(data)[2])
    p.close()
    return low, fallen_seen, p


def test_rope_catches_the_real_robot_when_its_servos_go_limp():
    caught, fallen_seen, p = _limp_robot_marker_low(with_rope=True)
    dropped, _, _ = _limp_robot_marker_low(with_rope=False)
    assert fallen_seen and p.end_reason == "fall"
    assert dropped < 0.2                  # collapsed without the rope
    assert caught > 0.35                  # held up by it, a rope's slack below the start
    assert p.handles.rope_tension(p.data) > 0.0


@pytest.mark.slow
def test_camera_tracking_over_a_whole_episode():
    """The camera keeps the marker within 10 % from the start until the episode ends."""
    errs, diffs, tension, _, w, p = _walk_under_platform("camera", 60.0, compare_ideal=True)
    assert p.state is S.END or w.time >= 60.0 - 1e-9
    assert w.torso_xy()[0] > DEFAULT_FIELD.start[0] + 1.0
    assert np.max(np.abs(errs[:, 0])) <= 0.1 * p.tracker.camera.width
    assert np.max(np.abs(errs[:, 1])) <= 0.1 * p.tracker.camera.height
    assert np.max(np.abs(diffs)) < 1.5
    assert tension == 0.0
