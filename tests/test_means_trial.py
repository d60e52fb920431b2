"""scripts/strong_drift_means_trial.py (issue 19's trials of other means): the potential, its
shaping reward in learner_reward codes, the action-set check, that the patches (made in a
child process, so none leaks into this one) reach the bit-true learner and controller, and
that the shaping learns as a table preloaded with the potential."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitcore.golden.learner import (REWARD_FMT, Algorithm, Experience, Kind, LearnerConfig,
                                     LearnerParams)
from gaitcore.golden.learner_bittrue import LearnerBitTrue

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "strong_drift_means_trial.py"


def _script():
    spec = importlib.util.spec_from_file_location("strong_drift_means_trial", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_potential_counts_rows_off_the_start_row_and_bins_off_the_centre():
    m = _script()
    assert m.potential(24, 0.1, 0.2, 1) == 0.0              # the start cell
    assert m.potential(12 * 1 + 5, 0.1, 0.2, 1) == pytest.approx(-0.1)
    assert m.potential(12 * 4 + 0, 0.1, 0.2, 1) == pytest.approx(-0.2)
    assert m.potential(60 + 24, 0.1, 0.2, 3) == 0.0         # centre bin of three
    assert m.potential(2 * 60 + 12 * 3 + 4, 0.1, 0.2, 3) == pytest.approx(-0.3)
    assert m.potential(0 * 60 + 12 * 2 + 7, 0.1, 0.2, 3) == pytest.approx(-0.2)


def test_shaping_code_is_gamma_phi_next_minus_phi_rounded_half_up():
    m = _script()
    # start row -> one row off: 0.95 * -0.1 - 0
    assert m.shaping_code(24, 17, False, 0.95, 0.1, 0.0, 1) == REWARD_FMT.to_int(-0.095)
    assert m.shaping_code(24, 17, False, 0.95, 0.1, 0.0, 1) == -6226
    # back to the start row: 0 - (-0.1)
    assert m.shaping_code(17, 24, False, 0.95, 0.1, 0.0, 1) == 6554
    # a terminal's potential is 0, whatever its state
    assert m.shaping_code(17, 5, True, 0.95, 0.1, 0.0, 1) == 6554
    assert m.shaping_code(24, 5, True, 0.95, 0.1, 0.0, 1) == 0


def test_shaping_telescopes_along_an_episode_with_gamma_one():
    m = _script()
    path = [24, 25, 14, 3, 15, 27, 40, 41]
    codes = [m.shaping_code(s, t, False, 1.0, 0.1, 0.0, 1) for s, t in zip(path, path[1:])]
    codes.append(m.shaping_code(path[-1], 53, True, 1.0, 0.1, 0.0, 1))
    # the shaped return is the unshaped one minus Phi(start) = 0, up to a code per step
    assert abs(sum(codes)) <= len(codes)


@pytest.mark.parametrize("phis, what", [
    ((-7, 0, 7, 12), "middle"), ((-7, 0, 0, 7, 9), "increasing"),
    (tuple(range(-8, 9)), "2..16"), ((-31, 0, 31), "30"), ((0,), "2..16")])
def test_action_sets_that_are_refused(phis, what):
    m = _script()
    with pytest.raises(ValueError, match=what):
        m.check_actions(phis)


def test_check_actions_takes_the_eleven_and_the_paper_set():
    m = _script()
    eleven = (-12, -7, -4, -2, -1, 0, 1, 2, 4, 7, 12)
    assert m.check_actions([str(p) for p in eleven]) == eleven
    assert m.check_actions((-7, -4, -2, -1, 0, 1, 2, 4, 7)) == (-7, -4, -2, -1, 0, 1, 2, 4, 7)


CHILD = r"""
import importlib.util, sys
spec = importlib.util.spec_from_file_location("t", sys.argv[1])
m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)
from gaitcore.golden.learner import Experience, Kind, LearnerConfig, LearnerParams
from gaitcore.golden.learner_bittrue import LearnerBitTrue
from gaitcore.cosim.experiments.straight_walk import settings as st
m.patch_shaping(0.1, 0.1, 3)
l = LearnerBitTrue(LearnerConfig(n_states=180, n_actions=11), LearnerParams(gamma=0.95))
print(l.reward(Experience(84, 0, Kind.NORMAL, s_next=84)))
print(l.reward(Experience(84, 0, Kind.NORMAL, s_next=12 + 5)))
print(l.reward(Experience(17, 0, Kind.DANGER, s_next=5)))
s = dict(st.PRESETS["results"], robot="strong_drift/s0",
         actions_deg=[-12, -7, -4, -2, -1, 0, 1, 2, 4, 7, 12])
c = st.controller_config(s, 0.2)
from gaitcore.golden.controller import BitTrueController
print(c.learner_config.n_actions, c.gait.phi_max, c.actions[-1])
BitTrueController(c)
"""


def test_patches_reach_the_bit_true_learner_and_controller():
    out = subprocess.run([sys.executable, "-c", CHILD, str(SCRIPT)], capture_output=True,
                         text=True, check=True, cwd=ROOT).stdout.split("\n")
    g = 62259 / 65536                       # the learner's own gamma code
    assert int(out[0]) == 0                 # centre bin, start row: no shaping
    # one row off and one bin off (bin 0): gamma * -0.2 - 0
    assert int(out[1]) == REWARD_FMT.to_int(g * -0.2)
    # danger from one row off in bin 0: -1 - (-0.2)
    assert int(out[2]) == REWARD_FMT.to_int(-1.0) + REWARD_FMT.to_int(0.2)
    assert out[3].split() == ["11", "12.0", "12"]


def test_shaping_is_a_preloaded_table_on_the_bit_true_learner():
    """Wiewiora (2003): potential-based shaping from Q = 0 learns as the unshaped learner
    from Q(s, .) = Phi(s).  On the bit-true Watkins Q(lambda) of the results preset, over
    random 180-state episodes: the same actions, the tables within a few codes (the
    rounding of gamma * Phi)."""
    m = _script()
    cfg = LearnerConfig(n_states=180)
    p = LearnerParams(alpha=0.3, gamma=0.95, lam=0.8, epsilon=0.2,
                      algorithm=Algorithm.WATKINS)
    w = (0.1, 0.1, 3)
    g = 62259 / 65536                       # the learner's own gamma code
    phi = np.array([REWARD_FMT.to_int(m.potential(s, *w)) for s in range(180)])
    shaped, preloaded = LearnerBitTrue(cfg, p, seed=12345), LearnerBitTrue(cfg, p, seed=12345)
    preloaded.load_table(np.repeat(phi[:, None], cfg.n_actions, axis=1))
    rng = np.random.default_rng(0)
    for _ in range(100):
        s = 84
        a, _ = shaped.act(s)
        assert preloaded.act(s)[0] == a
        for k in range(40):
            s2, term = int(rng.integers(180)), k == 39 or rng.random() < 0.03
            r0 = REWARD_FMT.to_int(rng.choice([-1.0, 2.5])) if term else 0
            a2 = 0
            if not term:
                a2, _ = shaped.act(s2)
                assert preloaded.act(s2)[0] == a2
            f = m.shaping_code(s, s2, term, g, *w)
            shaped.update(Experience(s, a, Kind.GIVEN, s_next=s2, a_next=a2, r=r0 + f,
                                     terminal=term))
            preloaded.update(Experience(s, a, Kind.GIVEN, s_next=s2, a_next=a2, r=r0,
                                        terminal=term))
            if term:
                break
            s, a = s2, a2
    assert np.abs(shaped.q + phi[:, None] - preloaded.q).max() <= 8
