"""Trunk pitch estimator: one IMU sample in, the trunk's pitch and pitch rate out.

The arithmetic, step by step, is :mod:`gaitcore.golden.pitch_bittrue`'s; its formats and
constants come from there, and this core equals that model bit for bit.  Per sample:

1. take ``i`` (gyro, ax, az); start the CORDIC's vectoring on ``(az, -ax)`` (``-ax``
   saturated) and, meanwhile, the gyro's angle step (one multiplication by the constant);
2. with the CORDIC's angle and magnitude: trust the accelerometer or not, predict, correct
   (shifts and adds on 24-bit binary angles, wrapping), filter the rate;
3. convert the angle to radians (one multiplication by the constant), offer ``o``.

One sample is in flight at a time (a control tick is thousands of clocks).
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal, signed
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.golden.cordic import Mode
from gaitcore.golden.pitch import PitchConfig
from gaitcore.golden.pitch_bittrue import (ACCEL, ACCEL_SHIFT, ANGLE_TO_RAD_FRAC, CORDIC, GYRO,
                                           GYRO_TO_ANGLE_FRAC, PITCH, PitchCodes)

from .cordic import Cordic
from .fixed import round_shift, saturate, shape

__all__ = ["Pitch", "default_core"]

IN_LAYOUT = data.StructLayout({"gyro": shape(GYRO), "ax": shape(ACCEL), "az": shape(ACCEL)})
OUT_LAYOUT = data.StructLayout({"pitch": shape(PITCH), "rate": shape(GYRO)})


class Pitch(wiring.Component):
    """Complementary-filter pitch estimator (:mod:`gaitcore.golden.pitch`).

    Parameters
    ----------
    config : PitchConfig
        Tick rate, the accelerometer's and the rate's filter shifts, the trusted band.
    cordic_arch : str
        Architecture of the CORDIC inside (``"iterative"``: smallest; ``"pipelined"``).

    Members
    -------
    i : In(stream.Signature(StructLayout{gyro, ax, az}))
        One IMU sample per control tick: ``imu_gyro`` and two ``imu_accel`` words; every
        word is defined.
    o : Out(stream.Signature(StructLayout{pitch, rate}))
        ``pitch`` (rad) and ``rate`` (rad/s), one per sample.  After reset the first
        sample starts the filter (from the accelerometer when it is trusted).
    """

    def __init__(self, config: PitchConfig = PitchConfig(), cordic_arch: str = "iterative"):
        if not isinstance(config, PitchConfig):
            raise TypeError(f"config must be a PitchConfig, got {config!r}")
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
        """Clocks from ``i`` taken to ``o`` valid: the CORDIC's, plus three."""
        return self.cordic.latency + 3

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
        theta_new = Signal(signed(aw))
        pitch_wide = Signal(signed(aw + 20))

        # The CORDIC's request, registered as the sample is taken: vectoring on (az, -ax)
        # at its input scale.
        req_valid = Signal()
        req = Signal(cordic.i.payload.shape(), name="req")
        m.d.comb += [cordic.i.valid.eq(req_valid), cordic.i.payload.eq(req),
                     cordic.o.ready.eq(1)]

        # Step 2's combinational filter, from the CORDIC's result.
        ang = cordic.o.payload.z
        mag = cordic.o.payload.x
        trusted = (mag >= c.lo_code) & (mag <= c.hi_code)
        pred = Signal(signed(aw))
        err = Signal(signed(aw))
        m.d.comb += [
            pred.eq((theta + inc)[:aw].as_signed()),
            err.eq(Mux(trusted, (ang - pred)[:aw], 0).as_signed()),
            theta_new.eq(Mux(started, (pred + round_shift(err, cfg.k_shift))[:aw],
                             Mux(trusted, ang, 0)).as_signed()),
        ]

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
                m.d.sync += inc.eq(round_shift(gyro * c.gyro_to_angle, GYRO_TO_ANGLE_FRAC))
                with m.If(cordic.o.valid):
                    m.d.sync += [
                        theta.eq(theta_new),
                        rate.eq(Mux(started, rate + round_shift(gyro - rate, cfg.rate_shift),
                                    gyro)),
                        started.eq(1),
                    ]
                    m.next = "SCALE"
            with m.State("SCALE"):
                m.d.sync += pitch_wide.eq(round_shift(theta * c.angle_to_rad,
                                                      ANGLE_TO_RAD_FRAC))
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
