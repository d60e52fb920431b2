"""Paper 002's balance learning rule (golden/balance.py): eq. 4's gradient and eq. 5's
targets, against the formulas written out here from the paper's numbers."""

import itertools
import math

import pytest

from gaitcore.golden.balance import BalanceLearner, BalanceParams, gradient
from gaitcore.golden.lwpr import LwprConfig


def test_gradient_is_eq_4_with_the_papers_constants():
    # p_theta 0.1, p_S 30: a step 1 cm too long takes 0.1 tanh(0.3) = 0.0291 off the pitch.
    assert gradient(0.05, 0.01, 0.0) == pytest.approx(0.05 - 0.1 * math.tanh(0.3))
    assert gradient(0.05, 0.0, 0.0) == pytest.approx(0.05)
    # a step far too short saturates the tanh: the pitch term gains at most p_theta
    assert gradient(0.0, -1.0, 0.0) == pytest.approx(0.1, abs=1e-12)
    assert gradient(0.0, 0.02, 0.02) == 0.0


def test_a_step_trains_its_states_towards_the_map_plus_eta_g():
    b = BalanceLearner(LwprConfig(n_in=2, norm_in=(0.1, 1.0)))
    states = [(0.00, 0.1), (0.01, 0.3), (0.02, 0.5)]
    assert [b.activation(x) for x in states] == [0.0, 0.0, 0.0]   # starts at zero output
    g, targets = b.end_step(theta_end=0.03, step_size=0.0, step_cmd=0.0, fallen=False)
    assert g == pytest.approx(0.03)
    assert targets == pytest.approx([2.0 * 0.03] * 3)     # eta 2.0, from the map before
    assert b.map.predict(states[0]) > 0                    # the map now asks for a step
    # the next step's targets start from the map as it now is
    before = [b.map.predict(x) for x in states]
    for x in states:
        b.activation(x)
    g2, targets2 = b.end_step(theta_end=-0.01, step_size=0.0, step_cmd=0.0, fallen=False)
    assert targets2 == pytest.approx([p + 2.0 * g2 for p in before])


def test_learning_pauses_while_fallen():
    b = BalanceLearner()
    b.activation((0.2, 1.0))
    g, targets = b.end_step(theta_end=0.4, step_size=0.0, step_cmd=0.0, fallen=True)
    assert g == pytest.approx(0.4) and targets == []
    assert b.map.fields == [] and b.step_states == []


def test_repeated_falls_forward_grow_the_step():
    """Steps that keep ending pitched forward keep raising B_p at their states (paper
    002's Fig. 7: the activation grows over the falling steps)."""
    b = BalanceLearner(LwprConfig(n_in=2, norm_in=(0.1, 1.0)))
    outs = []
    for _ in range(5):
        outs.append(b.activation((0.05, 0.4)))
        b.end_step(theta_end=0.05, step_size=0.0, step_cmd=0.0, fallen=False)
    assert all(later > earlier for earlier, later in itertools.pairwise(outs[1:]))


def test_a_step_below_the_gradient_floor_trains_nothing():
    # |G| = 0.02 < 0.03: nothing learnt, the states dropped; |G| = 0.05 above it: the
    # paper's rule, every state towards B_p + eta G.
    b = BalanceLearner(LwprConfig(n_in=2, norm_in=(0.1, 1.0)), BalanceParams(g_floor=0.03))
    b.activation((0.0, 0.1))
    g, targets = b.end_step(theta_end=-0.02, step_size=0.0, step_cmd=0.0, fallen=False)
    assert g == pytest.approx(-0.02) and targets == []
    assert b.map.fields == [] and b.step_states == []
    for x in ((0.0, 0.1), (0.01, 0.2)):
        b.activation(x)
    g, targets = b.end_step(theta_end=0.05, step_size=0.0, step_cmd=0.0, fallen=False)
    assert targets == pytest.approx([2.0 * 0.05] * 2) and b.map.fields


def test_recent_trains_only_the_last_states_of_the_step():
    b = BalanceLearner(LwprConfig(n_in=2, norm_in=(0.1, 1.0)), BalanceParams(recent=2))
    states = [(-0.3, -3.0), (0.0, 0.0), (0.01, 0.3), (0.02, 0.5)]
    for x in states:
        b.activation(x)
    g, targets = b.end_step(theta_end=0.1, step_size=0.0, step_cmd=0.0, fallen=False)
    assert targets == pytest.approx([0.2, 0.2])
    # The map learnt near the last two states only: the first, far away, is untouched.
    assert b.map.predict(states[-1]) > 0.05
    assert b.map.predict(states[0]) == 0.0
    assert b.step_states == []


@pytest.mark.parametrize("name", ["p_theta", "p_s", "eta", "g_floor"])
def test_bad_constants_name_the_parameter(name):
    with pytest.raises(ValueError, match=name):
        BalanceParams(**{name: -1.0})


@pytest.mark.parametrize("recent", [0, -2, 1.5, True])
def test_bad_recent_is_refused(recent):
    with pytest.raises(ValueError, match="recent"):
        BalanceParams(recent=recent)
