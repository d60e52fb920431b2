"""``gaitcore bench lwpr``: the bit-true LWPR beside the float model, and its clock plan.

Figures (stable names):

* ``balance`` -- per seed of :func:`balance_trace`, learnt with paper 002's step-end rule
  (:func:`learn_balance`): fields of each map, refusals, the largest centre difference
  (LSB of lwpr_x), the prediction's RMS and largest difference (LSB of lwpr_y) on 400
  probes near the trace, the fields taking part per update (mean, max), the samples that
  reached a field in one map and not in the other (``samples_differing``);
* ``float_sensitivity_max_lsb`` -- per seed, how far the float model itself moves when
  each input is moved by up to half an LSB of lwpr_x;
* ``cross_nmse_float``, ``cross_nmse_bittrue`` -- the 2005 paper's cross function at
  D = 100 (tests/test_lwpr_model.py's protocol), and both maps' field counts;
* ``clocks`` -- the sequential datapath's plan (golden/lwpr_bittrue.py): per field, and a
  prediction and an update at 32 fields all taking part and at the measured mean.
"""

from __future__ import annotations

import math

import numpy as np

from gaitcore.golden.balance import BalanceParams, gradient
from gaitcore.golden.lwpr import Lwpr, LwprConfig
from gaitcore.golden.lwpr_bittrue import MAX_FIELDS, X, Y, LwprBitTrue, plan_clocks

__all__ = ["BALANCE_NORM", "balance_config", "balance_trace", "learn_balance", "cross",
           "configure", "run"]

#: Scales that put the balance words' whole range into lwpr_x: trunk pitch (rad; +-4 in
#: the pitch word), pitch rate (rad/s; +-16 in the gyro word), commanded step (m).
BALANCE_NORM = (0.5, 2.0, 0.1)
SEEDS = (1, 2, 3, 5, 6)
CLOCK_HZ = 100e6


def balance_config(**kw) -> LwprConfig:
    """The balance map's settings: 3 inputs, the library's kernel, 32 fields; keywords
    replace any of them (``max_fields=2``)."""
    return LwprConfig(**{"n_in": 3, "norm_in": BALANCE_NORM, "max_fields": 32, **kw})


def balance_trace(seed: int, n: int = 2500) -> np.ndarray:
    """(theta, theta_dot, S_x) at 83.3 Hz: walking in place (small pitch at the step
    rhythm), two pushes that pitch the trunk forward by 0.3 and 0.2 rad and recover, a
    noisy rate, a commanded step that varies slowly."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.012
    th = 0.02 * np.sin(2 * np.pi * 1.8 * t)
    thd = 0.02 * 2 * np.pi * 1.8 * np.cos(2 * np.pi * 1.8 * t)
    for t_push, size in ((8.0, 0.3), (20.0, 0.2)):
        tau = np.clip(t - t_push, 0, None)
        th += size * (tau / 0.4) * np.exp(1 - tau / 0.4)
        thd += size * np.exp(1 - tau / 0.4) * (1 - tau / 0.4) / 0.4 * (t > t_push)
    thd += 0.05 * rng.normal(size=n)
    sx = 0.03 * np.sin(2 * np.pi * 0.03 * t)
    return np.c_[th, thd, sx]


def learn_balance(xs: np.ndarray, cfg: LwprConfig):
    """Paper 002's step-end rule on the float map (steps of 40 states, targets from the map
    before the step's updates, eq. 4 and 5), the same (x, target) pairs given to both maps.
    The trace is open loop (the pitch does not answer the map), so a pitched step's
    targets would grow without end; they are held within +-4, half of lwpr_y's range (past
    it they would saturate: a difference of the formats, not of the arithmetic).

    Returns (float map, bit-true map, [(x, target)], fields taking part per update)."""
    f, b = Lwpr(cfg), LwprBitTrue(cfg)
    params = BalanceParams()
    pairs, active = [], []
    for start in range(0, len(xs), 40):
        states = xs[start:start + 40]
        g = gradient(states[-1, 0], 0.0, 0.0, params)
        targets = [float(np.clip(f.predict(x) + params.eta * g, -4.0, 4.0)) for x in states]
        for x, t in zip(states, targets):
            code = b.encode(x)
            if b.fields:
                active.append(int(np.sum(b.activations(code) > b.codes.w_cutoff)))
            f.update(x, t)
            b.update(code, Y.to_int(t))
            pairs.append((x, t))
    return f, b, pairs, active


def cross(x) -> float:
    """The 2005 paper's 2-D 'cross' function."""
    return max(math.exp(-10 * x[0] ** 2), math.exp(-50 * x[1] ** 2),
               1.25 * math.exp(-5 * (x[0] ** 2 + x[1] ** 2)))


def _balance_figures(seed: int) -> dict:
    f, b, pairs, active = learn_balance(balance_trace(seed), balance_config())
    rng = np.random.default_rng(4)
    xs = np.array([p[0] for p in pairs])
    probe = xs[rng.integers(0, len(xs), 400)] + rng.normal(0, 0.01, (400, 3))
    err = (np.array([f.predict(x) for x in probe])
           - np.array([b.predict(b.encode(x)) for x in probe]) * Y.lsb) / Y.lsb
    same = len(f.fields) == len(b.fields)
    centre = (np.max(np.abs(b.centres() * X.lsb - f.centres() / np.asarray(BALANCE_NORM)))
              / X.lsb) if same and f.fields else None
    g = Lwpr(f.config)
    half = X.lsb / 2 * np.asarray(BALANCE_NORM)
    for x, t in pairs:
        g.update(x + rng.uniform(-1, 1, 3) * half, t)
    sens = max(abs(f.predict(x) - g.predict(x)) for x in xs[::7]) / Y.lsb
    return {"seed": seed, "fields_float": len(f.fields), "fields_bittrue": len(b.fields),
            "refused_float": f.refused, "refused_bittrue": b.refused,
            "centre_max_diff_lsb": centre, "pred_rms_lsb": float(np.sqrt(np.mean(err ** 2))),
            "pred_max_lsb": float(np.max(np.abs(err))),
            "active_mean": float(np.mean(active)), "active_max": int(np.max(active)),
            # samples that reached a field in one map and not the other (the cut-off)
            "samples_differing": int(sum(abs(rf.n_data - fc.n_data)
                                         for rf, fc in zip(f.fields, b.fields))) if same else None,
            "float_sensitivity_max_lsb": float(sens)}


def cross_figures(passes: int = 20) -> dict:
    """Both maps on the cross function (500 noisy points, ``passes`` passes, D = 100)."""
    rng = np.random.default_rng(1)
    xs = rng.uniform(-1, 1, (500, 2))
    ys = np.array([cross(x) for x in xs]) + rng.normal(0, 0.1, len(xs))
    cfg = LwprConfig(n_in=2, init_d=100.0, max_fields=MAX_FIELDS)
    f, b = Lwpr(cfg), LwprBitTrue(cfg)
    for _ in range(passes):
        for i in rng.permutation(len(xs)):
            f.update(xs[i], ys[i])
            b.update(b.encode(xs[i]), Y.to_int(ys[i]))
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 41), np.linspace(-1, 1, 41)), -1)
    grid = grid.reshape(-1, 2)
    truth = np.array([cross(x) for x in grid])
    pf = np.array([f.predict(x) for x in grid])
    pb = np.array([b.predict(b.encode(x)) for x in grid]) * Y.lsb
    return {"cross_nmse_float": float(np.mean((pf - truth) ** 2) / np.var(truth)),
            "cross_nmse_bittrue": float(np.mean((pb - truth) ** 2) / np.var(truth)),
            "cross_fields_float": len(f.fields), "cross_fields_bittrue": len(b.fields),
            "cross_refused_bittrue": b.refused}


def field_clocks() -> dict:
    """Clocks of the plan, counted on the model (3 inputs): per field, and the final
    division of a prediction."""
    b = LwprBitTrue(balance_config())
    b.update([0, 0, 0], 1000)
    update = plan_clocks(b.ops)
    b.ops.clear()
    b.activations([0, 0, 0])
    kernel = plan_clocks(b.ops)
    b.ops.clear()
    b.predict([0, 0, 0])
    final = plan_clocks({"div_y": b.ops["div_y"]})
    return {"kernel": kernel, "predict_field": plan_clocks(b.ops) - kernel - final,
            "predict_final": final, "update_field": update}


def _clocks(per: dict, fields: int, active: float) -> dict:
    predict = per["kernel"] * fields + per["predict_field"] * active + per["predict_final"]
    update = predict + per["update_field"] * active
    return {"fields": fields, "active": active, "predict": predict, "update": update,
            "predict_us": predict / CLOCK_HZ * 1e6, "update_us": update / CLOCK_HZ * 1e6}


def configure(parser):
    parser.add_argument("--seeds", type=int, nargs="+", default=None,
                        help=f"balance traces (default {' '.join(map(str, SEEDS))}; 1 with "
                             f"--quick)")


def run(args) -> dict:
    seeds = args.seeds or ((SEEDS[0],) if args.quick else SEEDS)
    balance = [_balance_figures(s) for s in seeds]
    out = {"balance": balance}
    out.update(cross_figures(passes=2 if args.quick else 20))
    per = field_clocks()
    mean_active = float(np.mean([r["active_mean"] for r in balance]))
    out["clocks"] = {"per_field": per, "worst_32": _clocks(per, 32, 32),
                     "balance_mean": _clocks(per, 32, mean_active)}
    return out
