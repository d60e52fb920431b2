"""IK core against the bit-true model (bit for bit) and the float model (in bound), in the
Amaranth simulator and under cocotb, with random valid/ready stalls."""

import math

import numpy as np
import pytest

from gaitcore.cosim.bench.ik import stimulus, stream_case
from gaitcore.cosim.verify.harness import run_amaranth, run_backends, run_cocotb
from gaitcore.golden.cordic import angle_error
from gaitcore.golden.ik_bittrue import DEFAULT_IK, angle_codes_to_rad, ik_float, quantize_inputs
from gaitcore.golden.shared.geometry import JOINTS
from gaitcore.hdl.ik import LegIK


def mixed_codes(n, seed):
    """Reachable, boundary and beyond-reach points plus gait-workspace grid corners."""
    stim = stimulus(DEFAULT_IK, n, 3, seed)
    codes, sides = [], []
    for region, share in (("random", 0.5), ("boundary", 0.2), ("beyond", 0.2), ("grid", 0.1)):
        L, yaw, side = stim[region]
        k = max(int(n * share), 1)
        codes.append(np.stack(quantize_inputs(DEFAULT_IK, L[:k], yaw[:k])))
        sides.append(side[:k])
    return np.concatenate(codes, axis=1), np.concatenate(sides)


def raw_codes(n, seed):
    """Random raw input words: every bit pattern is possible, most are far out of reach."""
    rng = np.random.default_rng(seed)
    f, a = DEFAULT_IK.length, DEFAULT_IK.angle
    lx, ly, lz = (rng.integers(f.min_int, f.max_int + 1, n) for _ in range(3))
    lz[:6] = [0, -1, f.min_int, f.max_int, 1, 0]
    lx[:6] = [0, f.max_int, f.min_int, f.max_int, 0, f.min_int]
    yaw = rng.integers(a.min_int, a.max_int + 1, n)
    yaw[:2] = [a.min_int, a.max_int]
    return np.stack([lx, ly, lz, yaw]), rng.integers(0, 2, n)


def check_against_float(codes, side, outs):
    """The core's outputs against the float golden model on every input word."""
    lx, ly, lz, yaw = codes
    fl = ik_float(DEFAULT_IK, lx, ly, lz, yaw, side)
    got = np.array([[o["angles"][j] for j in JOINTS] for o in outs])
    goals = np.array([[o["goals"][j] for j in JOINTS] for o in outs])
    flags = np.array([o["unreachable"] for o in outs], dtype=bool)
    err = np.degrees(np.abs(angle_error(angle_codes_to_rad(DEFAULT_IK, got), fl["angles"])))
    assert err.max() <= 0.01
    assert np.abs(goals - fl["goals"]).max() <= 1
    assert np.array_equal(flags, fl["unreachable"])
    assert flags[lz < DEFAULT_IK.lz_min].all()


@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_amaranth_mixed_points(arch):
    n = 80 if arch == "pipelined" else 40
    codes, side = mixed_codes(n, seed=21)
    outs = run_amaranth(stream_case(DEFAULT_IK, arch, codes, side, f"ik_mixed_{arch}"),
                        seed=3)
    assert len(outs) == codes.shape[1]
    assert [o["side"] for o in outs] == list(side)
    check_against_float(codes, side, outs)


def test_amaranth_raw_words_never_garbage():
    codes, side = raw_codes(60, seed=8)
    outs = run_amaranth(stream_case(DEFAULT_IK, "pipelined", codes, side, "ik_raw_words"),
                        seed=4, in_stall=0.1, out_stall=0.5)
    for o in outs:
        assert all(0 <= o["goals"][j] <= 4095 for j in JOINTS)
        a = DEFAULT_IK.angle
        assert all(a.min_int <= o["angles"][j] <= a.max_int for j in JOINTS)
    check_against_float(codes, side, outs)


def test_amaranth_one_lane_pipelined_and_three_lanes():
    codes, side = mixed_codes(20, seed=5)
    for lanes in (1, 3):
        run_amaranth(stream_case(DEFAULT_IK, "pipelined", codes, side, f"ik_lanes{lanes}",
                                 lanes=lanes), seed=lanes)


def test_cocotb_icarus():
    codes, side = mixed_codes(150, seed=31)
    outs = run_backends(stream_case(DEFAULT_IK, "pipelined", codes, side, "ik_icarus"),
                        ("amaranth", "icarus"), seed=6)["icarus"]
    check_against_float(codes, side, outs)


def test_cocotb_verilator():
    """One Verilator run (its build takes about a minute); the sweep is marked slow."""
    codes, side = mixed_codes(300, seed=41)
    raw, raw_side = raw_codes(100, seed=42)
    codes = np.concatenate([codes, raw], axis=1)
    side = np.concatenate([side, raw_side])
    outs = run_backends(stream_case(DEFAULT_IK, "pipelined", codes, side, "ik_verilator"),
                        ("amaranth", "verilator"), seed=7)["verilator"]
    check_against_float(codes, side, outs)


def test_cocotb_icarus_iterative():
    """Also the regression test of the Icarus time-zero fix (cosim.verilog.icarus_time_zero):
    without it the iterative CORDIC's first operation iterates on X."""
    codes, side = mixed_codes(10, seed=33)
    run_backends(stream_case(DEFAULT_IK, "iterative", codes, side, "ik_icarus_iterative"),
                 ("amaranth", "icarus"), seed=8)


@pytest.mark.slow
@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_amaranth_thousands_of_points(arch):
    codes, side = mixed_codes(3000, seed=51)
    outs = run_amaranth(stream_case(DEFAULT_IK, arch, codes, side, f"ik_slow_{arch}"),
                        seed=8, in_stall=0.0, out_stall=0.1)
    check_against_float(codes, side, outs)


@pytest.mark.slow
def test_cocotb_verilator_sweep():
    codes, side = mixed_codes(20_000, seed=61)
    run_cocotb(stream_case(DEFAULT_IK, "pipelined", codes, side, "ik_verilator_sweep"),
               simulator="verilator", seed=9)


def test_constructor_errors():
    with pytest.raises(ValueError, match="arch must be one of"):
        LegIK(arch="fast")
    with pytest.raises(ValueError, match=r"lanes must be in \[1, 4\]"):
        LegIK(lanes=0)
    with pytest.raises(TypeError, match="config must be an IKConfig"):
        LegIK(config=math.pi)
    assert LegIK().lanes == 2 and LegIK(arch="iterative").lanes == 1
    docs = LegIK().port_docs()
    assert docs["o.payload.goals.knee"]["unit"] == "tick"
