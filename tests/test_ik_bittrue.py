"""IK bit-true model against the float golden model: the issue's accuracy targets."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.golden.cordic import CordicConfig, angle_error
from gaitcore.golden.ik import GAIT_WORKSPACE
from gaitcore.golden.ik_bittrue import (DEFAULT_IK, IKConfig, angle_codes_to_rad, ik_bittrue,
                                        ik_float, quantize_inputs)
from gaitcore.golden.shared.geometry import LegGeometry

MAX_ERR_DEG = 0.01


def compare(cfg, L, yaw, side):
    codes = quantize_inputs(cfg, L, yaw)
    bt = ik_bittrue(cfg, *codes, side)
    fl = ik_float(cfg, *codes, side)
    err = np.degrees(np.abs(angle_error(angle_codes_to_rad(cfg, bt["angles"]), fl["angles"])))
    goal_diff = np.abs(bt["goals"] - fl["goals"])
    return err, goal_diff, bt, fl


def check(cfg, L, yaw, side):
    err, goal_diff, bt, fl = compare(cfg, L, yaw, side)
    assert err.max() <= MAX_ERR_DEG
    assert goal_diff.max() <= 1
    assert (goal_diff == 0).mean() >= 0.99
    assert np.array_equal(bt["unreachable"], fl["unreachable"])
    return bt, fl


def random_directions(rng, n):
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 0.3      # below the hip, up to about 73 degrees off vertical
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_dense_grid_of_gait_workspace():
    axes = [np.linspace(*GAIT_WORKSPACE[k], 21) for k in ("Lx", "Ly", "Lz", "yaw")]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)
    side = np.arange(len(g)) % 2
    bt, _ = check(DEFAULT_IK, g[:, :3], g[:, 3], side)
    assert not bt["unreachable"].any()


def test_100k_random_points_of_reachable_workspace():
    rng = np.random.default_rng(2026)
    n = 100_000
    r = DEFAULT_IK.geom.reach * np.sqrt(rng.uniform(0.2, 1.0, n))
    L = random_directions(rng, n) * r[:, None]
    yaw = rng.uniform(-math.pi, math.pi, n)
    bt, _ = check(DEFAULT_IK, L, yaw, rng.integers(0, 2, n))
    # Lz below MIN_LZ (0.9%: flagged in both models) and points rounded just past the limit.
    assert bt["unreachable"].mean() < 0.02


@pytest.mark.parametrize("dr", [-1e-7, -1e-8, 0.0, 1e-8, 1e-7])
def test_reach_boundary(dr):
    rng = np.random.default_rng(5)
    n = 20_000
    L = random_directions(rng, n) * (DEFAULT_IK.geom.reach + dr)
    bt, _ = check(DEFAULT_IK, L, rng.uniform(-0.3, 0.3, n), rng.integers(0, 2, n))
    # Beyond the input quantisation (|r error| <= sqrt(3) * LSB / 2 = 5.2e-8 m) the flag
    # follows the unquantised distance too.
    if dr >= 1e-7:
        assert bt["unreachable"].all()
    elif dr <= -1e-7:
        assert not bt["unreachable"].any()


def test_beyond_reach_flags_and_saturates_like_the_float_model():
    rng = np.random.default_rng(6)
    n = 20_000
    L = random_directions(rng, n) * rng.uniform(0.2201, 0.35, (n, 1))
    bt, _ = check(DEFAULT_IK, L, rng.uniform(-0.3, 0.3, n), rng.integers(0, 2, n))
    assert bt["unreachable"].all()
    knee = bt["angles"][:, 3]
    assert np.abs(knee).max() <= 2        # straight leg, within the CORDIC's residual


@settings(max_examples=200, deadline=None)
@given(lx=st.integers(-(1 << 23), (1 << 23) - 1), ly=st.integers(-(1 << 23), (1 << 23) - 1),
       lz=st.integers(-(1 << 23), (1 << 23) - 1), yaw=st.integers(-(1 << 23), (1 << 23) - 1),
       side=st.integers(0, 1))
def test_codes_property(lx, ly, lz, yaw, side):
    """Any input codes (Lz saturating at MIN_LZ, far targets halved for the CORDIC)."""
    cfg = DEFAULT_IK
    bt = ik_bittrue(cfg, lx, ly, lz, yaw, side)
    fl = ik_float(cfg, lx, ly, lz, yaw, side)
    assert bt["unreachable"][0] == fl["unreachable"][0]
    err = np.degrees(np.abs(angle_error(angle_codes_to_rad(cfg, bt["angles"]), fl["angles"])))
    assert err.max() <= MAX_ERR_DEG
    assert np.abs(bt["goals"] - fl["goals"]).max() <= 1


def test_random_raw_words_stay_in_range():
    """Any input bit pattern: angles and goals within their formats, flags where due, and
    the float model's result on the same codes."""
    cfg = DEFAULT_IK
    rng = np.random.default_rng(9)
    n = 50_000
    f = cfg.length
    lx, ly, lz = (rng.integers(f.min_int, f.max_int + 1, n) for _ in range(3))
    lz[:8] = [0, -1, f.min_int, f.max_int, 1, 0, f.min_int, f.max_int]
    lx[:8] = [0, 0, f.min_int, f.max_int, 0, f.max_int, f.min_int, f.min_int]
    yaw = rng.integers(cfg.angle.min_int, cfg.angle.max_int + 1, n)
    side = rng.integers(0, 2, n)
    bt = ik_bittrue(cfg, lx, ly, lz, yaw, side)
    assert not cfg.angle.saturates(bt["angles"]).any()
    assert ((bt["goals"] >= 0) & (bt["goals"] <= 4095)).all()
    assert bt["unreachable"][lz < cfg.lz_min].all()
    assert bt["unreachable"].mean() > 0.9      # most random words are far out of reach
    fl = ik_float(cfg, lx, ly, lz, yaw, side)
    err = np.degrees(np.abs(angle_error(angle_codes_to_rad(cfg, bt["angles"]), fl["angles"])))
    assert err.max() <= MAX_ERR_DEG
    assert np.abs(bt["goals"] - fl["goals"]).max() <= 1
    assert np.array_equal(bt["unreachable"], fl["unreachable"])


def test_unequal_legs():
    cfg = IKConfig(geom=LegGeometry(thigh=0.12, calf=0.10))
    rng = np.random.default_rng(8)
    n = 20_000
    r = rng.uniform(0.03, 0.215, n)
    L = random_directions(rng, n) * r[:, None]
    check(cfg, L, rng.uniform(-0.3, 0.3, n), rng.integers(0, 2, n))


def test_config_errors():
    with pytest.raises(ValueError, match=r"sq_frac must be in \[24, 40\]"):
        IKConfig(sq_frac=50)
    with pytest.raises(ValueError, match="geom.reach"):
        IKConfig(geom=LegGeometry(thigh=0.3, calf=0.3))
    with pytest.raises(ValueError, match="angle_width must be >= 13"):
        IKConfig(cordic=CordicConfig(width=12, iterations=10, angle_width=12))
    with pytest.raises(ValueError, match="lz must be an integer code"):
        ik_bittrue(DEFAULT_IK, 0, 0, 1 << 30, 0)
    with pytest.raises(ValueError, match="side must be 0"):
        ik_bittrue(DEFAULT_IK, 0, 0, 100, 0, 2)


def test_config_is_a_value():
    """Equal configurations are equal and hash alike (usable as cache keys)."""
    assert IKConfig() == DEFAULT_IK and hash(IKConfig()) == hash(DEFAULT_IK)
    assert IKConfig(sq_frac=30) != DEFAULT_IK
