"""Marker detection: HSV, erosion/dilation, blob, and the ideal tracker against the camera."""

import colorsys

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from gaitcore.sim.platform.scene import (
    SceneHandles, build_scene_mjcf, standin_robot_mjcf)
from gaitcore.sim.platform.tracking import (
    CameraConfig, CameraTracker, HsvThreshold, IdealTracker, blob, clean_mask, dilate, erode,
    make_tracker, rgb_to_hsv,
)


@given(hnp.arrays(np.uint8, (7, 3), elements=st.integers(0, 255)))
def test_hsv_matches_colorsys(pixels):
    h, s, v = rgb_to_hsv(pixels[None])
    for k, (r, g, b) in enumerate(pixels):
        hh, ss, vv = colorsys.rgb_to_hsv(r / 255, g / 255, b / 255)
        assert s[0, k] == pytest.approx(ss, abs=1e-5)
        assert v[0, k] == pytest.approx(vv, abs=1e-5)
        if ss > 0:
            d = abs(h[0, k] - 360 * hh) % 360
            assert min(d, 360 - d) < 1e-3


def _brute(mask, radius, op):
    h, w = mask.shape
    out = np.zeros_like(mask)
    for i in range(h):
        for j in range(w):
            win = [mask[i + di, j + dj] if 0 <= i + di < h and 0 <= j + dj < w else False
                   for di in range(-radius, radius + 1) for dj in range(-radius, radius + 1)]
            out[i, j] = op(win)
    return out


@settings(max_examples=30)
@given(hnp.arrays(bool, (9, 11)), st.integers(1, 2))
def test_morphology_matches_its_definition(mask, radius):
    assert np.array_equal(dilate(mask, radius), _brute(mask, radius, any))
    assert np.array_equal(erode(mask, radius), _brute(mask, radius, all))


def _disc(h, w, cx, cy, r):
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    return (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r


def test_clean_mask_drops_specks_and_fills_the_rope_stripe():
    mask = _disc(60, 80, 50.0, 20.0, 8.0)
    mask[:, 50] = False            # a one-pixel stripe across the disc (the rope)
    mask[45, 10] = True            # a speck of blue elsewhere
    cleaned = clean_mask(mask)
    assert not cleaned[45, 10]
    assert cleaned[20, 50] and cleaned[15, 50]
    m = blob(cleaned)
    assert m.found
    # Image-up positive y: a disc 10 px above the centre row has y_err = +10.
    assert (m.x_err, m.y_err) == (pytest.approx(10.0, abs=0.2), pytest.approx(10.0, abs=0.2))
    assert m.area == pytest.approx(np.pi * 64, rel=0.08)


def test_empty_mask_is_not_found():
    assert not blob(np.zeros((8, 8), bool)).found


@pytest.fixture(scope="module")
def scene():
    model = mujoco.MjModel.from_xml_string(build_scene_mjcf(standin_robot_mjcf()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    return model, data, SceneHandles(model)


def _pose(model, data, h, robot_xy, gantry_xyz):
    data.qpos[h.root_qpos:h.root_qpos + 3] = (*robot_xy, 0.0)
    data.qpos[h.root_qpos + 3:h.root_qpos + 7] = (1, 0, 0, 0)
    h.set_gantry(data, *gantry_xyz)
    mujoco.mj_forward(model, data)


@pytest.mark.parametrize("offset, z", [((0.0, 0.0), 0.80), ((0.03, 0.0), 0.80),
                                       ((0.0, -0.04), 0.80), ((0.05, 0.05), 0.76),
                                       ((-0.06, 0.02), 0.90)])
def test_ideal_tracker_agrees_with_the_rendered_camera(scene, offset, z):
    model, data, h = scene
    cam_xy = (1.0, 0.6)
    _pose(model, data, h, (cam_xy[0] + offset[0], cam_xy[1] + offset[1]), (*cam_xy, z))
    ideal = IdealTracker(model, handles=h).measure(data)
    cam = CameraTracker(model, handles=h)
    try:
        seen = cam.measure(data)
    finally:
        cam.close()
    assert ideal.found and seen.found
    assert seen.x_err == pytest.approx(ideal.x_err, abs=1.0)
    assert seen.y_err == pytest.approx(ideal.y_err, abs=1.0)
    assert seen.area == pytest.approx(ideal.area, rel=0.12)
    # Sign convention: the errors point the way the gantry must move (world +x, +y).
    assert np.sign(round(ideal.x_err, 6)) == np.sign(offset[0])
    assert np.sign(round(ideal.y_err, 6)) == np.sign(offset[1])


def test_ideal_error_is_the_pinhole_projection(scene):
    model, data, h = scene
    _pose(model, data, h, (1.04, 0.6), (1.0, 0.6, 0.80))
    m = IdealTracker(model, CameraConfig(width=320, height=240), handles=h).measure(data)
    depth = h.camera_pos(data)[2] - h.marker_pos(data)[2]
    focal = 120 / np.tan(np.radians(30))
    assert m.x_err == pytest.approx(focal * 0.04 / depth, rel=1e-9)
    assert m.y_err == pytest.approx(0.0, abs=1e-9)


def test_marker_out_of_view_is_not_found(scene):
    model, data, h = scene
    _pose(model, data, h, (1.5, 0.6), (1.0, 0.6, 0.80))
    assert not IdealTracker(model, handles=h).measure(data).found
    cam = CameraTracker(model, handles=h)
    try:
        assert not cam.measure(data).found
    finally:
        cam.close()


@pytest.mark.parametrize("kwargs, words", [
    (dict(width=8), "width"), (dict(height=2000), "height"), (dict(fps=0), "fps"),
])
def test_bad_camera_config_is_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        CameraConfig(**kwargs)


def test_bad_tracking_mode_and_threshold_are_refused(scene):
    model, _, h = scene
    with pytest.raises(ValueError, match="tracking mode"):
        make_tracker("sonar", model, handles=h)
    with pytest.raises(ValueError, match="hue"):
        HsvThreshold(hue_min=300, hue_max=200)
