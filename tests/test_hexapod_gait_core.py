"""The steered gait's bit-true model (golden/hexapod/steering_bittrue.py) against the float
model, and its core (hdl/hexapod/gait.py) against the bit-true model bit for bit, in the
Amaranth simulator and, as Verilog, on Icarus and Verilator at the same clocks."""

import numpy as np
import pytest

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.golden.hexapod.gait import TripodGait, leg_targets
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.ik_bittrue import leg_ik_bittrue
from gaitcore.golden.hexapod.navigation_bittrue import NAV_STEP
from gaitcore.golden.hexapod.steering import steered_offsets
from gaitcore.golden.hexapod.steering_bittrue import (DEFAULT_STEERED_GAIT, OFFSET_BOUND_M,
                                                      SteeredGaitConfig, foot_targets_bittrue,
                                                      phase_codes, steered_iteration_bittrue,
                                                      steered_sample_bittrue)
from gaitcore.hdl.hexapod.gait import SteeredGait

CFG = DEFAULT_STEERED_GAIT
LAM = CFG.gait.stroke
TRIPOD = (np.array([0, 1, 0, 1, 0, 1], bool), np.array([1, 0, 1, 0, 1, 0], bool))


def reachable_strokes(rng):
    ang = rng.uniform(-np.pi, np.pi, 6)
    r = rng.uniform(0.0, LAM, 6)
    return NAV_STEP.to_int(np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1))


def float_targets(cfg, p, dz):
    """The leg-frame targets from float offsets, as sim/hexapod/steered.py builds them."""
    out = np.zeros((6, 3))
    for j, (neutral, fwd, left) in enumerate(cfg.mounts):
        t = cfg.length.to_float(np.array(neutral))
        t[fwd[0]] += fwd[1] * p[j, 0]
        t[left[0]] += left[1] * p[j, 1]
        t[2] += dz[j]
        out[j] = t
    return out


def test_bit_true_offsets_match_the_float_model_within_the_bound():
    """Random reachable strokes, start offsets and leg states, every sample: the offsets,
    lifts and leg-frame targets against steered_offsets on the same input codes."""
    rng = np.random.default_rng(1)
    worst = worst_t = 0.0
    for _ in range(80):
        s = reachable_strokes(rng)
        p0 = CFG.offset.to_int(rng.uniform(-LAM / 2, LAM / 2, (6, 2)))
        pro = rng.integers(0, 2, 6).astype(bool)
        for k, u in enumerate(phase_codes(CFG), 1):
            p, dz = steered_sample_bittrue(CFG, pro, p0, s, int(u))
            pf, dzf = steered_offsets(CFG.gait, pro, CFG.offset.to_float(p0),
                                      NAV_STEP.to_float(s), k / CFG.samples)
            worst = max(worst, np.abs(CFG.offset.to_float(p) - pf).max(),
                        np.abs(CFG.length.to_float(dz) - dzf).max())
            t = CFG.length.to_float(foot_targets_bittrue(CFG, p, dz))
            worst_t = max(worst_t, np.abs(t - float_targets(CFG, pf, dzf)).max())
    assert worst <= OFFSET_BOUND_M
    assert worst_t <= OFFSET_BOUND_M + CFG.length.lsb


def test_straight_command_follows_the_tripod_gaits_periodic_path():
    """Alternating tripods under the straight command: from the second iteration on, the
    bit-true targets are gait.py's periodic leg targets (a stroke exact in hexnav_step)."""
    gait = TripodGait(stride=2 * 13107 / (1 << NAV_STEP.frac_bits))
    cfg = SteeredGaitConfig(gait=gait)
    s = np.tile([NAV_STEP.to_int(gait.stroke), 0], (6, 1))
    p0 = np.zeros((6, 2), np.int64)
    t_iter = gait.transfer_time
    worst = 0.0
    for it in range(4):
        tg, p0 = steered_iteration_bittrue(cfg, TRIPOD[it % 2], p0, s)
        if it:
            t = t_iter * (it + np.arange(1, cfg.samples + 1) / cfg.samples)
            ref = leg_targets(gait, t, cfg.ik.geom, from_rest=False)
            worst = max(worst, np.abs(cfg.length.to_float(tg) - ref).max())
    assert worst <= 2 * OFFSET_BOUND_M


def test_steered_targets_stay_in_the_leg_iks_reach():
    """Ten iterations of random reachable strokes and tripods: the leg IK (bit-true) never
    flags a target of the gait's."""
    rng = np.random.default_rng(2)
    p0 = np.zeros((6, 2), np.int64)
    for it in range(10):
        tg, p0 = steered_iteration_bittrue(CFG, TRIPOD[it % 2], p0, reachable_strokes(rng))
        res = leg_ik_bittrue(CFG.ik, *tg.reshape(-1, 3).T)
        assert not res["unreachable"].any()


def test_phase_codes_are_exact_and_end_at_one():
    u = phase_codes(CFG)
    f = CFG.phase.frac_bits
    assert u[-1] == 1 << f and len(u) == CFG.samples
    assert np.all(np.abs(u / (1 << f) - np.arange(1, CFG.samples + 1) / CFG.samples)
                  <= 0.5 / (1 << f))


def commands(cfg, n, seed, raw=False):
    """Commands (restart, leg states, strokes) and the targets the model gives; the first
    restarts, later ones restart at random; ``raw``: any stroke words, the rails first."""
    rng = np.random.default_rng(seed)
    inputs, expected = [], []
    p0 = np.zeros((6, 2), np.int64)
    for k in range(n):
        s = rng.integers(NAV_STEP.min_int, NAV_STEP.max_int + 1, (6, 2)) if raw \
            else reachable_strokes(rng)
        if raw and k == 0:
            s[:3] = [[NAV_STEP.min_int, NAV_STEP.max_int], [NAV_STEP.max_int] * 2,
                     [NAV_STEP.min_int] * 2]
        pro = rng.integers(0, 2, 6).astype(bool)
        restart = int(k == 0 or rng.random() < 0.3)
        if restart:
            p0 = np.zeros((6, 2), np.int64)
        tg, p0 = steered_iteration_bittrue(cfg, pro, p0, s)
        inputs.append({"restart": restart,
                       "protract": int(sum(int(b) << j for j, b in enumerate(pro))),
                       "strokes": {str(j): {"x": int(s[j, 0]), "y": int(s[j, 1])}
                                   for j in range(6)}})
        expected += [{"tag": j, "x": int(t[0]), "y": int(t[1]), "z": int(t[2])}
                     for sample in tg for j, t in enumerate(sample)]
    return inputs, expected


def gait_case(cfg, n, seed, name, raw=False):
    inputs, expected = commands(cfg, n, seed, raw)
    return StreamCase(name=name, make_core=lambda: SteeredGait(cfg), inputs=inputs,
                      expected=expected)


SHORT = SteeredGaitConfig(samples=3)


def test_amaranth_reachable_commands_with_stalls():
    outs = run_amaranth(gait_case(SHORT, 6, seed=3, name="hexgait_reach"), seed=4,
                        out_stall=0.5)
    assert len(outs) == 6 * 3 * 6 and outs.stats["out_backpressure"] > 0


def test_amaranth_raw_stroke_words_saturate_as_the_model():
    case = gait_case(SHORT, 4, seed=5, name="hexgait_raw", raw=True)
    lo, hi = CFG.length.min_int, CFG.length.max_int
    assert any(v in (lo, hi) for e in case.expected for v in (e["x"], e["y"]))
    run_amaranth(case, seed=6)


def test_amaranth_default_iteration_and_sample_clocks():
    """The registered configuration (25 samples): one iteration bit for bit, then the
    clocks a sample takes with the output always ready."""
    run_amaranth(gait_case(CFG, 1, seed=7, name="hexgait_default"), seed=8)
    outs = run_amaranth(gait_case(SHORT, 1, seed=9, name="hexgait_timing"), in_stall=0.0,
                        out_stall=0.0)
    got = np.array(outs.stats["out_cycles"]).reshape(3, 6)
    core = SteeredGait(SHORT)
    assert np.diff(got[:, 0]).tolist() == [core.sample_clocks] * 2
    assert np.diff(got, axis=1).ravel().tolist() == [core.leg_clocks] * 15
    assert got[0, 0] - outs.stats["in_cycles"][0] == core.latency
    assert SteeredGait(CFG).sample_clocks == 393


def test_amaranth_interval_between_commands():
    """Two commands back to back, the output always ready: the second is taken
    ``interval`` clocks after the first."""
    outs = run_amaranth(gait_case(SHORT, 2, seed=12, name="hexgait_interval"), in_stall=0.0,
                        out_stall=0.0)
    assert np.diff(outs.stats["in_cycles"]).tolist() == [SteeredGait(SHORT).interval]


def test_verilog_on_icarus_and_verilator_same_bits_same_clocks():
    cfg = SteeredGaitConfig(samples=2)
    outs = run_backends(gait_case(cfg, 3, seed=10, name="hexgait_verilog", raw=True),
                        ("amaranth", "icarus", "verilator"), seed=11)
    assert len(outs["verilator"]) == 3 * 2 * len(LEGS)


def test_config_errors():
    with pytest.raises(ValueError, match="samples must be an integer"):
        SteeredGaitConfig(samples=0)
    with pytest.raises(ValueError, match="gait must be a TripodGait"):
        SteeredGaitConfig(gait=0.5)
    with pytest.raises(TypeError, match="config must be a SteeredGaitConfig"):
        SteeredGait(CFG.gait)
