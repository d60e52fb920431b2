"""Eq. 4's gradient unit: ``(theta_E, S~) -> (G, eta G)``, bit for bit
:func:`gaitcore.golden.balance_bittrue.gradient_bittrue`.

Twenty-four clocks from acceptance to the result, one item at a time: ``(theta_E, S~)``
registered, ``p_S S~`` (:data:`gaitcore.hdl.pitch.PRODUCT_CLOCKS` clocks), then ``u =
sat(round(p_S S~))``; the tanh table read at ``|u|``'s index (one block RAM of ``(e0, e1 -
e0)`` entries, as the LWPR kernel's) and its words registered; the slope's product
``(e1 - e0) frac`` by shift and add, one of frac's ``TANH_FRAC_BITS`` (10) bits a clock (in
a multiplier block in one clock it was the critical path of the push controller with the
lateral reflex, 10.42 ns, 5.97 of it routing), then the interpolation and the sign; ``p_theta t``, then ``G = sat(theta_E - round(p_theta
t))``; ``eta G`` (:data:`gaitcore.hdl.pitch.PRODUCT_CLOCKS` clocks), then its rounding.
The three constants are products by constants, each registered before its rounding (for
100 MHz); the input words are registered before the first product (the push controller's
critical path ran from the step word's register outside, across the part, into that
product's block and its partial products' sum).  ``p_S S~`` and ``eta G`` are sums of
shifted copies of ``S~`` and ``G`` (:func:`gaitcore.hdl.pitch.const_product`,
``"adders"``): ``eta`` is 20 bits wide, so its product in multiplier blocks took four of
them whenever it is not a power of two (the push loop's 0.3; the paper's 2.0 was a
shift), two more than the LFE5U-25F had left beside the push controller; ``p_S`` (22
bits) took two, and their output's sum in the same clock was the critical path of the
push controller with the lateral reflex (10.51 ns, the blocks placed far from the rest).
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal, signed
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.balance_bittrue import (ETA, ETA_G, GRAD, P_S, P_THETA, STEP_ERR, TANH,
                                             TANH_ARG, TANH_FRAC_BITS, BalanceCodes,
                                             tanh_table)
from gaitcore.golden.pitch_bittrue import PITCH

from ..fixed import round_shift, saturate, shape
from ..pitch import PRODUCT_CLOCKS, const_product

__all__ = ["Gradient"]


class Gradient(wiring.Component):
    """Eq. 4 and eta G on codes.

    Parameters
    ----------
    params : BalanceParams
        Eq. 4 and 5's constants, each within its format (balance_p_s, balance_p_theta,
        balance_eta).

    Members
    -------
    i : In(stream.Signature(StructLayout{theta_e: pitch, s_err: balance_step_err}))
    o : Out(stream.Signature(StructLayout{g: balance_grad, eta_g: balance_eta_g}))
    """

    #: Clocks from an input's acceptance to its result's ``valid``.
    latency = 8 + TANH_FRAC_BITS + 2 * PRODUCT_CLOCKS

    def __init__(self, params: BalanceParams = BalanceParams()):
        self._codes = BalanceCodes.of(params)
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({"theta_e": shape(PITCH),
                                                         "s_err": shape(STEP_ERR)}))),
            "o": Out(stream.Signature(data.StructLayout({"g": shape(GRAD),
                                                         "eta_g": shape(ETA_G)}))),
        })

    def elaborate(self, platform):
        m = Module()
        codes = self._codes
        table = tanh_table()
        entry = data.StructLayout({"e0": shape(TANH), "de": shape(TANH)})
        m.submodules.table = tmem = memory.Memory(
            shape=entry, depth=len(table) - 1,
            init=[{"e0": int(table[i]), "de": int(table[i + 1] - table[i])}
                  for i in range(len(table) - 1)])
        rd = tmem.read_port()

        theta = Signal(shape(PITCH))
        s_err = Signal(shape(STEP_ERR))
        u = Signal(shape(TANH_ARG))
        frac = Signal(TANH_FRAC_BITS)
        neg = Signal()
        t = Signal(shape(TANH))
        g = Signal(shape(GRAD))
        mag_max = (1 << (TANH_ARG.width - 1)) - 1
        mag = Signal(TANH_ARG.width - 1)
        m.d.comb += [mag.eq(Mux(u < -mag_max, mag_max, Mux(u < 0, -u, u))),
                     rd.addr.eq(mag >> TANH_FRAC_BITS)]

        p_theta = Const(codes.p_theta, signed(P_THETA.width + 1))
        u_shift = STEP_ERR.frac_bits + P_S.frac_bits - TANH_ARG.frac_bits
        pt_shift = P_THETA.frac_bits + TANH.frac_bits - GRAD.frac_bits
        eta_shift = ETA.frac_bits + GRAD.frac_bits - ETA_G.frac_bits
        theta_up = GRAD.frac_bits - PITCH.frac_bits

        with m.If(self.o.valid & self.o.ready):
            m.d.sync += self.o.valid.eq(0)

        # Every product is registered before its rounding and saturation, and the table's
        # words before their product (100 MHz: no block RAM output or DSP feeds an adder
        # in the same clock).
        # s_err holds still from IDLE until the next item's, g from GRAD: each product is
        # ready PRODUCT_CLOCKS after
        ps_prod = const_product(m, s_err, codes.p_s, "ps", "adders")
        e0 = Signal(shape(TANH))
        de_frac = Signal(signed(TANH.width + TANH_FRAC_BITS + 1), name="de_frac")
        # the slope's product, one bit of frac a clock: de shifted up, frac shifted down
        de_sh = Signal(signed(TANH.width + TANH_FRAC_BITS + 1), name="de_shifted")
        bits = Signal(TANH_FRAC_BITS, name="frac_bits")
        left = Signal(range(TANH_FRAC_BITS + 1), name="slope_left")
        pt_prod = Signal(signed(P_THETA.width + 1 + TANH.width), name="pt_prod")
        eta_prod = const_product(m, g, codes.eta, "eta_g", "adders")
        with m.FSM():
            with m.State("IDLE"):
                m.d.comb += self.i.ready.eq(~self.o.valid)
                with m.If(self.i.valid & ~self.o.valid):
                    m.d.sync += [theta.eq(self.i.payload.theta_e),
                                 s_err.eq(self.i.payload.s_err)]
                    m.next = "PS_PRODUCT0"
            for k in range(PRODUCT_CLOCKS):
                with m.State(f"PS_PRODUCT{k}"):
                    m.next = f"PS_PRODUCT{k + 1}" if k + 1 < PRODUCT_CLOCKS else "ARG"
            with m.State("ARG"):
                m.d.sync += u.eq(saturate(round_shift(ps_prod, u_shift), TANH_ARG))
                m.next = "READ"
            with m.State("READ"):
                m.d.sync += [frac.eq(mag[:TANH_FRAC_BITS]), neg.eq(u < 0)]
                m.next = "TABLE"
            with m.State("TABLE"):
                m.d.sync += [e0.eq(rd.data.e0), de_sh.eq(rd.data.de), bits.eq(frac),
                             de_frac.eq(0), left.eq(TANH_FRAC_BITS)]
                m.next = "SLOPE"
            with m.State("SLOPE"):
                # de * frac as TANH_FRAC_BITS shift-and-add clocks (no multiplier block:
                # its product in one clock was the critical path, 10.42 ns)
                m.d.sync += [de_frac.eq(de_frac + Mux(bits[0], de_sh, 0)),
                             de_sh.eq(de_sh << 1), bits.eq(bits >> 1), left.eq(left - 1)]
                with m.If(left == 1):
                    m.next = "TANH"
            with m.State("TANH"):
                t_mag = e0 + round_shift(de_frac, TANH_FRAC_BITS)
                m.d.sync += t.eq(Mux(neg, -t_mag, t_mag))
                m.next = "PRODUCT"
            with m.State("PRODUCT"):
                m.d.sync += pt_prod.eq(p_theta * t)
                m.next = "GRAD"
            with m.State("GRAD"):
                m.d.sync += g.eq(saturate((theta << theta_up)
                                          - round_shift(pt_prod, pt_shift), GRAD))
                m.next = "ETA_PRODUCT0"
            for k in range(PRODUCT_CLOCKS):
                with m.State(f"ETA_PRODUCT{k}"):
                    m.next = f"ETA_PRODUCT{k + 1}" if k + 1 < PRODUCT_CLOCKS else "ETA"
            with m.State("ETA"):
                m.d.sync += [self.o.payload.g.eq(g),
                             self.o.payload.eta_g.eq(saturate(round_shift(eta_prod, eta_shift),
                                                              ETA_G)),
                             self.o.valid.eq(1)]
                m.next = "IDLE"
        return m
