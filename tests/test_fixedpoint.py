"""The fixed-point format module: conversion, rounding rule, saturation rails, wrapping."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st
from amaranth.hdl import Signal
from amaranth.sim import Simulator

from gaitcore.golden.fixedpoint import Fixed, ceil_log2, register, round_shift
from gaitcore.hdl import fixed as hfixed


def test_ranges_signed_and_unsigned():
    f = Fixed(True, 1, 7)
    assert (f.width, f.min_int, f.max_int) == (8, -128, 127)
    assert f.min_value == -1.0 and f.max_value == 127 / 128
    u = Fixed(False, 8, 8)
    assert (u.width, u.min_int, u.max_int) == (16, 0, 65535)
    assert u.lsb == 2 ** -8
    assert f.describe() == "sQ1.7" and u.describe() == "uQ8.8"


def test_round_half_up_rule():
    f = Fixed(True, 4, 2)  # LSB 0.25
    # Exact halves of an LSB go up (toward +inf), not away from zero.
    assert f.to_int(0.125) == 1
    assert f.to_int(-0.125) == 0
    assert f.to_int(-0.126) == -1
    assert f.to_int(0.37) == 1 and f.to_int(0.38) == 2


def test_saturation_rails():
    f = Fixed(True, 2, 6)
    assert f.to_int(100.0) == f.max_int
    assert f.to_int(-100.0) == f.min_int
    assert f.saturate(10 ** 9) == f.max_int and f.saturate(-10 ** 9) == f.min_int
    assert list(f.saturate(np.array([-1000, 0, 1000]))) == [f.min_int, 0, f.max_int]
    with pytest.raises(ValueError, match="out of range"):
        f.to_int(100.0, saturate=False)


def test_non_finite_refused():
    with pytest.raises(ValueError, match="finite"):
        Fixed(True, 2, 6).to_int(float("nan"))


@pytest.mark.parametrize("kw, match", [
    (dict(signed=True, int_bits=0, frac_bits=0), "width"),
    (dict(signed=True, int_bits=40, frac_bits=40), "width"),
    (dict(signed=1, int_bits=1, frac_bits=3), "signed"),
    (dict(signed=True, int_bits=1.5, frac_bits=3), "int_bits"),
])
def test_bad_formats_refused(kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        Fixed(**kw)


def test_wrap_is_modular():
    f = Fixed(True, 1, 7)
    assert f.wrap(128) == -128 and f.wrap(-129) == 127 and f.wrap(255) == -1
    assert list(f.wrap(np.array([128, 256, -1]))) == [-128, 0, -1]


def test_register_refuses_redefinition():
    register(Fixed(True, 3, 5, name="test_fmt_a"))
    register(Fixed(True, 3, 5, name="test_fmt_a"))
    with pytest.raises(ValueError, match="already registered"):
        register(Fixed(True, 3, 6, name="test_fmt_a"))


@given(st.integers(-(2 ** 40), 2 ** 40), st.integers(1, 20))
def test_round_shift_matches_exact_rounding(v, k):
    assert round_shift(v, k) == math.floor(v / 2 ** k + 0.5)


@given(st.floats(-3.0, 3.0, allow_nan=False))
def test_to_int_within_half_lsb(x):
    f = Fixed(True, 3, 12)
    code = f.to_int(x)
    assert abs(f.to_float(code) - x) <= f.lsb / 2


def test_ceil_log2():
    assert [ceil_log2(n) for n in (1, 2, 3, 4, 5, 20, 1024)] == [0, 1, 2, 2, 3, 5, 10]


def test_hdl_saturate_and_round_shift_match_model():
    """The Amaranth helpers compute what the model helpers compute, over every input."""
    fmt = Fixed(True, 2, 3)  # 5 bits
    a = Signal(range(-200, 200))
    sat = Signal(hfixed.shape(fmt))
    rs = Signal(range(-200, 200))
    m_sat = hfixed.saturate(a, fmt)
    m_rs = hfixed.round_shift(a, 3)
    from amaranth.hdl import Module
    m = Module()
    m.d.comb += [sat.eq(m_sat), rs.eq(m_rs)]
    sim = Simulator(m)
    seen = []

    async def tb(ctx):
        for v in range(-200, 200):
            ctx.set(a, v)
            await ctx.delay(1e-9)
            seen.append((v, ctx.get(sat), ctx.get(rs)))

    sim.add_testbench(tb)
    sim.run()
    for v, s, r in seen:
        assert s == fmt.saturate(v), v
        assert r == round_shift(v, 3), v
    # A value narrower than the format keeps its sign.
    wide = Fixed(True, 10, 0)
    narrow = Signal(range(-8, 8))
    out = Signal(hfixed.shape(wide))
    m2 = Module()
    m2.d.comb += out.eq(hfixed.saturate(narrow, wide))
    sim2 = Simulator(m2)
    seen2 = []

    async def tb2(ctx):
        for v in range(-8, 8):
            ctx.set(narrow, v)
            await ctx.delay(1e-9)
            seen2.append((v, ctx.get(out)))

    sim2.add_testbench(tb2)
    sim2.run()
    assert all(v == o for v, o in seen2), seen2
    ufmt = Fixed(False, 3, 1)
    assert hfixed.const(ufmt, 2.26).value == ufmt.to_int(2.26) == 5
