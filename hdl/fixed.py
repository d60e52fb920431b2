"""Amaranth view of :mod:`gaitcore.golden.fixedpoint` formats.

The HDL never states a width, a fraction split or a rounding rule of its own: it asks the
format object.  These helpers build the matching shapes, constants and expressions.
"""

from __future__ import annotations

from amaranth.hdl import Const, Mux, Shape, Value, signed, unsigned

from gaitcore.golden.fixedpoint import Fixed

__all__ = ["shape", "const", "const_code", "saturate", "round_shift", "rails"]


def shape(fmt: Fixed) -> Shape:
    """The Amaranth shape of a format."""
    return signed(fmt.width) if fmt.signed else unsigned(fmt.width)


def const(fmt: Fixed, value: float) -> Const:
    """A constant holding ``value`` in ``fmt`` (rounded and saturated as the models do)."""
    return Const(fmt.to_int(value), shape(fmt))


def const_code(fmt: Fixed, code: int) -> Const:
    """A constant from an integer code, checked against the format."""
    fmt.check_code(code, f"constant for {fmt.name or fmt.describe()}")
    return Const(code, shape(fmt))


def rails(fmt: Fixed):
    """``(min, max)`` codes of a format as constants of its shape."""
    return Const(fmt.min_int, shape(fmt)), Const(fmt.max_int, shape(fmt))


def saturate(value, fmt: Fixed):
    """Expression: ``value`` (any width, signed if it may be negative) clipped to ``fmt``.

    Returns a value of ``fmt``'s shape.  This is the HDL twin of :meth:`Fixed.saturate`.
    The rails are constants of ``fmt``'s shape, so the Mux is at least as wide as the format
    and a narrower ``value`` is sign- (or zero-) extended before the result is cut to width.
    """
    lo, hi = rails(fmt)
    value = Value.cast(value)
    # An unsigned value cannot lie below an unsigned format's rail of 0: no comparison
    # (a constant-false one is what strict linters reject).
    low = Mux(value < fmt.min_int, lo, value) if value.shape().signed or fmt.min_int > 0 \
        else value
    clipped = Mux(value > fmt.max_int, hi, low)
    return clipped[:fmt.width].as_signed() if fmt.signed else clipped[:fmt.width]


def round_shift(value, amount: int):
    """Expression: arithmetic right shift with round half up (twin of the model's helper).

    The result is one bit wider than ``value >> amount`` so that the rounding carry is kept.
    """
    if amount <= 0:
        return value << (-amount)
    half = 1 << (amount - 1)
    return (value + half) >> amount
