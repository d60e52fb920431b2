"""Parameter checks shared by the models: one number against its range, the error naming
the parameter and the range."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_range", "check_int"]


def check_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False,
                 unit: str = "") -> float:
    """Validate one number; the error names the parameter and its range (``hi`` may be
    ``math.inf``: any finite number above ``lo``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    lo_ok = v > lo if lo_open else v >= lo
    hi_ok = v < hi if hi_open else v <= hi
    if not (math.isfinite(v) and lo_ok and hi_ok):
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise ValueError(f"{name} must be in {rng}{' ' + unit if unit else ''}, got {value!r}")
    return v


def check_int(name: str, value, lo: int, hi: int) -> int:
    """Validate one integer (not a bool); the error names the parameter and its range."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in {lo}..{hi}, got {value!r}")
    return int(value)
