"""The bit-true balance rule (golden/balance_bittrue.py) against numpy's tanh and the float
model golden/balance.py: the tanh table on every input code, eq. 4's gradient within its
derived bound, the learner on a balance trace, the state store's capacity, fallen steps."""

import copy
import math

import numpy as np
import pytest

from gaitcore.cosim.bench.lwpr import balance_config, balance_trace
from gaitcore.golden.balance import BalanceLearner, BalanceParams, gradient
from gaitcore.golden.balance_bittrue import (ETA, ETA_G, GRAD, P_S, P_THETA, STEP_ERR, TANH,
                                             TANH_ARG, BalanceBitTrue, BalanceCodes,
                                             gradient_bittrue, tanh_bittrue)
from gaitcore.golden.lwpr_bittrue import Y
from gaitcore.golden.pitch_bittrue import PITCH

STEP = 37       # states a step: 0.44 s at 83.3 Hz


def test_tanh_on_every_code_within_1p5_lsb_monotone_and_odd():
    u = np.arange(TANH_ARG.min_int, TANH_ARG.max_int + 1)
    t = tanh_bittrue(u)
    err = np.abs(t * TANH.lsb - np.tanh(u * TANH_ARG.lsb)) / TANH.lsb
    # entries 0.5 + interpolation rounding 0.5 + curvature h^2/8 max|tanh''| = 0.38
    h = 8 / 1024
    assert err.max() <= 0.5 + 0.5 + h * h / 8 * 4 / (3 * math.sqrt(3)) / TANH.lsb
    assert err.max() > 0.5          # the test can see the interpolation
    assert np.all(np.diff(t) >= 0)
    assert np.array_equal(tanh_bittrue(-u[1:]), -t[1:])
    assert tanh_bittrue(0) == 0 and tanh_bittrue(TANH_ARG.min_int) == -(1 << TANH.frac_bits)
    with pytest.raises(ValueError, match="u must be an integer code"):
        tanh_bittrue(TANH_ARG.max_int + 1)


def g_bound(p: BalanceParams) -> float:
    """|G bit-true - G float| for inputs given as the codes' values: p_theta's rounding
    (2^-23 |t|), and p_theta times: p_S's rounding through tanh' <= 1 (2^-17 |S~| <= 2^-17),
    u's rounding (2^-18), the table (1.5 LSB of balance_tanh), tanh(8) against 1
    (2.3e-7, the saturation of u); then G's own rounding (2^-21)."""
    return (P_THETA.lsb / 2 + p.p_theta * (P_S.lsb / 2 + TANH_ARG.lsb / 2 + 1.5 * TANH.lsb
                                           + 1 - math.tanh(8)) + GRAD.lsb / 2)


def eg_bound(p: BalanceParams, g: float) -> float:
    return p.eta * g_bound(p) + ETA.lsb / 2 * abs(g) + ETA_G.lsb / 2


@pytest.mark.parametrize("params", [BalanceParams(), BalanceParams(p_theta=2.5, p_s=200.0,
                                                                   eta=7.3)])
def test_gradient_within_its_bound_of_the_float_model(params):
    rng = np.random.default_rng(3)
    codes = BalanceCodes.of(params)
    th = np.r_[PITCH.min_int, PITCH.max_int, 0, rng.integers(PITCH.min_int, PITCH.max_int, 3000)]
    se = np.r_[STEP_ERR.min_int, STEP_ERR.max_int, 0,
               rng.integers(-(1 << 16), 1 << 16, 1500),
               rng.integers(STEP_ERR.min_int, STEP_ERR.max_int, 1500)]
    worst = 0.0
    for a, b in zip(th, se):
        g, eg = gradient_bittrue(int(a), int(b), codes)
        gf = gradient(PITCH.to_float(a), STEP_ERR.to_float(b), 0.0, params)
        assert abs(g * GRAD.lsb - gf) <= g_bound(params), (a, b)
        assert abs(eg * ETA_G.lsb - params.eta * gf) <= eg_bound(params, gf), (a, b)
        worst = max(worst, abs(g * GRAD.lsb - gf) / g_bound(params))
    assert worst > 0.1


def test_bad_params_and_words_are_named():
    with pytest.raises(ValueError, match=r"params.p_s must be in \[0, 256\]"):
        BalanceCodes.of(BalanceParams(p_s=300.0))
    with pytest.raises(ValueError, match=r"params.eta must be in \[0, 16\]"):
        BalanceCodes.of(BalanceParams(eta=20.0))
    with pytest.raises(ValueError, match=r"capacity must be in \[1, 1024\]"):
        BalanceBitTrue(balance_config(), capacity=0)
    with pytest.raises(ValueError, match="theta_e must be an integer code"):
        gradient_bittrue(PITCH.max_int + 1, 0, BalanceCodes.of(BalanceParams()))
    with pytest.raises(ValueError, match="s_err must be an integer code"):
        gradient_bittrue(0, STEP_ERR.min_int - 1, BalanceCodes.of(BalanceParams()))


def steps_of(seed, n):
    """Steps of a balance trace: (states, theta_E, S~) with S~ from a seeded normal."""
    xs = balance_trace(seed, n)
    rng = np.random.default_rng(seed + 100)
    return [(xs[k:k + STEP], float(xs[min(k + STEP, n) - 1, 0]),
             float(np.clip(rng.normal(0, 0.03), -0.9, 0.9))) for k in range(0, n, STEP)]


def test_learner_against_the_float_model_on_a_balance_trace():
    """Both learners on the same steps (the float one given the codes' values of theta_E and
    S~).  Per step: G within g_bound; each target differs from the float one by no more
    than the maps' predictions at that state differ plus eg_bound (the gradient's part);
    and the maps after learning, probed near the trace.  That last part is measured, not
    derived: each map's targets are its own prediction plus eta G, so the maps'
    differences (LWPR's, tests/test_lwpr_bittrue.py) are carried into the targets; they
    jump when the push makes young fields (RMS 137 LSB after 20 steps) and then settle
    (112 after 33, docs/balance.md); held within twice the largest measured."""
    cfg = balance_config()
    params = BalanceParams()
    f, b = BalanceLearner(cfg, params), BalanceBitTrue(cfg, params)
    worst_extra = 0.0
    steps = steps_of(1, 1200)
    for states, th, se in steps:
        th_c, se_c = PITCH.to_int(th), STEP_ERR.to_int(se)
        for x in states:
            f.activation(x)
            b.record(b.encode(x))
        preds_f = [f.map.predict(x) for x in states]
        preds_b = [b.map.predict(b.encode(x)) * Y.lsb for x in states]
        gf, tf = f.end_step(PITCH.to_float(th_c), STEP_ERR.to_float(se_c), 0.0, False)
        g, eg, tb = b.end_step(th_c, se_c, False)
        assert abs(g * GRAD.lsb - gf) <= g_bound(params)
        for t1, t2, p1, p2 in zip(tf, tb, preds_f, preds_b):
            extra = abs(t2 * Y.lsb - t1) - abs(p2 - p1)
            assert extra <= eg_bound(params, gf) + 1e-12
            worst_extra = max(worst_extra, extra / eg_bound(params, gf))
        b.learn()
    assert worst_extra > 0.05
    rng = np.random.default_rng(4)
    xs = balance_trace(1, 1200)
    probe = xs[rng.integers(0, len(xs), 300)] + rng.normal(0, 0.01, (300, 3))
    err = np.array([f.map.predict(x) - b.activation(b.encode(x)) * Y.lsb
                    for x in probe]) / Y.lsb
    assert len(f.map.fields) == len(b.map.fields)
    rms, big = np.sqrt(np.mean(err ** 2)), np.max(np.abs(err))
    print(f"steps {len(steps)} fields {len(b.map.fields)} rms {rms:.1f} max {big:.1f} LSB; "
          f"map range {np.ptp([b.activation(b.encode(x)) for x in probe]) * Y.lsb:.3f}")
    assert rms <= 256 and big <= 1024


def test_targets_from_the_map_before_the_first_update_and_saturated():
    b = BalanceBitTrue(balance_config(), capacity=8)
    xs = [b.encode(x) for x in balance_trace(2, 8)]
    for x in xs:
        b.record(x)
    b.end_step(PITCH.to_int(0.3), 0, False)
    b.learn()
    for x in xs:
        b.record(x)
    before = copy.deepcopy(b.map)
    _, eg, targets = b.end_step(PITCH.to_int(3.9), STEP_ERR.to_int(-0.5), False)
    assert targets == [Y.saturate(before.predict(x) + eg) for x in xs]
    assert b.pending == 8 and b.learn(3) == 5
    # eta G of nearly 8 on a map already near 0.6: the targets reach lwpr_y's rail
    assert Y.max_int in targets


def test_fallen_steps_learn_nothing_and_capacity_drops_the_rest():
    b = BalanceBitTrue(balance_config(), capacity=5)
    xs = [b.encode(x) for x in balance_trace(3, 7)]
    assert [b.record(x) for x in xs] == [True] * 5 + [False] * 2 and b.dropped == 2
    _, _, targets = b.end_step(PITCH.to_int(0.2), 0, True)
    assert targets == [] and b.pending == 0 and not b.map.fields
    for x in xs:
        b.record(x)
    _, _, targets = b.end_step(PITCH.to_int(0.2), 0, False)
    assert len(targets) == 5 and b.dropped == 4
    # the next step's end finishes this step's learning first
    b.end_step(0, 0, False)
    assert b.map.fields and b.pending == 0
