"""Rounded integer square root as a stream core.

Digit-by-digit (restoring, radix 4) square root: each step brings down two radicand bits,
tries the next root bit with one subtraction and keeps the partial remainder
``rem = x_so_far - q**2``, which never exceeds ``2 q``.  After the last digit ``q`` is the
floor root and the rounding needs no further square: ``sqrt(x) >= q + 1/2`` exactly when
``rem > q`` (see :mod:`gaitcore.golden.isqrt`).  No multiplier, no table.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Module, Mux, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.isqrt import ARCHS, DEFAULT_CONFIG, IsqrtConfig

from .fixed import shape

__all__ = ["Isqrt", "default_core", "ARCHS"]


class Isqrt(wiring.Component):
    """Rounded unsigned square root ``r = round(sqrt(x))``.

    Parameters
    ----------
    config : IsqrtConfig
        Radicand width (the port formats come from it).
    arch : str
        ``"pipelined"``: one stage per root digit, one result per clock.  ``"iterative"``:
        one stage reused for every digit, one result every :attr:`interval` clocks.

    Members
    -------
    i : In(stream.Signature(StructLayout{x}))
        Radicand ``x`` in ``config.radicand``.
    o : Out(stream.Signature(StructLayout{r}))
        Root ``r`` in ``config.root``.

    Attributes
    ----------
    latency : int
        Cycles from the input handshake to the output becoming valid.
    interval : int
        Cycles between accepted inputs with the output always ready.
    """

    def __init__(self, config: IsqrtConfig = DEFAULT_CONFIG, arch: str = "pipelined"):
        if not isinstance(config, IsqrtConfig):
            raise TypeError(f"config must be an IsqrtConfig, got {config!r}")
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {ARCHS}, got {arch!r}")
        self._cfg = config
        self._arch = arch
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({"x": shape(config.radicand)}))),
            "o": Out(stream.Signature(data.StructLayout({"r": shape(config.root)}))),
        })

    @property
    def config(self) -> IsqrtConfig:
        return self._cfg

    @property
    def arch(self) -> str:
        return self._arch

    @property
    def latency(self) -> int:
        return self._cfg.latency(self._arch)

    @property
    def interval(self) -> int:
        return self._cfg.interval(self._arch)

    def port_docs(self) -> dict:
        cfg = self._cfg
        return {
            "i.payload.x": {"format": cfg.radicand, "unit": "code",
                            "meaning": "radicand; 2f fraction bits give a root with f"},
            "o.payload.r": {"format": cfg.root, "unit": "code",
                            "meaning": "round(sqrt(x)), rounded to nearest (no ties exist)"},
        }

    # --- datapath pieces (combinational) --------------------------------------------------
    def _state(self, name):
        n = self._cfg.digits
        return (Signal(unsigned(n + 2), name=f"{name}_rem"), Signal(unsigned(n), name=f"{name}_q"))

    def _step(self, m, rem, q, pair, name):
        """One root digit: returns the next ``(rem, q)`` as signals."""
        n = self._cfg.digits
        acc = Signal(unsigned(n + 4), name=f"{name}_acc")
        diff = Signal(unsigned(n + 5), name=f"{name}_diff")
        ge = Signal(name=f"{name}_ge")
        rem_n, q_n = self._state(name)
        m.d.comb += [
            acc.eq(Cat(pair, rem)),
            diff.eq(acc - Cat(Const(1, 2), q)),
            ge.eq(~diff[-1]),
            rem_n.eq(Mux(ge, diff, acc)),
            q_n.eq(Cat(ge, q)),
        ]
        return rem_n, q_n

    def _rounded(self, m, rem, q, name):
        r = Signal(shape(self._cfg.root), name=f"{name}_r")
        m.d.comb += r.eq(q + (rem > q))
        return r

    def _padded(self, x):
        """The radicand as ``2 * digits`` bits, so that every step takes a whole pair."""
        return Cat(x, Const(0, 2 * self._cfg.digits - self._cfg.width))

    # --- architectures --------------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        if self._arch == "pipelined":
            self._elaborate_pipelined(m)
        else:
            self._elaborate_iterative(m)
        return m

    def _elaborate_pipelined(self, m):
        n = self._cfg.digits
        # One enable for the whole pipeline: it advances unless a result waits untaken.
        en = Signal()
        m.d.comb += [en.eq(~self.o.valid | self.o.ready), self.i.ready.eq(en)]

        xs = self._padded(self.i.payload.x)
        rem, q = Const(0, 2), Const(0, 1)
        valid = self.i.valid
        # Stage k holds the radicand bits not yet consumed, the partial root and remainder.
        for k in range(n):
            rem_n, q_n = self._step(m, rem, q, xs[-2:], f"d{k}")
            last = k == n - 1
            if last:
                with m.If(en):
                    m.d.sync += [self.o.payload.r.eq(self._rounded(m, rem_n, q_n, "out")),
                                 self.o.valid.eq(valid)]
                break
            rest = Signal(2 * (n - k - 1), name=f"s{k}_x")
            rem_r, q_r = self._state(f"s{k}")
            valid_r = Signal(name=f"s{k}_valid")
            with m.If(en):
                m.d.sync += [rest.eq(xs[:-2]), rem_r.eq(rem_n), q_r.eq(q_n), valid_r.eq(valid)]
            xs, rem, q, valid = rest, rem_r, q_r, valid_r

    def _elaborate_iterative(self, m):
        n = self._cfg.digits
        busy = Signal()
        count = Signal(range(n))
        xs = Signal(2 * n, name="xs")
        rem, q = self._state("st")

        m.d.comb += self.i.ready.eq(~busy & (~self.o.valid | self.o.ready))
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += self.o.valid.eq(0)

        with m.If(self.i.valid & self.i.ready):
            m.d.sync += [xs.eq(self._padded(self.i.payload.x)), rem.eq(0), q.eq(0),
                         count.eq(0), busy.eq(1)]

        # The rounding's comparison and its increment each get a clock of their own
        # (``finish`` then ``round_up`` holds the comparison), out of the last digit's path.
        finish = Signal()
        rounding = Signal()
        round_up = Signal()
        rem_n, q_n = self._step(m, rem, q, xs[-2:], "it")
        with m.If(busy & ~finish & ~rounding):
            m.d.sync += [xs.eq(xs << 2), rem.eq(rem_n), q.eq(q_n), count.eq(count + 1)]
            with m.If(count == n - 1):
                m.d.sync += finish.eq(1)
        with m.If(finish):
            m.d.sync += [round_up.eq(rem > q), finish.eq(0), rounding.eq(1)]
        with m.If(rounding):
            m.d.sync += [self.o.payload.r.eq(q + round_up), self.o.valid.eq(1), busy.eq(0),
                         rounding.eq(0)]


def default_core() -> Isqrt:
    """The default configuration, as ``gaitcore verilog`` emits it."""
    return Isqrt(DEFAULT_CONFIG, arch="pipelined")
