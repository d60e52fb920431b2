"""The training scene: field markings, gantry slides, rope, and the robot's indices untouched."""

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import build_robot_mjcf
from gaitcore.sim.platform.field import DEFAULT_FIELD, FieldConfig
from gaitcore.sim.platform.scene import (GantryConfig, SceneHandles, build_scene_mjcf,
                                         standin_robot_mjcf)


def _model(xml):
    return mujoco.MjModel.from_xml_string(xml)


def _geom(model, name):
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


@pytest.fixture(scope="module")
def robot_and_scene():
    robot_xml = build_robot_mjcf(default_instance())
    return _model(robot_xml), _model(build_scene_mjcf(robot_xml))


def test_robot_indices_are_those_of_the_robot_alone(robot_and_scene):
    robot, scene = robot_and_scene
    for obj, n in ((mujoco.mjtObj.mjOBJ_JOINT, robot.njnt),
                   (mujoco.mjtObj.mjOBJ_ACTUATOR, robot.nu),
                   (mujoco.mjtObj.mjOBJ_SENSOR, robot.nsensor)):
        for i in range(n):
            assert mujoco.mj_id2name(scene, obj, i) == mujoco.mj_id2name(robot, obj, i)
    assert scene.nq == robot.nq + 3 and scene.nu == robot.nu + 3
    assert np.array_equal(scene.jnt_qposadr[:robot.njnt], robot.jnt_qposadr)


def test_home_keyframe_keeps_the_robot_pose_and_puts_the_gantry_over_the_start(
        robot_and_scene):
    robot, scene = robot_and_scene
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, 0)
    assert np.array_equal(data.qpos[:robot.nq], robot.key_qpos[0])
    h = SceneHandles(scene)
    mujoco.mj_forward(scene, data)
    # The slide positions are the camera's world coordinates.
    assert np.allclose(h.camera_pos(data), h.gantry_pos(data), atol=1e-12)
    assert np.allclose(h.gantry_pos(data)[:2], DEFAULT_FIELD.start)


def test_slides_move_the_camera_one_for_one():
    model = _model(build_scene_mjcf(standin_robot_mjcf()))
    data = mujoco.MjData(model)
    h = SceneHandles(model)
    for xyz in ((0.4, 0.3, 0.7), (2.0, 1.0, 1.05)):
        h.set_gantry(data, *xyz)
        mujoco.mj_forward(model, data)
        assert np.allclose(h.camera_pos(data), xyz, atol=1e-12)


def test_velocity_actuators_drive_the_slides():
    model = _model(build_scene_mjcf(standin_robot_mjcf()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    h = SceneHandles(model)
    data.qpos[h.root_qpos:h.root_qpos + 2] = DEFAULT_FIELD.start   # under the camera
    start = h.gantry_pos(data).copy()
    data.ctrl[h.gantry_act] = (0.05, -0.04, 0.05)
    mujoco.mj_step(model, data, nstep=500)      # 1 s
    moved = h.gantry_pos(data) - start
    assert moved == pytest.approx([0.05, -0.04, 0.05], abs=0.005)
    assert h.rope_tension(data) == 0.0


def test_field_markings_sit_where_the_field_says(robot_and_scene):
    _, scene = robot_and_scene
    f = DEFAULT_FIELD
    start = _geom(scene, "field_start")
    assert f.state(*scene.geom_pos[start][:2]) == f.start_state
    target = _geom(scene, "field_target")
    tx0 = scene.geom_pos[target][0] - scene.geom_size[target][0]
    ty0 = scene.geom_pos[target][1] - scene.geom_size[target][1]
    ty1 = scene.geom_pos[target][1] + scene.geom_size[target][1]
    assert (tx0, ty0, ty1) == pytest.approx((2.21, 0.34, 0.85))
    xs = sorted(scene.geom_pos[_geom(scene, f"field_grid_x{i}")][0] for i in range(15))
    assert np.allclose(np.diff(xs), 0.17)
    ys = sorted(scene.geom_pos[_geom(scene, f"field_grid_y{j}")][1] for j in range(8))
    assert np.allclose(np.diff(ys), 0.17) and ys[-1] == pytest.approx(1.19)
    # Markings and gantry are seen by cameras but touched by nothing.
    for i in range(scene.ngeom):
        name = mujoco.mj_id2name(scene, mujoco.mjtObj.mjOBJ_GEOM, i) or ""
        if name.startswith(("field_", "gantry_")):
            assert scene.geom_contype[i] == 0 and scene.geom_conaffinity[i] == 0, name


def test_rope_is_slack_with_the_robot_standing_under_the_camera():
    model = _model(build_scene_mjcf(standin_robot_mjcf()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    h = SceneHandles(model)
    data.qpos[h.root_qpos:h.root_qpos + 2] = DEFAULT_FIELD.start
    mujoco.mj_step(model, data, nstep=250)
    assert h.rope_slack(data) > 0.03
    assert h.rope_tension(data) == 0.0


def test_scene_follows_another_field():
    f = FieldConfig(length=1.02, width=0.85, start=(0.255, 0.425), target_line_x=0.85,
                    target_y=(0.34, 0.51))
    model = _model(build_scene_mjcf(standin_robot_mjcf(), field=f))
    assert _geom(model, "field_grid_x6") >= 0 and _geom(model, "field_grid_x7") < 0


@pytest.mark.parametrize("xml, words", [
    ("<mujoco><worldbody/></mujoco>", "head_marker"),
    ("not xml", "not valid XML"),
    ("<robot/>", "mujoco"),
    ("<mujoco><worldbody><body name='x'><site name='head_marker'/></body></worldbody>"
     "</mujoco>", "torso"),
])
def test_bad_robot_xml_is_refused(xml, words):
    with pytest.raises(ValueError, match=words):
        build_scene_mjcf(xml)


@pytest.mark.parametrize("kwargs, words", [
    (dict(rope_length=-0.1), "rope_length"),
    (dict(z_min=0.9, z_max=0.5), "z_min"),
    (dict(z_max=1.5), "frame_height"),
    (dict(kv=math.inf), "kv"),
])
def test_bad_gantry_is_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        GantryConfig(**kwargs)


def test_scene_mjcf_is_indented_xml():
    xml = build_scene_mjcf(standin_robot_mjcf())
    root = ET.fromstring(xml)
    assert root.find("./worldbody/body[@name='gantry_bridge']") is not None
    assert "\n  <worldbody>" in xml
