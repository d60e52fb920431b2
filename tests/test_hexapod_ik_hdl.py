"""Hexapod leg IK core against its bit-true model (bit for bit) in the Amaranth simulator
and, as Verilog, on Icarus and Verilator at the same clocks; the multiplier on its own."""

import math
import random

import numpy as np
import pytest
from amaranth.sim import Simulator

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.golden.cordic import angle_error
from gaitcore.golden.hexapod.gait import TripodGait, leg_targets
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, LEG_JOINT_KINDS
from gaitcore.golden.hexapod.ik import leg_fk
from gaitcore.golden.hexapod.ik_bittrue import (DEFAULT_LEG_IK, angle_codes_to_rad,
                                                leg_ik_bittrue, leg_ik_float, quantize_foot)
from gaitcore.hdl.hexapod.leg_ik import LegIK
from gaitcore.hdl.hexapod.multiplier import TiledMultiplier

CFG = DEFAULT_LEG_IK
GEOM = DEFAULT_HEXAPOD


def stream_case(codes, name, arch="iterative", tags=None):
    """A harness case: the core against the bit-true model on target codes (3, n)."""
    x, y, z = (np.asarray(c, dtype=np.int64) for c in codes)
    tags = np.arange(len(x)) % 8 if tags is None else np.asarray(tags)
    bt = leg_ik_bittrue(CFG, x, y, z)
    inputs = [{"tag": int(t), "x": int(a), "y": int(b), "z": int(c)}
              for t, a, b, c in zip(tags, x, y, z)]
    expected = [{"tag": int(tags[k]), "unreachable": int(bt["unreachable"][k]),
                 "angles": {j: int(bt["angles"][k, i]) for i, j in enumerate(LEG_JOINT_KINDS)}}
                for k in range(len(x))]
    return StreamCase(name=name, make_core=lambda: LegIK(CFG, arch), inputs=inputs,
                      expected=expected)


def mixed_codes(n, seed):
    """Reachable targets, targets beyond reach and too near, and raw words with rails."""
    rng = np.random.default_rng(seed)
    f = CFG.length
    k = n // 4
    d = np.concatenate([rng.uniform(GEOM.min_reach, GEOM.reach, 2 * k),
                        rng.uniform(GEOM.reach, 0.44, k), rng.uniform(0.0, GEOM.min_reach, k)])
    th = rng.uniform(-math.pi / 2, math.pi / 2, len(d))
    c = rng.uniform(-math.pi, math.pi, len(d))
    rho = GEOM.coxa + d * np.cos(th)
    foot = np.stack([rho * np.cos(c), rho * np.sin(c), d * np.sin(th)], -1)
    codes = np.stack(quantize_foot(CFG, foot))
    rails = np.array([[f.min_int, f.min_int, f.min_int], [f.max_int, f.max_int, f.max_int],
                      [f.max_int, f.min_int, f.min_int], [0, 0, 0], [0, 0, f.min_int],
                      [CFG.coxa_code, 0, 0], [-1, -1, -1], [f.min_int, 0, f.max_int]]).T
    raw = rng.integers(f.min_int, f.max_int + 1, (3, max(n - codes.shape[1] - 8, 0)))
    return np.concatenate([codes, rails, raw], axis=1)


def gait_codes(samples):
    """The gait's foot targets of all six legs, ``samples`` instants over the start from
    rest and a cycle (leg by leg at each instant, as a controller would send them)."""
    gait = TripodGait()
    t = np.linspace(0.0, 2 * gait.period, samples, endpoint=False)
    foot = leg_targets(gait, t, GEOM).reshape(-1, 3)
    return np.stack(quantize_foot(CFG, foot)), np.tile(np.arange(6), samples)


def test_amaranth_mixed_targets_with_stalls():
    codes = mixed_codes(40, seed=1)
    outs = run_amaranth(stream_case(codes, "hexik_mixed"), seed=2)
    assert len(outs) == codes.shape[1]
    assert [o["tag"] for o in outs] == [k % 8 for k in range(codes.shape[1])]
    # Both sides of the reach flag were driven.
    flags = [o["unreachable"] for o in outs]
    assert 0 < sum(flags) < len(flags)


def test_amaranth_gait_targets_of_all_six_legs_output_stalled():
    codes, legs = gait_codes(8)
    outs = run_amaranth(stream_case(codes, "hexik_gait", tags=legs), seed=4, in_stall=0.1,
                        out_stall=0.6)
    assert outs.stats["out_backpressure"] > 0
    q = angle_codes_to_rad(CFG, np.array([[o["angles"][j] for j in LEG_JOINT_KINDS]
                                          for o in outs]))
    target = CFG.length.to_float(codes.T)
    # The independent check: the core's angles put the foot on the target.
    assert np.linalg.norm(leg_fk(q, GEOM) - target, axis=1).max() <= 2e-6
    assert not any(o["unreachable"] for o in outs)


@pytest.mark.parametrize("arch", ["iterative", "pipelined"])
def test_latency_and_interval(arch):
    core = LegIK(CFG, arch)
    codes = mixed_codes(8, seed=5)[:, :4]
    outs = run_amaranth(stream_case(codes, f"hexik_timing_{arch}", arch), in_stall=0.0,
                        out_stall=0.0)
    ins, got = outs.stats["in_cycles"], outs.stats["out_cycles"]
    assert [o - i for i, o in zip(ins, got)] == [core.latency] * 4
    assert np.diff(ins).tolist() == [core.interval] * 3
    assert core.latency == {"iterative": 301, "pipelined": 146}[arch]


def test_pipelined_engines_same_bits_with_stalls():
    run_amaranth(stream_case(mixed_codes(12, seed=6), "hexik_pipelined", "pipelined"), seed=3)


def test_verilog_on_icarus_and_verilator_same_bits_same_clocks():
    """Amaranth, Icarus and Verilator: one stimulus, every transfer at the same clock."""
    codes = np.concatenate([mixed_codes(24, seed=7), gait_codes(2)[0]], axis=1)
    outs = run_backends(stream_case(codes, "hexik_verilog"),
                        ("amaranth", "icarus", "verilator"), seed=8)
    assert len(outs["verilator"]) == codes.shape[1]


@pytest.mark.slow
def test_amaranth_sweep():
    codes = np.concatenate([mixed_codes(1500, seed=9), gait_codes(40)[0]], axis=1)
    run_amaranth(stream_case(codes, "hexik_sweep"), seed=10, in_stall=0.05, out_stall=0.2)


def check_products(dut, pairs):
    """One pair a clock into ``dut``; each product ``latency`` clocks later equals a * b."""
    async def bench(ctx):
        seen = []
        for k in range(len(pairs) + dut.latency):
            a, b = pairs[k] if k < len(pairs) else (0, 0)
            ctx.set(dut.a, a)
            ctx.set(dut.b, b)
            await ctx.tick()
            if k + 1 >= dut.latency:
                seen.append(ctx.get(dut.p))
        assert seen[:len(pairs)] == [a * b for a, b in pairs]

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()


@pytest.mark.parametrize("width", [5, 17, 24, 29, 34])
def test_multiplier_products(width):
    dut = TiledMultiplier(width)
    rng = random.Random(width)
    top = (1 << width) - 1
    pairs = [(top, top), (0, top), (top, 1), (1 << (width - 1), top)]
    pairs += [(rng.getrandbits(width), rng.getrandbits(width)) for _ in range(60)]

    check_products(dut, pairs)


@pytest.mark.parametrize("width", [2, 18, 19, 35, 36, 42, 52])
def test_signed_multiplier_products(width):
    """The signed tiling (the LWPR core's 42 x 42 product): rails, -1 and random words."""
    dut = TiledMultiplier(width, signed=True)
    rng = random.Random(width)
    lo, hi = -(1 << (width - 1)), (1 << (width - 1)) - 1
    pairs = [(lo, lo), (lo, hi), (hi, hi), (0, lo), (-1, lo), (-1, -1), (hi, -1)]
    pairs += [(rng.randint(lo, hi), rng.randint(lo, hi)) for _ in range(60)]

    check_products(dut, pairs)
    with pytest.raises(ValueError, match=r"width must be in \[2, 52\] \(signed\)"):
        TiledMultiplier(53, signed=True)


def test_constructor_errors_and_port_docs():
    with pytest.raises(ValueError, match="arch must be one of"):
        LegIK(arch="fast")
    with pytest.raises(TypeError, match="config must be a LegIKConfig"):
        LegIK(config=0.35)
    with pytest.raises(ValueError, match=r"width must be in \[1, 34\]"):
        TiledMultiplier(35)
    with pytest.raises(TypeError, match="width must be an integer"):
        TiledMultiplier(17.0)
    docs = LegIK().port_docs()
    assert docs["i.payload.x"]["format"] is CFG.length
    assert docs["o.payload.angles.tibia"]["format"] is CFG.angle


def test_core_angles_match_the_float_model_on_gait_targets():
    """A second independent check beside the FK one: joint angles within the bit-true
    model's documented bound of the float model (docs/hexapod.md)."""
    codes, legs = gait_codes(2)
    outs = run_amaranth(stream_case(codes, "hexik_gait_float", tags=legs), seed=11)
    got = angle_codes_to_rad(CFG, np.array([[o["angles"][j] for j in LEG_JOINT_KINDS]
                                            for o in outs]))
    fl = leg_ik_float(CFG, *codes)["angles"]
    assert np.abs(angle_error(got, fl)).max() <= 24 * math.pi * CFG.angle.lsb
