"""``gaitcore hexapod gait|walk``: the figures and the walk's JSON."""

import json

import pytest

from gaitcore.cli import main
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT


def test_gait_figure(tmp_path):
    assert main(["hexapod", "gait", "--out", str(tmp_path), "--cycles", "1"]) == 0
    assert (tmp_path / "hexapod_gait.png").stat().st_size > 10_000


def test_walk_writes_its_metrics(tmp_path, capsys):
    assert main(["hexapod", "walk", "--out", str(tmp_path), "--robot", "perfect",
                 "--seconds", "1.5"]) == 0
    got = json.loads((tmp_path / "walk.json").read_text())
    m = got["perfect"]["metrics"]
    assert got["perfect"]["fell"] is False
    assert m["duration_s"] == pytest.approx(1.0)
    assert 0.8 * DEFAULT_GAIT.speed < m["forward_speed_m_s"] < 1.2 * DEFAULT_GAIT.speed
    assert (tmp_path / "hexapod_walk.png").stat().st_size > 10_000
    assert '"perfect"' in capsys.readouterr().out


def test_bad_clearance_is_refused(tmp_path, capsys):
    assert main(["hexapod", "gait", "--out", str(tmp_path), "--clearance", "-1"]) != 0
    assert "clearance" in capsys.readouterr().err


def test_learn_writes_runs_and_baselines(tmp_path, capsys):
    assert main(["hexapod", "learn", "--out", str(tmp_path), "--seeds", "1",
                 "--iterations", "20", "--eval-iterations", "6",
                 "--algorithm", "sarsa-lambda"]) == 0
    got = json.loads((tmp_path / "learn.json").read_text())
    base = got["baselines"]
    assert base["tripod"] == {"reward_per_leg_iteration": 10.0, "falls": 0,
                              "distance_m": pytest.approx(0.6, rel=0.15), "tripod": True}
    assert base["untrained"]["reward_per_leg_iteration"] == -1.0
    s = got["settings"]["sarsa-lambda"]
    assert s["algorithm"] == "SARSA_LAMBDA" and s["iterations"] == 20
    assert len(s["runs"]) == 1 and len(s["runs"][0]["train_reward_blocks"]) == 10
    assert "sarsa-lambda seed 0" in capsys.readouterr().out


def test_learn_bad_iterations_is_refused(tmp_path, capsys):
    assert main(["hexapod", "learn", "--out", str(tmp_path), "--iterations", "15"]) != 0
    assert "iterations" in capsys.readouterr().err
