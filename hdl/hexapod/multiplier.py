"""Unsigned multiplier on 17-bit tiles, one MULT18X18D per tile, fully registered."""

from __future__ import annotations

import operator

from amaranth.hdl import Cat, Module, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["TiledMultiplier", "TILE", "MAX_WIDTH", "multiplier_latency"]

#: Operand bits per tile: an unsigned 17-bit chunk fits an 18 x 18 signed multiplier
#: block whatever signedness the synthesis tool gives it.
TILE = 17
#: Two tiles per operand at most (four products, two adder levels).
MAX_WIDTH = 2 * TILE


def multiplier_latency(width: int) -> int:
    """Clock edges from the operands to the product of a ``width``-bit multiplier."""
    return 1 if width <= TILE else 3


class TiledMultiplier(wiring.Component):
    """``p = a * b`` for unsigned ``width``-bit operands, :attr:`latency` clocks later.

    No handshake: the product of the operands present at a clock edge appears
    ``latency`` edges later (a fixed-schedule datapath block; the caller holds the operands
    or counts the clocks).  Operands of up to 17 bits take one tile and one register; up
    to 34 bits, four tile products (registered), then ``lo = p00 + (p11 << 2 TILE)`` (a
    concatenation: the tiles do not overlap) beside ``mid = p01 + p10`` (registered), then
    ``lo + (mid << TILE)`` (registered).

    Parameters
    ----------
    width : int
        Operand width, 1 to :data:`MAX_WIDTH` (34).

    Members
    -------
    a, b : In(unsigned(width))
    p : Out(unsigned(2 * width))

    Attributes
    ----------
    latency : int
        Clock edges from the operands to the product: 1 (one tile) or 3.
    """

    def __init__(self, width: int):
        try:
            width = operator.index(width)
        except TypeError:
            raise TypeError(f"width must be an integer, got {width!r}") from None
        if not 1 <= width <= MAX_WIDTH:
            raise ValueError(f"width must be in [1, {MAX_WIDTH}], got {width}")
        self._width = width
        super().__init__({"a": In(unsigned(width)), "b": In(unsigned(width)),
                          "p": Out(unsigned(2 * width))})

    @property
    def width(self) -> int:
        return self._width

    @property
    def latency(self) -> int:
        return multiplier_latency(self._width)

    def elaborate(self, platform):
        m = Module()
        w = self._width
        if w <= TILE:
            m.d.sync += self.p.eq(self.a * self.b)
            return m
        a_lo, a_hi = self.a[:TILE], self.a[TILE:]
        b_lo, b_hi = self.b[:TILE], self.b[TILE:]
        hi = w - TILE
        p00 = Signal(2 * TILE, name="p00")
        p01 = Signal(TILE + hi, name="p01")
        p10 = Signal(TILE + hi, name="p10")
        p11 = Signal(2 * hi, name="p11")
        m.d.sync += [p00.eq(a_lo * b_lo), p01.eq(a_lo * b_hi), p10.eq(a_hi * b_lo),
                     p11.eq(a_hi * b_hi)]
        lo = Signal(2 * w, name="lo")
        mid = Signal(TILE + hi + 1, name="mid")
        m.d.sync += [lo.eq(Cat(p00, p11)), mid.eq(p01 + p10)]
        # The low TILE bits of lo pass by the adder.
        m.d.sync += self.p.eq(Cat(lo[:TILE], lo[TILE:] + mid))
        return m
