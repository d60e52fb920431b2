"""The field walk with the balance learner on (golden/push_field.py,
cosim/experiments/push_recovery/field.py, ``gaitcore push-field``): the controller against
paper 000's controller, the fall's and the target's ends, the run folder and its resume, and
the knee-error robot's walk (issue 15's third goal)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery.field import (
    FIELD_KEYS, _load_q, field_run, field_settings, make_controller, walk_settings)
from gaitcore.cosim.experiments.straight_walk.demo import shipped_qtable
from gaitcore.cosim.experiments.straight_walk.settings import controller_config, read_qtable
from gaitcore.golden.controller import BitTrueController, FloatController
from gaitcore.golden.learner import Kind

REFERENCE = {"fixed": BitTrueController, "float": FloatController}
STILL = {"fixed": ((0, 0, 0), 0), "float": ((0.0, 0.0, 9.81), 0.0)}


def _reference(backend, s):
    ref = REFERENCE[backend](controller_config(walk_settings(s), s["epsilon"]))
    ref.kind = backend
    _load_q(ref, read_qtable(shipped_qtable(), 60, walk_settings(s)["actions_deg"]))
    return ref


@pytest.mark.parametrize("backend", ["fixed", "float"])
def test_with_the_balance_learner_and_the_reflex_off_it_is_paper_000s_controller(backend):
    """B_p = 0 and no reflex: the stride is S_x every step, so the field controller must be
    the straight walk's controller tick for tick (goals, decisions, explorations, the
    Q-table), on the same observations, with exploration on."""
    s = field_settings(backend=backend, learn=False, lateral_gain=0.0, epsilon=0.3)
    ctl, ref = make_controller(s), _reference(backend, s)
    words, lead = STILL[backend]
    rng = np.random.default_rng(5)
    decisions = 0
    for _ in range(2):
        ctl.begin_episode()
        ref.begin_episode()
        for t in range(700):
            state = int(rng.integers(0, 60))
            event = Kind.NORMAL if t < 699 else Kind.TARGET
            ctl.sense(words, lead, False)
            a, b = ctl.tick(state, event), ref.tick(state, event)
            assert (a.walking, a.decided, a.state, a.action, a.explored) == \
                (b.walking, b.decided, b.state, b.action, b.explored), t
            assert np.array_equal(np.asarray(a.goals), np.asarray(b.goals)), t
            decisions += a.decided
    assert decisions == 16            # 8 gait cycles begin in 700 ticks (88 a cycle)
    assert np.array_equal(ctl.learner.q, ref.learner.q)
    assert not np.array_equal(ctl.learner.q, _reference(backend, s).learner.q)


@pytest.mark.parametrize("backend", ["fixed", "float"])
def test_a_fall_closes_the_falling_step_and_a_target_drops_it(backend):
    words, lead = STILL[backend]
    words = words * 2                 # the reflex on: the roll axis's words too
    ctl = make_controller(field_settings(backend=backend))
    ctl.begin_episode()
    for _ in range(300):
        ctl.sense(words, lead, False)
        ctl.tick(10, Kind.NORMAL)
    closed = len(ctl.steps)
    assert closed >= 5 and ctl.push.step_open       # 44 ticks a step
    q0 = np.array(ctl.learner.q, copy=True)
    ctl.sense(words, lead, True)
    out = ctl.tick(10, Kind.DANGER)
    assert not out.walking
    assert len(ctl.steps) == closed + 1 and ctl.steps[-1].fallen is False   # learnt from
    assert not ctl.push.walking
    assert not np.array_equal(q0, ctl.learner.q)          # eq. 21's -1
    ctl.sense(words, lead, False)
    assert not ctl.tick(10, Kind.NORMAL).walking           # nothing walks after the end
    ctl.begin_episode()
    for _ in range(300):
        ctl.sense(words, lead, False)
        ctl.tick(10, Kind.NORMAL)
    n = len(ctl.steps)
    ctl.sense(words, lead, False)
    assert not ctl.tick(10, Kind.TARGET).walking
    assert len(ctl.steps) == n and not ctl.push.step_open    # dropped, nothing learnt
    with pytest.raises(RuntimeError, match="sense"):
        ctl.tick(10, Kind.NORMAL)


def test_the_knee_error_robot_walks_the_field_with_the_balance_learner_on(tmp_path):
    """Issue 15's third goal on one robot and episode (docs/push-recovery.md, "The field
    walk"): left knee -0.045 rad falls on the field with the balance learner and the reflex
    off, and walks at least 150 cm without a fall with both on."""
    base = {"robot": "knee_error/left_knee_m0045", "epsilon": 0.0}
    off, _ = field_run({**base, "learn": False, "lateral_gain": 0.0}, 1, tmp_path / "off",
                       progress=False)
    on, summary = field_run(base, 1, tmp_path / "on", progress=False)
    assert off[0]["outcome"] == "fall" and off[0]["walking_distance_m"] < 1.0
    assert on[0]["outcome"] != "fall" and on[0]["walking_distance_m"] >= 1.5
    assert on[0]["map_fields"] > 0 and on[0]["steps"] > 40
    assert off[0]["stride_min_m"] == off[0]["stride_max_m"] == pytest.approx(0.07)   # S_x
    assert on[0]["stride_max_m"] - on[0]["stride_min_m"] > 0.01        # B_p at work
    assert summary["goal_met"] and summary["walks_at_least_150cm"] == 1
    for name in ("episodes.csv", "episodes.json", "field.json", "paths.png",
                 "distance.png", "report.md", "settings.json"):
        assert (tmp_path / "on" / name).is_file(), name


def test_a_stopped_run_resumes_as_an_unbroken_one(tmp_path):
    s = {"backend": "fixed", "max_seconds": 4.0, "epsilon": 0.3}
    whole, _ = field_run(s, 2, tmp_path / "whole", progress=False)
    field_run(s, 1, tmp_path / "broken", progress=False)
    with pytest.raises(ValueError, match="resume"):
        field_run(s, 2, tmp_path / "broken", progress=False)
    resumed, _ = field_run(s, 2, tmp_path / "broken", resume=True, progress=False,
                           log=lambda *a: None)
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in whole]
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in resumed] == strip
    assert list(whole[0]) == list(FIELD_KEYS) or set(FIELD_KEYS) <= set(whole[0])


@pytest.mark.parametrize("given, match", [
    ({"eta": -1.0}, "--eta"), ({"lateral_gain": 0.9}, "--lateral-gain"),
    ({"backend": "gpu"}, "--backend"), ({"qtable": "nosuch.csv"}, "--qtable"),
    ({"s_cmd": 0.5}, "--s-cmd"), ({"robot": "nosuch"}, "--robot"),
    ({"epsilon": 2.0}, "--epsilon"), ({"max_seconds": 0.5}, "--max-seconds"),
])
def test_bad_settings_name_the_option(given, match):
    with pytest.raises(ValueError, match=match):
        field_settings(**given)


def test_the_command_writes_the_run_folder_and_the_json(tmp_path):
    out, js = tmp_path / "run", tmp_path / "f.json"
    proc = subprocess.run([sys.executable, "-m", "gaitcore", "push-field", "--out", str(out),
                           "--episodes", "1", "--max-seconds", "3", "--quiet",
                           "--json", str(js)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(js.read_text())
    assert summary["episodes"] == 1 and summary["robot"] == "knee_error/left_knee_m0045"
    assert json.loads((out / "field.json").read_text())["summary"] == summary
    bad = subprocess.run([sys.executable, "-m", "gaitcore", "push-field", "--out",
                          str(tmp_path / "x"), "--eta", "0"], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and "--eta" in bad.stderr


def test_trimmed_actions_take_the_shipped_table_by_index_and_widen_phi_max():
    shifted = [v + 7 for v in (-7, -4, -2, -1, 0, 1, 2, 4, 7)]
    ctl = make_controller(field_settings(actions_deg=shifted, backend="fixed"))
    assert ctl.config.actions == tuple(shifted)
    assert ctl.push.settings.gait.phi_max == 14
    shipped = read_qtable(shipped_qtable(), 60, walk_settings(field_settings())["actions_deg"])
    assert np.array_equal(ctl.learner.q, shipped)
    ctl.begin_episode()
    words, lead = STILL["fixed"]
    phis = set()
    for _ in range(400):
        ctl.sense(words * 2, lead, False)
        out = ctl.tick(25, Kind.NORMAL)
        if out.decided:
            phis.add(ctl.config.actions[out.action])
    assert phis and phis <= set(shifted)
    with pytest.raises(ValueError, match="--actions"):
        make_controller(field_settings(actions_deg=[-7, 0, 7]))
    with pytest.raises(ValueError, match="--actions"):
        field_settings(actions_deg=[3, 1])


def test_a_core_run_does_not_resume(tmp_path):
    with pytest.raises(ValueError, match="--resume"):
        field_run({"backend": "icarus", "turning": False}, 1, tmp_path, resume=True,
                  progress=False)
