"""The LWPR core's divider (hdl/divider.py) against the bit-true divide of
golden/lwpr_bittrue.py, on the four divisions the LWPR makes, and against exact rationals."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_cocotb
from gaitcore.golden.fixedpoint import Fixed
from gaitcore.golden.lwpr_bittrue import (ACC_DEN, ACC_NUM, BETA, KERNEL_W, RATE, SR, SS, U,
                                          U_HAT, U_NORM, W_SUM, Y, divide, divide_clocks)
from gaitcore.hdl.divider import Divider

#: (name, dividend, divisor, quotient): every division of the bit-true LWPR.
DIVISIONS = [
    # a and w are unsigned in the model; the divider takes a signed dividend and quotient
    ("rate", Fixed(True, KERNEL_W.int_bits + 1, KERNEL_W.frac_bits), W_SUM,
     Fixed(True, RATE.int_bits + 1, RATE.frac_bits)),
    ("u_hat", U, U_NORM, U_HAT),
    ("beta", SR, SS, BETA),
    ("mean", ACC_NUM, ACC_DEN, Y),
]


def operands(num: Fixed, den: Fixed, n: int, seed: int) -> list[tuple[int, int]]:
    """Rails, zero divisors, exact halves and random pairs, some with the divisor near the
    dividend (quotients in range) and some far below it (saturating)."""
    rng = np.random.default_rng(seed)
    pts = [(num.max_int, den.max_int), (num.min_int, den.max_int), (num.max_int, 1),
           (num.min_int, 1), (0, 0), (num.max_int, 0), (num.min_int, 0), (0, 5),
           (-1, 2), (1, 2), (-3, 2), (3, 6)]
    pts = [(min(max(num.min_int, a), num.max_int), min(b, den.max_int)) for a, b in pts]
    for _ in range(n):
        d = int(rng.integers(1, den.max_int + 1)) >> int(rng.integers(0, den.width))
        scale = 2.0 ** (num.frac_bits - den.frac_bits) * d * float(rng.uniform(-3, 3))
        a = int(np.clip(scale, num.min_int, num.max_int)) if rng.random() < 0.7 else \
            int(rng.integers(num.min_int, num.max_int + 1))
        pts.append((a, max(d, 0)))
    return pts


def make_case(name, num, den, out, pairs):
    expected = [{"q": divide(a, num.frac_bits, d, den.frac_bits, out)} for a, d in pairs]

    def check_float(ins, outs):
        errs = []
        for k, (i, o) in enumerate(zip(ins, outs)):
            if i["den"] == 0:
                continue
            exact = Fraction(i["num"], 2 ** num.frac_bits) / Fraction(i["den"], 2 ** den.frac_bits)
            code = exact * 2 ** out.frac_bits
            if out.min_int <= code <= out.max_int and abs(o["q"] - code) > Fraction(1, 2):
                errs.append(f"#{k}: q = {o['q']} is not within half an LSB of {float(code)}")
        return errs

    return StreamCase(name=f"divider_{name}", make_core=lambda: Divider(num, den, out),
                      inputs=[{"num": a, "den": d} for a, d in pairs], expected=expected,
                      check_float=check_float)


@pytest.mark.parametrize("name, num, den, out", DIVISIONS, ids=[d[0] for d in DIVISIONS])
def test_amaranth_equals_the_model(name, num, den, out):
    case = make_case(name, num, den, out, operands(num, den, 120, seed=len(name)))
    res = run_amaranth(case, seed=3, in_stall=0.3, out_stall=0.3)
    assert res.stats["out_backpressure"] > 0
    # some results saturate, some are in range
    qs = [e["q"] for e in case.expected]
    assert out.max_int in qs and any(out.min_int < q < out.max_int for q in qs)


def test_latency_and_interval():
    name, num, den, out = DIVISIONS[2]
    pairs = operands(num, den, 20, seed=9)
    case = make_case("timing", num, den, out, pairs)
    core = Divider(num, den, out)
    case.make_core = lambda: core          # the core whose figures are checked is the one run
    res = run_amaranth(case, in_stall=0.0, out_stall=0.0)
    ins, outs = res.stats["in_cycles"], res.stats["out_cycles"]
    assert core.latency == core.interval == divide_clocks(out) == out.width + 3
    assert {o - i for i, o in zip(ins, outs)} == {core.latency}
    assert set(np.diff(ins)) == {core.interval}


@pytest.mark.parametrize("kwargs, match", [
    ({"den": SR}, "den must be an unsigned"), ({"out": SS}, "out must be a signed"),
    ({"num": 3}, "num must be a Fixed"),
])
def test_bad_formats_are_named(kwargs, match):
    args = {"num": SR, "den": SS, "out": BETA, **kwargs}
    with pytest.raises((ValueError, TypeError), match=match):
        Divider(**args)


@pytest.mark.parametrize("simulator", ["icarus", "verilator"])
def test_generated_verilog_equals_the_model(simulator):
    """The core's Verilog, on both simulators, at the Amaranth simulator's clocks."""
    name, num, den, out = DIVISIONS[3]
    case = make_case(f"mean_{simulator}", num, den, out, operands(num, den, 60, seed=13))
    res = run_cocotb(case, simulator=simulator, seed=14)
    assert res.stats == run_amaranth(case, seed=14).stats


@settings(max_examples=10, deadline=None)
@given(st.data())
def test_any_formats(data):
    """Formats other than the LWPR's (fraction bits moving the quotient either way, unsigned
    dividends): the core still equals the model."""
    num = Fixed(data.draw(st.booleans(), label="num signed"), data.draw(st.integers(1, 12)),
                data.draw(st.integers(0, 24)))
    den = Fixed(False, data.draw(st.integers(1, 12)), data.draw(st.integers(0, 24)))
    out = Fixed(True, data.draw(st.integers(1, 10)), data.draw(st.integers(0, 20)))
    pairs = data.draw(st.lists(st.tuples(st.integers(num.min_int, num.max_int),
                                         st.integers(0, den.max_int)), min_size=1,
                               max_size=16), label="pairs")
    run_amaranth(make_case("any", num, den, out, operands(num, den, 8, seed=1) + pairs),
                 seed=2)
