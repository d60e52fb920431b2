"""Accuracy of a CORDIC configuration, measured on the bit-true model against numpy.

Shared by ``gaitcore bench cordic`` and the tests, so the figures the docs quote and the
figures the tests check come from one measurement.  The bit-true model equals the hardware
bit for bit (the harness checks that separately), so these are the hardware's errors.
"""

from __future__ import annotations

import math

import numpy as np

from .cordic import CordicConfig, Mode, angle_error, cordic_bittrue

__all__ = ["vector_stimulus", "rotate_stimulus", "divide_stimulus", "measure",
           "atan2_bound_deg", "DIV_MIN_QUOTIENT", "DIV_MIN_DIVISOR"]

#: Smallest |y / x| and |x| (full scale) of the documented division range
#: (see golden/cordic.py).
DIV_MIN_QUOTIENT = 2.0 ** -5
DIV_MIN_DIVISOR = 2.0 ** -8


def _edges(cfg: CordicConfig) -> np.ndarray:
    f = cfg.data_in
    return np.array([f.min_int, f.min_int + 1, -1, 0, 1, f.max_int - 1, f.max_int])


def vector_stimulus(cfg: CordicConfig, n: int, rng: np.random.Generator):
    """(x, y) codes: random angles over the full circle with log-uniform magnitudes, the
    four axes at many magnitudes, and every pair of range-edge codes."""
    f = cfg.data_in
    ang = rng.uniform(-math.pi, math.pi, n)
    mag = 2.0 ** rng.uniform(-(cfg.width - 4), 0.5, n)
    x = f.to_int(mag * np.cos(ang))
    y = f.to_int(mag * np.sin(ang))
    mags = f.to_int(2.0 ** -np.arange(0, cfg.width - 1))
    zeros = np.zeros_like(mags)
    ax_x = np.concatenate([mags, -mags, zeros, zeros])
    ax_y = np.concatenate([zeros, zeros, mags, -mags])
    e = _edges(cfg)
    ex, ey = np.meshgrid(e, e)
    return (np.concatenate([x, ax_x, ex.ravel()]), np.concatenate([y, ax_y, ey.ravel()]))


def rotate_stimulus(cfg: CordicConfig, n: int, rng: np.random.Generator):
    """Angle codes: random over the full circle, plus the axes and the wrap edges."""
    a = cfg.angle
    q = 1 << (cfg.angle_width - 2)
    special = np.array([0, 1, -1, q, q - 1, q + 1, -q, -q - 1, -q + 1, a.min_int,
                        a.min_int + 1, a.max_int, 2 * q - 1])
    return np.concatenate([rng.integers(a.min_int, a.max_int + 1, n), special])


def divide_stimulus(cfg: CordicConfig, n: int, rng: np.random.Generator):
    """(x, y) codes with 2**-5 <= |y/x| < 2 - 2**-(n-1) and |x| >= 2**-8: random, plus the
    range edges."""
    f = cfg.data_in
    qmax = 2.0 - 2.0 ** -(cfg.iterations - 1)
    q = np.exp(rng.uniform(math.log(DIV_MIN_QUOTIENT), math.log(qmax), n))
    q *= rng.choice([-1.0, 1.0], n)
    xm = 2.0 ** rng.uniform(math.log2(DIV_MIN_DIVISOR), 0, n) * rng.choice([-1.0, 1.0], n)
    # Keep |y| within full scale: shrink x when q*x would overflow.
    xm = np.where(np.abs(q * xm) >= 1.0, np.sign(xm) * 0.999 / np.abs(q), xm)
    x = f.to_int(xm)
    y = f.to_int(q * f.to_float(x))
    big = f.max_int
    ex = np.array([big, -big, big, -big, big // 2, big // 2, f.min_int, f.min_int])
    ey = np.array([big, big, -big, -big, big // 32 + 1, -(big // 32 + 1), f.min_int // 2, big])
    return np.concatenate([x, ex]), np.concatenate([y, ey])


def atan2_bound_deg(cfg: CordicConfig, magnitude):
    """The documented bound on the atan2 error (degrees) for an input of ``magnitude`` FS.

    Three terms: the angle left after the last micro-rotation (``atan(2**-(n-1))``), the
    rounding of the ``>> i`` shifts seen from a vector of that magnitude (``n`` steps of one
    internal LSB each), and half an output LSB.
    """
    n, g = cfg.iterations, cfg.guard
    internal_lsb = 2.0 ** -(cfg.width - 1 + g)
    rad = (math.atan(2.0 ** -(n - 1)) + n * internal_lsb / np.asarray(magnitude)
           + math.pi * 2.0 ** -cfg.angle_width)
    return np.degrees(rad)


def measure(cfg: CordicConfig, n: int = 100_000, seed: int = 1) -> dict:
    """All accuracy figures of a configuration, with the sample counts they rest on."""
    rng = np.random.default_rng(seed)
    fi, fo, fa, fq = cfg.data_in, cfg.data_out, cfg.angle, cfg.quotient

    x, y = vector_stimulus(cfg, n, rng)
    xo, _, zo = cordic_bittrue(cfg, Mode.VECTOR, x, y, 0)
    xr, yr = fi.to_float(x), fi.to_float(y)
    mag = np.hypot(xr, yr)
    nz = mag > 0
    err_deg = np.degrees(np.abs(angle_error(fa.to_float(zo) * math.pi, np.arctan2(yr, xr))))
    big = mag >= 1 / 64
    rel = np.abs(fo.to_float(xo) - mag)[mag >= 0.01] / mag[mag >= 0.01]
    bands = []
    for k in range(6, cfg.width - 3):
        sel = (mag >= 2.0 ** -(k + 1)) & (mag < 2.0 ** -k)
        if np.any(sel):
            bands.append({"magnitude_min": 2.0 ** -(k + 1), "count": int(sel.sum()),
                          "max_err_deg": float(err_deg[sel].max()),
                          "bound_deg": float(atan2_bound_deg(cfg, 2.0 ** -(k + 1)))})
    within_bound = bool(np.all(err_deg[nz] <= atan2_bound_deg(cfg, mag[nz])))
    zero_ok = bool(np.all(xo[~nz] == 0))

    z = rotate_stimulus(cfg, n, rng)
    amp = fi.to_float(fi.max_int)
    cx, sy, _ = cordic_bittrue(cfg, Mode.ROTATE, fi.max_int, 0, z)
    zr = fa.to_float(z) * math.pi
    sincos = max(np.abs(fo.to_float(cx) - amp * np.cos(zr)).max(),
                 np.abs(fo.to_float(sy) - amp * np.sin(zr)).max())

    dx, dy = divide_stimulus(cfg, n, rng)
    _, _, q = cordic_bittrue(cfg, Mode.DIVIDE, dx, dy, 0)
    qr = fi.to_float(dy) / fi.to_float(dx)
    qrel = np.abs(fq.to_float(q) - qr) / np.abs(qr)

    return {
        "atan2_max_err_deg": float(err_deg[big].max()),
        "atan2_within_bound_all_magnitudes": within_bound and zero_ok,
        "atan2_bands": bands,
        "magnitude_max_rel_err": float(rel.max()),
        "sincos_max_abs_err": float(sincos),
        "div_max_rel_err": float(qrel.max()),
        "div_range": [DIV_MIN_QUOTIENT, 2.0 - 2.0 ** -(cfg.iterations - 1)],
        "div_min_divisor": DIV_MIN_DIVISOR,
        "samples": {"vector": int(x.size), "rotate": int(z.size), "divide": int(dx.size)},
    }
