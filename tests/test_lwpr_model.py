"""The LWPR float model (golden/lwpr.py) against independent references: batch weighted
least squares, the kernel's own geometry, and the 2005 paper's 'cross' benchmark function."""

import math

import numpy as np
import pytest

from gaitcore.golden.lwpr import Lwpr, LwprConfig


def test_an_empty_model_predicts_zero_and_far_from_every_field_too():
    m = Lwpr(LwprConfig(n_in=2))
    assert m.predict([0.1, -0.2]) == 0.0
    m.update([0.0, 0.0], 1.0)
    assert len(m.fields) == 1
    assert m.predict([0.0, 0.0]) == pytest.approx(1.0)
    # 10 kernel widths away every activation is below the cut-off: no field predicts.
    assert m.predict([10.0, 0.0]) == 0.0


def test_one_field_equals_batch_weighted_least_squares():
    """With no forgetting, a field's local model is the linear least-squares fit of its data
    weighted by its kernel (computed here directly, with numpy's solver)."""
    rng = np.random.default_rng(2)
    m = Lwpr(LwprConfig(n_in=2, init_d=0.5, init_lambda=1.0, final_lambda=1.0))
    xs = rng.uniform(-1, 1, (5000, 2))
    ys = 0.3 + 1.5 * xs[:, 0] - 2 * xs[:, 1] + 0.05 * rng.normal(size=len(xs))
    for x, y in zip(xs, ys):
        m.update(x, y)
    assert len(m.fields) == 1
    c = m.fields[0].c
    w = np.exp(-0.5 * np.sum(0.5 * (xs - c) ** 2, axis=1))
    a = np.c_[np.ones(len(xs)), xs]
    beta = np.linalg.lstsq(a * np.sqrt(w)[:, None], ys * np.sqrt(w), rcond=None)[0]
    test = rng.uniform(-0.8, 0.8, (200, 2))
    ours = np.array([m.predict(x) for x in test])
    diff = np.abs(ours - np.c_[np.ones(len(test)), test] @ beta)
    # Incremental PLS approaches the batch fit (its early projections used other means).
    assert np.max(diff) < 0.03 and np.mean(diff) < 0.01
    assert beta == pytest.approx([0.3, 1.5, -2.0], abs=0.01)


def test_fields_are_created_where_no_kernel_reaches_w_gen():
    """A sweep along one input makes fields spaced by the kernel's generation radius
    sqrt(2 ln(1/w_gen) / D), times the input scale."""
    cfg = LwprConfig(n_in=1, init_d=25.0, norm_in=(2.0,), max_fields=100)
    radius = math.sqrt(2 * math.log(1 / cfg.w_gen) / 25.0) * 2.0
    assert cfg.generation_radius == pytest.approx([radius])
    m = Lwpr(cfg)
    step = 0.001
    for x in np.arange(-3, 3, step):
        m.update([x], 0.0)
    gaps = np.diff(m.centres()[:, 0])
    assert len(gaps) > 5
    assert np.all(gaps > radius) and np.all(gaps <= radius + step + 1e-12)


def test_a_full_model_refuses_new_fields_and_counts_them():
    m = Lwpr(LwprConfig(n_in=1, init_d=100.0, max_fields=3))
    for x in (0.0, 1.0, 2.0, 3.0, 4.0):
        m.update([x], x)
    assert len(m.fields) == 3 and m.refused == 2
    assert m.predict([4.0]) == 0.0


def test_cross_function_of_the_2005_paper():
    """The paper's 2-D 'cross' benchmark (500 noisy points, 20 passes).  With the kernel
    fixed (no distance-metric adaptation, our reading) a narrow kernel fits it to a
    normalised mean squared error of about 0.05 (measured 0.055 at D = 100, 54 fields; 0.095
    at 50; `gaitcore bench lwpr` gives the first beside the bit-true figure)."""
    def cross(x):
        return max(math.exp(-10 * x[0] ** 2), math.exp(-50 * x[1] ** 2),
                   1.25 * math.exp(-5 * (x[0] ** 2 + x[1] ** 2)))
    rng = np.random.default_rng(1)
    xs = rng.uniform(-1, 1, (500, 2))
    ys = np.array([cross(x) for x in xs]) + rng.normal(0, 0.1, len(xs))
    m = Lwpr(LwprConfig(n_in=2, init_d=100.0, max_fields=400))
    for _ in range(20):
        for i in rng.permutation(len(xs)):
            m.update(xs[i], ys[i])
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 41), np.linspace(-1, 1, 41)), -1)
    grid = grid.reshape(-1, 2)
    truth = np.array([cross(x) for x in grid])
    err = np.array([m.predict(x) for x in grid]) - truth
    assert np.mean(err ** 2) / np.var(truth) < 0.08


def test_forgetting_lets_new_data_replace_old():
    """Paper 002 relies on LWPR forgetting bad data.  At one input the field predicts the
    mean of what it saw, sample i weighted by the product of the forgetting factors of the
    updates after it, the factor moving from 0.999 to 0.99999 at rate tau (computed here in
    one batch)."""
    cfg = LwprConfig(n_in=1, init_d=1.0)
    m = Lwpr(cfg)
    ys = np.r_[np.ones(3000), -np.ones(5000)]
    for y in ys:
        m.update([0.0], y)
    lam = np.empty(len(ys))
    lam[0] = cfg.init_lambda
    for n in range(1, len(ys)):
        lam[n] = cfg.tau_lambda * lam[n - 1] + (1 - cfg.tau_lambda) * cfg.final_lambda
    # weight of sample i: prod of lam[j] for j > i (the factor each later update applied)
    weights = np.r_[np.cumprod(lam[:0:-1])[::-1], 1.0]
    expected = float(np.dot(weights, ys) / weights.sum())
    assert m.predict([0.0]) == pytest.approx(expected, abs=1e-9)
    assert -0.97 < expected < -0.9     # about 5 % of the old data's weight is left


@pytest.mark.parametrize("kwargs, name", [
    ({"n_in": 0}, "n_in"), ({"max_fields": 0}, "max_fields"),
    ({"init_d": -1.0}, "init_d"), ({"init_d": (1.0, 2.0, 3.0)}, "init_d"),
    ({"norm_in": (1.0, 0.0)}, "norm_in"), ({"w_gen": 1.5}, "w_gen"),
    ({"w_cutoff": 0.2}, "w_cutoff"), ({"init_lambda": 0.0}, "init_lambda"),
    ({"final_lambda": 1.1}, "final_lambda"), ({"init_ss": 0.0}, "init_ss"),
])
def test_bad_settings_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LwprConfig(**kwargs)


def test_bad_inputs_name_what_is_wrong():
    m = Lwpr(LwprConfig(n_in=2))
    with pytest.raises(ValueError, match="x must have 2"):
        m.update([0.0], 1.0)
    with pytest.raises(ValueError, match="x must be finite"):
        m.predict([0.0, math.nan])
    with pytest.raises(ValueError, match="y must be finite"):
        m.update([0.0, 0.0], math.inf)


def test_equal_targets_leave_the_projections_empty():
    """Paper 002's first step trains every state towards one target (the map starts at 0).
    Then res is 0 and u must stay exactly 0: were rounding noise left in the mean output,
    it would set u's direction and, through SS and SZ, the field's later regressions, so
    that perturbations of the inputs far below any rounding moved the predictions."""
    rng = np.random.default_rng(3)
    m = Lwpr(LwprConfig(n_in=3, init_d=1.0))
    for x in rng.uniform(-0.5, 0.5, (40, 3)):
        m.update(x, 0.0637)
    assert len(m.fields) == 1
    rf = m.fields[0]
    assert rf.b0 == 0.0637 and np.all(rf.u == 0) and np.all(rf.sr == 0)
    assert m.predict([0.3, -0.2, 0.1]) == 0.0637
