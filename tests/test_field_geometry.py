"""Training field: state numbering (eq. 20), regions, range sensors, config validation."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from gaitcore.sim.platform.field import (CELL, DEFAULT_FIELD, FIELD_LENGTH, FIELD_WIDTH,
                                         FieldConfig, RangeSensorConfig, RangeSensors, Region)

F = DEFAULT_FIELD
on_field_x = st.floats(min_value=0.0, max_value=FIELD_LENGTH, allow_nan=False)
on_field_y = st.floats(min_value=0.0, max_value=FIELD_WIDTH, allow_nan=False)


def test_paper_numbers():
    assert (F.n_cells_x, F.n_cells_y, F.n_states) == (14, 7, 60)
    # Fig. 17: 1 at the lower-left inner cell, 12 at the lower right, 49 and 60 on top.
    assert F.state(0.17 + 0.01, 0.17 + 0.01) == 1
    assert F.state(2.21 - 0.01, 0.17 + 0.01) == 12
    assert F.state(0.17 + 0.01, 1.02 - 0.01) == 49
    assert F.state(2.21 - 0.01, 1.02 - 0.01) == 60
    assert F.start_state == 25
    assert F.region(*F.start) == Region.NORMAL
    # The paper's target centre (229.5, 59.5) cm is in the target region.
    assert F.region(2.295, 0.595) == Region.TARGET


@given(on_field_x, on_field_y)
def test_state_matches_cell_arithmetic(x, y):
    # Independent of the module: the cell containing (x, y) in centimetres.
    cx, cy = int(math.floor(round(x * 100, 6) / 17)), int(math.floor(round(y * 100, 6) / 17))
    cx, cy = min(cx, 13), min(cy, 6)
    inner = 1 <= cx <= 12 and 1 <= cy <= 5
    s = F.state(x, y)
    if inner:
        assert s == 12 * (cy - 1) + (cx - 1) + 1
        assert F.region(x, y) == Region.NORMAL
        assert F.nearest_state(x, y) == s
    else:
        assert s is None
        target = x >= 2.21 and 0.34 <= y < 0.85
        assert F.region(x, y) == (Region.TARGET if target else Region.DANGER)
        assert 1 <= F.nearest_state(x, y) <= 60


@given(st.integers(min_value=1, max_value=60))
def test_state_centre_round_trip(s):
    x, y = F.state_centre(s)
    assert F.state(x, y) == s
    assert F.region(x, y) == Region.NORMAL


def test_cell_lines_belong_to_the_upper_cell():
    assert F.state(0.34, 0.34) == 12 * 1 + 1 + 1
    assert F.region(2.21, 0.34) == Region.TARGET
    assert F.region(2.21, 0.85) == Region.DANGER
    assert F.region(2.2099, 0.595) == Region.NORMAL
    assert F.region(0.1699, 0.595) == Region.DANGER


@pytest.mark.parametrize("x, y", [(-0.05, 0.6), (1.0, -0.01), (1.0, 1.25), (2.5, 0.2)])
def test_off_the_field_is_danger(x, y):
    assert F.region(x, y) == Region.DANGER


def test_nearest_state_clamps_into_the_grid():
    assert F.nearest_state(2.25, 0.595) == 36   # past the target line, in the start row
    assert F.nearest_state(0.05, 0.05) == 1
    assert F.nearest_state(3.0, 2.0) == 60


@pytest.mark.parametrize("kwargs, words", [
    (dict(start=(0.10, 0.595)), "start"),          # in the boundary ring
    (dict(start=(0.255, 1.10)), "start"),
    (dict(start=(5.0, 0.5)), "start"),             # off the field
    (dict(length=2.30), "length"),                 # not whole cells
    (dict(width=0.34), "width"),                   # too few cells
    (dict(cell=-0.17), "cell"),
    (dict(target_line_x=0.2), "target_line_x"),
    (dict(target_y=(0.9, 0.3)), "target_y"),
    (dict(start=(float("nan"), 0.5)), "start"),
])
def test_bad_field_is_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        FieldConfig(**kwargs)


def test_other_field_sizes_number_states_the_same_way():
    f = FieldConfig(length=6 * CELL, width=5 * CELL, start=(0.255, 0.425),
                    target_line_x=5 * CELL, target_y=(0.34, 0.51))
    assert f.n_states == 4 * 3
    assert f.state(0.255, 0.425) == 4 * 1 + 0 + 1
    assert f.region(0.9, 0.4) == Region.TARGET


@pytest.mark.parametrize("name", ["noise_x", "noise_y"])
def test_negative_noise_is_refused(name):
    with pytest.raises(ValueError, match=f"{name}.*>= 0"):
        RangeSensorConfig(**{name: -0.001})


def test_sensor_noise_is_seeded_and_has_the_configured_spread():
    cfg = RangeSensorConfig(noise_x=0.01, noise_y=0.02)
    a, b = RangeSensors(cfg, seed=3), RangeSensors(cfg, seed=3)
    assert [a.read(1.0, 0.6) for _ in range(5)] == [b.read(1.0, 0.6) for _ in range(5)]
    sensors = RangeSensors(cfg, seed=4)
    r = np.array([sensors.read(1.0, 0.6) for _ in range(4000)])
    assert abs(r[:, 0].mean() - 1.0) < 0.001 and abs(r[:, 1].mean() - 0.6) < 0.002
    assert r[:, 0].std() == pytest.approx(0.01, rel=0.06)
    assert r[:, 1].std() == pytest.approx(0.02, rel=0.06)
    assert RangeSensors(RangeSensorConfig(noise_x=0, noise_y=0)).read(1.0, 0.6) == (1.0, 0.6)


def test_sensor_readings_saturate_at_the_rails():
    s = RangeSensors(RangeSensorConfig(noise_x=0.0, noise_y=0.0, max_range=2.0))
    assert s.read(-0.3, 2.5) == (0.0, 2.0)
