"""``gaitcore hexapod gait|walk|learn``: the figures, the walk's JSON, the leg learning runs."""

import argparse
import json
from pathlib import Path

import pytest

from gaitcore.cli import main
from gaitcore.commands import hexapod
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


RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "hexapod" / "legs"
DOC = Path(__file__).resolve().parents[1] / "docs" / "hexapod.md"


def _doc_figures(summary: dict) -> list[str]:
    n = summary["runs"]
    return [f"{round(summary['tripod_share'] * n)} / {n}",
            f"{round(summary['no_fall_share'] * n)} / {n}",
            f"{summary['greedy_reward_mean']:.2f} ± {summary['greedy_reward_sd']:.2f}"]


@pytest.mark.parametrize("name, argv", [
    ("default.json", []),
    ("eps01.json", ["--epsilon", "0.1"]),
    ("alpha005.json", ["--alpha", "0.05", "--epsilon", "0.1", "--seeds", "5"]),
])
def test_the_documented_leg_learning_runs_are_the_committed_files(name, argv):
    """docs/hexapod.md's tables quote these files, and each file holds what its command's
    settings are."""
    parser = argparse.ArgumentParser()
    hexapod.configure(parser)
    args = parser.parse_args(["learn", "--out", "x", *argv])
    got = json.loads((RESULTS / name).read_text())
    doc = DOC.read_text()
    assert list(got["settings"]) == args.algorithm
    for s in got["settings"].values():
        assert (s["alpha"], s["gamma"], s["lambda"], s["epsilon"]) == (
            args.alpha, args.gamma, args.lam, args.epsilon)
        assert (s["iterations"], s["eval_iterations"], s["bit_true"]) == (
            args.iterations, args.eval_iterations, not args.float)
        assert [r["seed"] for r in s["runs"]] == list(range(args.seeds))
        for fig in _doc_figures(s["summary"]):
            assert fig in doc, (name, fig)
