"""CORDIC hardware against the bit-true model (bit for bit) and the float model (in bound),
on the Amaranth simulator and under cocotb, with random valid/ready stalls."""

import math

import numpy as np
import pytest

from gaitcore.cosim.bench.cordic import measure_timing
from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.golden.cordic import (DEFAULT_CONFIG, CordicConfig, Mode, angle_error,
                                    cordic_bittrue)
from gaitcore.golden.cordic_accuracy import DIV_MIN_DIVISOR, atan2_bound_deg
from gaitcore.hdl.cordic import Cordic


def operands(cfg: CordicConfig, n: int, seed: int, modes=tuple(Mode)):
    """Random operands over the full range, plus the range edges in every mode."""
    rng = np.random.default_rng(seed)
    f, a = cfg.data_in, cfg.angle
    edges = np.array([f.min_int, f.min_int + 1, -1, 0, 1, f.max_int])
    ex, ey = (g.ravel() for g in np.meshgrid(edges, edges))
    ez = np.resize(np.array([0, a.min_int, a.max_int, 1 << (cfg.angle_width - 2)]), ex.size)
    m = np.concatenate([rng.choice([int(v) for v in modes], n),
                        np.resize([int(v) for v in modes], ex.size)])
    x = np.concatenate([rng.integers(f.min_int, f.max_int + 1, n), ex])
    y = np.concatenate([rng.integers(f.min_int, f.max_int + 1, n), ey])
    z = np.concatenate([rng.integers(a.min_int, a.max_int + 1, n), ez])
    return m, x, y, z


def make_case(cfg, arch, n, seed, modes=tuple(Mode), hw_modes=None):
    hw_modes = tuple(Mode) if hw_modes is None else hw_modes
    m, x, y, z = operands(cfg, n, seed, modes)
    xo, yo, zo = cordic_bittrue(cfg, m, x, y, z, modes=hw_modes)
    inputs = [{"mode": int(a), "x": int(b), "y": int(c), "z": int(d)}
              for a, b, c, d in zip(m, x, y, z)]
    expected = [{"x": int(a), "y": int(b), "z": int(c)} for a, b, c in zip(xo, yo, zo)]

    def check_float(ins, outs):
        return float_errors(cfg, ins, outs)

    return StreamCase(name=f"cordic_w{cfg.width}_n{cfg.iterations}_{arch}_{seed}",
                      make_core=lambda: Cordic(cfg, arch=arch, modes=hw_modes),
                      inputs=inputs, expected=expected, check_float=check_float)


def float_errors(cfg, ins, outs):
    """Each output against numpy, within the bounds the formats give."""
    f, o, a, q = cfg.data_in, cfg.data_out, cfg.angle, cfg.quotient
    errs = []
    resid = math.atan(2.0 ** -(cfg.iterations - 1))
    for k, (i, r) in enumerate(zip(ins, outs)):
        x, y = f.to_float(i["x"]), f.to_float(i["y"])
        if i["mode"] == Mode.ROTATE:
            t = a.to_float(i["z"]) * math.pi
            ex = abs(o.to_float(r["x"]) - (x * math.cos(t) - y * math.sin(t)))
            ey = abs(o.to_float(r["y"]) - (x * math.sin(t) + y * math.cos(t)))
            if max(ex, ey) > 2 * resid + 2 ** -(cfg.width - 2):
                errs.append(f"#{k} ROTATE error {max(ex, ey):.3g}")
        elif i["mode"] == Mode.VECTOR:
            mag = math.hypot(x, y)
            if abs(o.to_float(r["x"]) - mag) > resid * mag + 2 ** -(cfg.width - 2):
                errs.append(f"#{k} VECTOR magnitude error")
            if mag > 0:
                e = abs(math.degrees(angle_error(a.to_float(r["z"]) * math.pi,
                                                 math.atan2(y, x))))
                if e > atan2_bound_deg(cfg, mag):
                    errs.append(f"#{k} VECTOR angle error {e:.3g} deg")
        else:
            if abs(x) >= DIV_MIN_DIVISOR and abs(y / x) < 2 - 2 ** -(cfg.iterations - 2):
                e = abs(q.to_float(r["z"]) - y / x)
                if e > 2.0 ** -(cfg.iterations - 1) + q.lsb:
                    errs.append(f"#{k} DIVIDE error {e:.3g}")
    return errs


@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_amaranth_default_config(arch):
    out = run_amaranth(make_case(DEFAULT_CONFIG, arch, 400, seed=1), seed=2,
                       in_stall=0.3, out_stall=0.3)
    assert len(out) == 436


@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_amaranth_small_config(arch):
    cfg = CordicConfig(width=12, iterations=10, angle_width=14)
    run_amaranth(make_case(cfg, arch, 300, seed=4), seed=5, in_stall=0.5, out_stall=0.5)


def test_single_mode_core_computes_first_mode_for_others():
    cfg = CordicConfig(width=16, iterations=14, angle_width=16)
    case = make_case(cfg, "pipelined", 200, seed=6, hw_modes=(Mode.VECTOR,))
    case.check_float = None  # other mode codes are computed as VECTOR on purpose
    run_amaranth(case, seed=7)


@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_latency_and_throughput(arch):
    cfg = DEFAULT_CONFIG
    t = measure_timing(cfg, arch, burst=40)
    assert t["latency_cycles"] == cfg.latency(arch)
    assert t["interval_cycles"] == cfg.interval(arch)
    if arch == "pipelined":
        assert t["results_per_clock"] == 1.0 and cfg.latency(arch) == cfg.iterations + 4
    assert Cordic(cfg, arch).latency == cfg.latency(arch)


@pytest.mark.parametrize("arch", ["pipelined", "iterative"])
def test_icarus_cycle_by_cycle_as_amaranth(arch):
    outs = run_backends(make_case(DEFAULT_CONFIG, arch, 200, seed=8), ("amaranth", "icarus"),
                        seed=9)
    assert len(outs["icarus"].stats["out_cycles"]) > 200   # the cases' edges too


def test_verilator_cycle_by_cycle_as_amaranth():
    run_backends(make_case(DEFAULT_CONFIG, "pipelined", 300, seed=10),
                 ("amaranth", "verilator"), seed=11)


@pytest.mark.parametrize("kw, match", [
    (dict(arch="systolic"), "arch"),
    (dict(modes=()), "modes"),
    (dict(modes=(Mode.VECTOR, Mode.VECTOR)), "modes"),
])
def test_bad_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        Cordic(DEFAULT_CONFIG, **kw)
    with pytest.raises(TypeError, match="config"):
        Cordic(config=24)
