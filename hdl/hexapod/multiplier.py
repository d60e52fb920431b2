"""Multiplier on 17-bit tiles, one MULT18X18D per tile product, fully registered.

Unsigned operands of up to two tiles (the leg IK's), or signed ones of up to three tiles
(the LWPR core's 42 x 42 product): the low tiles unsigned 17-bit chunks, the top tile the
signed rest (up to 18 bits), so every tile product fits one 18 x 18 signed block."""

from __future__ import annotations

import operator

from amaranth.hdl import Cat, Module, Signal, unsigned
from amaranth.hdl import signed as signed_shape
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from ..fixed import round_shift

__all__ = ["TiledMultiplier", "TILE", "MAX_WIDTH", "MAX_SIGNED_WIDTH", "multiplier_latency",
           "ProductStep", "product_clocks"]

#: Operand bits per tile: an unsigned 17-bit chunk fits an 18 x 18 signed multiplier
#: block whatever signedness the synthesis tool gives it.
TILE = 17
#: Two tiles per operand at most (four products, two adder levels).
MAX_WIDTH = 2 * TILE
#: Signed operands: two unsigned tiles and a signed top tile of up to TILE + 1 bits.
MAX_SIGNED_WIDTH = 3 * TILE + 1


def _signed_tiles(width: int) -> int:
    return 1 if width <= TILE + 1 else 2 if width <= 2 * TILE + 1 else 3


def multiplier_latency(width: int, signed: bool = False) -> int:
    """Clock edges from the operands to the product of a ``width``-bit multiplier."""
    if signed:
        return {1: 1, 2: 3, 3: 4}[_signed_tiles(width)]
    return 1 if width <= TILE else 3


class TiledMultiplier(wiring.Component):
    """``p = a * b`` for ``width``-bit operands, :attr:`latency` clocks later.

    No handshake: the product of the operands present at a clock edge appears
    ``latency`` edges later (a fixed-schedule datapath block; the caller holds the operands
    or counts the clocks).  Operands of up to 17 bits take one tile and one register; up
    to 34 bits, four tile products (registered), then ``lo = p00 + (p11 << 2 TILE)`` (a
    concatenation: the tiles do not overlap) beside ``mid = p01 + p10`` (registered), then
    ``lo + (mid << TILE)`` (registered).

    Signed operands (``signed=True``) split the same way with the top tile signed: up to 18
    bits one product (1 clock); up to 35 bits the same three levels as the unsigned case;
    up to 52 bits nine tile products (registered), then the three non-overlapping
    diagonals as concatenations ``p00 p11 p22`` and ``p01 p12``, ``p10 p21`` beside
    ``p02 + p20`` (registered), then two sums and their sum (registered each): 4 clocks.
    Every adder has two inputs.

    Parameters
    ----------
    width : int
        Operand width, 1 to :data:`MAX_WIDTH` (34) unsigned, 2 to :data:`MAX_SIGNED_WIDTH`
        (52) signed.
    signed : bool, optional
        Two's complement operands and product (default unsigned).

    Members
    -------
    a, b : In(unsigned(width)) or In(signed(width))
    p : Out(unsigned(2 * width)) or Out(signed(2 * width))

    Attributes
    ----------
    latency : int
        Clock edges from the operands to the product: 1 (one tile) or 3; signed, 1, 3 or 4
        (one, two or three tiles).
    """

    def __init__(self, width: int, signed: bool = False):
        try:
            width = operator.index(width)
        except TypeError:
            raise TypeError(f"width must be an integer, got {width!r}") from None
        lo, hi = (2, MAX_SIGNED_WIDTH) if signed else (1, MAX_WIDTH)
        if not lo <= width <= hi:
            raise ValueError(f"width must be in [{lo}, {hi}]"
                             f"{' (signed)' if signed else ''}, got {width}")
        self._width = width
        self._signed = bool(signed)
        shape = signed_shape if signed else unsigned
        super().__init__({"a": In(shape(width)), "b": In(shape(width)),
                          "p": Out(shape(2 * width))})

    @property
    def width(self) -> int:
        return self._width

    @property
    def signed(self) -> bool:
        return self._signed

    @property
    def latency(self) -> int:
        return multiplier_latency(self._width, self._signed)

    def elaborate(self, platform):
        if self._signed:
            return self._elaborate_signed()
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

    def _elaborate_signed(self):
        m = Module()
        w, n = self._width, _signed_tiles(self._width)
        if n == 1:
            m.d.sync += self.p.eq(self.a * self.b)
            return m

        def tiles(v):
            low = [v[TILE * i:TILE * (i + 1)] for i in range(n - 1)]
            return low + [v[TILE * (n - 1):].as_signed()]
        a, b = tiles(self.a), tiles(self.b)
        p = {}
        for i in range(n):
            for j in range(n):
                shape = a[i].shape().width + b[j].shape().width
                p[i, j] = Signal(signed_shape(shape) if n - 1 in (i, j) else unsigned(shape),
                                 name=f"p{i}{j}")
                m.d.sync += p[i, j].eq(a[i] * b[j])
        if n == 2:
            lo = Signal(signed_shape(2 * w), name="lo")
            mid = Signal(signed_shape(2 * w - TILE), name="mid")
            m.d.sync += [lo.eq(Cat(p[0, 0], p[1, 1]).as_signed()), mid.eq(p[0, 1] + p[1, 0])]
            m.d.sync += self.p.eq(Cat(lo[:TILE], lo[TILE:] + mid))
            return m
        # three tiles: diagonals 0 and 1 as concatenations (the low products are unsigned
        # and exactly 2 TILE bits wide), diagonal 2's off-diagonal pair summed
        d0 = Signal(signed_shape(2 * w), name="d0")
        d1 = Signal(signed_shape(2 * w - TILE), name="d1")
        d2 = Signal(signed_shape(2 * w - TILE), name="d2")
        m02 = Signal(signed_shape(2 * w - 2 * TILE), name="m02")
        m.d.sync += [d0.eq(Cat(p[0, 0], p[1, 1], p[2, 2]).as_signed()),
                     d1.eq(Cat(p[0, 1], p[1, 2]).as_signed()),
                     d2.eq(Cat(p[1, 0], p[2, 1]).as_signed()),
                     m02.eq(p[0, 2] + p[2, 0])]
        e0 = Signal(signed_shape(2 * w), name="e0")
        e1 = Signal(signed_shape(2 * w - TILE), name="e1")
        # The low 2 TILE bits of d0 pass by the adder.
        m.d.sync += [e0.eq(Cat(d0[:2 * TILE], d0[2 * TILE:] + m02)), e1.eq(d1 + d2)]
        m.d.sync += self.p.eq(Cat(e0[:TILE], e0[TILE:] + e1))
        return m


def product_clocks(width: int, signed: bool = False) -> int:
    """Clocks a :class:`ProductStep` takes on a ``width``-bit multiplier: the operand load,
    the multiplier's latency and its last clock, the rounding register, the consumer."""
    return multiplier_latency(width, signed) + 3


class ProductStep:
    """FSM states that run one product through a shared :class:`TiledMultiplier`.

    A sequencer that uses one multiplier for a list of products (the hexapod's navigation
    and gait cores) calls :meth:`states` inside its ``m.FSM()`` once per product: state
    ``name`` loads the operand registers, ``name_WAIT`` counts the multiplier's latency
    and registers the product rounded half up by ``shift`` bits, ``name_DONE`` hands that
    register to ``done``: :func:`product_clocks` clocks in all.  The rounding register
    keeps the product's wide rounding adder and the consumer's logic in separate clocks.

    Parameters
    ----------
    m : Module
    mul : TiledMultiplier
        The shared multiplier; its operands are driven from registers made here.
    """

    def __init__(self, m, mul: TiledMultiplier):
        shape = signed_shape(mul.width) if mul.signed else unsigned(mul.width)
        self._m = m
        self._mul = mul
        self._a = Signal(shape, name="mul_a")
        self._b = Signal(shape, name="mul_b")
        self._count = Signal(range(mul.latency + 1), name="mul_count")
        self._rounded = Signal(signed_shape(2 * mul.width + 2), name="mul_rounded")
        m.d.comb += [mul.a.eq(self._a), mul.b.eq(self._b)]

    def states(self, name: str, a, b, shift: int, done, then: str) -> None:
        """``done(round(a * b / 2**shift))`` (a list of statements for ``m.d.sync``), then
        state ``then``."""
        m = self._m
        with m.State(name):
            m.d.sync += [self._a.eq(a), self._b.eq(b), self._count.eq(self._mul.latency)]
            m.next = f"{name}_WAIT"
        with m.State(f"{name}_WAIT"):
            m.d.sync += self._count.eq(self._count - 1)
            with m.If(self._count == 0):
                m.d.sync += self._rounded.eq(round_shift(self._mul.p, shift))
                m.next = f"{name}_DONE"
        with m.State(f"{name}_DONE"):
            m.d.sync += done(self._rounded)
            m.next = then
