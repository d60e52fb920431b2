"""The CORDIC engine shared by the oscillator and the inverse kinematics.

Its arithmetic is specified, step by step, in :mod:`gaitcore.golden.cordic`; this module
builds that datapath from the same :class:`~gaitcore.golden.cordic.CordicConfig`, so the
bit-true model and the hardware cannot disagree on a width, a table entry or a constant.
"""

from __future__ import annotations

from amaranth.hdl import Array, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import DEFAULT_CONFIG, CordicConfig, Mode

from .fixed import shape

__all__ = ["Cordic", "default_core", "ARCHS"]

ARCHS = ("pipelined", "iterative")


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


def _state_layout(cfg: CordicConfig) -> data.StructLayout:
    return data.StructLayout({
        "mode": unsigned(2),
        "x": signed(cfg.xw),
        "y": signed(cfg.xw),
        "z": signed(cfg.zw),
    })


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

    def _prerotate(self, m, payload, st):
        cfg = self._cfg
        g = cfg.guard
        mode = self._mode_of(m, payload.mode)
        x0 = Signal(signed(cfg.xw), name="pre_x")
        y0 = Signal(signed(cfg.xw), name="pre_y")
        z0 = Signal(signed(cfg.zw), name="pre_z")
        m.d.comb += [x0.eq(payload.x << g), y0.eq(payload.y << g)]
        with m.If(mode == Mode.ROTATE):
            m.d.comb += z0.eq(payload.z << g)
        flip_rot = (mode == Mode.ROTATE) & (z0[-1] != z0[-2])
        flip_vec = (mode == Mode.VECTOR) & x0[-1]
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

    def _iterate(self, m, cur, nxt, i, atan, name):
        """One micro-rotation: ``i`` is the shift (constant or signal), ``atan`` its angle."""
        cfg = self._cfg
        quo_frac = cfg.zw - 2
        rot = cur.mode == Mode.ROTATE
        vec = cur.mode == Mode.VECTOR
        div = cur.mode == Mode.DIVIDE
        # d = +1 (rotate counter-clockwise, subtract the angle) or -1.
        plus = Signal(name=f"{name}_plus")
        m.d.comb += plus.eq(Mux(rot, ~cur.z[-1], Mux(vec, cur.y[-1], cur.y[-1] ^ cur.x[-1])))
        xs = Signal(signed(cfg.xw), name=f"{name}_xs")
        ys = Signal(signed(cfg.xw), name=f"{name}_ys")
        m.d.comb += [xs.eq(cur.x >> i), ys.eq(cur.y >> i)]
        if isinstance(i, int):
            lin_step = Const(1 << (quo_frac - i), signed(cfg.zw))
        else:
            lin_step = Signal(signed(cfg.zw), name=f"{name}_lin")
            m.d.comb += lin_step.eq(Const(1 << quo_frac, signed(cfg.zw + 1)) >> i)
        step = Signal(signed(cfg.zw), name=f"{name}_step")
        m.d.comb += step.eq(Mux(div, lin_step, atan))
        m.d.comb += [
            nxt.mode.eq(cur.mode),
            nxt.x.eq(Mux(div, cur.x, Mux(plus, cur.x - ys, cur.x + ys))),
            nxt.y.eq(Mux(plus, cur.y + xs, cur.y - xs)),
            nxt.z.eq(Mux(plus, cur.z - step, cur.z + step)),
        ]

    def _finish(self, m, st, out):
        """Gain compensation, rounding and saturation into the output payload."""
        cfg = self._cfg
        g = cfg.guard
        fmt = cfg.data_out
        k = Const(cfg.k_code, unsigned(cfg.k_frac))
        div = st.mode == Mode.DIVIDE

        def rounded(v, shift, name):
            r = Signal(signed(len(v) + 1), name=name)
            m.d.comb += r.eq((v + (1 << (shift - 1))) >> shift)
            return r

        def sat(v, lo, hi, width, name):
            r = Signal(signed(width), name=name)
            m.d.comb += r.eq(Mux(v > hi, hi, Mux(v < lo, lo, v)))
            return r

        kx = rounded(st.x * k, g + cfg.k_frac, "kx")
        ky = rounded(st.y * k, g + cfg.k_frac, "ky")
        ux = rounded(st.x, g, "ux")
        uy = rounded(st.y, g, "uy")
        zr = rounded(st.z, g, "zr")
        x_out = sat(Mux(div, ux, kx), fmt.min_int, fmt.max_int, fmt.width, "x_sat")
        y_out = sat(Mux(div, uy, ky), fmt.min_int, fmt.max_int, fmt.width, "y_sat")
        q = cfg.quotient
        z_quo = sat(zr, q.min_int, q.max_int, q.width, "z_quo")
        m.d.comb += [
            out.x.eq(x_out),
            out.y.eq(y_out),
            # Angles wrap (the low bits of the rounded value); quotients saturate.
            out.z.eq(Mux(div, z_quo, zr[:cfg.angle_width])),
        ]

    # --- architectures --------------------------------------------------------------------
    def elaborate(self, platform):
        m = Module()
        if self._arch == "pipelined":
            self._elaborate_pipelined(m)
        else:
            self._elaborate_iterative(m)
        return m

    def _elaborate_pipelined(self, m):
        cfg = self._cfg
        n = cfg.iterations
        layout = _state_layout(cfg)
        # One enable for the whole pipeline: it advances unless a result waits untaken.
        en = Signal()
        m.d.comb += [en.eq(~self.o.valid | self.o.ready), self.i.ready.eq(en)]

        pre = Signal(layout, name="pre")
        self._prerotate(m, self.i.payload, pre)
        stages = [Signal(layout, name=f"s{k}") for k in range(n + 1)]
        valid = [Signal(name=f"v{k}") for k in range(n + 1)]
        with m.If(en):
            m.d.sync += [stages[0].eq(pre), valid[0].eq(self.i.valid)]
        for k in range(n):
            nxt = Signal(layout, name=f"it{k}")
            self._iterate(m, stages[k], nxt, k, Const(cfg.atan_table[k], signed(cfg.zw)),
                          f"it{k}")
            with m.If(en):
                m.d.sync += [stages[k + 1].eq(nxt), valid[k + 1].eq(valid[k])]
        res = Signal(self.o.payload.shape(), name="res")
        self._finish(m, stages[n], res)
        with m.If(en):
            m.d.sync += [self.o.payload.eq(res), self.o.valid.eq(valid[n])]

    def _elaborate_iterative(self, m):
        cfg = self._cfg
        n = cfg.iterations
        layout = _state_layout(cfg)
        busy = Signal()
        count = Signal(range(n + 1))
        st = Signal(layout, name="st")

        m.d.comb += self.i.ready.eq(~busy & (~self.o.valid | self.o.ready))
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += self.o.valid.eq(0)

        pre = Signal(layout, name="pre")
        self._prerotate(m, self.i.payload, pre)
        with m.If(self.i.valid & self.i.ready):
            m.d.sync += [st.eq(pre), count.eq(0), busy.eq(1)]

        atan_rom = Array(Const(a, signed(cfg.zw)) for a in cfg.atan_table)
        atan = Signal(signed(cfg.zw), name="atan")
        m.d.comb += atan.eq(atan_rom[count[:max(1, (n - 1).bit_length())]])
        nxt = Signal(layout, name="it")
        self._iterate(m, st, nxt, count, atan, "it")
        res = Signal(self.o.payload.shape(), name="res")
        self._finish(m, st, res)
        with m.If(busy):
            with m.If(count == n):
                m.d.sync += [self.o.payload.eq(res), self.o.valid.eq(1), busy.eq(0)]
            with m.Else():
                m.d.sync += [st.eq(nxt), count.eq(count + 1)]


def default_core() -> Cordic:
    """The default configuration, as ``gaitcore verilog`` emits it."""
    return Cordic(DEFAULT_CONFIG, arch="pipelined")
