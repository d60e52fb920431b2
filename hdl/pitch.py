"""Trunk pitch estimator: one IMU sample in, the trunk's pitch and pitch rate out.

The arithmetic, step by step, is :mod:`gaitcore.golden.pitch_bittrue`'s; its formats and
constants come from there, and this core equals that model bit for bit.  Per sample:

1. take ``i`` (gyro, ax, az); start the CORDIC's vectoring on ``(az, -ax)`` (``-ax``
   saturated) and, meanwhile, the gyro's angle step (one multiplication by the constant);
2. predict while the CORDIC runs; with its angle and magnitude: trust the accelerometer or
   not, correct (shifts and adds on 24-bit binary angles, wrapping; registered every two
   adders), filter the rate;
3. convert the angle to radians (one multiplication by the constant, its product registered
   before the rounding), offer ``o``.

One sample is in flight at a time (a control tick is thousands of clocks).
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal, signed
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import Mode
from gaitcore.golden.pitch import PitchConfig
from gaitcore.golden.pitch_bittrue import (ACCEL, ACCEL_SHIFT, ANGLE_TO_RAD_FRAC, CORDIC, GYRO,
                                           GYRO_TO_ANGLE_FRAC, PITCH, PitchCodes)

from .cordic import Cordic
from .fixed import round_shift, saturate, shape

__all__ = ["Pitch", "default_core", "const_product", "PRODUCTS"]

IN_LAYOUT = data.StructLayout({"gyro": shape(GYRO), "ax": shape(ACCEL), "az": shape(ACCEL)})
OUT_LAYOUT = data.StructLayout({"pitch": shape(PITCH), "rate": shape(GYRO)})


#: Clocks from a registered operand to its constant product (:func:`const_product`).
PRODUCT_CLOCKS = 3


#: How :func:`const_product` multiplies: in multiplier blocks, or in adders alone.
PRODUCTS = ("dsp", "adders")


def _signed_digits(k: int) -> list[tuple[int, int]]:
    """``k >= 0`` as (sign, bit) digits, non-adjacent form (the fewest non-zero digits)."""
    out, bit = [], 0
    while k:
        if k & 1:
            d = 2 - (k & 3)
            out.append((d, bit))
            k -= d
        k >>= 1
        bit += 1
    return out


def const_product(m, a, k: int, name: str, products: str = "dsp"):
    """``a * k`` for a signed signal ``a`` and a constant ``k >= 0``, PRODUCT_CLOCKS clocks
    after ``a``: four registered parts summed in two registered levels.  ``"dsp"``: ``a``
    and ``k`` split in halves, the four partial products (each small enough for one DSP);
    ``"adders"``: ``k``'s signed digits (non-adjacent form) in four groups, each part the
    sum of its group's shifted copies of ``a`` (no multiplier block)."""
    if products not in PRODUCTS:
        raise ValueError(f"products must be one of {PRODUCTS}, got {products!r}")
    wa, wk = len(a), max(k.bit_length(), 1)
    width = wa + wk + 2
    regs = []
    if products == "dsp":
        la, lk = wa // 2, (wk + 1) // 2
        a_lo, a_hi = a[:la].as_unsigned(), a[la:].as_signed()
        k_lo, k_hi = k & ((1 << lk) - 1), k >> lk
        parts = [(a_lo, k_lo, 0), (a_lo, k_hi, lk), (a_hi, k_lo, la), (a_hi, k_hi, la + lk)]
        values = [x * kk for x, kk, _ in parts]
        shifts = [shift for _, _, shift in parts]
    else:
        digits = _signed_digits(k)
        n = -(-len(digits) // 4) or 1
        groups = [digits[g * n:(g + 1) * n] for g in range(4)]
        values = [sum((a << b if d > 0 else -(a << b) for d, b in grp), Const(0, 1))
                  for grp in groups]
        shifts = [0] * 4
    for i, (value, shift) in enumerate(zip(values, shifts)):
        r = Signal(signed(width), name=f"{name}_p{i}")
        m.d.sync += r.eq(value)
        regs.append((r, shift))
    s0 = Signal(signed(width), name=f"{name}_s0")
    s1 = Signal(signed(width), name=f"{name}_s1")
    out = Signal(signed(width), name=f"{name}_product")
    m.d.sync += [s0.eq(regs[0][0] + (regs[1][0] << regs[1][1])),
                 s1.eq((regs[2][0] << regs[2][1]) + (regs[3][0] << regs[3][1])),
                 out.eq(s0 + s1)]
    return out


class Pitch(wiring.Component):
    """Complementary-filter pitch estimator (:mod:`gaitcore.golden.pitch`).

    Parameters
    ----------
    config : PitchConfig
        Tick rate, the accelerometer's and the rate's filter shifts, the trusted band.
    cordic_arch : str
        Architecture of the CORDIC inside (``"iterative"``: smallest; ``"pipelined"``).
    products : str
        The two constant products (:func:`const_product`): ``"dsp"`` (eight multiplier
        blocks) or ``"adders"`` (none; the same codes and clocks).

    Members
    -------
    i : In(stream.Signature(StructLayout{gyro, ax, az}))
        One IMU sample per control tick: ``imu_gyro`` and two ``imu_accel`` words; every
        word is defined.
    o : Out(stream.Signature(StructLayout{pitch, rate}))
        ``pitch`` (rad) and ``rate`` (rad/s), one per sample.  After reset the first
        sample starts the filter (from the accelerometer when it is trusted).
    """

    def __init__(self, config: PitchConfig = PitchConfig(), cordic_arch: str = "iterative",
                 products: str = "dsp"):
        if not isinstance(config, PitchConfig):
            raise TypeError(f"config must be a PitchConfig, got {config!r}")
        if products not in PRODUCTS:
            raise ValueError(f"products must be one of {PRODUCTS}, got {products!r}")
        self._products = products
        self._cfg = config
        self._codes = PitchCodes(config)
        # Every mode built: the engine's single-mode variant ties its mode to a constant,
        # which Verilator's lint reads as undriven bits.
        self.cordic = Cordic(CORDIC, arch=cordic_arch)
        super().__init__({"i": In(stream.Signature(IN_LAYOUT)),
                          "o": Out(stream.Signature(OUT_LAYOUT))})

    @property
    def config(self) -> PitchConfig:
        return self._cfg

    @property
    def latency(self) -> int:
        """Clocks from ``i`` taken to ``o`` valid: the CORDIC's, plus five and the
        product's pipeline."""
        return self.cordic.latency + 5 + PRODUCT_CLOCKS

    @property
    def interval(self) -> int:
        """Clocks between samples taken, with ``o`` always ready."""
        return self.latency + 1

    def port_docs(self) -> dict:
        return {
            "i.payload.gyro": {"format": GYRO, "unit": "rad/s",
                               "meaning": "pitch rate, positive pitching forward"},
            "i.payload.ax": {"format": ACCEL, "unit": "g", "meaning": "specific force, body x"},
            "i.payload.az": {"format": ACCEL, "unit": "g", "meaning": "specific force, body z"},
            "o.payload.pitch": {"format": PITCH, "unit": "rad",
                                "meaning": "trunk pitch, positive leaning forward"},
            "o.payload.rate": {"format": GYRO, "unit": "rad/s",
                               "meaning": "pitch rate, low-passed by 2**-rate_shift"},
        }

    def elaborate(self, platform):
        m = Module()
        m.submodules.cordic = cordic = self.cordic
        cfg, c = self._cfg, self._codes
        aw = CORDIC.angle_width

        gyro = Signal(shape(GYRO))
        inc = Signal(signed(aw + 2))          # one tick's angle step, |inc| < 2**20
        theta = Signal(signed(aw))            # binary angle, wraps
        rate = Signal(shape(GYRO))
        started = Signal()
        # The two constant products, in pipelined pieces (timing): PRODUCT_CLOCKS after
        # their operand is registered.
        prod_g = const_product(m, gyro, c.gyro_to_angle, "gyro_step", self._products)
        pitch_wide = Signal(signed(aw + 20))

        # The CORDIC's request, registered as the sample is taken: vectoring on (az, -ax)
        # at its input scale.
        req_valid = Signal()
        req = Signal(cordic.i.payload.shape(), name="req")
        m.d.comb += [cordic.i.valid.eq(req_valid), cordic.i.payload.eq(req),
                     cordic.o.ready.eq(1)]

        # Step 2, in registered pieces (each at most two adders deep): the prediction while
        # the CORDIC runs, then the error, then the correction.
        ang = Signal(signed(aw))
        trusted = Signal()
        pred = Signal(signed(aw))
        err = Signal(signed(aw))
        mag = cordic.o.payload.x

        prod_t = const_product(m, theta, c.angle_to_rad, "to_rad", self._products)

        with m.FSM():
            with m.State("IDLE"):
                m.d.comb += self.i.ready.eq(1)
                with m.If(self.i.valid):
                    m.d.sync += [
                        gyro.eq(self.i.payload.gyro),
                        req.mode.eq(Mode.VECTOR),
                        req.x.eq(self.i.payload.az << ACCEL_SHIFT),
                        req.y.eq(saturate(-self.i.payload.ax, ACCEL) << ACCEL_SHIFT),
                        req.z.eq(0),
                        req_valid.eq(1),
                    ]
                    m.next = "CORDIC"
            with m.State("CORDIC"):
                with m.If(cordic.i.ready):
                    m.d.sync += req_valid.eq(0)
                # Three clocks to the prediction; the CORDIC takes longer (latency >= 8).
                m.d.sync += [inc.eq(round_shift(prod_g, GYRO_TO_ANGLE_FRAC)),
                             pred.eq((theta + inc)[:aw].as_signed())]
                with m.If(cordic.o.valid):
                    m.d.sync += [ang.eq(cordic.o.payload.z),
                                 trusted.eq((mag >= c.lo_code) & (mag <= c.hi_code))]
                    m.next = "ERROR"
            with m.State("ERROR"):
                m.d.sync += [
                    err.eq(Mux(trusted, (ang - pred)[:aw], 0).as_signed()),
                    rate.eq(Mux(started, rate + round_shift(gyro - rate, cfg.rate_shift), gyro)),
                ]
                m.next = "CORRECT"
            with m.State("CORRECT"):
                m.d.sync += [
                    theta.eq(Mux(started, (pred + round_shift(err, cfg.k_shift))[:aw],
                                 Mux(trusted, ang, 0)).as_signed()),
                    started.eq(1),
                ]
                m.next = "SCALE"
            with m.State("SCALE"):
                # theta holds still from here on: its product is ready PRODUCT_CLOCKS later.
                wait = Signal(range(PRODUCT_CLOCKS + 1))
                m.d.sync += wait.eq(wait + 1)
                with m.If(wait == PRODUCT_CLOCKS):
                    m.d.sync += [wait.eq(0),
                                 pitch_wide.eq(round_shift(prod_t, ANGLE_TO_RAD_FRAC))]
                    m.next = "OUT"
            with m.State("OUT"):
                m.d.comb += [self.o.valid.eq(1),
                             self.o.payload.pitch.eq(saturate(pitch_wide, PITCH)),
                             self.o.payload.rate.eq(rate)]
                with m.If(self.o.ready):
                    m.next = "IDLE"
        return m


def default_core() -> Pitch:
    """The core ``gaitcore verilog`` writes: the default configuration."""
    return Pitch()
