"""Steered tripod gait core: the six legs' foot targets of an iteration, for the leg IK.

Computes, bit for bit, :func:`gaitcore.golden.hexapod.steering_bittrue.steered_iteration_
bittrue` (read that module for the arithmetic): per command (one iteration: the leg
states and the six stroke vectors) ``n`` samples, each six foot targets in the leg IK
core's input layout (:func:`gaitcore.hdl.hexapod.leg_ik.input_layout`, ``tag`` = leg - 1),
so ``o`` connects to :class:`~gaitcore.hdl.hexapod.leg_ik.LegIK`'s ``i`` unchanged.  The
start offsets ``p0`` are the core's state: the last sample's offsets, or 0 after a
command with ``restart``.

One iterative :class:`~gaitcore.hdl.cordic.Cordic` (ROTATE) gives ``sin(pi u)`` and
``sin(2 pi u)`` per sample; one signed :class:`~gaitcore.hdl.hexapod.multiplier.
TiledMultiplier` does every product in turn (two a sample, three per leg and axis).  Time
is no constraint: a sample takes :attr:`SteeredGait.sample_clocks` (393 by default) clocks with the
output always ready, and the leg IK core behind it needs 301 a leg.
"""

from __future__ import annotations

from amaranth.hdl import Array, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.navigation_bittrue import NAV_STEP
from gaitcore.golden.hexapod.steering_bittrue import DEFAULT_STEERED_GAIT, SteeredGaitConfig

from ..cordic import Cordic
from ..fixed import saturate, shape
from .leg_ik import input_layout as target_layout
from .multiplier import ProductStep, TiledMultiplier, product_clocks
from .navigation import rotate_and_hold, stroke_layout

__all__ = ["SteeredGait", "command_layout", "default_core"]


def command_layout() -> data.StructLayout:
    return data.StructLayout({
        "restart": unsigned(1),
        "protract": unsigned(len(LEGS)),
        "strokes": data.ArrayLayout(stroke_layout(), len(LEGS)),
    })


class SteeredGait(wiring.Component):
    """The steered tripod gait: one iteration's foot targets per command.

    Parameters
    ----------
    config : SteeredGaitConfig

    Members
    -------
    i : In(stream.Signature(StructLayout{restart, protract, strokes[6]{x, y}}))
        One iteration: ``protract`` bit ``j - 1`` set where leg ``j`` swings, the stroke
        vectors (``hexnav_step``, body frame), ``restart``: start from every foot at
        neutral (``p0 = 0``) instead of where the last iteration ended.
    o : Out(stream.Signature(StructLayout{tag, x, y, z}))
        ``6 n`` foot targets per command, sample by sample, legs 1-6 (``tag`` 0-5) in
        each: the leg IK core's input.

    Attributes
    ----------
    sample_clocks : int
        Clocks per sample with the output always ready.
    """

    def __init__(self, config: SteeredGaitConfig = DEFAULT_STEERED_GAIT):
        if not isinstance(config, SteeredGaitConfig):
            raise TypeError(f"config must be a SteeredGaitConfig, got {config!r}")
        self._cfg = config
        super().__init__({
            "i": In(stream.Signature(command_layout())),
            "o": Out(stream.Signature(target_layout(config.ik))),
        })

    @property
    def config(self) -> SteeredGaitConfig:
        return self._cfg

    @property
    def mul_width(self) -> int:
        """Signed operand width: ``h - p0 + b`` needs two bits over the offset format."""
        return self._cfg.offset.width + 2

    @property
    def leg_clocks(self) -> int:
        """Clocks between two legs' targets of one sample, with the output always ready."""
        return 2 * (3 * product_clocks(self.mul_width, signed=True) + 2) + 2

    @property
    def sample_clocks(self) -> int:
        lc = self._cfg.ik.cordic.latency("iterative")
        product = product_clocks(self.mul_width, signed=True)
        return 1 + 2 * (lc + 2) + 2 * product + len(LEGS) * self.leg_clocks

    @property
    def latency(self) -> int:
        """Clocks from a taken command to its first foot target (leg 1 of sample 1)."""
        return self.sample_clocks - (len(LEGS) - 1) * self.leg_clocks

    @property
    def interval(self) -> int:
        """Clocks between taken commands with the output always ready: every sample's six
        targets, then one clock to take the next command."""
        return self._cfg.samples * self.sample_clocks + 1

    def port_docs(self) -> dict:
        cfg = self._cfg
        docs = {
            "i.payload.restart": {"format": None, "unit": "",
                                  "meaning": "start from every foot at neutral"},
            "i.payload.protract": {"format": None, "unit": "",
                                   "meaning": "bit j-1: leg j swings this iteration"},
            "o.payload.tag": {"format": None, "unit": "", "meaning": "leg number - 1"},
        }
        for j in range(len(LEGS)):
            for a in "xy":
                docs[f"i.payload.strokes.{j}.{a}"] = {
                    "format": NAV_STEP, "unit": "m",
                    "meaning": f"leg {j + 1}'s stroke vector, body {a}"}
        for a in "xyz":
            docs[f"o.payload.{a}"] = {"format": cfg.length, "unit": "m",
                                      "meaning": f"foot target {a} in the leg frame"}
        return docs

    def elaborate(self, platform):
        cfg = self._cfg
        m = Module()
        m.submodules.cordic = cordic = Cordic(cfg.ik.cordic, arch="iterative",
                                              modes=cfg.ik.cordic_modes)
        m.submodules.mul = mul = TiledMultiplier(self.mul_width, signed=True)
        prod = ProductStep(m, mul)
        w = self._words()
        rotate_and_hold(m, cordic, cfg.amplitude, w, self.o)
        with m.FSM():
            self._command(m, w)
            self._sines(m, w, cordic)
            self._shared_products(m, w, prod)
            self._leg_products(m, w, prod)
            self._target(m, w)
        return m

    def _words(self) -> dict:
        """The registers: the command, the state ``p0``, the sample's and leg's words."""
        cfg = self._cfg
        n = len(LEGS)
        off = shape(cfg.offset)
        return {
            "protract": Signal(n, name="protract"),
            "s": Array(Signal(shape(NAV_STEP), name=f"s{j // 2}{'xy'[j % 2]}")
                       for j in range(2 * n)),
            "p0": Array(Signal(off, name=f"p0_{j // 2}{'xy'[j % 2]}") for j in range(2 * n)),
            "pn": Array(Signal(off, name=f"pn_{'xy'[a]}") for a in range(2)),
            "k": Signal(range(cfg.samples + 1), name="k"),
            "u": Signal(shape(cfg.phase), name="u"),
            "rem": Signal(range(2 * cfg.samples), name="rem"),
            "cz": Signal(shape(cfg.ik.cordic.angle), name="cz"),
            "s1": Signal(shape(cfg.ik.cordic.data_out), name="s1"),
            "s2": Signal(shape(cfg.ik.cordic.data_out), name="s2"),
            "cyc": Signal(signed(cfg.phase.width + 1), name="cyc"),
            "dz": Signal(signed(cfg.length.width), name="dz"),
            "leg": Signal(range(n), name="leg"),
            "ax": Signal(1, name="ax"),
            "s_sel": Signal(shape(NAV_STEP), name="s_sel"),
            "p0_sel": Signal(off, name="p0_sel"),
            "swing": Signal(name="swing"),
            "b": Signal(signed(cfg.offset.width + 1), name="b"),
            "t1": Signal(signed(self.mul_width + 2), name="t1"),
            "acc": Signal(signed(self.mul_width + 4), name="acc"),
            "out": Signal(target_layout(cfg.ik), name="out"),
            "full": Signal(name="full"),
        }

    def _advance(self, w) -> list:
        """``u`` to the next sample: ``k 2**F / n`` rounded, by remainders (no divider)."""
        cfg = self._cfg
        two_n = 2 * cfg.samples
        q, r = divmod(1 << (cfg.phase.frac_bits + 1), two_n)
        carry = w["rem"] + r >= two_n
        return [w["u"].eq(w["u"] + q + carry),
                w["rem"].eq(Mux(carry, w["rem"] + r - two_n, w["rem"] + r)),
                w["k"].eq(w["k"] + 1)]

    def _command(self, m, w):
        with m.State("IDLE"):
            m.d.comb += self.i.ready.eq(1)
            with m.If(self.i.valid):
                cmd = self.i.payload
                m.d.sync += [w["protract"].eq(cmd.protract),
                             w["u"].eq(0), w["rem"].eq(self._cfg.samples), w["k"].eq(0)]
                for j in range(len(LEGS)):
                    m.d.sync += [w["s"][2 * j].eq(cmd.strokes[j].x),
                                 w["s"][2 * j + 1].eq(cmd.strokes[j].y)]
                with m.If(cmd.restart):
                    m.d.sync += [p.eq(0) for p in w["p0"]]
                m.next = "NEXT_SAMPLE"
        with m.State("NEXT_SAMPLE"):
            m.d.sync += [*self._advance(w), w["leg"].eq(0), w["ax"].eq(0)]
            m.next = "SIN1_LOAD"

    def _sines(self, m, w, cordic):
        ang = self._cfg.ik.cordic.angle.width
        for name, angle, dst, then in (("SIN1", w["u"], w["s1"], "SIN2_LOAD"),
                                       ("SIN2", w["u"] << 1, w["s2"], "CYC")):
            with m.State(f"{name}_LOAD"):
                m.d.sync += w["cz"].eq(angle[:ang].as_signed())
                m.next = name
            with m.State(name):
                m.d.comb += cordic.i.valid.eq(1)
                with m.If(cordic.i.ready):
                    m.next = f"{name}_WAIT"
            with m.State(f"{name}_WAIT"):
                with m.If(cordic.o.valid):
                    m.d.sync += dst.eq(cordic.o.payload.y)
                    m.next = then

    def _shared_products(self, m, w, prod):
        cfg = self._cfg
        prod.states("CYC", w["s2"], cfg.inv2pi, cfg.inv2pi_frac,
                    lambda p: [w["cyc"].eq(w["u"] - p)], "LIFT")
        prod.states("LIFT", w["s1"], cfg.clearance, cfg.phase.frac_bits,
                    lambda p: [w["dz"].eq(p)], "SELECT")

    def _leg_products(self, m, w, prod):
        """The leg and axis's words selected into registers, then ``b``, ``A w`` and
        ``B u``; the offset into ``pn``."""
        cfg = self._cfg
        f = cfg.phase.frac_bits
        s, p0, swing = w["s_sel"], w["p0_sel"], w["swing"]
        with m.State("SELECT"):
            idx = w["leg"] * 2 + w["ax"]
            m.d.sync += [s.eq(w["s"][idx]), p0.eq(w["p0"][idx]),
                         swing.eq(w["protract"].bit_select(w["leg"], 1))]
            m.next = "B"
        h = s << (cfg.step_shift - 1)
        prod.states("B", s, cfg.ratio, cfg.ratio_frac - cfg.step_shift,
                    lambda p: [w["b"].eq(p)], "AW")
        prod.states("AW", Mux(swing, h - p0 + w["b"], -h - p0),
                    Mux(swing, w["cyc"], w["u"]), f, lambda p: [w["t1"].eq(p)], "BU")

        prod.states("BU", Mux(swing, w["b"], 0), w["u"], f,
                    lambda p: [w["acc"].eq(p0 + w["t1"] - p)], "AXIS")
        with m.State("AXIS"):
            m.d.sync += [w["pn"][w["ax"]].eq(saturate(w["acc"], cfg.offset)),
                         w["ax"].eq(~w["ax"])]
            with m.If(w["ax"]):
                m.next = "TARGET"
            with m.Else():
                m.next = "SELECT"

    def _target(self, m, w):
        """The leg's target into the output register; at the last sample the offsets
        become the next iteration's start."""
        cfg = self._cfg
        leg, pn = w["leg"], w["pn"]
        # The leg's swing bit as SELECT registered it (not the state word's bit select).
        dz = Mux(w["swing"], w["dz"], 0)
        per_leg = []
        for neutral, fwd, left in cfg.mounts:
            t = [Const(c, signed(cfg.length.width)) for c in neutral]
            t[fwd[0]] = t[fwd[0]] + (pn[0] if fwd[1] > 0 else -pn[0])
            t[left[0]] = t[left[0]] + (pn[1] if left[1] > 0 else -pn[1])
            t[2] = t[2] + dz
            per_leg.append([saturate(v, cfg.length) for v in t])
        last = w["k"] == cfg.samples
        with m.State("TARGET"):
            m.d.sync += [w["out"].tag.eq(leg), w["full"].eq(1)]
            for c, axis in enumerate("xyz"):
                m.d.sync += w["out"][axis].eq(Array(t[c] for t in per_leg)[leg])
            with m.If(last):
                m.d.sync += [w["p0"][leg * 2].eq(pn[0]), w["p0"][leg * 2 + 1].eq(pn[1])]
            m.next = "OUT"
        with m.State("OUT"):
            with m.If(self.o.ready):
                with m.If(leg != len(LEGS) - 1):
                    m.d.sync += w["leg"].eq(leg + 1)
                    m.next = "SELECT"
                with m.Elif(last):
                    m.next = "IDLE"
                with m.Else():
                    m.next = "NEXT_SAMPLE"


def default_core() -> SteeredGait:
    """The default configuration, as ``gaitcore verilog`` emits it."""
    return SteeredGait(DEFAULT_STEERED_GAIT)
