"""The bit-true LWPR (golden/lwpr_bittrue.py) against the float model (golden/lwpr.py) on the
balance task's inputs and on the 2005 paper's cross function, its saturation and its words,
and one multiply-accumulate step each against apytypes, an independent fixed-point library.

Error bound of a prediction against the float model, in LSB of lwpr_y (2**-16).  Per
query, with both maps holding the same statistics:

* the output's rounding: 0.5 (RMS 0.29);
* the input's rounding to lwpr_x (at most 2**-17 a component, in scaled units), through the
  map's slope: ||grad||_1 / 2 LSB; the float map's ||grad||_1 on the probes below is at
  most 14.5 per scaled unit, so 7.3 (RMS ||grad||_2 / sqrt(12), 1-2 at the probes' slopes);
* the kernel's 2 LSB of lwpr_kernel_w on each weight, times the spread of the local
  predictions about the mean (under 0.5), over the weights' sum (about 1 where the data
  is): 1;
* the words of the local models (24 fraction bits) through coefficients up to 10: 0.1.

That is 8.9 LSB at most and about 2 RMS: the test holds the RMS under 4 LSB. The largest
difference is larger, because the maps do not hold quite the same statistics: each sample
reaches a field with its input rounded and its weight off by up to 2 LSB (2 % of a weight
near the cut-off; 0-3 samples of a trace's 2,500 reach a field in one map only), and young
fields' third projections are ill-conditioned (SS near 1e-4, beta near 10), so the local
regressions carry these perturbations into the prediction. The float model shows that
conditioning of itself: its inputs moved by at most half an LSB of lwpr_x move its
predictions by up to 14 LSB (``gaitcore bench lwpr``, five traces). The largest difference
is held within 64 LSB (9.8e-4, 0.01 % of the map's +-4 range); measured on the five traces:
RMS 1.4-2.7 LSB, largest 9.9-41.
"""

import json
import math
from fractions import Fraction

import apytypes as apy
import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.bench.lwpr import (BALANCE_NORM, balance_config, balance_trace,
                                       cross_figures, learn_balance)
from gaitcore.golden.fixedpoint import Fixed
from gaitcore.golden.lwpr import Lwpr, LwprConfig
from gaitcore.golden.lwpr_bittrue import (BETA, D, DX, KERNEL_Q, KERNEL_W, MAX_FIELDS,
                                          MEAN_X, MEAN_Y, RATE, SR, SS, SZ, U, W_SUM, X, Y,
                                          LwprBitTrue, divide, kernel_q, mean_step,
                                          plan_clocks)

@pytest.fixture(scope="module")
def balance_run():
    return learn_balance(balance_trace(3), balance_config())[:3]


def test_balance_task_fields_and_centres_equal_the_float_model(balance_run):
    f, b, _ = balance_run
    assert len(f.fields) == len(b.fields) >= 5
    assert f.refused == b.refused
    # a centre is the input that made the field, rounded to lwpr_x: within half an LSB
    scaled = f.centres() / np.asarray(BALANCE_NORM)
    assert np.max(np.abs(b.centres() * X.lsb - scaled)) <= X.lsb / 2


def test_balance_task_predictions_within_the_bound(balance_run):
    f, b, pairs = balance_run
    rng = np.random.default_rng(4)
    xs = np.array([p[0] for p in pairs])
    probe = xs[rng.integers(0, len(xs), 400)] + rng.normal(0, 0.01, (400, 3))
    pf = np.array([f.predict(x) for x in probe])
    pb = np.array([b.predict(b.encode(x)) for x in probe]) * Y.lsb
    assert np.ptp(pf) > 1.0                       # the map has learnt something to compare
    err = pf - pb
    assert np.sqrt(np.mean(err ** 2)) < 4 * Y.lsb     # measured 2.2 LSB
    assert np.max(np.abs(err)) < 64 * Y.lsb          # measured 9.9 LSB
    # the maps' state agrees too: a field's samples differ only by those within the
    # kernel's error of the cut-off (at most 2 here), and where none do, so do its means
    for rf, fc in zip(f.fields, b.fields):
        assert abs(rf.n_data - fc.n_data) <= 2
        if rf.n_data == fc.n_data:
            assert abs(rf.b0 - fc.b0 * MEAN_Y.lsb) < 64 * Y.lsb


def test_the_float_models_own_sensitivity_to_the_input_rounding(balance_run):
    """The figure the bound above rests on: the float model given the same trace with each
    input moved by up to half an LSB of lwpr_x moves by a few LSB of lwpr_y."""
    f, _, pairs = balance_run
    rng = np.random.default_rng(8)
    g = Lwpr(f.config)
    half = X.lsb / 2 * np.asarray(BALANCE_NORM)
    for x, t in pairs:
        g.update(x + rng.uniform(-1, 1, 3) * half, t)
    probe = np.array([p[0] for p in pairs])[::7]
    d = np.array([f.predict(x) - g.predict(x) for x in probe])
    assert 0.2 * Y.lsb < np.max(np.abs(d)) < 64 * Y.lsb    # measured 2.2 LSB


def test_cross_function_beside_the_float_model():
    """tests/test_lwpr_model.py's cross function at D = 100 (cosim/bench/lwpr.py runs it on
    both maps with the same data): the bit-true map's normalised MSE equals the float
    one's within 0.001 (measured: 0.0513 both), with the same fields."""
    fig = cross_figures()
    assert fig["cross_fields_float"] == fig["cross_fields_bittrue"]
    assert fig["cross_refused_bittrue"] == 0
    assert fig["cross_nmse_bittrue"] < 0.08
    assert abs(fig["cross_nmse_bittrue"] - fig["cross_nmse_float"]) < 1e-3


def test_a_full_map_refuses_new_fields_and_counts_them():
    cfg = LwprConfig(n_in=1, init_d=100.0, max_fields=3)
    f, b = Lwpr(cfg), LwprBitTrue(cfg)
    for x in (0.0, 1.0, 2.0, 3.0, 4.0):
        f.update([x], x)
        b.update(b.encode([x]), Y.to_int(x))
    assert len(b.fields) == 3 and b.refused == f.refused == 2
    assert b.predict(b.encode([4.0])) == 0
    assert b.predict(b.encode([2.0])) == Y.to_int(2.0)     # a field's first target, exactly


@pytest.mark.parametrize("y", [Y.max_int, Y.min_int])
def test_targets_at_the_rails_give_the_rails(y):
    b = LwprBitTrue(balance_config())
    x = b.encode([0.1, 0.5, 0.0])
    for _ in range(200):
        b.update(x, y)
    # the mean output reaches the rail and never passes it
    assert abs(b.predict(x) - y) <= 2 and Y.min_int <= b.predict(x) <= Y.max_int


def test_out_of_range_inputs_saturate_to_the_rails_and_are_defined():
    b = LwprBitTrue(balance_config())
    far = b.encode([1e6, -1e6, 3.0])
    assert far == [X.max_int, X.min_int, X.max_int]
    b.update(far, Y.to_int(1e9))                  # a target past the rail saturates too
    assert b.fields[0].c == far and b.predict(far) == Y.max_int
    with pytest.raises(ValueError, match="x must be an integer code"):
        b.predict([X.max_int + 1, 0, 0])
    with pytest.raises(ValueError, match="y must be an integer code"):
        b.update([0, 0, 0], Y.min_int - 1)
    with pytest.raises(ValueError, match="x must have 3"):
        b.predict([0, 0])


def test_every_mean_stays_inside_its_format_and_between_its_samples():
    """The moving averages' a lies in (0, 1], so no mean ever saturates: each field's x0 lies
    within the inputs that field saw, on random inputs over the whole lwpr_x range."""
    rng = np.random.default_rng(7)
    b = LwprBitTrue(LwprConfig(n_in=3, init_d=0.05, max_fields=8))
    seen: dict[int, list] = {}
    for _ in range(300):
        x = [int(v) for v in rng.integers(X.min_int, X.max_int + 1, 3)]
        y = int(rng.integers(Y.min_int, Y.max_int + 1))
        ws = b.activations(x) if b.fields else np.zeros(0)
        for k in np.flatnonzero(ws > b.codes.w_cutoff):
            seen.setdefault(int(k), []).append(x)
        n_before = len(b.fields)
        b.update(x, y)
        if len(b.fields) > n_before:
            seen.setdefault(n_before, []).append(x)
    shift = MEAN_X.frac_bits - X.frac_bits
    for k, f in enumerate(b.fields):
        xs = np.asarray(seen[k]) << shift
        assert np.all(xs.min(0) <= f.x0) and np.all(f.x0 <= xs.max(0))
        assert 0 < f.W <= W_SUM.max_int
        for fmt, vals in ((U, f.u), (SS, [f.ss]), (SR, [f.sr]), (SZ, f.sz)):
            assert not np.any(fmt.saturates(np.asarray(vals)))


def test_the_divider_rounds_half_up_saturates_and_defines_zero():
    int_fmt = Fixed(True, 8, 0)
    for n, d in ((-3, 2), (3, 2), (-5, 4), (7, 3), (-7, 3), (0, 5)):
        exact = Fraction(n, d)
        assert divide(n, 0, d, 0, int_fmt) == math.floor(exact + Fraction(1, 2))
    assert divide(1 << 40, 0, 1, 0, BETA) == BETA.max_int
    assert divide(-(1 << 40), 0, 1, 0, BETA) == BETA.min_int
    assert divide(123, 0, 0, 0, BETA) == 0
    rng = np.random.default_rng(5)
    for _ in range(200):     # against exact rationals, the formats' own fraction bits
        n, d = int(rng.integers(-2**40, 2**40)), int(rng.integers(1, 2**40))
        q = Fraction(n, 2**SR.frac_bits) / Fraction(d, 2**SS.frac_bits)
        want = BETA.saturate(math.floor(q * 2**BETA.frac_bits + Fraction(1, 2)))
        assert divide(n, SR.frac_bits, d, SS.frac_bits, BETA) == want


def test_same_inputs_same_bits():
    xs = balance_trace(9, n=400)
    maps = []
    for _ in range(2):
        b = LwprBitTrue(balance_config())
        outs = [b.update(b.encode(x), Y.to_int(0.5 * x[0] + 0.1 * x[1])) for x in xs]
        maps.append((b, outs))
    (b1, o1), (b2, o2) = maps
    assert o1 == o2 and b1.fields == b2.fields and b1.refused == b2.refused
    assert b1.ops == b2.ops


def test_apytypes_agrees_on_the_kernel_sum_of_products():
    """q = sat(round(sum D dx^2)) in uQ4.16: apytypes' exact products and sum, then its
    round-half-up (TIES_POS) and saturating cast (a signed sQ5.16 holds uQ4.16's range,
    and q is never negative)."""
    rng = np.random.default_rng(11)
    dx = rng.integers(DX.min_int, DX.max_int + 1, (300, 3))
    dx[:100] >>= 10                       # most inside the kernel, the rest saturating
    d = np.array([D.to_int(25.0), D.to_int(3.7), D.to_int(100.0)])
    ours = kernel_q(dx, d)
    assert np.any(ours == KERNEL_Q.max_int) and np.any(ours < KERNEL_Q.max_int // 4)
    for row, q in zip(dx, ours):
        acc = apy.APyFixed(0, int_bits=40, frac_bits=40)
        for v, dj in zip(row, d):
            xv = apy.APyFixed(int(v) & ((1 << DX.width) - 1), int_bits=DX.int_bits,
                              frac_bits=DX.frac_bits)
            dv = apy.APyFixed(int(dj), int_bits=D.int_bits + 1, frac_bits=D.frac_bits)
            acc = acc + dv * xv * xv
        out = acc.cast(int_bits=KERNEL_Q.int_bits + 1, frac_bits=KERNEL_Q.frac_bits,
                       quantization=apy.QuantizationMode.TIES_POS,
                       overflow=apy.OverflowMode.SAT)
        assert int(out.to_bits()) == int(q)


def test_apytypes_agrees_on_the_moving_average_step():
    """mean + round(a (new - mean)): a in uQ1.40, the means in sQ4.32."""
    rng = np.random.default_rng(12)
    width = MEAN_X.width + 1
    for _ in range(500):
        m, new = (int(v) for v in rng.integers(MEAN_X.min_int, MEAN_X.max_int + 1, 2))
        a = int(rng.integers(0, (1 << RATE.frac_bits) + 1))
        am = apy.APyFixed(m & ((1 << MEAN_X.width) - 1), int_bits=MEAN_X.int_bits,
                          frac_bits=MEAN_X.frac_bits)
        an = apy.APyFixed(new & ((1 << MEAN_X.width) - 1), int_bits=MEAN_X.int_bits,
                          frac_bits=MEAN_X.frac_bits)
        aa = apy.APyFixed(a, int_bits=RATE.int_bits + 1, frac_bits=RATE.frac_bits)
        step = (aa * (an - am)).cast(int_bits=MEAN_X.int_bits + 1, frac_bits=MEAN_X.frac_bits,
                                     quantization=apy.QuantizationMode.TIES_POS)
        out = (am + step).cast(int_bits=MEAN_X.int_bits + 1, frac_bits=MEAN_X.frac_bits)
        got = mean_step(m, new, a)
        assert got == apy_signed(out, width)
        assert min(m, new) <= got <= max(m, new)


def apy_signed(v: apy.APyFixed, width: int) -> int:
    bits = int(v.to_bits())
    return bits - (1 << width) if bits >> (width - 1) else bits


def test_the_clock_plan_counts_what_the_model_does():
    """Per field with 3 inputs: the kernel 29 clocks, its part of a prediction 76, its
    update 1,160 (module docstring); an update of one field answers its prediction first."""
    b = LwprBitTrue(balance_config())
    b.update([0, 0, 0], 1000)
    assert plan_clocks(b.ops) == 1160                     # a new field: its first update
    b.ops.clear()
    b.predict([100, 0, 0])
    assert plan_clocks(b.ops) == 29 + 76 + 23
    b.ops.clear()
    b.update([100, 0, 0], 2000)
    assert len(b.fields) == 1 and plan_clocks(b.ops) == 29 + 1236 + 23
    with pytest.raises(ValueError, match="ops has unknown"):
        plan_clocks({"fft": 1})


@pytest.mark.parametrize("kwargs, name", [
    ({"init_d": 2000.0}, "init_d"), ({"max_fields": MAX_FIELDS + 1}, "max_fields"),
    ({"w_cutoff": 1e-6}, "w_cutoff"),
])
def test_settings_the_formats_cannot_hold_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LwprBitTrue(LwprConfig(n_in=3, **kwargs))


def test_bench_quick_figures(tmp_path):
    out = tmp_path / "lwpr.json"
    assert main(["bench", "lwpr", "--quick", "--json", str(out)]) == 0
    fig = json.loads(out.read_text())
    (bal,) = fig["balance"]
    assert bal["fields_float"] == bal["fields_bittrue"] and bal["centre_max_diff_lsb"] <= 0.5
    assert bal["pred_rms_lsb"] < 4 and 1 <= bal["active_mean"] <= bal["active_max"] <= 32
    per = fig["clocks"]["per_field"]
    assert per == {"kernel": 29, "predict_field": 76, "predict_final": 23,
                   "update_field": 1160}
    assert fig["clocks"]["worst_32"]["update"] == 29 * 32 + 1236 * 32 + 23


def test_without_forgetting_w_stops_at_its_rail_and_the_means_still_move():
    b = LwprBitTrue(LwprConfig(n_in=1, init_d=1.0, init_lambda=1.0, final_lambda=1.0))
    b.update([0], 0)
    f = b.fields[0]
    f.W = W_SUM.max_int - (5 << W_SUM.frac_bits)      # five updates of w = 1 from the rail
    for _ in range(8):
        b.update([0], Y.max_int)
    assert f.W == W_SUM.max_int
    # a = w / W at the rail: the mean output keeps stepping towards the new target
    a = divide(1 << KERNEL_W.frac_bits, KERNEL_W.frac_bits, W_SUM.max_int, W_SUM.frac_bits,
               RATE)
    assert a > 0 and 0 < f.b0 < Y.max_int << (MEAN_Y.frac_bits - Y.frac_bits)


def test_the_bench_config_takes_replacements():
    from gaitcore.cosim.bench.lwpr import BALANCE_NORM
    cfg = balance_config(max_fields=2, init_d=50.0)
    assert (cfg.max_fields, tuple(cfg.init_d), cfg.n_in, tuple(cfg.norm_in)) == (
        2, (50.0,) * 3, 3, BALANCE_NORM)
    assert balance_config().max_fields == 32
