"""The pitch estimator's core (hdl/pitch.py) equals its bit-true model bit for bit, on the
Amaranth simulator, Icarus and Verilator, cycle by cycle the same on all three: on a
swaying trunk's IMU words and on uniformly random raw words (every field's full range)."""

import random

import numpy as np

from gaitcore.cosim.verify.harness import StreamCase, run_backends
from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.golden.pitch import PitchConfig, PitchFloat, wrap_pi
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO, PITCH, PitchBitTrue
from gaitcore.hdl.pitch import Pitch

BACKENDS = ("amaranth", "icarus", "verilator")


def expected(cfg, ins):
    model = PitchBitTrue(cfg)
    return [dict(zip(("pitch", "rate"), model.step(d["gyro"], d["ax"], d["az"])))
            for d in ins]


def swaying_words(cfg, n, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / cfg.tick_hz
    theta = 0.2 * np.sin(2 * np.pi * 0.8 * t) + 0.05
    omega = np.gradient(theta, 1 / cfg.tick_hz)
    gyro = omega + 0.03 * rng.normal(size=n)
    ax = -np.sin(theta) + 0.03 * rng.normal(size=n)
    az = np.cos(theta) + 0.03 * rng.normal(size=n)
    return [{"gyro": int(GYRO.to_int(g)), "ax": int(ACCEL.to_int(x)), "az": int(ACCEL.to_int(z))}
            for g, x, z in zip(gyro, ax, az)], theta


def float_check(cfg):
    def check(ins, outs):
        f = PitchFloat(cfg)
        errs = []
        for k, (d, o) in enumerate(zip(ins, outs)):
            p, _ = f.step(GYRO.to_float(d["gyro"]), ACCEL.to_float(d["ax"]),
                          ACCEL.to_float(d["az"]))
            if abs(wrap_pi(PITCH.to_float(o["pitch"]) - p)) > 2 ** cfg.k_shift * 4e-7 + 1e-5:
                errs.append(f"sample {k}: pitch {PITCH.to_float(o['pitch'])} against float {p}")
        return errs
    return check


def test_core_tracks_a_swaying_trunk_as_the_model():
    k, m, arch = 6, 0, "iterative"
    cfg = PitchConfig(k_shift=k, rate_shift=m)
    ins, theta = swaying_words(cfg, 120, seed=k)
    case = StreamCase(f"pitch_sway_k{k}_m{m}_{arch}", lambda: Pitch(cfg, cordic_arch=arch),
                      ins, expected(cfg, ins), check_float=float_check(cfg))
    outs = run_backends(case, BACKENDS, seed=3)
    got = [PITCH.to_float(o["pitch"]) for o in outs["verilator"]]
    # after the filter's settling the estimate follows the true pitch
    assert np.max(np.abs(np.array(got[60:]) - theta[60:])) < 0.08


def test_core_on_random_raw_words_and_its_timing():
    """Another configuration (rate low-pass on, faster accelerometer pull, the pipelined
    CORDIC), on raw words."""
    cfg = PitchConfig(k_shift=4, rate_shift=2)
    core = Pitch(cfg, cordic_arch="pipelined")
    codec = PayloadCodec.from_layout(core.i.payload.shape())
    rng = random.Random(5)
    ins = [codec.unpack(rng.getrandbits(codec.width)) for _ in range(60)]
    ins += [{"gyro": GYRO.min_int, "ax": ACCEL.min_int, "az": ACCEL.min_int},
            {"gyro": GYRO.max_int, "ax": 0, "az": 0},
            {"gyro": 0, "ax": ACCEL.max_int, "az": ACCEL.max_int}]
    case = StreamCase("pitch_raw_words", lambda: Pitch(cfg, cordic_arch="pipelined"), ins,
                      expected(cfg, ins))
    outs = run_backends(case, BACKENDS, seed=4, out_stall=0.0)
    stats = outs["verilator"].stats
    assert [o - i for i, o in zip(stats["in_cycles"], stats["out_cycles"])] \
        == [core.latency] * len(ins)
    assert min(np.diff(stats["in_cycles"])) == core.interval
