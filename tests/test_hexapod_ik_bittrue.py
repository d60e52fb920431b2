"""Hexapod leg IK, bit-true model against the float model and its forward kinematics.

The float model (golden/hexapod/ik.py) on the same input codes and its forward kinematics
``leg_fk`` are the independent references; the bounds are derived in docs/hexapod.md
("The bit-true IK and its core").
"""

import math
import subprocess
import sys

import numpy as np
import pytest

from gaitcore.commands.formats import load_all_formats
from gaitcore.golden.cordic import CordicConfig, angle_error
from gaitcore.golden.hexapod.gait import TripodGait, leg_targets
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, HexapodGeometry
from gaitcore.golden.hexapod.ik import leg_fk
from gaitcore.golden.hexapod.ik_bittrue import (DEFAULT_LEG_IK, LegIKConfig,
                                                angle_codes_to_rad, leg_ik_bittrue,
                                                leg_ik_float, quantize_foot)

CFG = DEFAULT_LEG_IK
GEOM = DEFAULT_HEXAPOD
LSB = math.pi * CFG.angle.lsb                # one angle code, rad
#: Joint-angle bounds away from the singular edges (rho >= 10 mm, D >= 1 mm inside the
#: reach limits), in angle codes: coxa, femur, tibia.
INNER_LSB = np.array([8, 24, 24])
#: Femur and tibia anywhere in reach: the IK's own 1 / sqrt(A) sensitivity to D.
EDGE_RAD = 2e-3
#: Forward kinematics of the bit-true angles from the target, anywhere in reach.
FK_M = 2e-6


def annulus_targets(rng, n, d_lo, d_hi, rho_min=0.0):
    """Targets ``d_lo <= D <= d_hi`` from the femur joint (uniform over the (r, h) annulus),
    at random coxa angles, in front of the coxa axis by ``rho_min`` at least."""
    out = np.empty((0, 3))
    while len(out) < n:
        d = np.sqrt(rng.uniform(d_lo ** 2, d_hi ** 2, 2 * n))
        th = rng.uniform(-math.pi, math.pi, 2 * n)
        rho = GEOM.coxa + d * np.cos(th)
        keep = rho > rho_min
        c = rng.uniform(-math.pi, math.pi, 2 * n)
        p = np.stack([rho * np.cos(c), rho * np.sin(c), d * np.sin(th)], -1)[keep]
        out = np.concatenate([out, p])
    return out[:n]


def reachable_targets(rng, n, rho_min=0.0):
    return annulus_targets(rng, n, GEOM.min_reach, GEOM.reach, rho_min)


def run(foot):
    codes = quantize_foot(CFG, foot)
    bt = leg_ik_bittrue(CFG, *codes)
    fl = leg_ik_float(CFG, *codes)
    target = CFG.length.to_float(np.stack(codes, -1))
    q = angle_codes_to_rad(CFG, bt["angles"])
    err = np.abs(angle_error(q, fl["angles"]))
    miss = np.linalg.norm(leg_fk(q, GEOM) - target, axis=-1)
    rho = np.hypot(target[:, 0], target[:, 1])
    dist = np.hypot(rho - GEOM.coxa, target[:, 2])
    return bt, fl, err, miss, rho, dist, q


def test_reachable_workspace_bounds():
    rng = np.random.default_rng(2026)
    bt, fl, err, miss, rho, dist, _ = run(reachable_targets(rng, 100_000))
    inside = (dist > GEOM.min_reach + 1e-6) & (dist < GEOM.reach - 1e-6)
    assert not bt["unreachable"][inside].any() and not fl["unreachable"][inside].any()
    assert miss[~fl["unreachable"]].max() <= FK_M
    assert err[:, 1:][~fl["unreachable"]].max() <= EDGE_RAD
    inner = (dist > GEOM.min_reach + 1e-3) & (dist < GEOM.reach - 1e-3)
    assert (err[inner & (rho > 0.01)] <= INNER_LSB * LSB).all()
    # The bound is not slack by orders of magnitude: the CORDIC's residual is there.
    assert err[inner & (rho > 0.01)].max() > LSB


@pytest.mark.parametrize("edge", ["far", "near"])
def test_reach_limits(edge):
    """Within 10 um inside a reach limit: the joint angles' edge bound holds and is needed
    (the error exceeds the inner bound), the foot still lands within FK_M."""
    rng = np.random.default_rng(21 if edge == "far" else 22)
    lo, hi = ((GEOM.reach - 1e-5, GEOM.reach - 1e-7) if edge == "far"
              else (GEOM.min_reach + 1e-7, GEOM.min_reach + 1e-5))
    bt, fl, err, miss, rho, dist, _ = run(annulus_targets(rng, 20_000, lo, hi, 0.01))
    assert not bt["unreachable"].any() and not fl["unreachable"].any()
    assert err[:, 1:].max() <= EDGE_RAD
    assert err[:, 1:].max() > INNER_LSB[1] * LSB
    assert miss.max() <= FK_M


def test_targets_near_the_coxa_axis():
    """rho below 10 mm: the coxa angle is as ill-conditioned as the float model's, but
    the foot still lands on the target."""
    rng = np.random.default_rng(3)
    foot = reachable_targets(rng, 20_000)
    foot[:, :2] *= rng.uniform(0, 1e-2, (len(foot), 1)) / np.hypot(foot[:, 0],
                                                                  foot[:, 1])[:, None]
    bt, fl, err, miss, rho, dist, _ = run(foot)
    ok = ~fl["unreachable"]
    assert ok.mean() > 0.5
    assert miss[ok].max() <= FK_M


def test_gait_targets_of_all_six_legs_over_a_cycle():
    gait = TripodGait()
    t = np.linspace(0.0, 2 * gait.period, 401)       # the start from rest and a cycle
    foot = leg_targets(gait, t, GEOM).reshape(-1, 3)
    bt, fl, err, miss, rho, dist, q = run(foot)
    assert not bt["unreachable"].any() and not fl["unreachable"].any()
    assert (err <= INNER_LSB * LSB).all()
    assert miss.max() <= FK_M
    # The servo ranges of the gait (docs/hexapod.md): femur 8.5..39.6, tibia 95.9..123 deg.
    deg = np.degrees(q)
    assert 8 < deg[:, 1].min() and deg[:, 1].max() < 40
    assert 95 < deg[:, 2].min() and deg[:, 2].max() < 124


@pytest.mark.parametrize("too", ["far", "near"])
def test_out_of_reach_clamps_and_flags_like_the_float_model(too):
    rng = np.random.default_rng(11 if too == "far" else 12)
    n = 20_000
    d_lo, d_hi = ((GEOM.reach + 1e-5, 0.44) if too == "far"
                  else (1e-3, GEOM.min_reach - 1e-5))
    foot = annulus_targets(rng, n, d_lo, d_hi, rho_min=0.01)
    bt, fl, err, miss, rho, dist, q = run(foot)
    assert bt["unreachable"].all() and fl["unreachable"].all()
    # Straight (tibia 0) or folded (tibia pi), aimed at the target: the float model's
    # pose within the CORDIC's residuals.
    want = 0.0 if too == "far" else math.pi
    assert np.abs(angle_error(q[:, 2], want)).max() <= 8 * LSB
    # gamma of a target a few millimetres from the femur joint: an LSB is a larger angle.
    ok = (rho > 0.01) & (dist > 0.01)
    assert (err[ok] <= INNER_LSB * LSB).all()
    fk_float = leg_fk(fl["angles"], GEOM)
    assert np.linalg.norm(leg_fk(q, GEOM) - fk_float, axis=1)[ok].max() <= FK_M


def raw_words(rng, n):
    f = CFG.length
    codes = np.stack([rng.integers(f.min_int, f.max_int + 1, n) for _ in range(3)])
    rails = np.array(np.meshgrid(*[[f.min_int, -1, 0, 1, f.max_int]] * 3)).reshape(3, -1)
    return np.concatenate([rails, codes], axis=1)


def test_every_input_word_has_the_float_models_result():
    """Raw words, the rails included: flags agree but within a micrometre of the reach
    limits (the CORDIC's rho against the exact hypot), and where the pose is well defined
    (rho >= 10 mm) the foot lands where the float model's does."""
    rng = np.random.default_rng(9)
    codes = raw_words(rng, 50_000)
    bt = leg_ik_bittrue(CFG, *codes)
    fl = leg_ik_float(CFG, *codes)
    assert not CFG.angle.saturates(bt["angles"]).any()
    target = CFG.length.to_float(codes.T)
    rho = np.hypot(target[:, 0], target[:, 1])
    dist = np.hypot(rho - GEOM.coxa, target[:, 2])
    edge = (np.abs(dist - GEOM.reach) < 1e-6) | (np.abs(dist - GEOM.min_reach) < 1e-6)
    assert np.array_equal(bt["unreachable"][~edge], fl["unreachable"][~edge])
    assert bt["unreachable"].mean() > 0.5
    q = angle_codes_to_rad(CFG, bt["angles"])
    ok = rho > 0.01
    miss = np.linalg.norm(leg_fk(q, GEOM) - leg_fk(fl["angles"], GEOM), axis=1)
    assert miss[ok].max() <= FK_M
    assert (np.abs(angle_error(q, fl["angles"]))[ok & ~edge][:, 0] <= INNER_LSB[0] * LSB).all()


def test_zero_vectors_take_angle_zero():
    """``(0, 0)`` into a vectoring: coxa on the axis, gamma with the target at the femur
    joint (both float rules: ``arctan2(0, 0) = 0``)."""
    f = CFG.length
    bt = leg_ik_bittrue(CFG, [0, 0, 0], [0, 0, 0], [0, f.max_int, f.min_int])
    assert (bt["angles"][:, 0] == 0).all()
    # A target whose r and h are 0 in the model: the femur joint itself.
    xs = np.arange(CFG.coxa_code - 4, CFG.coxa_code + 5)
    at = leg_ik_bittrue(CFG, xs, 0, 0)
    hit = at["r"] == 0
    assert hit.any()
    assert (at["gamma"][hit] == 0).all() and at["unreachable"][hit].all()
    # Folded (alpha = pi, beta = 0): femur pi, tibia pi, as the float model gives.
    pi = CFG.angle.min_int
    assert (np.abs(CFG.angle.wrap(at["angles"][hit, 1:] - pi)) <= 2).all()
    fl = leg_ik_float(CFG, xs[hit], 0, 0)
    assert np.abs(angle_error(angle_codes_to_rad(CFG, at["angles"][hit]),
                              fl["angles"])).max() <= 8 * LSB


def test_far_targets_are_halved_for_the_cordic_and_keep_their_direction():
    f = CFG.length
    x = np.array([f.max_int, f.max_int, f.min_int, 0])
    y = np.array([f.max_int, f.min_int, f.max_int, f.max_int])
    z = np.array([f.min_int, f.max_int, 0, f.min_int])
    bt = leg_ik_bittrue(CFG, x, y, z)
    assert (bt["r"] > CFG.cordic.data_in.max_int).any()
    fl = leg_ik_float(CFG, x, y, z)
    err = np.abs(angle_error(angle_codes_to_rad(CFG, bt["angles"]), fl["angles"]))
    assert err.max() <= 8 * LSB
    assert bt["unreachable"].all()


def test_quantize_foot_saturates_radially():
    far = np.array([[2.0, -1.0, 0.5]])
    x, y, z = quantize_foot(CFG, far)
    assert x[0] == CFG.length.max_int
    assert abs(y[0] + CFG.length.max_int / 2) <= 1 and abs(z[0] - CFG.length.max_int / 4) <= 1
    with pytest.raises(ValueError, match="shape"):
        quantize_foot(CFG, [1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        quantize_foot(CFG, [[np.nan, 0.0, 0.0]])


def test_config_errors():
    with pytest.raises(ValueError, match=r"sq_frac must be in \[24, 40\]"):
        LegIKConfig(sq_frac=50)
    with pytest.raises(ValueError, match="sq_frac must be an integer"):
        LegIKConfig(sq_frac=32.5)
    with pytest.raises(ValueError, match="coxa \\+ femur \\+ tibia"):
        LegIKConfig(geom=HexapodGeometry(coxa=0.1, femur=0.2, tibia=0.3, stance_reach=0.4,
                                         body_height=0.2))
    with pytest.raises(ValueError, match="geom must be a HexapodGeometry"):
        LegIKConfig(geom=0.35)
    with pytest.raises(ValueError, match="cordic.width must be >= 16"):
        LegIKConfig(cordic=CordicConfig(width=12, iterations=10, angle_width=14))
    with pytest.raises(ValueError, match="x must be an integer code"):
        leg_ik_bittrue(CFG, 1 << 30, 0, 0)


def test_format_is_registered_and_shared():
    # A fresh interpreter: `gaitcore formats` must find the format without this module.
    out = subprocess.run([sys.executable, "-c", "from gaitcore.commands.formats import "
                          "load_all_formats; print(load_all_formats()['hexik_length24'])"],
                         capture_output=True, text=True, check=True).stdout
    assert "frac_bits=24" in out and "signed=True" in out
    assert load_all_formats()["hexik_length24"] == CFG.length
    assert CFG.length.describe() == "sQ0.24" and CFG.angle.name == "angle24"
