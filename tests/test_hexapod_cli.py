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
