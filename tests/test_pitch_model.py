"""The trunk-pitch estimator (golden/pitch.py, golden/pitch_bittrue.py): the float filter
against its closed forms and a known motion, and the bit-true model against the float one
on the same quantised IMU words."""

import math

import numpy as np
import pytest

from gaitcore.golden.pitch import PitchConfig, PitchFloat, wrap_pi
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO, PITCH, PitchBitTrue


def level_then_tilt(theta0: float, n: int, cfg=PitchConfig()):
    f = PitchFloat(cfg)
    f.step(0.0, 0.0, 1.0)                      # starts level
    return [f.step(0.0, -math.sin(theta0), math.cos(theta0))[0] for _ in range(n)]


def test_a_still_tilt_is_reached_at_the_filters_rate():
    """No rotation, the accelerometer tilted by theta0: theta_n = theta0 (1 - (1-2^-k)^n)."""
    cfg = PitchConfig(k_shift=6)
    est = level_then_tilt(0.2, 300, cfg)
    a = 1 - 2 ** -6
    assert est == pytest.approx([0.2 * (1 - a ** n) for n in range(1, 301)], abs=1e-12)
    assert cfg.tau == pytest.approx(0.63)


def test_a_gyro_bias_settles_to_its_closed_form():
    """Level and still, gyro bias b: the fixed point of theta = a (theta + b dt)."""
    cfg = PitchConfig(k_shift=5)
    f = PitchFloat(cfg)
    for _ in range(3000):
        theta, rate = f.step(0.05, 0.0, 1.0)
    assert theta == pytest.approx((2 ** 5 - 1) * 0.05 * cfg.dt, rel=1e-9)
    assert rate == 0.05


def imu_of(theta, dt, rng, *, gyro_noise=0.05, gyro_bias=0.02, acc_noise=0.03, lever=0.3):
    """IMU readings of a torso pitching by theta(t) about a point ``lever`` m below it."""
    omega = np.gradient(theta, dt)
    alpha = np.gradient(omega, dt)
    # the IMU's acceleration: tangential lever*alpha forward, centripetal lever*omega^2 down
    acc_fwd, acc_down = lever * alpha, lever * omega ** 2
    ax = -np.sin(theta) + acc_fwd / 9.80665
    az = np.cos(theta) - acc_down / 9.80665
    gyro = omega + gyro_bias + gyro_noise * rng.normal(size=len(theta))
    return (gyro, ax + acc_noise * rng.normal(size=len(theta)),
            az + acc_noise * rng.normal(size=len(theta)))


def test_the_filter_tracks_a_swaying_trunk_better_than_either_sensor_alone():
    cfg = PitchConfig()
    dt = cfg.dt
    t = np.arange(0, 30, dt)
    theta = 0.15 * np.sin(2 * np.pi * 0.7 * t) + 0.05 * np.sin(2 * np.pi * 2.1 * t)
    rng = np.random.default_rng(4)
    gyro, ax, az = imu_of(theta, dt, rng)
    f = PitchFloat(cfg)
    est = np.array([f.step(g, x, z)[0] for g, x, z in zip(gyro, ax, az)])
    acc_only = np.arctan2(-ax, az)
    gyro_only = np.cumsum(gyro) * dt
    rms = lambda e: float(np.sqrt(np.mean(e[100:] ** 2)))  # noqa: E731
    # the gyro bias alone leaves (2^6 - 1) * 0.02 rad/s * 10 ms = 0.013 rad; the 0.3 m lever
    # puts up to 0.27 g of the trunk's own acceleration on the accelerometer
    assert rms(est - theta) < 0.035
    assert rms(est - theta) < 0.5 * rms(acc_only - theta)
    assert rms(est - theta) < 0.5 * rms(gyro_only - theta)


def test_an_impact_does_not_pull_the_pitch():
    """An accelerometer reading of 3 g (a foot strike) is not trusted: the pitch follows the
    gyro alone for that tick."""
    f = PitchFloat()
    for _ in range(500):
        f.step(0.0, 0.0, 1.0)
    theta, _ = f.step(0.0, -2.0, 2.2)
    assert theta == 0.0
    theta, _ = f.step(0.0, -0.5, 0.8)          # 0.94 g: trusted again
    assert theta == pytest.approx(math.atan2(0.5, 0.8) / 64)


def test_a_robot_on_its_back_reads_near_pi_without_jumping_through_zero():
    f = PitchFloat()
    out = []
    for n in range(400):
        a = math.pi - 0.01 if n % 2 else -math.pi + 0.01
        out.append(f.step(0.0, -math.sin(a), math.cos(a))[0])
    assert min(abs(o) for o in out) > math.pi - 0.02


def quantised(gyro, ax, az):
    return ([int(GYRO.to_int(v)) for v in gyro], [int(ACCEL.to_int(v)) for v in ax],
            [int(ACCEL.to_int(v)) for v in az])


@pytest.mark.parametrize("k, m", [(6, 0), (4, 3)])
def test_bit_true_equals_float_on_the_same_words(k, m):
    cfg = PitchConfig(k_shift=k, rate_shift=m)
    t = np.arange(0, 8, cfg.dt)
    theta = 0.3 * np.sin(2 * np.pi * 0.5 * t) - 0.1
    gyro, ax, az = quantised(*imu_of(theta, cfg.dt, np.random.default_rng(k)))
    fl, bt = PitchFloat(cfg), PitchBitTrue(cfg)
    worst_p = worst_r = 0.0
    for g, x, z in zip(gyro, ax, az):
        pf, rf = fl.step(GYRO.to_float(g), ACCEL.to_float(x), ACCEL.to_float(z))
        pb, rb = bt.step(g, x, z)
        worst_p = max(worst_p, abs(wrap_pi(PITCH.to_float(pb) - pf)))
        worst_r = max(worst_r, abs(GYRO.to_float(rb) - rf))
    # CORDIC arctangent, the gyro step's rounding, accumulated over 2^k ticks of memory
    assert worst_p < 2 ** k * 4e-7 + 1e-5
    # each tick's rounding (half an LSB) remembered over 2^m ticks
    assert worst_r <= 2 ** m * 0.5 * GYRO.lsb * (m > 0)


def test_every_imu_word_is_defined():
    bt = PitchBitTrue()
    extremes = [GYRO.min_int, -1, 0, 1, GYRO.max_int]
    acc = [ACCEL.min_int, -1, 0, 1, ACCEL.max_int]
    for g in extremes:
        for x in acc:
            for z in acc:
                p, r = bt.step(g, x, z)
                assert PITCH.min_int <= p <= PITCH.max_int and GYRO.min_int <= r <= GYRO.max_int
    fresh = PitchBitTrue()
    assert fresh.accel(0, 0)[1] is False            # no gravity seen: not trusted
    assert fresh.step(0, 0, 0) == (0, 0)            # so the first tick starts level
    ang, ok = fresh.accel(ACCEL.min_int, 0)          # -ax saturates: straight up, 4 g
    assert ok is False and ang == pytest.approx(2 ** 22, abs=4)


def test_bad_settings_and_words_are_named():
    for kwargs, name in [({"tick_hz": 5}, "tick_hz"), ({"k_shift": 0}, "k_shift"),
                         ({"rate_shift": 9}, "rate_shift"), ({"accel_lo_g": 1.2}, "accel_lo_g")]:
        with pytest.raises(ValueError, match=name):
            PitchConfig(**kwargs)
    with pytest.raises(ValueError, match="gyro"):
        PitchFloat().step(math.nan, 0.0, 1.0)
    with pytest.raises(ValueError, match="ax"):
        PitchBitTrue().step(0, ACCEL.max_int + 1, 0)
