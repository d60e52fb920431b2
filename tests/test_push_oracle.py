"""The feasibility oracle (cosim/experiments/push_recovery/oracle.py): scripted strides reach
the gait at the steps after the hit and nowhere else; the search finds a surviving stride
on a push the untrained robot does not survive, and none on a push that fells the robot
before any step after it begins; the push is aimed at the middle of the back."""

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery import loop as L
from gaitcore.cosim.experiments.push_recovery import oracle as O


def test_the_scripted_strides_are_latched_at_the_steps_after_the_hit():
    cfg = L.LoopConfig(mass_scale=0.01)
    hit = O.hit_time(cfg, 0.5)
    run = L.run_balance(L.LoopConfig(mass_scale=0.01, push_times=(hit,), duration=hit + 2.0),
                        0, learner=O.ScriptedStrides(cfg, hit, (0.05, -0.03)),
                        keep_maps=False)
    after = [s.stride for s in run.steps if s.t_start > hit]
    assert after[:3] == pytest.approx([0.05, -0.03, 0.0])
    assert all(s.stride == 0.0 for s in run.steps if s.t_start <= hit)
    # the hit is at half a step: 0.22 s past a step start at T = 0.44 s
    assert hit % 0.44 == pytest.approx(0.22, abs=0.006)


def test_a_stride_after_the_hit_saves_a_push_that_fells_the_robot_in_place():
    # 0.5 x the mass-scaled paper pendulum at 0.7 of a step (measured: 1.57 N s): walking
    # on in place it falls 1.28 s after the hit; a 0.1 m stride at the next step holds it.
    cfg = L.LoopConfig(mass_scale=0.5)
    hit = O.hit_time(cfg, 0.7)
    trials = O.search(cfg, hit, (0.0, 0.1), depth=1, hold_s=2.5)
    assert [t.strides for t in trials] == [(0.0,), (0.1,)]
    assert not trials[0].survived and trials[1].survived
    assert trials[1].impulse_ns == pytest.approx(1.57, abs=0.1)


def test_no_stride_saves_a_push_that_fells_before_the_next_step():
    # The full mass-scaled paper push at 0.1 of a step: the robot falls 0.33 s after the
    # hit, before the next step starts (0.40 s after it): every stride gives the same run,
    # and the search does not branch.
    cfg = L.LoopConfig(mass_scale=1.0)
    hit = O.hit_time(cfg, 0.1)
    trials = O.search(cfg, hit, (0.0, 0.38), depth=2, hold_s=1.0)
    assert len(trials) == 2 and not any(t.survived for t in trials)
    assert trials[0].fall_after_s == pytest.approx(trials[1].fall_after_s)
    assert trials[0].fall_after_s < 0.40


def test_the_push_meets_the_middle_of_the_back_along_x():
    # Walking in place sways the chest 0.13 m from side to side; the sphere is aimed where
    # the back is at the hit, and its contact is frictionless: the impulse is along x.
    cfg = L.LoopConfig(duration=4.4, push_times=(4.0,), mass_scale=1.0, learn=False)
    seen = {}

    def on_tick(model, data, t):
        if abs(t - 4.0) < 0.005:
            seen["back"] = L.back_point(data, model)

    run = L.run_balance(cfg, 0, keep_maps=False, on_tick=on_tick)
    x, y, z = run.impulses[0]
    assert x > 2.0                          # 0.49 m/s of the 5 kg robot: the paper's 0.5
    assert abs(y) < 0.1 * x and abs(z) < 0.1 * x
    np.testing.assert_allclose(run.aims[0][1:], seen["back"][1:], atol=0.02)
