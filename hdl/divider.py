"""Sequential restoring divider: the LWPR core's one divider, as a stream core.

It computes :func:`gaitcore.golden.lwpr_bittrue.divide` bit for bit: ``num / den`` (codes
of the formats ``num`` and ``den``) rounded half up to ``out``'s fraction bits, saturated to
``out``, 0 when ``den`` is 0.  How:

* ``A = |num| << (k + 1)`` and ``B = den`` when ``k = out.frac - num.frac + den.frac`` is
  at least 0, else ``A = |num| << 1`` and ``B = den << -k``: ``A / B`` is twice the exact
  quotient in ``out``'s codes.
* ``Q = floor(A / B)`` on ``out.width + 1`` bits, one bit a clock (restoring: the partial
  remainder shifted left by one, the next bit of ``A`` brought in, ``B`` subtracted where it
  fits).  ``A >= B << (out.width + 1)`` is found at the load and saturates.
* The sign: ``F = Q`` for ``num >= 0``, else ``-Q - (remainder != 0)`` (the floor of the
  negative quotient); ``q = sat((F + 1) >> 1)``, the half-up rounding, computed as one
  sum of ``Q`` and the rails as comparisons of ``Q`` with constants (every path from the
  registers crosses one carry chain).

One load clock, ``out.width + 1`` quotient clocks, one clock for sign, rounding and
saturation: ``latency = interval = out.width + 3`` (``divide_clocks``).
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.fixedpoint import Fixed
from gaitcore.golden.lwpr_bittrue import divide_clocks

from .fixed import shape

__all__ = ["Divider"]


class Divider(wiring.Component):
    """``q = sat(round_half_up(num / den))`` in ``out``, iterative.

    Parameters
    ----------
    num : Fixed
        Dividend's format (signed or unsigned).
    den : Fixed
        Divisor's format, unsigned (every divisor of the LWPR is non-negative).
    out : Fixed
        Quotient's format, signed.

    Members
    -------
    i : In(stream.Signature(StructLayout{num, den}))
    o : Out(stream.Signature(StructLayout{q}))

    Attributes
    ----------
    latency, interval : int
        Clocks from an accepted input to its result, and between accepted inputs.
    """

    def __init__(self, num: Fixed, den: Fixed, out: Fixed):
        for name, fmt in (("num", num), ("den", den), ("out", out)):
            if not isinstance(fmt, Fixed):
                raise TypeError(f"{name} must be a Fixed, got {fmt!r}")
        if den.signed:
            raise ValueError(f"den must be an unsigned format, got {den.describe()}")
        if not out.signed:
            raise ValueError(f"out must be a signed format, got {out.describe()}")
        self._num, self._den, self._out = num, den, out
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({"num": shape(num),
                                                        "den": shape(den)}))),
            "o": Out(stream.Signature(data.StructLayout({"q": shape(out)}))),
        })

    @property
    def latency(self) -> int:
        return divide_clocks(self._out)

    @property
    def interval(self) -> int:
        return divide_clocks(self._out)

    def elaborate(self, platform):
        m = Module()
        num, den, out = self._num, self._den, self._out
        k = out.frac_bits - num.frac_bits + den.frac_bits
        qb = out.width + 1                                 # quotient bits
        a_shift = k + 1 if k >= 0 else 1
        b_shift = 0 if k >= 0 else -k
        a_width = num.width + a_shift
        b_width = den.width + b_shift

        busy = Signal()
        finish = Signal()
        count = Signal(range(qb + 1))
        neg = Signal()
        zero = Signal()
        over = Signal()
        low = Signal(qb, name="a_low")               # A's bits still to bring down
        b = Signal(unsigned(b_width))
        rem = Signal(unsigned(b_width + 1))
        q = Signal(unsigned(qb))

        m.d.comb += self.i.ready.eq(~busy & (~self.o.valid | self.o.ready))
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += self.o.valid.eq(0)

        # Load: |num| aligned into A, its top bits as the first partial remainder.
        p = self.i.payload
        mag = Signal(unsigned(num.width), name="mag")
        a = Signal(unsigned(max(a_width, qb + 1)), name="a")
        b_in = Signal(unsigned(b_width), name="b_in")
        m.d.comb += [
            mag.eq(Mux(p.num < 0, -p.num, p.num) if num.signed else p.num),
            a.eq(mag << a_shift),
            b_in.eq(p.den << b_shift),
        ]
        with m.If(self.i.valid & self.i.ready):
            m.d.sync += [
                neg.eq(p.num < 0 if num.signed else 0),
                zero.eq(p.den == 0),
                over.eq((a >> qb) >= b_in),
                rem.eq(a >> qb), low.eq(a[:qb]), b.eq(b_in), q.eq(0),
                count.eq(0), busy.eq(1),
            ]

        # One quotient bit a clock.  nz = (rem != 0) is registered beside the remainder
        # (timing: no wide OR in front of the rounding's carry chain): the new remainder
        # is x - b (fits) or x, so it is non-zero iff x != b or x != 0, comparisons of
        # registers beside the subtraction (exact while rem < b, i.e. unless ``over``,
        # whose result does not read nz).
        x = Cat(low[-1], rem)
        trial = Signal(unsigned(b_width + 2), name="trial")
        fits = Signal()
        nz = Signal(name="nz")
        m.d.comb += [trial.eq(x - b), fits.eq(~trial[-1])]
        with m.If(busy & ~finish):
            m.d.sync += [
                rem.eq(Mux(fits, trial, x)),
                nz.eq(Mux(fits, x != b, x != 0)),
                low.eq(low << 1),
                q.eq(Cat(fits, q)),
                count.eq(count + 1),
            ]
            with m.If(count == qb - 1):
                m.d.sync += finish.eq(1)

        # Sign, half-up rounding, saturation, each from the registers by one carry chain:
        # with nz = (rem != 0) (registered above), F = Q or -Q - nz and q = (F + 1) >> 1 is
        # (Q + 1) >> 1 (above the rail iff Q >= 2 max + 1) or ((1 - nz) - Q) >> 1 (below
        # the rail iff Q >= 2 - 2 min - nz).
        pos = Signal(signed(qb + 2), name="pos")
        neg_q = Signal(signed(qb + 2), name="neg_q")
        m.d.comb += [
            pos.eq((q + 1) >> 1),
            neg_q.eq(((~nz).as_unsigned() - q) >> 1),
        ]
        pos_over = q >= 2 * out.max_int + 1
        neg_under = Mux(nz, q >= 1 - 2 * out.min_int, q >= 2 - 2 * out.min_int)
        lo, hi = Const(out.min_int, shape(out)), Const(out.max_int, shape(out))
        with m.If(finish):
            m.d.sync += [busy.eq(0), finish.eq(0), self.o.valid.eq(1)]
            with m.If(zero):
                m.d.sync += self.o.payload.q.eq(0)
            with m.Elif(over):
                m.d.sync += self.o.payload.q.eq(Mux(neg, lo, hi))
            with m.Elif(neg):
                m.d.sync += self.o.payload.q.eq(Mux(neg_under, lo, neg_q))
            with m.Else():
                m.d.sync += self.o.payload.q.eq(Mux(pos_over, hi, pos))
        return m
