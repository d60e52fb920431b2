"""Rounded square root: the bit-true model against integer math, the cores against the model
(Amaranth simulator, Icarus, Verilator) with random stalls, throughput and bad parameters."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_cocotb
from gaitcore.golden.isqrt import (MAX_WIDTH, MIN_WIDTH, IsqrtConfig, isqrt_bittrue,
                                   isqrt_float, isqrt_round)
from gaitcore.hdl.isqrt import Isqrt

ARCHS = ["pipelined", "iterative"]


def is_rounded_root(x: int, r: int) -> bool:
    """``|r - sqrt(x)| <= 1/2`` decided exactly: ``(2r - 1)**2 <= 4x <= (2r + 1)**2``.

    No square root is taken, so this is independent of both the model and the hardware.
    For ``r = 0`` the lower bound holds trivially (squaring would flip it).
    """
    return r >= 0 and (r == 0 or (2 * r - 1) ** 2 <= 4 * x) and 4 * x <= (2 * r + 1) ** 2


def edges(width: int) -> list[int]:
    """Range edges and the places where rounding or the floor root changes."""
    top = (1 << width) - 1
    pts = {0, 1, 2, 3, top, top - 1}
    for k in {1, 2, 3, math.isqrt(top) // 2, math.isqrt(top) - 1, math.isqrt(top)}:
        for v in (k * k - 1, k * k, k * k + 1, k * k + k, k * k + k + 1):
            pts.add(v)
    return sorted(v for v in pts if 0 <= v <= top)


def radicands(width: int, n: int, seed: int) -> list[int]:
    rng = np.random.default_rng(seed)
    rand = rng.integers(0, 1 << width, n, dtype=np.int64, endpoint=False)
    return edges(width) + [int(v) for v in rand]


def make_case(width: int, arch: str, xs: list[int], tag: str) -> StreamCase:
    cfg = IsqrtConfig(width)

    def check_float(ins, outs):
        ref = isqrt_float([d["x"] for d in ins])
        return [f"#{k}: r = {o['r']} is {abs(o['r'] - s):.3f} from sqrt({i['x']}) = {s:.3f}"
                for k, (i, o, s) in enumerate(zip(ins, outs, ref)) if abs(o["r"] - s) > 0.5]

    return StreamCase(
        name=f"isqrt_w{width}_{arch}_{tag}",
        make_core=lambda: Isqrt(cfg, arch),
        inputs=[{"x": x} for x in xs],
        expected=[{"r": int(r)} for r in isqrt_bittrue(cfg, xs)],
        check_float=check_float)


# --- bit-true model -------------------------------------------------------------------------

@pytest.mark.parametrize("width", range(MIN_WIDTH, 15))
def test_model_exhaustive_small_widths(width):
    cfg = IsqrtConfig(width)
    xs = np.arange(1 << width)
    got = isqrt_bittrue(cfg, xs)
    assert [int(r) for r in got] == [isqrt_round(int(x)) for x in xs]
    assert all(is_rounded_root(int(x), int(r)) for x, r in zip(xs, got))
    assert int(got.max()) <= cfg.root.max_int
    if width % 2 == 0:
        # The largest radicand rounds up to 2**(width/2): one bit beyond the floor root.
        assert int(got[-1]) == 1 << (width // 2)


@pytest.mark.parametrize("width", [31, 32, 47, MAX_WIDTH])
def test_model_random_and_edges_wide(width):
    cfg = IsqrtConfig(width)
    xs = radicands(width, 20000, seed=width)
    got = isqrt_bittrue(cfg, xs)
    for x, r in zip(xs, got):
        assert is_rounded_root(x, int(r)), (x, int(r))
        assert int(r) == isqrt_round(x)
    assert int(got.max()) <= cfg.root.max_int


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_model_property(data):
    width = data.draw(st.integers(MIN_WIDTH, MAX_WIDTH), label="width")
    x = data.draw(st.integers(0, (1 << width) - 1), label="x")
    r = int(isqrt_bittrue(IsqrtConfig(width), [x])[0])
    assert r == isqrt_round(x)
    assert is_rounded_root(x, r)
    assert r <= IsqrtConfig(width).root.max_int


def test_model_refuses_out_of_range():
    cfg = IsqrtConfig(8)
    with pytest.raises(ValueError, match="x must be"):
        isqrt_bittrue(cfg, [256])
    with pytest.raises(ValueError, match="x must be"):
        isqrt_bittrue(cfg, [-1])
    with pytest.raises(ValueError, match="x must be >= 0"):
        isqrt_round(-1)


@pytest.mark.parametrize("width, err", [(1, ValueError), (MAX_WIDTH + 1, ValueError),
                                        (0, ValueError), (8.5, TypeError), ("8", TypeError)])
def test_bad_width(width, err):
    with pytest.raises(err, match="width"):
        IsqrtConfig(width)


def test_bad_core_parameters():
    with pytest.raises(ValueError, match="arch"):
        Isqrt(IsqrtConfig(8), "systolic")
    with pytest.raises(TypeError, match="config"):
        Isqrt(8)
    with pytest.raises(ValueError, match="arch"):
        IsqrtConfig(8).latency("systolic")


def test_formats_from_config():
    for width in (2, 7, 8, 32):
        cfg = IsqrtConfig(width)
        core = Isqrt(cfg)
        assert core.i.payload.x.shape().width == cfg.radicand.width == width
        assert core.o.payload.r.shape().width == cfg.root.width == width // 2 + 1
        assert not cfg.radicand.signed and not cfg.root.signed


# --- hardware against the model ---------------------------------------------------------

@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("width", [2, 3, 7, 8])
def test_amaranth_exhaustive(width, arch):
    xs = list(range(1 << width))
    run_amaranth(make_case(width, arch, xs, "all"), seed=width)


@pytest.mark.parametrize("arch", ARCHS)
def test_amaranth_wide(arch):
    out = run_amaranth(make_case(32, arch, radicands(32, 600, seed=1), "rand"), seed=2,
                       in_stall=0.4, out_stall=0.4)
    assert out.stats["out_backpressure"] > 0 and out.stats["in_idle"] > 0


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("width", [21, MAX_WIDTH])
def test_amaranth_other_widths(width, arch):
    run_amaranth(make_case(width, arch, radicands(width, 200, seed=3), "rand"), seed=4)


@settings(max_examples=12, deadline=None)
@given(st.data())
def test_amaranth_any_width(data):
    """Every width, even or odd, up to the model's limit: the cores equal the model."""
    width = data.draw(st.integers(MIN_WIDTH, MAX_WIDTH), label="width")
    arch = data.draw(st.sampled_from(ARCHS), label="arch")
    xs = data.draw(st.lists(st.integers(0, (1 << width) - 1), min_size=1, max_size=24),
                   label="xs")
    run_amaranth(make_case(width, arch, edges(width)[-6:] + xs, "hyp"), seed=width)


@pytest.mark.parametrize("arch", ARCHS)
def test_icarus(arch):
    out = run_cocotb(make_case(32, arch, radicands(32, 400, seed=5), "rand"),
                     simulator="icarus", seed=6)
    assert out.stats["out_backpressure"] > 0


@pytest.mark.parametrize("arch", ARCHS)
def test_verilator(arch):
    case = make_case(32, arch, radicands(32, 400, seed=7), "rand")
    out = run_cocotb(case, simulator="verilator", seed=8)
    # Same seed, same cycle-by-cycle behaviour as the Amaranth simulator.
    assert out.stats == run_amaranth(case, seed=8).stats


# --- timing --------------------------------------------------------------------------------

@pytest.mark.parametrize("arch", ARCHS)
def test_latency_and_interval(arch):
    """With no stalls: inputs are taken every `interval` clocks and each result is ready
    `latency` clocks after its input (pipelined: one result per clock)."""
    cfg = IsqrtConfig(32)
    n = 40
    out = run_amaranth(make_case(32, arch, radicands(32, n, seed=9), "timing"),
                       in_stall=0.0, out_stall=0.0)
    core = Isqrt(cfg, arch)
    ins, outs = out.stats["in_cycles"], out.stats["out_cycles"]
    assert len(ins) == len(outs) == len(edges(32)) + n
    assert set(np.diff(ins)) == {core.interval}
    assert set(np.diff(outs)) == {core.interval}
    assert {o - i for i, o in zip(ins, outs)} == {core.latency}
    if arch == "pipelined":
        assert core.interval == 1 and core.latency == cfg.digits
    else:
        assert core.interval == cfg.digits + 3


def test_pipelined_throughput_under_cocotb():
    """One result per clock holds in the generated Verilog too."""
    out = run_cocotb(make_case(16, "pipelined", radicands(16, 100, seed=10), "timing"),
                     simulator="icarus", in_stall=0.0, out_stall=0.0)
    outs = out.stats["out_cycles"]
    assert list(np.diff(outs)) == [1] * (len(outs) - 1)
