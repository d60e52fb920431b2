"""Paper 002's push on the walking humanoid (cosim/experiments/push_recovery/scene.py): the
pendulum, scaled by the robot's mass, hits the back of the robot walking paper 000's gait;
without a balance learner the robot falls, as the paper's did at its first push."""

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery.scene import walk_and_push


@pytest.fixture(scope="module")
def pushed():
    return walk_and_push(3.0, 3.0)


def test_the_push_hits_the_walking_robot_and_it_falls(pushed):
    # The hit adds about the paper's 0.5 m/s to the walking robot's forward velocity
    # (measured: 0.14 before, 0.54 at the peak).
    assert pushed.vx_peak - pushed.vx_before == pytest.approx(0.45, abs=0.15)
    assert pushed.fell and 3.0 < pushed.fall_time < 4.5


def test_the_same_walk_unpushed_does_not_fall(pushed):
    calm = walk_and_push(3.0, 3.0, push=False)
    assert not calm.fell
    # Aimed at the same point, and the walk up to the hit is the same walk.
    np.testing.assert_allclose(calm.target, pushed.target)
    assert calm.vx_before == pytest.approx(pushed.vx_before, abs=1e-9)
    assert calm.vx_peak < pushed.vx_peak - 0.3


@pytest.mark.parametrize("kwargs, name", [({"hit_at": 0.5}, "hit_at"),
                                          ({"horizon": 0.0}, "horizon")])
def test_bad_times_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        walk_and_push(**kwargs)
