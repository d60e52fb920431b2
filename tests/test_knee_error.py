"""The knee-error probe (cosim/experiments/push_recovery/knee_error.py): the lean it reads,
the walks it reuses unchanged, its arguments, the shipped robots and the committed record
of docs/push-recovery.md."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery.knee_error import (FORWARD_S_CMD, loop_falls,
                                                                 open_loop_fall, torso_lean)
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig, push_settings, run_balance
from gaitcore.golden.push_controller import FloatPushController
from gaitcore.sim.humanoid.drift import straight_walk
from gaitcore.sim.humanoid.instances import ROBOTS_DIR, load_instance
from gaitcore.sim.humanoid.walker import WalkerConfig

ROOT = Path(__file__).resolve().parents[1]
KNEE_DIR = ROBOTS_DIR / "knee_error"
RECORD = ROOT / "docs" / "results" / "push" / "knee_error" / "probe.json"
REFERENCE = RECORD.with_name("default.json")
LONG = RECORD.with_name("long.json")
GENTLE = RECORD.with_name("eta005.json")
FALL_TILT = WalkerConfig().fall_tilt


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5])
def test_the_lean_is_pitch_along_the_heading_and_roll_across_it(yaw):
    # A turn about the body's y axis tips its top forward (+x); about its x axis by +a,
    # to its right (-y): roll -a.  Either way whatever the heading.
    for a in (0.3, -0.7):
        assert torso_lean((_rz(yaw) @ _ry(a)).ravel()) == pytest.approx((a, 0.0), abs=1e-12)
        assert torso_lean(_rz(yaw) @ _rx(a)) == pytest.approx((0.0, -a), abs=1e-12)


def _tilt(pitch, roll):
    """The tilt from upright of an up axis with these projected angles."""
    return math.atan(math.hypot(math.tan(pitch), math.tan(roll)))


@pytest.mark.parametrize("robot, lateral", [("right_knee_0045", True),
                                             ("right_knee_0052", False)])
def test_open_loop_fall_is_the_straight_walk_and_reads_the_fall(robot, lateral):
    inst = load_instance(f"knee_error/{robot}")
    probe = open_loop_fall(inst, 0)
    walk = straight_walk(inst, seed=0)
    assert probe.fell and walk.fell
    assert probe.x_distance == walk.x_distance and probe.t == walk.result.t[-1]
    # The walker calls a fall past 0.8 rad of tilt: the lean read there is that tilt.
    assert FALL_TILT < _tilt(probe.pitch, probe.roll) < FALL_TILT + 0.05
    assert probe.lateral is lateral


def test_loop_falls_is_the_push_loop_walking_forward():
    inst = load_instance("knee_error/right_knee_0045")
    off = loop_falls(inst, s_cmd=FORWARD_S_CMD, learn=False, duration=6.0, seed=0)
    # The same run straight from the loop, built here.
    cfg = LoopConfig(duration=6.0, push_times=(), learn=False)
    ctl = FloatPushController(dataclasses.replace(push_settings(cfg), s_cmd=FORWARD_S_CMD))
    run = run_balance(cfg, 0, instance=inst, controller=ctl, keep_maps=False)
    assert [f.t for f in off.falls] == run.falls and run.falls
    assert off.steps == len(run.steps)
    assert off.strides == pytest.approx((FORWARD_S_CMD,) * 3) and off.n_fields == 0
    for f in off.falls:
        assert FALL_TILT < _tilt(f.pitch, f.roll) < FALL_TILT + 0.05
    assert 0.05 < off.best_x < 1.0
    # Learning on, same seed and code path: the map fills and the strides move off s_cmd.
    on = loop_falls(inst, s_cmd=FORWARD_S_CMD, learn=True, duration=6.0, seed=0)
    assert on.n_fields > 0 and on.strides[1] < on.strides[2]
    assert loop_falls(inst, s_cmd=FORWARD_S_CMD, learn=True, duration=6.0, seed=0) == on


def test_loop_falls_runs_the_bit_true_controller():
    inst = load_instance("knee_error/right_knee_0045")
    p = loop_falls(inst, s_cmd=0.0, learn=True, backend="fixed", duration=4.0, seed=1)
    assert p.backend == "fixed" and p.steps > 0 and p.n_fields > 0
    assert p.row()["lateral_falls"] == sum(f.lateral for f in p.falls)


@pytest.mark.parametrize("kwargs, message", [
    ({"s_cmd": 0.5}, r"s_cmd must be in \[-0\.3\d+, 0\.3\d+\] m"),
    ({"s_cmd": 0.0, "backend": "verilator"}, "backend must be one of float, fixed"),
    ({"s_cmd": 0.0, "learn": "yes"}, "learn must be True or False"),
    ({"s_cmd": 0.0, "duration": 0.0}, r"duration must be in \(0, 120\]"),
])
def test_bad_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        loop_falls(load_instance("default"), **kwargs)


@pytest.mark.parametrize("path", sorted(KNEE_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_each_knee_error_robot_is_the_default_with_one_knee_offset(path):
    side, sign, digits = re.fullmatch(r"(left|right)_knee_(m?)(\d{4})", path.stem).groups()
    offset = (-1 if sign else 1) * int(digits) / 1000
    inst = load_instance(f"knee_error/{path.stem}")
    base = load_instance("default")
    diff = {j: inst.offsets[j] - base.offsets[j] for j in inst.offsets
            if inst.offsets[j] != base.offsets[j]}
    assert diff.keys() == {f"{side}_knee"}
    assert diff[f"{side}_knee"] == pytest.approx(offset, abs=1e-12)
    assert inst.backlash == base.backlash and inst.kp_scale == base.kp_scale


def test_the_record_holds_what_docs_say():
    rec = json.loads(RECORD.read_text())
    robots = sorted(p.stem for p in KNEE_DIR.glob("*.toml"))
    assert sorted(rec["summary"]) == robots
    for robot, s in rec["summary"].items():
        ol = [o for o in rec["open_loop"] if o["robot"] == robot]
        assert s["open_loop"]["fell"] == sum(o["fell"] for o in ol)
        for key, v in s.items():
            if key == "open_loop":
                continue
            backend, learn, s_cmd = re.fullmatch(r"(\w+) learn=(\d) s_cmd=([\d.]+)",
                                                 key).groups()
            rows = [x for x in rec["loop"] if x["robot"] == robot and x["backend"] == backend
                    and x["learn"] == bool(int(learn)) and x["s_cmd"] == float(s_cmd)]
            assert v["falls"] == sum(len(x["falls"]) for x in rows)
            assert v["lateral"] == sum(sum(abs(f["roll"]) > abs(f["pitch"])
                                           for f in x["falls"]) for x in rows)
    # docs/push-recovery.md: no robot whose open-loop walk fell walked forward with the
    # learner on without a fall, nor got 150 cm along x.
    fell = [r for r, s in rec["summary"].items() if s["open_loop"]["fell"]]
    assert fell
    for r in fell:
        for b in ("float", "fixed"):
            on = rec["summary"][r].get(f"{b} learn=1 s_cmd={FORWARD_S_CMD:g}")
            if on:
                assert on["falls"] > 0 and on["best_x_m"] < 1.5


def test_the_reference_robot_walks_forward_and_falls_with_the_learner_on():
    # docs/push-recovery.md: the learner of the push runs makes even the robot without the
    # knee error fall walking forward.
    s = json.loads(REFERENCE.read_text())["summary"]["default"]
    assert s["open_loop"]["fell"] == 0
    assert s[f"float learn=0 s_cmd={FORWARD_S_CMD:g}"]["falls"] == 0
    assert s[f"float learn=1 s_cmd={FORWARD_S_CMD:g}"]["falls"] > 0


def test_a_probe_continues_the_controller_of_another():
    inst = load_instance("knee_error/right_knee_0045")
    first = loop_falls(inst, s_cmd=FORWARD_S_CMD, duration=3.0, seed=0)
    nxt = loop_falls(inst, s_cmd=FORWARD_S_CMD, duration=3.0, seed=100,
                     controller=first.controller)
    assert nxt.controller is first.controller and nxt.n_fields >= first.n_fields > 0
    assert "controller" not in nxt.row()
    with pytest.raises(ValueError, match="controller: made with other settings"):
        loop_falls(inst, s_cmd=0.0, duration=3.0, controller=first.controller)


def test_the_long_learning_run_falls_more_as_it_learns():
    # docs/push-recovery.md: four 120 s runs on one map, more falls each, none to 150 cm.
    runs = json.loads(LONG.read_text())["runs"]
    falls = [len(r["falls"]) for r in runs]
    assert len(runs) == 4 and falls == sorted(falls) and falls[0] > 10
    assert max(r["best_x"] for r in runs) < 1.5
    assert [r["seed"] for r in runs] == [0, 100, 200, 300]


def test_a_gentler_learner_spares_the_reference_and_still_drops_the_knee_robot():
    rec = json.loads(GENTLE.read_text())
    assert rec["eta"] == 0.05
    fwd = f"s_cmd={FORWARD_S_CMD:g}"
    assert rec["summary"]["default"][f"float learn=1 {fwd}"]["falls"] == 0
    knee = rec["summary"]["right_knee_0045"]
    for b in ("float", "fixed"):
        assert knee[f"{b} learn=1 {fwd}"]["falls"] >= knee[f"{b} learn=0 {fwd}"]["falls"] > 0
        assert knee[f"{b} learn=1 {fwd}"]["best_x_m"] < 1.5
