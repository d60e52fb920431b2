"""CORDIC bit-true model against numpy: the accuracy targets of the default configuration."""

import math

import numpy as np
import pytest

from gaitcore.golden.cordic import (DEFAULT_CONFIG, CordicConfig, Mode, angle_error,
                                    cordic_bittrue, cordic_float)
from gaitcore.golden.cordic_accuracy import atan2_bound_deg, measure


@pytest.fixture(scope="module")
def figures():
    return measure(DEFAULT_CONFIG, n=100_000, seed=7)


def test_sample_counts(figures):
    assert all(v >= 100_000 for v in figures["samples"].values())


def test_atan2_accuracy(figures):
    assert figures["atan2_max_err_deg"] <= 0.002
    # Below 1/64 of full scale, every sample is within the documented bound.
    assert figures["atan2_within_bound_all_magnitudes"]
    for band in figures["atan2_bands"]:
        assert band["max_err_deg"] <= band["bound_deg"]


def test_magnitude_accuracy(figures):
    assert figures["magnitude_max_rel_err"] <= 2 ** -14


def test_sincos_accuracy(figures):
    assert figures["sincos_max_abs_err"] <= 2 ** -14


def test_division_accuracy(figures):
    assert figures["div_max_rel_err"] <= 2 ** -13


def test_axes_and_quadrants_exact_where_they_must_be():
    cfg = DEFAULT_CONFIG
    f, a = cfg.data_in, cfg.angle
    big = f.max_int
    x = np.array([big, 0, -big, 0, big, -big])
    y = np.array([0, big, 0, -big, big, -big])
    mag, _, ang = cordic_bittrue(cfg, Mode.VECTOR, x, y, 0)
    half = 1 << (cfg.angle_width - 1)
    want = np.array([0, half // 2, -half, -half // 2, half // 4, -3 * half // 4])
    # Within the residual angle of the last micro-rotation (atan(2**-19) is about five
    # angle LSBs) of the exact axis and diagonal angles (pi wraps to -pi).
    residual_lsb = math.atan(2.0 ** -(cfg.iterations - 1)) / (math.pi * a.lsb) + 1
    assert np.all(np.abs(a.wrap(ang - want)) <= residual_lsb)
    assert np.all(np.abs(cfg.data_out.to_float(mag[:4]) - f.to_float(big)) < 2 ** -20)
    zero = cordic_bittrue(cfg, Mode.VECTOR, 0, 0, 0)
    assert zero[0] == 0


def test_rotation_preserves_vector():
    cfg = DEFAULT_CONFIG
    rng = np.random.default_rng(3)
    f, a, o = cfg.data_in, cfg.angle, cfg.data_out
    x = rng.integers(f.min_int, f.max_int, 20_000)
    y = rng.integers(f.min_int, f.max_int, 20_000)
    z = rng.integers(a.min_int, a.max_int, 20_000)
    xo, yo, _ = cordic_bittrue(cfg, Mode.ROTATE, x, y, z)
    rx, ry, _ = cordic_float(Mode.ROTATE, f.to_float(x), f.to_float(y), a.to_float(z) * math.pi)
    assert np.abs(o.to_float(xo) - rx).max() <= 2 ** -16
    assert np.abs(o.to_float(yo) - ry).max() <= 2 ** -16


def test_division_saturates_outside_its_range():
    cfg = DEFAULT_CONFIG
    f, q = cfg.data_in, cfg.quotient
    _, _, z = cordic_bittrue(cfg, Mode.DIVIDE, [f.to_int(0.1), f.to_int(0.1), 0],
                             [f.to_int(0.9), -f.to_int(0.9), f.to_int(0.5)], 0)
    assert q.to_float(z[0]) > 1.99 and q.to_float(z[1]) < -1.99
    assert abs(q.to_float(z[2])) > 1.99  # x = 0: the rail, never a wrapped value


def test_magnitude_of_the_corner_needs_no_saturation():
    cfg = DEFAULT_CONFIG
    f, o = cfg.data_in, cfg.data_out
    mag, _, _ = cordic_bittrue(cfg, Mode.VECTOR, f.min_int, f.min_int, 0)
    assert abs(o.to_float(mag) - math.sqrt(2)) < 2 ** -18
    assert mag < o.max_int


def test_more_iterations_more_accuracy():
    coarse = measure(CordicConfig(width=24, iterations=12), n=20_000, seed=2)
    fine = measure(CordicConfig(width=24, iterations=20), n=20_000, seed=2)
    assert fine["atan2_max_err_deg"] < coarse["atan2_max_err_deg"] / 50
    assert fine["sincos_max_abs_err"] < coarse["sincos_max_abs_err"] / 50


def test_bound_grows_as_magnitude_shrinks():
    b = atan2_bound_deg(DEFAULT_CONFIG, np.array([1.0, 1 / 64, 1 / 4096]))
    assert b[0] < b[1] < b[2]


def test_unsupported_mode_computes_the_first_mode():
    cfg = DEFAULT_CONFIG
    got = cordic_bittrue(cfg, Mode.DIVIDE, 1000, 2000, 0, modes=(Mode.VECTOR,))
    want = cordic_bittrue(cfg, Mode.VECTOR, 1000, 2000, 0)
    assert all(int(g) == int(w) for g, w in zip(got, want))


def test_angle_error_wraps():
    assert abs(angle_error(math.pi - 1e-3, -math.pi + 1e-3) + 2e-3) < 1e-12


@pytest.mark.parametrize("kw, match", [
    (dict(width=0), "width"),
    (dict(width=40), "width"),
    (dict(iterations=30), "iterations"),
    (dict(iterations=3), "iterations"),
    (dict(angle_width=16, iterations=20), "angle_width"),
    (dict(width=12.5), "width"),
])
def test_bad_config_refused(kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        CordicConfig(**kw)


def test_out_of_range_operand_refused():
    with pytest.raises(ValueError, match="x must be codes"):
        cordic_bittrue(DEFAULT_CONFIG, Mode.VECTOR, 1 << 30, 0, 0)
    with pytest.raises(ValueError, match="mode"):
        cordic_bittrue(DEFAULT_CONFIG, 5, 0, 0, 0)
