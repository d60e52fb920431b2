"""The lateral reflex as hardware: the roll axis's IMU words and the oscillator's samples
in, the samples with both ankles moved across out, bit for bit
:class:`gaitcore.golden.lateral_bittrue.LateralBitTrue` (its module docstring gives the
steps; the formats, the product's shift and the ROMs' codes come from there).

Per control tick:

1. ``imu`` (``gyro_x``, ``a_y``, ``a_z``) goes to a pitch core (:class:`gaitcore.hdl.pitch.
   Pitch`, the same configuration as the pitch's) as ``(sat(-gyro_x), a_y, a_z)``; its
   estimate comes out on ``roll`` (roll, rate) and the roll is kept for the next sample;
2. a sample on ``i``: at a phase's first sample (its phase differs from the last one's)
   the blend starts from the last offset, towards ``clip(round_shift(d * gain,
   PRODUCT_SHIFT), +-limit)`` at phases 3 and 4 (``d = sat_PITCH(roll - nominal)``,
   ``nominal`` the profile's word at the gait cycle's tick 0 for phase 3, ``ticks_gait``
   for phase 4: the only two of its ``2 ticks_gait`` words the model reads), towards 0 at
   any other phase; the offset is ``from + round_shift((to - from) * H[j], BLEND_FRAC)``
   with the half-cosine ROM ``H`` (``j`` = the phase's tick in a gait phase, ``2 k + 1``
   in a start or end phase, the last word otherwise; all min'd to the last);
3. the sample on ``o``: both ankles' y codes minus the offset, saturated to ``gait_pos``,
   the rest unchanged.

In registered stages: ``o`` is valid :data:`SAMPLE_CLOCKS` (29) clocks after ``i`` takes the
sample.  No multiplier block: the constant products (the estimator's two, ``d * gain``)
are sums of shifted copies (:func:`gaitcore.hdl.pitch.const_product`, ``"adders"``), and
the blend's ``(to - from) * H[j]`` is shifted and added one of ``H[j]``'s
:data:`BLEND_BITS` bits a clock (a tick is a million clocks; the push controller beside
it uses 26 of the LFE5U-25F's 28 multiplier blocks).
A reset (the model's ``reset()``) restarts the estimator and the blend (offset 0, the next
sample a phase's first).
"""

from __future__ import annotations

from amaranth.hdl import Array, Module, Mux, Signal, signed
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.gait_bittrue import POS
from gaitcore.golden.lateral_bittrue import BLEND_FRAC, PRODUCT_SHIFT, LateralCodes
from gaitcore.golden.pitch import PitchConfig
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO, PITCH

from .fixed import const_code, round_shift, saturate, shape
from .oscillator import SAMPLE_LAYOUT
from .pitch import PRODUCT_CLOCKS, Pitch, const_product

__all__ = ["Lateral", "IMU_LAYOUT", "ROLL_LAYOUT", "SAMPLE_CLOCKS", "BLEND_BITS"]

IMU_LAYOUT = data.StructLayout({"gyro_x": shape(GYRO), "ay": shape(ACCEL),
                                "az": shape(ACCEL)})
ROLL_LAYOUT = data.StructLayout({"roll": shape(PITCH), "rate": shape(GYRO)})

#: Bits of a blend ROM word (its last is exactly ``2**BLEND_FRAC``), one a clock in the
#: blend's product.
BLEND_BITS = BLEND_FRAC + 1

#: Clocks from a sample taken on ``i`` to ``o`` valid.
SAMPLE_CLOCKS = 9 + PRODUCT_CLOCKS + BLEND_BITS


class Lateral(wiring.Component):
    """The lateral reflex (:mod:`gaitcore.golden.lateral_bittrue`).

    Parameters
    ----------
    codes : LateralCodes
        The reflex's constants for one configuration and gait (build time): the gain, the
        limit, the nominal roll's words and the blend ROM.  The oscillator must run that
        gait's ``ticks_half``.
    cordic_arch : str
        The roll estimator's CORDIC (``"iterative"``, ``"pipelined"``).

    Members
    -------
    imu : In(stream.Signature(IMU_LAYOUT))
        One per control tick: the roll axis's ``imu_gyro`` (x) and two ``imu_accel``
        words (y, z).
    roll : Out(stream.Signature(ROLL_LAYOUT))
        The roll (``pitch`` format, rad, to the left +) and roll rate, one per ``imu``.
    i : In(stream.Signature(SAMPLE_LAYOUT))
        The oscillator's sample, after this tick's ``imu`` estimate is taken.
    o : Out(stream.Signature(SAMPLE_LAYOUT))
        The sample with both ankles' y moved by ``-offset``.
    offset : Out(gait_pos)
        The last sample's offset (the model's ``offset``).
    """

    def __init__(self, codes: LateralCodes, cordic_arch: str = "iterative"):
        if not isinstance(codes, LateralCodes):
            raise TypeError(f"codes must be a LateralCodes, got {codes!r}")
        if codes.blend[-1] != 1 << BLEND_FRAC:
            raise ValueError(f"codes.blend must end at 2**{BLEND_FRAC}, got {codes.blend[-1]}")
        self._codes = codes
        self.est = Pitch(PitchConfig(tick_hz=codes.params.tick_rate), cordic_arch,
                         products="adders")
        super().__init__({"imu": In(stream.Signature(IMU_LAYOUT)),
                          "roll": Out(stream.Signature(ROLL_LAYOUT)),
                          "i": In(stream.Signature(SAMPLE_LAYOUT)),
                          "o": Out(stream.Signature(SAMPLE_LAYOUT)),
                          "offset": Out(shape(POS))})

    @property
    def codes(self) -> LateralCodes:
        return self._codes

    @property
    def latency(self) -> int:
        """Clocks from ``imu`` taken to ``roll`` valid (the pitch core's)."""
        return self.est.latency

    def port_docs(self) -> dict:
        return {
            "imu.payload.gyro_x": {"format": GYRO, "unit": "rad/s",
                                   "meaning": "body x rate, positive rolling right"},
            "imu.payload.ay": {"format": ACCEL, "unit": "g", "meaning": "specific force, body y"},
            "imu.payload.az": {"format": ACCEL, "unit": "g", "meaning": "specific force, body z"},
            "roll.payload.roll": {"format": PITCH, "unit": "rad",
                                  "meaning": "torso roll, positive to the left"},
            "roll.payload.rate": {"format": GYRO, "unit": "rad/s",
                                  "meaning": "roll rate, low-passed"},
            "offset": {"format": POS, "unit": "m",
                       "meaning": "waist offset over the feet, the ankles' y minus it"},
        }

    def elaborate(self, platform):
        m = Module()
        m.submodules.est = est = self.est
        imu, out = self.imu, self.roll
        m.d.comb += [est.i.valid.eq(imu.valid), imu.ready.eq(est.i.ready),
                     est.i.payload.gyro.eq(saturate(-imu.payload.gyro_x, GYRO)),
                     est.i.payload.ax.eq(imu.payload.ay), est.i.payload.az.eq(imu.payload.az),
                     out.valid.eq(est.o.valid), est.o.ready.eq(out.ready),
                     out.payload.roll.eq(est.o.payload.pitch),
                     out.payload.rate.eq(est.o.payload.rate)]
        roll = Signal(shape(PITCH), name="roll_r")
        with m.If(est.o.valid & est.o.ready):
            m.d.sync += roll.eq(est.o.payload.pitch)
        self._apply(m, roll)
        return m

    def _apply(self, m, roll):
        """Step 2 and 3 of the module docstring, one registered stage a state (timing: at
        most one carry chain and its saturation or clip between two registers)."""
        c = self._codes
        last = len(c.blend) - 1
        # The offset, its start and its target lie within +-limit: narrow words.
        ow = c.limit.bit_length() + 1
        s = Signal(SAMPLE_LAYOUT, name="lat_sample")
        phase = Signal(3, init=7, name="lat_phase")    # 7: no sample yet (no phase has it)
        index = Signal(range(last + 1), name="lat_index")
        new, gait = Signal(name="lat_new"), Signal(name="lat_gait")
        wide = Signal(signed(PITCH.width + 1), name="lat_dev_wide")
        dev = Signal(shape(PITCH), name="lat_dev")
        prod = const_product(m, dev, c.gain, "lat_gain", "adders")
        wait = Signal(range(PRODUCT_CLOCKS + 1), name="lat_wait")
        frm = Signal(signed(ow), name="lat_from")
        to = Signal(signed(ow), name="lat_to")
        j = Signal(range(last + 1), name="lat_j")
        h = Signal(BLEND_BITS, name="lat_h")
        bit = Signal(range(BLEND_BITS), name="lat_bit")
        diff = Signal(signed(ow + 1), name="lat_diff")
        bprod = Signal(signed(ow + 1 + len(h) + 1), name="lat_blend_prod")
        step = Signal(signed(len(bprod) + 1 - BLEND_FRAC), name="lat_step")
        left_y = Signal(shape(POS), name="lat_left_y")
        right_y = Signal(shape(POS), name="lat_right_y")
        offset = Signal(signed(ow), name="lat_offset")
        nom3 = const_code(PITCH, c.nominal[0])
        nom4 = const_code(PITCH, c.nominal[c.params.ticks_gait])
        rom = Array(c.blend)
        m.d.comb += self.offset.eq(offset)

        target = Signal(signed(PITCH.width + 18), name="lat_target")
        m.d.sync += target.eq(round_shift(prod, PRODUCT_SHIFT))     # free running
        half = (s.phase == 1) | (s.phase == 2) | (s.phase == 5) | (s.phase == 6)
        with m.FSM(name="lateral"):
            with m.State("IDLE"):
                m.d.comb += self.i.ready.eq(1)
                with m.If(self.i.valid):
                    m.d.sync += s.eq(self.i.payload)
                    m.next = "PHASE"
            with m.State("PHASE"):
                is_new = s.phase != phase
                m.d.sync += [new.eq(is_new), gait.eq((s.phase == 3) | (s.phase == 4)),
                             wide.eq(roll - Mux(s.phase == 3, nom3, nom4))]
                with m.If(is_new):
                    m.d.sync += [phase.eq(s.phase), index.eq(0), frm.eq(offset)]
                with m.Elif(index != last):
                    m.d.sync += index.eq(index + 1)
                m.next = "DEVIATION"
            with m.State("DEVIATION"):
                m.d.sync += dev.eq(saturate(wide, PITCH))
                m.next = "PRODUCT"
            with m.State("PRODUCT"):
                # dev holds still from here: its product is ready PRODUCT_CLOCKS later,
                # its target one clock after
                m.d.sync += wait.eq(wait + 1)
                with m.If(wait == PRODUCT_CLOCKS):
                    m.d.sync += wait.eq(0)
                    m.next = "TARGET"
            with m.State("TARGET"):
                with m.If(new):
                    m.d.sync += to.eq(Mux(gait, Mux(target > c.limit, c.limit,
                                                    Mux(target < -c.limit, -c.limit, target)),
                                          0))
                # index saturates at last, so min(2 index + 1, last) is last from there on
                odd = (index << 1) + 1
                m.d.sync += j.eq(Mux(gait, index,
                                     Mux(half, Mux(odd > last, last, odd), last)))
                m.next = "BLEND"
            with m.State("BLEND"):
                m.d.sync += [h.eq(rom[j]), diff.eq(to - frm), bprod.eq(0), bit.eq(0)]
                m.next = "BLEND_PRODUCT"
            with m.State("BLEND_PRODUCT"):
                # diff * h from h's top bit down (Horner): no multiplier block
                m.d.sync += [bprod.eq((bprod << 1) + Mux(h[-1], diff, 0)), h.eq(h << 1),
                             bit.eq(bit + 1)]
                with m.If(bit == BLEND_BITS - 1):
                    m.next = "ROUND"
            with m.State("ROUND"):
                m.d.sync += step.eq(round_shift(bprod, BLEND_FRAC))
                m.next = "OFFSET"
            with m.State("OFFSET"):
                m.d.sync += offset.eq(frm + step)
                m.next = "MOVE"
            with m.State("MOVE"):
                m.d.sync += [left_y.eq(saturate(s.left.y - offset, POS)),
                             right_y.eq(saturate(s.right.y - offset, POS))]
                m.next = "OUT"
            with m.State("OUT"):
                m.d.comb += [self.o.valid.eq(1), self.o.payload.eq(s),
                             self.o.payload.left.y.eq(left_y),
                             self.o.payload.right.y.eq(right_y)]
                with m.If(self.o.ready):
                    m.next = "IDLE"
