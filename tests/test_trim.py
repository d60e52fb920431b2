"""``gaitcore trim``: a robot's turning trim from three constant-phi walks (issue 19).

Against independent references: the committed constant-phi record of the strong-drift
family (scripts/strong_drift_constant_phi.py walked the same robot with the same phi,
seed and cycles, each walk on a model of its own), a least-squares line written out here,
and the perfect robot, which walks straight at phi = 0.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.straight_walk.trim import MAX_TRIM, measure_trim, trim_table
from gaitcore.golden.shared.actions import ACTION_PHI

ROOT = Path(__file__).resolve().parents[1]
CONSTANT_PHI = ROOT / "docs" / "results" / "strong_drift" / "constant_phi.json"


def test_s13s_walks_are_the_committed_ones_and_its_trim_the_line_through_them():
    rec = measure_trim("strong_drift/s13")
    committed = {b["phi"]: b for r in json.loads(CONSTANT_PHI.read_text())["robots"]
                 if r["robot"] == "s13" for b in r["by_phi"]}
    for w in rec["walks"]:
        assert not w["fell"] and not committed[w["phi"]]["fell"]
        assert w["turn_deg_per_cycle"] == pytest.approx(committed[w["phi"]]["turn_deg_per_cycle"],
                                                        abs=1e-3)
    # The least-squares line, written out: slope = cov(x, y) / var(x).
    x = np.array([-7.0, 0.0, 7.0])
    y = np.array([committed[p]["turn_deg_per_cycle"] for p in (-7, 0, 7)])
    slope = ((x - x.mean()) * (y - y.mean())).sum() / ((x - x.mean()) ** 2).sum()
    straight = x.mean() - y.mean() / slope
    assert rec["straight_phi_deg"] == pytest.approx(straight, abs=2e-3)
    assert rec["trim_deg"] == round(straight) == 5
    assert rec["actions_deg"] == [5 + p for p in ACTION_PHI] == [-2, 1, 3, 4, 5, 6, 7, 9, 12]


def test_the_perfect_robot_needs_no_trim():
    rec = measure_trim("perfect", cycles=8)
    assert rec["trim_deg"] == 0 and abs(rec["straight_phi_deg"]) < 0.5
    assert tuple(rec["actions_deg"]) == ACTION_PHI
    assert rec["slope_deg_per_cycle_per_deg"] > 0


def test_a_robot_that_falls_has_no_trim(tmp_path):
    robot = tmp_path / "knee.toml"
    robot.write_text((ROOT / "sim/humanoid/robots/default.toml").read_text().replace(
        "[backlash]", "[calibration.offsets]\nright_knee = 0.052\n\n[backlash]"))
    with pytest.raises(ValueError, match=r"stands in [01] of the walks at phi \[-7, 0, 7\]"):
        measure_trim(str(robot), cycles=6)


def test_the_command_writes_its_record_and_refuses_bad_input(tmp_path, capsys):
    out = tmp_path / "t"
    assert main(["trim", "--robot", "perfect", "--cycles", "4", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "gaitcore train --actions=-7,-4,-2,-1,0,1,2,4,7" in printed
    rec = json.loads((out / "trim.json").read_text())
    assert rec["robot"] == "perfect" and len(rec["walks"]) == 3
    assert (out / "trim.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["trim", "--cycles", "1", "--out", str(tmp_path / "bad")]) == 2
    assert "--cycles must be an integer in 2..200" in capsys.readouterr().err
    with pytest.raises(ValueError, match=f"trim must be an integer in -{MAX_TRIM}..{MAX_TRIM}"):
        trim_table(MAX_TRIM + 1)


def test_train_with_trim_learns_around_it_and_records_it(tmp_path, capsys):
    out = tmp_path / "run"
    short = ["--episodes", "1", "--max-seconds", "2", "--no-progress", "--out", str(out)]
    assert main(["train", "--robot", "strong_drift/s13", "--trim", *short]) == 0
    assert "--actions=-2,1,3,4,5,6,7,9,12" in capsys.readouterr().out
    assert json.loads((out / "settings.json").read_text())["actions_deg"] == \
        [-2, 1, 3, 4, 5, 6, 7, 9, 12]
    assert json.loads((out / "trim.json").read_text())["trim_deg"] == 5
    assert "actions = [-2, 1, 3," in (out / "run.toml").read_text()
    # Resumed with --trim the same table is measured; --trim with --actions is refused.
    assert main(["train", "--robot", "strong_drift/s13", "--trim", "--resume",
                 *short[:1], "2", *short[2:]]) == 0
    assert main(["train", "--trim", "--actions=-1,0,1", *short]) == 2
    assert "--trim sets the actions from the robot's trim: drop --actions" in \
        capsys.readouterr().err


def test_the_committed_default_trim_run_is_its_record():
    """docs/results/default_trim: the run learnt with the table of the trim it recorded,
    and that trim re-measures the same (default robot, +1)."""
    folder = ROOT / "docs" / "results" / "default_trim"
    rec = json.loads((folder / "trim.json").read_text())
    assert measure_trim("default") == rec and rec["trim_deg"] == 1
    settings = json.loads((folder / "settings.json").read_text())
    assert settings["actions_deg"] == rec["actions_deg"] == [1 + p for p in ACTION_PHI]
    final = next(s for s in json.loads((folder / "stages.json").read_text())
                 if s["stage"] == "final")
    assert final["count"] == 100
