"""Trunk pitch estimator, bit-true: the formats and every step the core will take.

The float model and its reading are :mod:`gaitcore.golden.pitch`.  Here, per tick, with
integer codes (a future core in ``hdl/`` must equal this bit for bit):

1. The IMU words: ``gyro`` in :data:`GYRO` (sQ5.11 rad/s), ``ax``, ``az`` in :data:`ACCEL`
   (sQ3.13 g).  Every 16-bit word is defined: ``-ax`` of the most negative code saturates to
   the most positive one.
2. The CORDIC (:data:`CORDIC`, the default engine's formats) in vectoring mode on
   ``(az, -ax)`` moved to its ``sQ1.23`` input (``<< 8``: full scale is 4 g): ``z_out`` is
   ``atan2(-ax, az)`` as a 24-bit binary angle (one turn is ``2**24`` codes), ``x_out`` the
   magnitude (``sQ2.23`` of 4 g).  The accelerometer is trusted while ``x_out`` lies within
   ``[lo_code, hi_code]`` (the configured band, rounded half up).
3. The gyro's angle step: ``inc = round_half_up(gyro * GYRO_TO_ANGLE_CODE / 2**GYRO_TO_ANGLE_FRAC)``
   angle codes, where the constant is ``lsb(GYRO) * dt * 2**24 / (2 pi)`` rounded half up
   to ``GYRO_TO_ANGLE_FRAC`` fraction bits.
4. The filter on binary angles (modulo ``2**24``, wrapping being the point: the pitch is an
   angle): ``pred = theta + inc``; ``e = z_out - pred`` (0 when the accelerometer is not
   trusted); ``theta = pred + round_half_up(e / 2**k)``.  The first tick after a reset
   loads ``theta = z_out`` (0 when not trusted).
5. The rate: ``rate = rate + round_half_up((gyro - rate) / 2**m)`` (the first tick loads
   ``gyro``); it stays within :data:`GYRO` (it lies between its last value and ``gyro``).
6. The outputs: ``pitch = round_half_up(theta * ANGLE_TO_RAD_CODE / 2**ANGLE_TO_RAD_FRAC)``
   in :data:`PITCH` (sQ3.20 rad; the angle is within +-pi, so it never saturates) and
   ``rate`` in :data:`GYRO`.
"""

from __future__ import annotations

import math

from gaitcore.golden.cordic import DEFAULT_CONFIG, Mode, cordic_bittrue
from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.pitch import PitchConfig

__all__ = ["GYRO", "ACCEL", "PITCH", "CORDIC", "ACCEL_SHIFT", "GYRO_TO_ANGLE_FRAC",
           "ANGLE_TO_RAD_FRAC", "PitchCodes", "PitchBitTrue"]

GYRO = register(Fixed(True, 5, 11, name="imu_gyro", unit="rad/s",
                      meaning="torso gyro about the pitch axis (positive pitching forward), "
                              "and the estimated pitch rate"))
ACCEL = register(Fixed(True, 3, 13, name="imu_accel", unit="g",
                       meaning="torso accelerometer, body x (forward) or z (up)"))
PITCH = register(Fixed(True, 3, 20, name="pitch", unit="rad",
                       meaning="estimated trunk pitch (positive leaning forward)"))
CORDIC = DEFAULT_CONFIG
#: Left shift from an ACCEL code to the CORDIC's input (4 g is its full scale).
ACCEL_SHIFT = CORDIC.data_in.frac_bits - (ACCEL.frac_bits + ACCEL.int_bits - 1)
GYRO_TO_ANGLE_FRAC = 18
ANGLE_TO_RAD_FRAC = 20


class PitchCodes:
    """The constants of one configuration, as integer codes."""

    def __init__(self, config: PitchConfig):
        self.config = config
        turn = 1 << CORDIC.angle_width
        self.gyro_to_angle = round_shift(
            round(GYRO.lsb * config.dt * turn / (2 * math.pi) * 2 ** (GYRO_TO_ANGLE_FRAC + 1)), 1)
        self.angle_to_rad = round_shift(
            round(2 * math.pi / turn / PITCH.lsb * 2 ** (ANGLE_TO_RAD_FRAC + 1)), 1)
        full = 4.0  # g at the CORDIC's full scale
        mag_lsb = 2.0 ** -CORDIC.data_out.frac_bits * full
        self.lo_code = math.floor(config.accel_lo_g / mag_lsb + 0.5)
        self.hi_code = math.floor(config.accel_hi_g / mag_lsb + 0.5)


class PitchBitTrue:
    """The estimator on codes: ``step(gyro, ax, az)`` -> ``(pitch, rate)`` codes."""

    def __init__(self, config: PitchConfig = PitchConfig()):
        self.config = config
        self.codes = PitchCodes(config)
        self.reset()

    def reset(self) -> None:
        self.theta = 0          # binary angle, CORDIC.angle_width bits, signed
        self.rate = 0
        self.started = False

    def _wrap(self, v: int) -> int:
        return CORDIC.angle.wrap(v)

    def accel(self, ax: int, az: int) -> tuple[int, bool]:
        """(angle code of atan2(-ax, az), accelerometer trusted)."""
        ny = ACCEL.saturate(-ax)
        mag, _, ang = cordic_bittrue(CORDIC, Mode.VECTOR, az << ACCEL_SHIFT, ny << ACCEL_SHIFT)
        mag, ang = int(mag), int(ang)
        return ang, self.codes.lo_code <= mag <= self.codes.hi_code

    def step(self, gyro: int, ax: int, az: int) -> tuple[int, int]:
        GYRO.check_code(gyro, "gyro")
        ACCEL.check_code(ax, "ax")
        ACCEL.check_code(az, "az")
        cfg, c = self.config, self.codes
        ang, ok = self.accel(ax, az)
        if not self.started:
            self.theta = ang if ok else 0
            self.rate = gyro
            self.started = True
        else:
            inc = round_shift(gyro * c.gyro_to_angle, GYRO_TO_ANGLE_FRAC)
            pred = self._wrap(self.theta + inc)
            e = self._wrap(ang - pred) if ok else 0
            self.theta = self._wrap(pred + round_shift(e, cfg.k_shift))
            self.rate = self.rate + round_shift(gyro - self.rate, cfg.rate_shift)
        pitch = PITCH.saturate(round_shift(self.theta * c.angle_to_rad, ANGLE_TO_RAD_FRAC))
        return int(pitch), int(self.rate)
