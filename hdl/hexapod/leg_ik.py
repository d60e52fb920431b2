"""Coxa-femur-tibia leg IK core on the project's CORDIC and square root.

Computes, bit for bit, :func:`gaitcore.golden.hexapod.ik_bittrue.leg_ik_bittrue`: four
VECTOR operations on one :class:`~gaitcore.hdl.cordic.Cordic` (built with VECTOR and ROTATE, see
:attr:`~gaitcore.golden.hexapod.ik_bittrue.LegIKConfig.cordic_modes`), one rounded square root on
one :class:`~gaitcore.hdl.isqrt.Isqrt` and three products on one
:class:`~gaitcore.hdl.hexapod.multiplier.TiledMultiplier`, one leg at a time, in a fixed
order:

1. ``VECTOR(x, y)`` -> ``rho``, ``coxa``; ``r = rho - L_c`` and ``h = -z`` registered;
2. ``|r|^2``, then ``|h|^2`` through the multiplier, summed into ``D2``;
3. the reach flag and the offset sums of ``A``, ``B``, ``N1``, ``N2`` (one clock), their
   shifts and clamps (one clock), ``A * B`` through the multiplier;
4. the square root of ``A * B``, rounded to the CORDIC's ``S``;
5. ``VECTOR(N1, S)`` -> ``alpha``, ``VECTOR(N2, S)`` -> ``beta``, ``VECTOR(r, h)`` (halved
   when beyond the CORDIC input) -> ``gamma``;
6. ``femur = alpha - gamma``, ``tibia = alpha + beta`` into the output register.

Each CORDIC operand pair is loaded into one register pair before it is issued, so the
engine sees registers, not a multiplexer, and a registered zero test on that pair gives
the model's rule that the vector ``(0, 0)`` takes angle 0.

Why one leg at a time, iterative engines by default: the hexapod's controller runs at
100 Hz (``ctrl_dt`` 10 ms) and needs six legs a step.  The iterative core solves a leg in
:attr:`LegIK.latency` = 301 clocks, six legs in 1806 clocks = 18 us at 100 MHz, 0.2 % of
the step; a pipelined CORDIC (24 stages of 24-bit adders) and square root (29 stages)
would buy a 2x shorter leg at several times the area, for nothing the gait can use (one
leg at a time leaves a pipeline empty but for one operation).  ``arch="pipelined"`` builds
the same sequence on the pipelined engines (146 clocks a leg, the same bits).

Every input word has a defined result (:mod:`gaitcore.golden.hexapod.ik_bittrue`).
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import ARCHS, Mode
from gaitcore.golden.hexapod.geometry import LEG_JOINT_KINDS
from gaitcore.golden.hexapod.ik_bittrue import (CORDIC_OPS_PER_LEG, DEFAULT_LEG_IK,
                                                LegIKConfig)

from ..cordic import Cordic
from ..fixed import round_shift, saturate, shape
from ..isqrt import Isqrt
from .multiplier import TiledMultiplier, multiplier_latency

__all__ = ["LegIK", "ARCHS", "TAG_BITS", "input_layout", "output_layout", "default_core",
           "pipelined_core"]

#: Width of the tag passed from input to output (the caller's leg number, 0-7).
TAG_BITS = 3


def input_layout(cfg: LegIKConfig) -> data.StructLayout:
    return data.StructLayout({
        "tag": unsigned(TAG_BITS),
        "x": shape(cfg.length),
        "y": shape(cfg.length),
        "z": shape(cfg.length),
    })


def output_layout(cfg: LegIKConfig) -> data.StructLayout:
    return data.StructLayout({
        "tag": unsigned(TAG_BITS),
        "unreachable": unsigned(1),
        "angles": data.StructLayout({j: shape(cfg.angle) for j in LEG_JOINT_KINDS}),
    })


def _clamp_unsigned(value, bits: int):
    """A signed ``value`` clipped to ``[0, 2**bits - 1]`` by bit tests (the sign, an OR of
    the bits above), no comparator."""
    top = Const((1 << bits) - 1, bits)
    above = value[bits:-1].any() if len(value) > bits + 1 else Const(0)
    return Mux(value[-1], 0, Mux(above, top, value[:bits]))


def _magnitude(value, bits: int):
    """``|value|`` of a signed value, cut to ``bits`` (the caller knows it fits)."""
    return Mux(value[-1], -value, value)[:bits]


class LegIK(wiring.Component):
    """Inverse kinematics of one hexapod leg per transaction: foot target in the leg frame
    to coxa, femur and tibia angles, with the reach flag.

    Parameters
    ----------
    config : LegIKConfig
        Geometry, CORDIC configuration and internal widths.
    arch : str
        ``"iterative"`` (default) or ``"pipelined"``: the architecture of the CORDIC and the
        square root; the sequence and the results are the same.

    Members
    -------
    i : In(stream.Signature(StructLayout{tag, x, y, z}))
        Foot target ``(x, y, z)`` in ``config.length`` (leg frame: x out along the mount,
        z up); ``tag`` is passed through.
    o : Out(stream.Signature(StructLayout{tag, unreachable, angles{coxa, femur, tibia}}))
        Joint angles in ``config.angle`` (binary angle, the hexapod's joint convention);
        ``unreachable`` set when the target lay beyond the femur and tibia's reach (then
        the leg is straight or folded and aimed at it).  In input order.

    Attributes
    ----------
    latency : int
        Clocks from taking a target to the first clock its result can be taken at:
        ``4 (Lc + 1) + (Lq + 1) + 3 (Lm + 1) + 4`` (an issue clock per engine operation,
        a wait per product, the squaring, offset and clamp clocks, the output register),
        ``Lc``, ``Lq``, ``Lm`` being the CORDIC's, the square root's and the multiplier's
        latencies: 301 iterative, 146 pipelined by default.
    interval : int
        Clocks between taken targets with the output always ready: ``latency`` (the next
        target is taken in the clock its predecessor's result is).
    """

    def __init__(self, config: LegIKConfig = DEFAULT_LEG_IK, arch: str = "iterative"):
        if not isinstance(config, LegIKConfig):
            raise TypeError(f"config must be a LegIKConfig, got {config!r}")
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {ARCHS}, got {arch!r}")
        self._cfg = config
        self._arch = arch
        super().__init__({
            "i": In(stream.Signature(input_layout(config))),
            "o": Out(stream.Signature(output_layout(config))),
        })

    @property
    def config(self) -> LegIKConfig:
        return self._cfg

    @property
    def arch(self) -> str:
        return self._arch

    @property
    def mul_width(self) -> int:
        """Operand width of the multiplier: ``|r|``, ``|h|`` or ``A``, ``B``."""
        cfg = self._cfg
        return max(cfg.mag_bits, cfg.a_bits, cfg.b_bits)

    @property
    def latency(self) -> int:
        cfg = self._cfg
        lc = cfg.cordic.latency(self._arch)
        lq = cfg.isqrt.latency(self._arch)
        lm = multiplier_latency(self.mul_width)
        return CORDIC_OPS_PER_LEG * (lc + 1) + (lq + 1) + 3 * (lm + 1) + 4

    @property
    def interval(self) -> int:
        return self.latency

    def port_docs(self) -> dict:
        cfg = self._cfg
        docs = {
            "i.payload.tag": {"format": None, "unit": "",
                              "meaning": "passed through to the output (the leg number)"},
            "o.payload.tag": {"format": None, "unit": "", "meaning": "the input's tag"},
            "o.payload.unreachable": {"format": None, "unit": "",
                                      "meaning": "target beyond the femur and tibia's reach "
                                                 "(leg straight or folded, aimed at it)"},
        }
        for k, axis in enumerate("xyz"):
            docs[f"i.payload.{axis}"] = {"format": cfg.length, "unit": "m",
                                         "meaning": f"foot target {axis} in the leg frame"}
        for j in LEG_JOINT_KINDS:
            docs[f"o.payload.angles.{j}"] = {"format": cfg.angle, "unit": "pi rad",
                                             "meaning": f"{j} joint angle (docs/hexapod.md)"}
        return docs

    def elaborate(self, platform):
        cfg = self._cfg
        din = cfg.cordic.data_in
        ang = shape(cfg.angle)
        m = Module()
        m.submodules.cordic = cordic = Cordic(cfg.cordic, arch=self._arch,
                                              modes=cfg.cordic_modes)
        m.submodules.isqrt = isqrt = Isqrt(cfg.isqrt, arch=self._arch)
        m.submodules.mul = mul = TiledMultiplier(self.mul_width)

        tag = Signal(TAG_BITS)
        z = Signal(shape(cfg.length))
        # The CORDIC's operand registers and their zero test (the (0, 0) rule).
        cx = Signal(shape(din))
        cy = Signal(shape(din))
        zero = Signal()
        r = Signal(signed(cfg.r_bits))
        h = Signal(signed(cfg.length.width + 1))
        d2 = Signal(unsigned(cfg.d2_bits))
        raw_bits = cfg.d2_bits + 2
        a_raw = Signal(signed(raw_bits))
        b_raw = Signal(signed(raw_bits))
        n1_raw = Signal(signed(raw_bits))
        n2_raw = Signal(signed(raw_bits))
        flag = Signal()
        n1 = Signal(shape(din))
        n2 = Signal(shape(din))
        s = Signal(shape(din))
        alpha = Signal(ang)
        beta = Signal(ang)
        count = Signal(range(mul.latency + 1))
        op_a = Signal(unsigned(self.mul_width))
        op_b = Signal(unsigned(self.mul_width))
        result = Signal(output_layout(cfg))
        full = Signal()

        m.d.comb += [
            mul.a.eq(op_a), mul.b.eq(op_b),
            cordic.i.payload.mode.eq(int(Mode.VECTOR)),
            cordic.i.payload.x.eq(cx), cordic.i.payload.y.eq(cy),
            cordic.i.payload.z.eq(0),
            cordic.o.ready.eq(1),
            isqrt.i.payload.x.eq(mul.p[:cfg.isqrt.width]),
            isqrt.o.ready.eq(1),
            self.o.valid.eq(full),
            self.o.payload.eq(result),
        ]
        # Registered: the operands hold still from their load to the result (the CORDIC's
        # latency, many clocks), and the zero test stays off the angle adders' path.
        m.d.sync += zero.eq((cx == 0) & (cy == 0))
        angle_out = Mux(zero, 0, cordic.o.payload.z)

        def load(vx, vy):
            return [cx.eq(vx), cy.eq(vy)]

        def issue(state_next):
            m.d.comb += cordic.i.valid.eq(1)
            with m.If(cordic.i.ready):
                m.next = state_next

        big = (r > din.max_int) | (h > din.max_int)
        half_ab = 1 << (cfg.ab_shift - 1)
        nshift = cfg.r2_frac - cfg.nq
        half_n = 1 << (nshift - 1)
        with m.FSM():
            with m.State("IDLE"):
                # A waiting result may be taken in the same clock (the result register is
                # written again only at the end of this leg).
                m.d.comb += self.i.ready.eq(~full | self.o.ready)
                with m.If(self.i.valid & self.i.ready):
                    m.d.sync += [tag.eq(self.i.payload.tag), z.eq(self.i.payload.z),
                                 *load(self.i.payload.x, self.i.payload.y)]
                    m.next = "COXA"
            with m.State("COXA"):
                issue("COXA_WAIT")
            with m.State("COXA_WAIT"):
                with m.If(cordic.o.valid):
                    m.d.sync += [r.eq(cordic.o.payload.x - cfg.coxa_code), h.eq(-z),
                                 result.angles.coxa.eq(angle_out)]
                    m.next = "SQUARE_R"
            with m.State("SQUARE_R"):
                mag = _magnitude(r, cfg.mag_bits)
                m.d.sync += [op_a.eq(mag), op_b.eq(mag), count.eq(mul.latency)]
                m.next = "WAIT_R"
            with m.State("WAIT_R"):
                m.d.sync += count.eq(count - 1)
                with m.If(count == 0):
                    mag = _magnitude(h, cfg.mag_bits)
                    m.d.sync += [d2.eq(mul.p), op_a.eq(mag), op_b.eq(mag),
                                 count.eq(mul.latency)]
                    m.next = "WAIT_H"
            with m.State("WAIT_H"):
                m.d.sync += count.eq(count - 1)
                with m.If(count == 0):
                    m.d.sync += d2.eq(d2 + mul.p)
                    m.next = "OFFSETS"
            with m.State("OFFSETS"):
                m.d.sync += [
                    a_raw.eq(Const(cfg.r2_max + half_ab, signed(raw_bits)) - d2),
                    b_raw.eq(d2 + (half_ab - cfg.r2_min)),
                    n1_raw.eq(d2 + (cfg.c_alpha + half_n)),
                    n2_raw.eq(d2 + (half_n - cfg.c_alpha)),
                    flag.eq((d2 > cfg.r2_max) | (d2 < cfg.r2_min)),
                ]
                m.next = "CLAMPS"
            with m.State("CLAMPS"):
                m.d.sync += [
                    op_a.eq(_clamp_unsigned(a_raw >> cfg.ab_shift, cfg.a_bits)),
                    op_b.eq(_clamp_unsigned(b_raw >> cfg.ab_shift, cfg.b_bits)),
                    n1.eq(saturate(n1_raw >> nshift, din)),
                    n2.eq(saturate(n2_raw >> nshift, din)),
                    count.eq(mul.latency),
                ]
                m.next = "WAIT_AB"
            with m.State("WAIT_AB"):
                m.d.sync += count.eq(count - 1)
                with m.If(count == 0):
                    m.next = "ROOT"
            with m.State("ROOT"):
                # The product register holds A * B while the operands stay still.
                m.d.comb += isqrt.i.valid.eq(1)
                with m.If(isqrt.i.ready):
                    m.next = "ROOT_WAIT"
            with m.State("ROOT_WAIT"):
                with m.If(isqrt.o.valid):
                    root = saturate(round_shift(isqrt.o.payload.r, cfg.sq_frac - cfg.nq), din)
                    m.d.sync += [s.eq(root), *load(n1, root)]
                    m.next = "ALPHA"
            with m.State("ALPHA"):
                issue("ALPHA_WAIT")
            with m.State("ALPHA_WAIT"):
                with m.If(cordic.o.valid):
                    m.d.sync += [alpha.eq(angle_out), *load(n2, s)]
                    m.next = "BETA"
            with m.State("BETA"):
                issue("BETA_WAIT")
            with m.State("BETA_WAIT"):
                with m.If(cordic.o.valid):
                    m.d.sync += [beta.eq(angle_out),
                                 *load(saturate(Mux(big, r >> 1, r), din),
                                       saturate(Mux(big, h >> 1, h), din))]
                    m.next = "GAMMA"
            with m.State("GAMMA"):
                issue("GAMMA_WAIT")
            with m.State("GAMMA_WAIT"):
                with m.If(cordic.o.valid):
                    aw = cfg.angle.width
                    m.d.sync += [
                        result.tag.eq(tag), result.unreachable.eq(flag),
                        result.angles.femur.eq((alpha - angle_out)[:aw].as_signed()),
                        result.angles.tibia.eq((alpha + beta)[:aw].as_signed()),
                        full.eq(1),
                    ]
                    m.next = "IDLE"
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += full.eq(0)
        return m


def default_core() -> LegIK:
    """The default configuration (iterative engines), as ``gaitcore verilog`` emits it."""
    return LegIK(DEFAULT_LEG_IK, arch="iterative")


def pipelined_core() -> LegIK:
    """The same sequence on the pipelined engines."""
    return LegIK(DEFAULT_LEG_IK, arch="pipelined")
