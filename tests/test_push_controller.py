"""Paper 002's controller models (golden/push_controller.py): the bit-true glue against
float arithmetic, the bit-true closed loop against the float one, and the loop's learnt
map against an independent replay of its steps on the balance model."""

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery import loop as L
from gaitcore.golden.balance_bittrue import STEP_ERR, BalanceBitTrue
from gaitcore.golden.controller import gait_to_ik_codes
from gaitcore.golden.gait_bittrue import POS, BitTrueGait
from gaitcore.golden.ik_bittrue import DEFAULT_IK, ik_bittrue
from gaitcore.golden.lwpr_bittrue import X, Y
from gaitcore.golden.pitch_bittrue import GYRO, PITCH
from gaitcore.golden.push_controller import (BitTruePushController, state_codes,
                                             state_constants, starts_step, stride_code)


def test_state_words_are_the_inputs_divided_by_norm_in():
    rng = np.random.default_rng(5)
    k = state_constants((0.5, 2.0, 0.1))
    for _ in range(2000):
        p = int(rng.integers(PITCH.min_int, PITCH.max_int + 1))
        r = int(rng.integers(GYRO.min_int, GYRO.max_int + 1))
        s = int(rng.integers(-POS.to_int(0.2), POS.to_int(0.2)))
        x = state_codes(p, r, s, k)
        # Powers of two: exactly float's division, rounded half up and saturated.
        assert x[0] == X.to_int(PITCH.to_float(p) / 0.5)
        assert x[1] == X.to_int(GYRO.to_float(r) / 2.0)
        # 0.1 m is no power of two: the constant's rounding, within one LSB.
        assert abs(x[2] - X.to_int(POS.to_float(s) / 0.1)) <= 1


def test_the_stride_is_the_activation_plus_command_saturated_to_the_limit():
    lim = int(POS.to_int(0.1))
    b = int(Y.to_int(0.03))
    assert stride_code(b, 0, lim) == POS.to_int(Y.to_float(b))           # exact
    assert stride_code(b, POS.to_int(0.02), lim) == POS.to_int(Y.to_float(b) + 0.02)
    assert stride_code(Y.max_int, 0, lim) == lim
    assert stride_code(Y.min_int, 0, lim) == -lim


def test_the_bit_true_controller_refuses_the_float_only_options():
    with pytest.raises(ValueError, match="g_floor"):
        L.make_controller(L.LoopConfig(backend="fixed", g_floor=0.01))
    with pytest.raises(ValueError, match="backend"):
        L.LoopConfig(backend="icarus-ish")


def test_block_goals_equal_the_per_tick_chain():
    # The controller puts a step's ticks through the IK at once; the same strides through
    # a gait and the IK one tick at a time give the same goals.
    ctl = L.make_controller(L.LoopConfig(backend="fixed"))
    assert isinstance(ctl, BitTruePushController)
    ref = BitTrueGait(L.IN_PLACE_GAIT)
    lift = int(POS.to_int(L.IN_PLACE_GAIT.lift_gait))
    codes = iter([0, 4000, -9000, 15000, -2000, 30000, 0, -30000] * 10)
    ctl.reset()
    for _ in range(300):
        if ctl.starts_step():
            assert starts_step(ref)
            ctl.b_code = next(codes)
            ctl.latch(0.0)
            ref.set_step_codes(stride_code(ctl.b_code, 0, ctl.limit_code), lift)
        else:
            assert not starts_step(ref)
        got = ctl.goals()
        smp = ref.tick_codes()
        lx, ly, lz, yaw = gait_to_ik_codes(smp.codes, DEFAULT_IK)
        want = ik_bittrue(DEFAULT_IK, lx, ly, lz, yaw, side=np.array([0, 1]))["goals"]
        np.testing.assert_array_equal(got, want.reshape(12))


@pytest.fixture(scope="module")
def pair():
    """6 s, a push at 4 s, seed 3: the float and the bit-true loop."""
    cfg = L.LoopConfig(duration=6.0, push_times=(4.0,))
    return (L.run_balance(cfg, 3, keep_maps=False),
            L.run_balance(L.LoopConfig(duration=6.0, push_times=(4.0,), backend="fixed"), 3,
                          keep_maps=False))


def test_the_bit_true_loop_follows_the_float_loop(pair):
    fl, bt = pair
    assert bt.falls == fl.falls
    assert len(bt.steps) == len(fl.steps) >= 8
    strides = np.array([[a.stride, b.stride] for a, b in zip(fl.steps, bt.steps)])
    assert np.any(strides[:, 0] != 0.0)            # it learnt something
    assert np.max(np.abs(strides[:, 0] - strides[:, 1])) < 0.005      # m
    ok = ~np.isnan(fl.theta)
    assert np.max(np.abs(fl.theta[ok] - bt.theta[ok])) < 0.02          # rad
    # The pitch it reports is the estimator's word.
    np.testing.assert_array_equal(PITCH.to_int(bt.theta[ok]) * PITCH.lsb, bt.theta[ok])


def test_the_bit_true_loops_map_is_its_steps_replayed(pair):
    # An independent replay: every closed step's states and step-end words through a fresh
    # balance model, learning done before the next step, give the loop's map field by field.
    _, bt = pair
    ctl = bt.controller
    cfg = bt.config
    ref = BalanceBitTrue(cfg.lwpr(), cfg.balance())
    k = state_constants(cfg.norm_in)
    for s in bt.steps:
        for th, rate, s_cmd in s.states:
            ref.record(state_codes(PITCH.to_int(th), GYRO.to_int(rate), POS.to_int(s_cmd), k))
        s_err = int(STEP_ERR.saturate(POS.to_int(s.step_size)))
        ref.end_step(int(PITCH.to_int(s.theta_end)), s_err, s.fallen)
        ref.learn()
    got, want = ctl.balance.map.fields, ref.map.fields
    assert len(got) == len(want) > 0
    for a, b in zip(got, want):
        assert vars(a).keys() == vars(b).keys()
        for key in vars(a):
            np.testing.assert_array_equal(np.asarray(getattr(a, key)),
                                          np.asarray(getattr(b, key)), err_msg=key)


def test_the_tick_names_bad_words_and_waits_for_a_reset_after_a_fall():
    ctl = L.make_controller(L.LoopConfig(backend="fixed"))
    with pytest.raises(ValueError, match="gyro"):
        ctl.tick((GYRO.max_int + 1, 0, 8192), 0, False)
    with pytest.raises(ValueError, match="lead"):
        ctl.tick((0, 0, 8192), POS.min_int - 1, False)
    cmd = ctl.tick((0, 0, 8192), 0, False)
    assert cmd.started and cmd.goals.shape == (12,) and cmd.words["stride"] == 0
    cmd = ctl.tick((0, 0, 8192), 0, True)          # a fall: the running step ends
    assert cmd.goals is None and cmd.closed is not None and cmd.closed.fallen is False
    with pytest.raises(RuntimeError, match="reset"):
        ctl.tick((0, 0, 8192), 0, False)
    ctl.reset()
    assert ctl.tick((0, 0, 8192), 0, False).started
