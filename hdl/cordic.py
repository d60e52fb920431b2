"""The CORDIC engine shared by the oscillator and the inverse kinematics.

Its arithmetic is specified, step by step, in :mod:`gaitcore.golden.cordic`; this module
builds that datapath from the same :class:`~gaitcore.golden.cordic.CordicConfig`, so the
bit-true model and the hardware cannot disagree on a width, a table entry or a constant.
"""

from __future__ import annotations

from amaranth.hdl import Array, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import ARCHS, DEFAULT_CONFIG, CordicConfig, Mode

from .fixed import shape

__all__ = ["Cordic", "default_core", "ARCHS"]



def _input_layout(cfg: CordicConfig) -> data.StructLayout:
    return data.StructLayout({
        "mode": unsigned(2),
        "x": shape(cfg.data_in),
        "y": shape(cfg.data_in),
        "z": shape(cfg.angle),
    })


def _output_layout(cfg: CordicConfig) -> data.StructLayout:
    return data.StructLayout({
        "x": shape(cfg.data_out),
        "y": shape(cfg.data_out),
        "z": shape(cfg.angle),
    })


def _core_layout(cfg: CordicConfig) -> data.StructLayout:
    return data.StructLayout({
        "mode": unsigned(2),
        "x": signed(cfg.xw),
        "y": signed(cfg.xw),
        "z": signed(cfg.zw),
    })


def _state_layout(cfg: CordicConfig) -> data.StructLayout:
    """A registered step: the core values and the direction of the next micro-rotation."""
    return data.StructLayout({
        "mode": unsigned(2),
        "plus": unsigned(1),            # d = +1 for the next micro-rotation
        "x": signed(cfg.xw),
        "y": signed(cfg.xw),
        "z": signed(cfg.zw),
    })


def _load(dst, core, plus):
    """Register a step's values and its next direction."""
    return [dst.mode.eq(core.mode), dst.plus.eq(plus), dst.x.eq(core.x), dst.y.eq(core.y),
            dst.z.eq(core.z)]


def _sum_layout(cfg: CordicConfig, count: int) -> data.StructLayout:
    """Partial sums of the gain compensation, with the angle riding along."""
    w = cfg.xw + 1
    return data.StructLayout({
        "mode": unsigned(2),
        "x": data.ArrayLayout(signed(w), count),
        "y": data.ArrayLayout(signed(w), count),
        "z": signed(cfg.zw),
    })


def _add_sub(a, b, subtract):
    """``a - b`` if ``subtract`` else ``a + b``, as one adder (inverted operand, carry in)."""
    return a + (b ^ subtract.replicate(len(b)).as_signed()) + subtract


class Cordic(wiring.Component):
    """CORDIC engine: circular rotation, circular vectoring and linear vectoring (division).

    Parameters
    ----------
    config : CordicConfig
        Widths and iterations (the formats of every port come from it).
    arch : str
        ``"pipelined"``: one stage per iteration, one result per clock.  ``"iterative"``:
        one stage reused ``iterations`` times, one result every :attr:`interval` clocks.
    modes : tuple of Mode
        Modes built into the datapath.  A mode code the engine lacks is computed as
        ``modes[0]`` (never undefined).

    Members
    -------
    i : In(stream.Signature(StructLayout{mode, x, y, z}))
        Operands: ``x``, ``y`` in ``config.data_in``, ``z`` in ``config.angle``.
    o : Out(stream.Signature(StructLayout{x, y, z}))
        Results: ``x``, ``y`` in ``config.data_out``; ``z`` in ``config.angle`` (ROTATE,
        VECTOR) or ``config.quotient`` (DIVIDE).

    Attributes
    ----------
    latency : int
        Cycles from the input handshake to the output becoming valid.
    interval : int
        Cycles between accepted inputs with the output always ready.
    """

    def __init__(self, config: CordicConfig = DEFAULT_CONFIG, arch: str = "pipelined",
                 modes=tuple(Mode)):
        if not isinstance(config, CordicConfig):
            raise TypeError(f"config must be a CordicConfig, got {config!r}")
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {ARCHS}, got {arch!r}")
        modes = tuple(Mode(m) for m in modes)
        if not modes or len(set(modes)) != len(modes):
            raise ValueError(f"modes must be a non-empty tuple of distinct Mode values, "
                             f"got {modes!r}")
        self._cfg = config
        self._arch = arch
        self._modes = modes
        super().__init__({
            "i": In(stream.Signature(_input_layout(config))),
            "o": Out(stream.Signature(_output_layout(config))),
        })

    @property
    def config(self) -> CordicConfig:
        return self._cfg

    @property
    def arch(self) -> str:
        return self._arch

    @property
    def modes(self) -> tuple:
        return self._modes

    @property
    def latency(self) -> int:
        return self._cfg.latency(self._arch)

    @property
    def interval(self) -> int:
        return self._cfg.interval(self._arch)

    def port_docs(self) -> dict:
        cfg = self._cfg
        return {
            "i.payload.mode": {"format": None, "unit": "",
                               "meaning": "0 ROTATE (rotate (x, y) by z), 1 VECTOR "
                                          "(magnitude, atan2), 2 DIVIDE (y / x)"},
            "i.payload.x": {"format": cfg.data_in, "unit": "FS", "meaning": "x operand"},
            "i.payload.y": {"format": cfg.data_in, "unit": "FS", "meaning": "y operand"},
            "i.payload.z": {"format": cfg.angle, "unit": "pi rad",
                            "meaning": "rotation angle (ROTATE only)"},
            "o.payload.x": {"format": cfg.data_out, "unit": "FS",
                            "meaning": "rotated x (ROTATE), magnitude (VECTOR), x (DIVIDE)"},
            "o.payload.y": {"format": cfg.data_out, "unit": "FS",
                            "meaning": "rotated y (ROTATE), residual y (VECTOR, DIVIDE)"},
            "o.payload.z": {"format": cfg.angle, "unit": "pi rad",
                            "meaning": "atan2(y, x) (VECTOR), residual angle (ROTATE); "
                                       f"in DIVIDE the quotient y/x as {cfg.quotient.describe()}"},
        }

    # --- datapath pieces (combinational) --------------------------------------------------
    def _mode_of(self, m, code):
        """The mode actually computed for a payload mode code."""
        if len(self._modes) == 1:
            return Const(int(self._modes[0]), 2)
        sel = Signal(2, name="mode_eff")
        m.d.comb += sel.eq(int(self._modes[0]))
        for md in self._modes[1:]:
            with m.If(code == int(md)):
                m.d.comb += sel.eq(int(md))
        return sel

    def _is(self, mode, md):
        """``mode == md`` for a mode register or signal that only ever holds a built mode:
        constant when the built modes decide it (an engine without DIVIDE has no divider
        logic)."""
        if md not in self._modes:
            return Const(0)
        if len(self._modes) == 1:
            return Const(1)
        return mode == int(md)

    def _direction(self, m, core, name):
        """``d = +1`` for the next micro-rotation: computed once, then registered with the
        step, so a clock cycle holds only shift, add and register."""
        rule = {Mode.ROTATE: ~core.z[-1], Mode.VECTOR: core.y[-1],
                Mode.DIVIDE: core.y[-1] ^ core.x[-1]}
        built = [md for md in Mode if md in self._modes]
        out = rule[built[-1]]
        for md in reversed(built[:-1]):
            out = Mux(core.mode == int(md), rule[md], out)
        plus = Signal(name=f"{name}_plus")
        m.d.comb += plus.eq(out)
        return plus

    def _prerotate(self, m, payload, st):
        """Fold the operands into the CORDIC's range of convergence (into ``st``)."""
        cfg = self._cfg
        g = cfg.guard
        mode = self._mode_of(m, payload.mode)
        x0 = Signal(signed(cfg.xw), name="pre_x")
        y0 = Signal(signed(cfg.xw), name="pre_y")
        z0 = Signal(signed(cfg.zw), name="pre_z")
        m.d.comb += [x0.eq(payload.x << g), y0.eq(payload.y << g)]
        with m.If(self._is(mode, Mode.ROTATE)):
            m.d.comb += z0.eq(payload.z << g)
        flip_rot = self._is(mode, Mode.ROTATE) & (z0[-1] != z0[-2])
        flip_vec = self._is(mode, Mode.VECTOR) & x0[-1]
        m.d.comb += [
            st.mode.eq(mode),
            st.x.eq(Mux(flip_rot | flip_vec, -x0, x0)),
            st.y.eq(Mux(flip_rot | flip_vec, -y0, y0)),
        ]
        with m.If(flip_rot):
            m.d.comb += st.z.eq(z0 ^ (1 << (cfg.zw - 1)))
        with m.Elif(flip_vec):
            m.d.comb += st.z.eq(-(1 << (cfg.zw - 1)))
        with m.Else():
            m.d.comb += st.z.eq(z0)

    def _z_step(self, m, mode, i, atan, name):
        """The angle (or quotient) step of micro-rotation ``i``: ``atan`` or, in DIVIDE,
        ``2**-i``."""
        cfg = self._cfg
        quo_frac = cfg.zw - 2
        if isinstance(i, int):
            lin_step = Const(1 << (quo_frac - i), signed(cfg.zw))
        else:
            lin_step = Signal(signed(cfg.zw), name=f"{name}_lin")
            m.d.comb += lin_step.eq(Const(1 << quo_frac, signed(cfg.zw + 1)) >> i)
        step = Signal(signed(cfg.zw), name=f"{name}_step")
        m.d.comb += step.eq(Mux(self._is(mode, Mode.DIVIDE), lin_step, atan))
        return step

    def _iterate(self, m, cur, nxt, xs, ys, step):
        """One micro-rotation: ``xs``, ``ys`` are ``cur.x >> i``, ``cur.y >> i`` and
        ``step`` the angle step of :meth:`_z_step`; :meth:`_direction` of ``nxt`` gives
        the next step's direction."""
        div = self._is(cur.mode, Mode.DIVIDE)
        plus = cur.plus
        m.d.comb += [
            nxt.mode.eq(cur.mode),
            nxt.x.eq(Mux(div, cur.x, _add_sub(cur.x, ys, plus))),
            nxt.y.eq(_add_sub(cur.y, xs, ~plus)),
            nxt.z.eq(_add_sub(cur.z, step, plus)),
        ]

    def _round_z(self, z):
        """``z`` without its guard bits, rounded half up."""
        g = self._cfg.guard
        return (z + (1 << (g - 1))) >> g

    def _finish(self, m, mode, x, y, zr, out):
        """Drop the guard bits (the half LSB is already in the sum), saturate; ``zr`` is
        :meth:`_round_z` of the angle, which wraps (a quotient saturates)."""
        cfg = self._cfg
        g = cfg.guard
        fmt = cfg.data_out
        q = cfg.quotient

        def sat(v, lo, hi, width, name):
            r = Signal(signed(width), name=name)
            m.d.comb += r.eq(Mux(v > hi, hi, Mux(v < lo, lo, v)))
            return r

        m.d.comb += [
            out.x.eq(sat(x >> g, fmt.min_int, fmt.max_int, fmt.width, "x_sat")),
            out.y.eq(sat(y >> g, fmt.min_int, fmt.max_int, fmt.width, "y_sat")),
            # Angles wrap (the low bits of the rounded value); quotients saturate.
            out.z.eq(Mux(self._is(mode, Mode.DIVIDE),
                         sat(zr, q.min_int, q.max_int, q.width, "z_quo"),
                         zr[:cfg.angle_width])),
        ]

    # --- architectures --------------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        if self._arch == "pipelined":
            self._elaborate_pipelined(m)
        else:
            self._elaborate_iterative(m)
        return m

    def _gain_tree(self, m, nodes, levels, name):
        """Reduce ``(negative, value)`` terms pairwise for ``levels`` adder levels."""
        w = self._cfg.xw + 1
        for lvl in range(levels):
            nxt = []
            for k in range(0, len(nodes), 2):
                if k + 1 == len(nodes):
                    nxt.append(nodes[k])
                    continue
                (na, a), (nb, b) = nodes[k], nodes[k + 1]
                v = Signal(signed(w), name=f"{name}_l{lvl}_{k // 2}")
                if na == nb:
                    m.d.comb += v.eq(a + b)
                elif nb:
                    m.d.comb += v.eq(a - b)
                else:
                    m.d.comb += v.eq(b - a)
                nxt.append((na and nb, v))
            nodes = nxt
        return nodes

    def _elaborate_pipelined(self, m):
        cfg = self._cfg
        n = cfg.iterations
        layout = _state_layout(cfg)
        # One enable for the whole pipeline: it advances unless a result waits untaken.
        en = Signal()
        m.d.comb += [en.eq(~self.o.valid | self.o.ready), self.i.ready.eq(en)]

        pre = Signal(_core_layout(cfg), name="pre")
        self._prerotate(m, self.i.payload, pre)
        pre_plus = self._direction(m, pre, "pre")
        stages = [Signal(layout, name=f"s{k}") for k in range(n + 1)]
        valid = [Signal(name=f"v{k}") for k in range(n + 1)]
        with m.If(en):
            m.d.sync += [*_load(stages[0], pre, pre_plus), valid[0].eq(self.i.valid)]
        for k in range(n):
            cur = stages[k]
            nxt = Signal(_core_layout(cfg), name=f"it{k}")
            step = self._z_step(m, cur.mode, k, Const(cfg.atan_table[k], signed(cfg.zw)),
                                f"it{k}")
            self._iterate(m, cur, nxt, cur.x >> k, cur.y >> k, step)
            plus = self._direction(m, nxt, f"it{k}")
            with m.If(en):
                m.d.sync += [*_load(stages[k + 1], nxt, plus), valid[k + 1].eq(valid[k])]

        # Gain: terms (v >> e) and the rounding half, two adder levels per register.
        last = stages[n]
        div = self._is(last.mode, Mode.DIVIDE)
        half = Const(1 << (cfg.guard - 1), signed(cfg.xw + 1))
        n_nodes = len(cfg.gain_terms) + 1
        levels = max(1, (n_nodes - 1).bit_length())
        first = min(2, levels)
        count = -(-n_nodes // (1 << first))
        part = Signal(_sum_layout(cfg, count), name="part")
        part_q = Signal(_sum_layout(cfg, count), name="part_q")
        total = Signal(_sum_layout(cfg, 1), name="total")
        total_q = Signal(_sum_layout(cfg, 1), name="total_q")
        m.d.comb += [part.mode.eq(last.mode), part.z.eq(last.z),
                     total.mode.eq(part_q.mode), total.z.eq(part_q.z)]
        for axis in ("x", "y"):
            v = getattr(last, axis)
            nodes = [(neg, v >> e) for neg, e in cfg.gain_terms] + [(False, half)]
            nodes = self._gain_tree(m, nodes, first, f"g{axis}")
            if any(neg for neg, _ in nodes):
                raise AssertionError("gain tree left a negative partial sum at its register")
            bypass = Signal(signed(cfg.xw + 1), name=f"g{axis}_div")
            m.d.comb += bypass.eq(v + half)
            for k, (_, val) in enumerate(nodes):
                m.d.comb += getattr(part, axis)[k].eq(Mux(div, bypass if k == 0 else 0, val))
            src = getattr(part_q, axis)
            (neg, val), = self._gain_tree(m, [(False, src[k]) for k in range(count)],
                                          levels - first, f"h{axis}")
            m.d.comb += getattr(total, axis)[0].eq(val)
        res = Signal(self.o.payload.shape(), name="res")
        zr = Signal(signed(cfg.zw + 1 - cfg.guard), name="zr")
        m.d.comb += zr.eq(self._round_z(total_q.z))
        self._finish(m, total_q.mode, total_q.x[0], total_q.y[0], zr, res)
        part_valid, total_valid = Signal(), Signal()
        with m.If(en):
            m.d.sync += [
                part_q.eq(part), part_valid.eq(valid[n]),
                total_q.eq(total), total_valid.eq(part_valid),
                self.o.payload.eq(res), self.o.valid.eq(total_valid),
            ]

    def _elaborate_iterative(self, m):
        cfg = self._cfg
        n = cfg.iterations
        terms = cfg.gain_terms
        layout = _state_layout(cfg)
        st = Signal(layout, name="st")
        acc_x = Signal(signed(cfg.xw + 1))
        acc_y = Signal(signed(cfg.xw + 1))
        busy = Signal()
        gain = Signal()                 # the iterations are done; adding gain terms
        add = Signal()                  # second clock of a step: shifted operands are ready
        count = Signal(range(max(n, len(terms)) + 1))

        m.d.comb += self.i.ready.eq(~busy & (~self.o.valid | self.o.ready))
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += self.o.valid.eq(0)

        # Each step takes two clocks: the barrel shifters (by i for a micro-rotation, by e_j
        # for a gain term) fill a register, then one adder per axis uses it.  Latency is of
        # no concern at a 100 Hz control tick; the clock rate and the area are.  Everything
        # the step counter selects (shift amount, angle step, gain sign) comes from a
        # register loaded a clock or more ahead, so no path runs from the counter through a
        # table into the shifters or adders.
        amount = Signal(range(cfg.xw + 1), name="amount")
        e_first = terms[0][1]
        # The shift amount of the next gain step; the last step's successor is never used.
        e_next = Array(Const(terms[k + 1][1] if k + 1 < len(terms) else 0, range(cfg.xw + 1))
                       for k in range(1 << len(count)))
        neg_rom = Array(Const(int(neg), 1) for neg, _ in terms)
        neg = Signal(name="neg")
        xs = Signal(signed(cfg.xw), name="xs")
        ys = Signal(signed(cfg.xw), name="ys")
        atan_rom = Array(Const(a, signed(cfg.zw)) for a in cfg.atan_table)
        step_next = self._z_step(m, st.mode, count, atan_rom[count], "it")
        step = Signal(signed(cfg.zw), name="step")
        with m.If(busy & ~add):
            m.d.sync += [xs.eq(st.x >> amount), ys.eq(st.y >> amount), step.eq(step_next),
                         neg.eq(neg_rom[count])]
        # The first direction from the pre-rotated operands once they are registered (not
        # through the pre-rotation's negations); every later one from the adders' sums.
        with m.If(busy & ~add & ~gain & (count == 0)):
            m.d.sync += st.plus.eq(self._direction(m, st, "first"))

        pre = Signal(_core_layout(cfg), name="pre")
        self._prerotate(m, self.i.payload, pre)
        nxt = Signal(_core_layout(cfg), name="it")
        self._iterate(m, st, nxt, xs, ys, step)

        half = 1 << (cfg.guard - 1)
        div = self._is(st.mode, Mode.DIVIDE)
        # The angle is final once the iterations are; its rounding is registered during the
        # gain steps, well before the result is.
        zr = Signal(signed(cfg.zw + 1 - cfg.guard), name="zr")
        m.d.sync += zr.eq(self._round_z(st.z))
        res = Signal(self.o.payload.shape(), name="res")
        self._finish(m, st.mode, acc_x, acc_y, zr, res)

        with m.If(self.i.valid & self.i.ready):
            m.d.sync += [st.mode.eq(pre.mode), st.x.eq(pre.x), st.y.eq(pre.y),
                         st.z.eq(pre.z), count.eq(0), busy.eq(1), gain.eq(0),
                         add.eq(0), amount.eq(0),
                         acc_x.eq(half), acc_y.eq(half)]
        with m.If(busy & ~add & ~(gain & (count == len(terms)))):
            m.d.sync += add.eq(1)
        with m.If(busy & add & ~gain):
            m.d.sync += [*_load(st, nxt, self._direction(m, nxt, "it")),
                         count.eq(count + 1), add.eq(0),
                         amount.eq(count + 1)]
            with m.If(count == n - 1):
                m.d.sync += [gain.eq(1), count.eq(0), amount.eq(e_first)]
        with m.If(busy & add & gain):
            m.d.sync += [count.eq(count + 1), add.eq(0), amount.eq(e_next[count])]
            with m.If(div):
                # Scaled by 1: the first gain step adds v itself, the others nothing.
                with m.If(count == 0):
                    m.d.sync += [acc_x.eq(acc_x + st.x), acc_y.eq(acc_y + st.y)]
            with m.Else():
                m.d.sync += [acc_x.eq(_add_sub(acc_x, xs, neg)),
                             acc_y.eq(_add_sub(acc_y, ys, neg))]
        with m.If(busy & gain & (count == len(terms))):
            m.d.sync += [self.o.payload.eq(res), self.o.valid.eq(1), busy.eq(0)]


def default_core() -> Cordic:
    """The default configuration, as ``gaitcore verilog`` emits it."""
    return Cordic(DEFAULT_CONFIG, arch="pipelined")


def iterative_core() -> Cordic:
    """The default configuration on the iterative architecture."""
    return Cordic(DEFAULT_CONFIG, arch="iterative")
