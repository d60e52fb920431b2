"""Trunk pitch from a torso IMU, float model: a complementary filter (paper 002's input).

Paper 002's balance function reads the trunk pitch ``theta_p`` and its rate.  A torso IMU
gives the pitch rate (gyro, about the body's y axis) and the specific force (accelerometer,
body x forward and z up); at rest the accelerometer reads ``(-g sin theta, ., g cos
theta)``, so ``theta_acc = atan2(-a_x, a_z)``.  The filter, once per control tick::

    pred  = theta + omega * dt                          (gyro integration)
    theta = pred + 2**-k * wrap(theta_acc - pred)       (accelerometer correction)

a first-order complementary filter with the accelerometer weight a power of two (a shift
in hardware): time constant ``tau = dt (2**k - 1)`` (k = 6 at 100 Hz: 0.63 s).  It is
"better" than the textbook filter in one way a walking robot needs: the correction is
skipped while the accelerometer's magnitude is far from 1 g (a foot impact or a fall,
when it does not point along gravity), outside ``[accel_lo_g, accel_hi_g]``.  The first
tick after a reset starts from ``theta_acc`` (or 0 when that is gated out).  The pitch
rate is the gyro through a first-order low-pass of weight ``2**-m`` (``m = 0``: the gyro
itself).

Angles wrap: the pitch lives on the circle (a robot on its back reads near +-pi), so the
correction's difference is taken modulo ``2 pi`` into ``(-pi, pi]``.

The bit-true model (:mod:`gaitcore.golden.pitch_bittrue`) computes the same with integer
codes and the CORDIC for the arctangent and magnitude.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

from gaitcore.golden.checks import check_range

__all__ = ["G", "PitchConfig", "PitchFloat", "wrap_pi"]

#: Standard gravity, m/s^2: the accelerometer's unit is g.
G = 9.80665


def wrap_pi(a: float) -> float:
    """``a`` modulo 2 pi into (-pi, pi]."""
    w = math.remainder(a, 2 * math.pi)
    return math.pi if w == -math.pi else w


@dataclass(frozen=True)
class PitchConfig:
    """Settings of the pitch estimator.

    Parameters
    ----------
    tick_hz : float
        Control ticks per second, 10..1000 (the step of the gyro integration).
    k_shift : int
        Accelerometer weight ``2**-k_shift``, 1..12.
    rate_shift : int
        Pitch-rate low-pass weight ``2**-rate_shift``, 0..8 (0: the gyro itself).
    accel_lo_g, accel_hi_g : float
        The correction runs while the accelerometer's magnitude is within this band (g);
        0 <= lo < 1 < hi <= 3.9.
    """
    tick_hz: float = 100.0
    k_shift: int = 6
    rate_shift: int = 0
    accel_lo_g: float = 0.5
    accel_hi_g: float = 1.5

    def __post_init__(self):
        check_range("tick_hz", self.tick_hz, 10.0, 1000.0, unit="Hz")
        for name, lo, hi in (("k_shift", 1, 12), ("rate_shift", 0, 8)):
            v = operator.index(getattr(self, name))
            if not lo <= v <= hi:
                raise ValueError(f"{name} must be in {lo}..{hi}, got {v}")
        lo, hi = float(self.accel_lo_g), float(self.accel_hi_g)
        if not (0 <= lo < 1 < hi <= 3.9):
            raise ValueError(f"accel_lo_g, accel_hi_g must satisfy 0 <= lo < 1 < hi <= 3.9 "
                             f"(g), got {lo}, {hi}")

    @property
    def dt(self) -> float:
        return 1.0 / float(self.tick_hz)

    @property
    def tau(self) -> float:
        """The filter's time constant, s."""
        return self.dt * (2 ** self.k_shift - 1)


class PitchFloat:
    """The estimator in float64 (module docstring).

    ``step(gyro, ax, az)``: gyro in rad/s (positive pitching forward), accelerometer in g
    (body x forward, z up); returns ``(pitch, rate)`` in rad and rad/s.
    """

    def __init__(self, config: PitchConfig = PitchConfig()):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.theta = 0.0
        self.rate = 0.0
        self.started = False

    def accel_ok(self, ax: float, az: float) -> bool:
        mag = math.hypot(ax, az)
        return self.config.accel_lo_g <= mag <= self.config.accel_hi_g

    def step(self, gyro: float, ax: float, az: float) -> tuple[float, float]:
        for name, v in (("gyro", gyro), ("ax", ax), ("az", az)):
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
        cfg = self.config
        ok = self.accel_ok(ax, az)
        acc = math.atan2(-ax, az)
        if not self.started:
            self.theta = acc if ok else 0.0
            self.rate = gyro
            self.started = True
        else:
            pred = wrap_pi(self.theta + gyro * cfg.dt)
            self.theta = wrap_pi(pred + (wrap_pi(acc - pred) if ok else 0.0)
                                 / 2 ** cfg.k_shift)
            self.rate += (gyro - self.rate) / 2 ** cfg.rate_shift
        return self.theta, self.rate
