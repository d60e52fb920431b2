"""A torso IMU as the hardware sees it: MuJoCo's gyro and accelerometer, with noise, bias
and the 16-bit words of :mod:`gaitcore.golden.pitch_bittrue`.

MuJoCo's ``gyro`` and ``accelerometer`` sensors (on the robot's ``imu`` site, frame +x
forward, +y left, +z up) are exact.  A real MEMS IMU adds white noise and a bias that stays
for a run; its ADC then rounds and clips the reading to its word.  Defaults, for a small
MEMS IMU after a bench calibration (our choice, in SI units): gyro noise 0.005 rad/s and
bias up to 0.01 rad/s, accelerometer noise 0.005 g and bias up to 0.01 g, per axis; the
biases are drawn once per :class:`Imu` from its seed.

The pitch axis is the body's y: a positive pitch rate tilts +x (forward) down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.pitch import G
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO

__all__ = ["ImuNoise", "Imu", "true_pitch"]


@dataclass(frozen=True)
class ImuNoise:
    """Noise of the IMU (standard deviations and bias bounds, per axis; each >= 0)."""
    gyro_sd: float = 0.005       # rad/s
    gyro_bias: float = 0.01      # rad/s, bias drawn uniformly in +-this
    acc_sd: float = 0.005        # g
    acc_bias: float = 0.01       # g

    def __post_init__(self):
        for name in ("gyro_sd", "gyro_bias", "acc_sd", "acc_bias"):
            check_range(name, getattr(self, name), 0.0, math.inf)


class Imu:
    """Turns exact sensor readings into IMU words.

    Parameters
    ----------
    noise : ImuNoise
    seed : int or None
        Seed of the biases and the noise; ``None``: an exact IMU (only the words' rounding).
    """

    def __init__(self, noise: ImuNoise = ImuNoise(), seed: int | None = 0):
        self.noise = noise
        self._rng = None if seed is None else np.random.default_rng(seed)
        if self._rng is None:
            self.gyro_bias, self.acc_bias = 0.0, np.zeros(2)
        else:
            self.gyro_bias = float(self._rng.uniform(-noise.gyro_bias, noise.gyro_bias))
            self.acc_bias = self._rng.uniform(-noise.acc_bias, noise.acc_bias, 2)
        # The roll axis (read_roll): its own stream, so that reading it leaves the pitch
        # axis's noise as it was.
        self._roll_rng = None if seed is None else np.random.default_rng([seed, 1])
        if self._roll_rng is None:
            self.roll_gyro_bias, self.roll_acc_bias = 0.0, np.zeros(2)
        else:
            self.roll_gyro_bias = float(self._roll_rng.uniform(-noise.gyro_bias,
                                                               noise.gyro_bias))
            self.roll_acc_bias = self._roll_rng.uniform(-noise.acc_bias, noise.acc_bias, 2)

    def read(self, gyro_xyz, acc_xyz) -> tuple[float, float, float]:
        """(pitch rate rad/s, a_x g, a_z g) with noise and bias, before the ADC."""
        return self._axis(self._rng, self.gyro_bias, self.acc_bias, gyro_xyz[1],
                          (acc_xyz[0], acc_xyz[2]))

    def read_roll(self, gyro_xyz, acc_xyz) -> tuple[float, float, float]:
        """(gyro x rad/s, a_y g, a_z g) with noise and bias of their own (the roll axis,
        :class:`gaitcore.golden.lateral.RollFloat`'s input), before the ADC."""
        return self._axis(self._roll_rng, self.roll_gyro_bias, self.roll_acc_bias,
                          gyro_xyz[0], (acc_xyz[1], acc_xyz[2]))

    def _axis(self, rng, gyro_bias, acc_bias, gyro, acc) -> tuple[float, float, float]:
        gyro = float(gyro) + gyro_bias
        acc = np.array(acc, float) / G + acc_bias
        if rng is not None:
            gyro += self.noise.gyro_sd * float(rng.normal())
            acc = acc + self.noise.acc_sd * rng.normal(size=2)
        return gyro, float(acc[0]), float(acc[1])

    def words(self, gyro_xyz, acc_xyz) -> tuple[int, int, int]:
        """The IMU's words (gyro, ax, az): rounded half up and clipped to their formats."""
        return _words(self.read(gyro_xyz, acc_xyz))

    def roll_words(self, gyro_xyz, acc_xyz) -> tuple[int, int, int]:
        """The roll axis's words (gyro x, a_y, a_z): :meth:`read_roll` rounded half up
        and clipped to their formats."""
        return _words(self.read_roll(gyro_xyz, acc_xyz))


def _words(reading) -> tuple[int, int, int]:
    g, a1, a2 = reading
    return int(GYRO.to_int(g)), int(ACCEL.to_int(a1)), int(ACCEL.to_int(a2))


def true_pitch(xmat) -> float:
    """The body's pitch from its rotation matrix (row-major 9 or 3x3): the angle of gravity
    in the body's x-z plane, as an ideal accelerometer at rest would read it."""
    r = np.asarray(xmat, float).reshape(3, 3)
    return math.atan2(-r[2, 0], r[2, 2])
