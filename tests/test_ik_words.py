"""Every IK input word has defined behaviour (issue 13, point 5): far targets saturate
radially, ``Lz`` below ``MIN_LZ`` saturates at it, a foot at the hip is flagged, in the float
model, the bit-true model and the core (Amaranth simulator, Icarus), all checked against
geometry computed here; random raw words on the core equal the model and the float model."""

import json
import math

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.bench.ik import stream_case
from gaitcore.cosim.verify.harness import run_amaranth, run_backends
from gaitcore.golden.cordic import angle_error
from gaitcore.golden.ik import MIN_LZ, forward_kinematics, leg_ik
from gaitcore.golden.ik_bittrue import (DEFAULT_IK, angle_codes_to_rad, ik_bittrue, ik_float,
                                        quantize_inputs)
from gaitcore.golden.shared.geometry import DEFAULT_LEG, JOINTS

CFG = DEFAULT_IK
F = CFG.length
MAX, MIN = F.max_int, F.min_int
LT, LC = DEFAULT_LEG.thigh, DEFAULT_LEG.calf
MAX_ERR_DEG = 0.01

# The issue's words (codes): a far target whose Lz' was clipped at 0.5 m (hip pitch 45 for
# 35.26 degrees), Lz <= 0 inside reach (roll 108 degrees), a foot 10 um from the hip (20-39
# degrees off), and the edges of each rule.
FAR_WORDS = [(MAX, MIN, MAX), (MAX, MAX, MAX), (MIN, 0, MAX), (MIN, MIN, 1 << 22),
             (1 << 22, 0, 1 << 22), ((1 << 22) - 1, 0, (1 << 22) - 1), (MAX, 0, 0)]
LOW_WORDS = [(0, 0, -1000), (100_000, 200_000, -1000), (0, 0, MIN), (3 << 20, -(1 << 20), 0),
             (1 << 21, 0, CFG.lz_min - 1), (MAX, 12_345, -5)]
NEAR_WORDS = [(160, 30, 50), (0, 0, 0), (0, 0, 1), (-170, 100, 3), (1000, -1500, 300)]
EDGE_WORDS = [(1 << 21, 1 << 20, CFG.lz_min), (0, 0, CFG.lz_min)]   # at MIN_LZ: solved as is


def expected_target(L):
    """Where the ankle must go, from plain geometry: ``Lz`` raised to ``MIN_LZ``, then a
    target beyond reach scaled onto the reach sphere along its direction."""
    L = np.array(L, dtype=np.float64)
    L[..., 2] = np.maximum(L[..., 2], MIN_LZ)
    peak = np.max(np.abs(L), axis=-1, keepdims=True)
    u = L / peak
    r = peak[..., 0] * np.linalg.norm(u, axis=-1)
    far = (r > DEFAULT_LEG.reach)[..., None]
    return np.where(far, u / np.linalg.norm(u, axis=-1, keepdims=True) * DEFAULT_LEG.reach, L)


def straight_leg_angles(L):
    """A straight leg aimed at ``L`` (yaw 0): roll, hip pitch, knee, ankle pitch."""
    lx, ly, lz = L
    roll = math.atan2(ly, lz)
    pitch = math.atan2(lx, math.hypot(ly, lz))
    return np.array([0.0, roll, pitch, 0.0, -pitch, roll])


def words(*groups):
    codes = np.array([w for g in groups for w in g], dtype=np.int64).T
    rng = np.random.default_rng(len(codes[0]))
    yaw = np.zeros(len(codes[0]), dtype=np.int64)
    yaw[::3] = rng.integers(CFG.angle.min_int, CFG.angle.max_int + 1, len(yaw[::3]))
    return np.vstack([codes, yaw]), np.arange(len(yaw)) % 2


def deg_err(codes_out, rad):
    return np.degrees(np.abs(angle_error(angle_codes_to_rad(CFG, codes_out), rad)))


def check_float(codes, side, angles, goals, flags):
    """Angle codes, goals and flags of the bit-true model or the core against the float
    model on the same codes; the flags are also checked against the rules directly."""
    lx, ly, lz, yaw = codes
    fl = ik_float(CFG, lx, ly, lz, yaw, side)
    assert deg_err(angles, fl["angles"]).max() <= MAX_ERR_DEG
    assert np.abs(goals - fl["goals"]).max() <= 1
    assert np.array_equal(flags, fl["unreachable"])
    L = F.to_float(np.stack([lx, ly, np.maximum(lz, CFG.lz_min)], axis=-1))
    r = np.linalg.norm(L, axis=-1)
    assert np.array_equal(flags, (lz < CFG.lz_min) | (r > DEFAULT_LEG.reach))


# --- float model ------------------------------------------------------------------------
@pytest.mark.parametrize("k", [1.0, 3.0, 1e100, 1.7e308])
def test_float_far_target_keeps_its_direction(k):
    L = np.array([0.5, -0.5, 0.5]) * k
    angles, unreachable = leg_ik(L)
    assert unreachable
    np.testing.assert_allclose(angles, straight_leg_angles([1, -1, 1]), atol=1e-9)
    assert math.degrees(angles[2]) == pytest.approx(35.2644, abs=1e-4)
    np.testing.assert_allclose(forward_kinematics(angles), expected_target(L), atol=1e-12)


def test_float_1e308_is_a_straight_leg_forward():
    angles, unreachable = leg_ik([1e308, 0.0, 0.19])
    assert unreachable
    np.testing.assert_allclose(angles, straight_leg_angles([1.0, 0.0, 0.0]), atol=1e-9)
    np.testing.assert_allclose(forward_kinematics(angles), [DEFAULT_LEG.reach, 0, 0],
                               atol=1e-12)


@pytest.mark.parametrize("L", [(0.05, 0.03, -0.1), (0.1, -0.02, 0.0), (0.0, 0.0, -0.3),
                               (0.2, 0.1, 0.01), (0.05, 0.0, MIN_LZ * 0.999),
                               (0.0, 0.0, -1e300), (1e-5, 0.0, 0.0), (0.0, 0.0, 0.0)])
def test_float_low_lz_saturates_at_min_lz(L):
    angles, unreachable = leg_ik(L)
    assert unreachable
    np.testing.assert_allclose(forward_kinematics(angles), expected_target(L), atol=1e-12)
    assert abs(angles[1]) < math.pi / 2                    # never a roll past the horizontal


def test_float_at_min_lz_is_solved_unflagged():
    L = np.array([0.1, 0.05, MIN_LZ])
    angles, unreachable = leg_ik(L)
    assert not unreachable
    np.testing.assert_allclose(forward_kinematics(angles), L, atol=1e-12)


def test_float_foot_at_the_hip_is_the_folded_leg_at_min_lz():
    """A foot within 10 um of the hip: flagged, solved at (Lx, Ly, MIN_LZ); the knee from the
    law of cosines."""
    for L in [(1e-5, 2e-6, 3e-6), (0.0, 0.0, 0.0), (-1e-5, 6e-6, -2e-7)]:
        angles, unreachable = leg_ik(L)
        assert unreachable
        target = np.array([L[0], L[1], MIN_LZ])
        np.testing.assert_allclose(forward_kinematics(angles), target, atol=1e-12)
        r = np.linalg.norm(target)
        knee = math.pi - math.acos((LT * LT + LC * LC - r * r) / (2 * LT * LC))
        assert angles[3] == pytest.approx(knee, abs=1e-9)


# --- bit-true model -----------------------------------------------------------------------
def test_quantize_saturates_radially():
    L = np.array([[1.0, -0.3, 0.4], [-7.0, 7.0, 7.0], [1e308, 0.0, 0.19]])
    lx, ly, lz, _ = quantize_inputs(CFG, L, 0.0)
    codes = np.stack([lx, ly, lz], axis=-1)
    want = L / np.max(np.abs(L), axis=-1, keepdims=True) * F.max_value
    assert np.abs(F.to_float(codes) - want).max() <= F.lsb / 2
    assert (np.max(np.abs(codes), axis=-1) == MAX).all()


def test_bittrue_far_words_keep_their_direction():
    for w in FAR_WORDS:
        bt = ik_bittrue(CFG, *w, 0)
        assert bt["unreachable"][0]
        L = F.to_float(np.array(w[:2] + (max(w[2], CFG.lz_min),)))
        assert deg_err(bt["angles"][0], straight_leg_angles(L)).max() <= MAX_ERR_DEG
    hip_pitch = angle_codes_to_rad(CFG, ik_bittrue(CFG, MAX, MIN, MAX, 0)["angles"][0, 2])
    assert math.degrees(hip_pitch) == pytest.approx(35.2644, abs=0.01)   # was 45.0


def test_bittrue_far_float_targets_as_the_float_model():
    """A float target beyond the input format: quantised radially, the bit-true result is
    the float model's for the original target."""
    L = np.array([[1.0, -0.3, 0.4], [0.6, -0.6, 0.6], [-2.0, 0.5, 1.5]])
    codes = quantize_inputs(CFG, L, 0.1)
    bt = ik_bittrue(CFG, *codes)
    angles, unreachable = leg_ik(L, 0.1)
    assert bt["unreachable"].all() and unreachable.all()
    assert deg_err(bt["angles"], angles).max() <= MAX_ERR_DEG


def test_bittrue_low_near_and_edge_words_as_the_float_model():
    codes, side = words(LOW_WORDS, NEAR_WORDS, EDGE_WORDS, FAR_WORDS)
    bt = ik_bittrue(CFG, *codes, side)
    check_float(codes, side, bt["angles"], bt["goals"], bt["unreachable"])
    n_flagged = len(LOW_WORDS) + len(NEAR_WORDS)
    assert bt["unreachable"][:n_flagged].all()
    assert not bt["unreachable"][n_flagged:n_flagged + len(EDGE_WORDS)].any()
    roll = angle_codes_to_rad(CFG, bt["angles"][:, 1])
    assert np.abs(roll).max() < math.pi / 2


# --- core ---------------------------------------------------------------------------------
def outputs(outs):
    angles = np.array([[o["angles"][j] for j in JOINTS] for o in outs])
    goals = np.array([[o["goals"][j] for j in JOINTS] for o in outs])
    return angles, goals, np.array([o["unreachable"] for o in outs], dtype=bool)


@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_amaranth_issue_words(arch):
    codes, side = words(FAR_WORDS, LOW_WORDS, NEAR_WORDS, EDGE_WORDS)
    outs = run_amaranth(stream_case(CFG, arch, codes, side, f"ik_words_{arch}"), seed=11)
    check_float(codes, side, *outputs(outs))


def random_words(n, seed):
    """Every input field random bits over its whole word."""
    rng = np.random.default_rng(seed)
    codes = [rng.integers(MIN, MAX + 1, n) for _ in range(3)]
    codes.append(rng.integers(CFG.angle.min_int, CFG.angle.max_int + 1, n))
    return np.stack(codes), rng.integers(0, 2, n)


def test_amaranth_random_raw_words():
    codes, side = random_words(100, seed=13)
    outs = run_amaranth(stream_case(CFG, "pipelined", codes, side, "ik_random_words"),
                        seed=12, in_stall=0.2, out_stall=0.2)
    check_float(codes, side, *outputs(outs))
    assert (codes[2] < CFG.lz_min).any() and (np.abs(codes[:3]) >= 1 << 22).any()


def test_amaranth_random_raw_words_iterative():
    codes, side = random_words(16, seed=14)
    outs = run_amaranth(stream_case(CFG, "iterative", codes, side, "ik_random_words_it"),
                        seed=13, in_stall=0.2, out_stall=0.2)
    check_float(codes, side, *outputs(outs))


def test_cocotb_icarus_issue_words():
    codes, side = words(FAR_WORDS, LOW_WORDS, NEAR_WORDS, EDGE_WORDS)
    outs = run_backends(stream_case(CFG, "pipelined", codes, side, "ik_words_icarus"),
                        ("amaranth", "icarus"), seed=14)["icarus"]
    check_float(codes, side, *outputs(outs))


# --- CLI ----------------------------------------------------------------------------------
def test_cli_saturates_a_huge_target_radially_and_says_so(capsys):
    assert main(["ik", "1e308", "0", "0.19", "--bittrue"]) == 0
    captured = capsys.readouterr()
    printed = json.loads(captured.out)
    assert printed["unreachable"] is True
    assert "note: target saturated" in captured.err and "0.22" in captured.err
    want = straight_leg_angles([1.0, 0.0, 0.0])
    got = [printed["angles_rad"][j] for j in JOINTS]
    np.testing.assert_allclose(got, want, atol=1e-9)
    np.testing.assert_allclose(printed["fk_L_m"], [DEFAULT_LEG.reach, 0, 0], atol=1e-12)
    bt = printed["bittrue"]
    assert bt["unreachable"] is True
    assert bt["input_codes"] == {"lx": MAX, "ly": 0, "lz": 0, "yaw": 0}
    # The core solves its radially saturated input (0.5, 0, 0) m, with Lz raised to MIN_LZ.
    bt_want = straight_leg_angles([F.max_value, 0.0, MIN_LZ])
    bt_got = np.radians([bt["angles_deg"][j] for j in JOINTS])
    assert np.degrees(np.abs(angle_error(bt_got, bt_want))).max() <= MAX_ERR_DEG


@pytest.mark.parametrize("argv", [["0.05", "0.03", "-0.1"], ["0", "0", "0"]])
def test_cli_saturates_lz_below_min_lz_and_says_so(argv, capsys):
    assert main(["ik", *argv, "--bittrue"]) == 0
    captured = capsys.readouterr()
    printed = json.loads(captured.out)
    assert printed["unreachable"] is True and printed["bittrue"]["unreachable"] is True
    assert f"Lz below {MIN_LZ} m" in captured.err
    L = [float(v) for v in argv]
    np.testing.assert_allclose(printed["fk_L_m"], expected_target(L), atol=1e-12)
    diff = [abs(printed["bittrue"]["angles_deg"][j] - printed["angles_deg"][j]) for j in JOINTS]
    assert max(diff) <= MAX_ERR_DEG


def test_cli_reachable_target_has_no_note(capsys):
    assert main(["ik", "0.01", "0.0", "0.19"]) == 0
    assert capsys.readouterr().err == ""
