"""The oscillator core on the Amaranth simulator: bit-true on every sample, float-accurate.

Twenty random parameter sets walk back to back on one simulation (each loads its own
parameters while the core is idle, with a decoy configuration offered during every walk):
start, nine gait cycles taking the nine actions in a random order with random strides and
lifts, end.  Every sample must equal the bit-true model's, lie within 0.05 mm and
0.01 degrees of the float model's, and every phase must last exactly its ticks.
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitcore.cosim.verify.oscillator import WalkScenario, check_walk, random_walk, run_amaranth
from gaitcore.golden.gait import GaitParams
from gaitcore.golden.gait_bittrue import (PHASE_BITS, POS, OscConfig, ParamCodes, encode_params,
                                          shape_code)
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.hdl.oscillator import Oscillator, cfg_payload

N_RANDOM = 20
# Walks run back to back in groups (one simulation each), so pytest-xdist can spread them.
GROUPS = 4


@pytest.mark.parametrize("group", range(GROUPS))
def test_random_walks_bit_true_and_within_float_bounds(group):
    scs = [random_walk(seed, max_ticks_half=4) for seed in range(group, N_RANDOM, GROUPS)]
    for sc, r in zip(scs, run_amaranth(scs)):
        assert sorted(sc.phis) == sorted(ACTION_PHI)
        check_walk(sc, r)


def test_default_gait_one_walk():
    """The shipped parameters at 100 Hz: four cycles left, right and straight."""
    sc = WalkScenario(GaitParams(), [7.0, -7.0, 0.0, 2.0], out_stall=0.2, max_gap=2,
                      name="default")
    check_walk(sc, run_amaranth(sc, busy_cfg=False))


def test_stop_during_start_mode_and_internal_divider():
    """No gait cycle at all (p2 straight into p5), ticks from the internal divider."""
    p = GaitParams(period=0.08, tick_rate=100.0)
    sc = WalkScenario(p, [], out_stall=0.0, tick_div=100, name="divider")
    r = run_amaranth(sc, measure=True)
    check_walk(sc, r)
    # The divider ticks every 100 cycles and every sample follows its tick
    # max_cycles_per_sample cycles later, so samples are taken 100 +- 1 cycles apart (the
    # bench waits n cycles, then one more for the transfer) and average exactly 100.
    spacing = [n + 1 for n in r.cycles_to_valid[1:]]
    assert set(spacing) <= {99, 100, 101}
    assert abs(sum(spacing) - 100 * len(spacing)) <= 1


def test_cycles_per_sample_within_stated_bound():
    sc = WalkScenario(GaitParams(period=0.08), [1.0], out_stall=0.0, max_gap=0, name="lat")
    r = run_amaranth(sc, measure=True, busy_cfg=False)
    assert not r.errors
    # Every sample takes the same clocks, at a phase start or not.
    assert set(r.cycles_to_valid) == {Oscillator().max_cycles_per_sample}


@pytest.mark.parametrize("table_bits", [3, 10])
def test_other_table_sizes_bit_true(table_bits):
    """The extremes of the fraction's split over the multiplier ports: 24 bits (17 + 7)
    with 8 segments, 17 bits (15 + 2) with 1024."""
    sc = random_walk(50 + table_bits, max_ticks_half=3)
    sc.config = OscConfig(table_bits)
    check_walk(sc, run_amaranth(sc, busy_cfg=False))


def test_rest_pose_beyond_the_rail():
    """A raw d^y of -1 m puts the right foot's rest at +1 m, one LSB past the rail: the core
    must carry it and clip the sample, as the model does, not wrap it to -1 m."""
    p = GaitParams(period=0.08)
    codes = encode_params(p)._replace(hip_y=POS.min_int)
    sc = WalkScenario(p, [0.0], codes=codes, out_stall=0.0, name="rest_rail")
    r = run_amaranth(sc, busy_cfg=False)
    assert not r.errors, r.errors[:3]
    assert {s["right"]["y"] for s in r.samples} == {POS.max_int}
    assert {s["left"]["y"] for s in r.samples} == {POS.min_int}


def test_rails_saturate_never_wrap():
    """Raw codes beyond anything valid: the ankle z sums past -1 m and must clip there."""
    p = GaitParams(period=0.08)
    good = encode_params(p)
    # d^z = 0.9 m and a lift of -0.9 m: -d^z + lift*sin(pi u) runs down to -1.8 m.
    codes = good._replace(height=POS.to_int(0.9), lift_start=POS.to_int(-0.9),
                          lift_end=POS.to_int(-0.9), sway_y=POS.max_int)
    sc = WalkScenario(p, [0.0], codes=codes, out_stall=0.0, name="rails")
    r = run_amaranth(sc, busy_cfg=False)
    assert not r.errors, r.errors[:3]
    z = np.array([[s["left"]["z"], s["right"]["z"]] for s in r.samples])
    assert z.min() == POS.min_int          # clipped at the rail, in core and model alike
    assert np.all(z <= 0)                  # never wrapped to a positive height
    wy = np.array([s["waist"]["y"] for s in r.samples])
    assert wy.max() <= POS.max_int and wy.min() >= POS.min_int


def test_overrun_flag_when_ticks_come_faster_than_samples_are_taken():
    from amaranth.sim import Simulator
    from gaitcore.cosim.verify.oscillator import cfg_codec

    dut = Oscillator()
    p = GaitParams(period=0.08)
    flags = {}

    async def tb(ctx):
        ctx.set(dut.cfg.payload.as_value(), cfg_codec().pack(cfg_payload(encode_params(p))))
        ctx.set(dut.cfg.valid, 1)
        await ctx.tick()
        ctx.set(dut.cfg.valid, 0)
        ctx.set(dut.start, 1)
        await ctx.tick()
        ctx.set(dut.start, 0)
        for _ in range(3):   # three ticks, nobody takes a sample
            ctx.set(dut.tick, 1)
            await ctx.tick()
            ctx.set(dut.tick, 0)
            await ctx.tick().repeat(30)
        flags["overrun"] = ctx.get(dut.overrun)
        flags["valid"] = ctx.get(dut.o.valid)
        flags["busy"] = ctx.get(dut.busy)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(tb)
    sim.run()
    assert flags == {"overrun": 1, "valid": 1, "busy": 1}


def test_start_ignored_until_configured():
    from amaranth.sim import Simulator
    dut = Oscillator()
    seen = {}

    async def tb(ctx):
        ctx.set(dut.start, 1)
        await ctx.tick()
        ctx.set(dut.start, 0)
        await ctx.tick()
        seen["busy"] = ctx.get(dut.busy)
        seen["ready"] = ctx.get(dut.cfg.ready)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(tb)
    sim.run()
    assert seen == {"busy": 0, "ready": 1}


# --- the sine table --------------------------------------------------------------------

@pytest.mark.parametrize("table_bits", [4, 6, 8])
def test_sine_table_accuracy_and_symmetry(table_bits):
    cfg = OscConfig(table_bits)
    angle = np.arange(0, 1 << PHASE_BITS, 997, dtype=np.int64)
    s = shape_code(cfg, angle) / 2.0 ** 18
    err = np.abs(s - np.sin(2 * np.pi * angle / 2.0 ** PHASE_BITS)).max()
    # Linear interpolation over segments of h = (pi/2) / 2**table_bits: h**2 / 8, plus
    # the rounding of the entries and of the interpolation.
    h = (np.pi / 2) / (1 << table_bits)
    assert err <= h * h / 8 + 2 * 2.0 ** -18
    q = 1 << (PHASE_BITS - 2)
    assert shape_code(cfg, np.array([0, q, 2 * q, 3 * q])).tolist() == [0, 1 << 18, 0,
                                                                         -(1 << 18)]
    a = np.arange(1, q, 12345, dtype=np.int64)
    assert np.array_equal(shape_code(cfg, a), shape_code(cfg, 2 * q - a))
    assert np.array_equal(shape_code(cfg, a), -shape_code(cfg, a + 2 * q))


# --- bad input ---------------------------------------------------------------------------

def test_bad_configuration_refused():
    with pytest.raises(ValueError, match=r"table_bits must be an integer in \[3, 10\]"):
        OscConfig(2)
    with pytest.raises(TypeError, match="config must be an OscConfig"):
        Oscillator(config=6)
    with pytest.raises(ValueError, match="tick_div must be in"):
        cfg_payload(encode_params(GaitParams()), tick_div=-1)
    with pytest.raises(ValueError, match="out_stall must be in"):
        WalkScenario(GaitParams(), [0.0], out_stall=1.0)
    with pytest.raises(ValueError, match="phi must be in"):
        WalkScenario(GaitParams(), [12.0])
    assert isinstance(encode_params(GaitParams()), ParamCodes)


@pytest.mark.slow
def test_many_longer_random_walks():
    """Forty walks with up to 20 ticks a half phase and twelve gait cycles each."""
    scs = [random_walk(1000 + seed, max_ticks_half=20, cycles=12) for seed in range(40)]
    for sc, r in zip(scs, run_amaranth(scs)):
        check_walk(sc, r)


def test_bench_oscillator_quick(tmp_path):
    import json

    from gaitcore.cli import main
    out = tmp_path / "osc.json"
    assert main(["bench", "--quick", "oscillator", "--json", str(out)]) == 0
    fig = json.loads(out.read_text())
    assert fig["cycles_per_sample"] == Oscillator().max_cycles_per_sample
    assert 0 < fig["pos_max_err_mm"] <= 0.05 and 0 < fig["yaw_max_err_deg"] <= 0.01
    assert fig["table_sweep"]["6"]["pos_max_err_mm"] < fig["table_sweep"]["3"]["pos_max_err_mm"]
