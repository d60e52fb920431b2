"""The torso IMU (sim/imu.py) into the pitch estimator's bit-true model, on the walking
humanoid: the estimate against the torso's true pitch from MuJoCo's pose."""

import math

import numpy as np
import pytest

from gaitcore.golden.pitch import PitchConfig
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO, PITCH, PitchBitTrue
from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, robot_alone
from gaitcore.sim.imu import Imu, ImuNoise, true_pitch


def walk_with_imu(ticks=600, seed=3):
    inst = default_instance()
    model, data = robot_alone(inst, WALK_GAIT)
    w = Walker(model, data, inst, WALK_GAIT, seed=1)
    w.reset()
    imu = Imu(seed=seed)
    est = PitchBitTrue(PitchConfig(tick_hz=1 / WALK_GAIT.dt))
    rows = []
    for _ in range(ticks):
        w.tick(0.0)
        gyro, acc = w.view.sensor(data, "imu_gyro"), w.view.sensor(data, "imu_acc")
        g, ax, az = imu.words(gyro, acc)
        p, r = est.step(g, ax, az)
        rows.append((true_pitch(data.xmat[w.view.torso_id]), PITCH.to_float(p),
                     math.atan2(-ACCEL.to_float(ax), ACCEL.to_float(az)), gyro[1],
                     GYRO.to_float(r)))
        assert not w.fallen()
    return np.array(rows)


def test_the_estimate_follows_the_walking_torsos_pitch():
    rows = walk_with_imu()[100:]          # after the filter's first second
    truth, est, acc_only, rate, rate_est = rows.T
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    assert np.std(truth) > 0.03                        # the torso does pitch while walking
    # measured: 0.012 rad, against 0.094 for the accelerometer alone
    assert rms(est - truth) < 0.025
    assert rms(est - truth) < 0.3 * rms(acc_only - truth)
    # the rate is the gyro's word: off by its bias and noise only
    assert rms(rate_est - rate) < 0.02


def test_true_pitch_is_the_rotation_about_y():
    for a in (-1.0, -0.2, 0.0, 0.3, 1.2):
        c, s = math.cos(a), math.sin(a)
        r = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        assert true_pitch(r) == pytest.approx(a)


def test_an_exact_imu_only_rounds_and_clips_to_its_words():
    imu = Imu(seed=None)
    g, ax, az = imu.words([0.3, -1.25, 9.0], [2.0, 0.0, 9.80665])
    assert (g, ax, az) == (int(GYRO.to_int(-1.25)), int(ACCEL.to_int(2.0 / 9.80665)),
                           int(ACCEL.to_int(1.0)))
    assert imu.words([0, 100.0, 0], [-100.0, 0, 0])[:2] == (GYRO.max_int, ACCEL.min_int)


def test_biases_are_drawn_once_per_imu_within_their_bounds():
    noise = ImuNoise()
    biases = [Imu(noise, seed=s).gyro_bias for s in range(50)]
    assert max(map(abs, biases)) <= noise.gyro_bias and np.std(biases) > 0
    assert Imu(noise, seed=7).gyro_bias == Imu(noise, seed=7).gyro_bias


@pytest.mark.parametrize("name", ["gyro_sd", "gyro_bias", "acc_sd", "acc_bias"])
def test_bad_noise_names_the_parameter(name):
    with pytest.raises(ValueError, match=name):
        ImuNoise(**{name: -1.0})
