"""``gaitcore ik``: results equal the float model; bad input is refused with exit status 2."""

import json

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.golden.ik import leg_ik
from gaitcore.golden.shared.geometry import JOINTS
from gaitcore.golden.shared.servo import angle_to_goal


def test_solution_matches_the_model(tmp_path, capsys):
    out = tmp_path / "ik.json"
    assert main(["ik", "0.02", "-0.01", "0.18", "--yaw", "0.1", "--side", "R", "--bittrue",
                 "--json", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(out.read_text())
    angles, unreachable = leg_ik([0.02, -0.01, 0.18], 0.1)
    assert printed["unreachable"] is bool(unreachable) is False
    assert np.allclose([printed["angles_rad"][j] for j in JOINTS], angles)
    assert [printed["goals"][j] for j in JOINTS] == list(angle_to_goal(angles, "R"))
    assert np.allclose(printed["fk_L_m"], [0.02, -0.01, 0.18])
    bt = printed["bittrue"]
    assert max(abs(bt["angles_deg"][j] - printed["angles_deg"][j]) for j in JOINTS) < 0.01
    assert max(abs(bt["goals"][j] - printed["goals"][j]) for j in JOINTS) <= 1


def test_out_of_reach_is_flagged(capsys):
    assert main(["ik", "0.0", "0.0", "0.3"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["unreachable"] is True
    assert np.allclose(printed["fk_L_m"], [0.0, 0.0, 0.22])


@pytest.mark.parametrize("argv, message", [
    (["nan", "0", "0.19"], "lx must be a finite number, got nan"),
    (["0", "inf", "0.19"], "ly must be a finite number, got inf"),
    (["0", "0", "0.19", "--yaw", "nan"], "--yaw must be a finite number, got nan"),
    (["0", "0", "0.19", "--thigh", "0"], "thigh must be a finite length > 0"),
    (["0", "0", "0.19", "--calf", "-0.1"], "calf must be a finite length > 0"),
    (["0", "0", "0.19", "--thigh", "0.12", "--bittrue"], "--bittrue models the default leg"),
])
def test_bad_input(argv, message, capsys):
    assert main(["ik", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gaitcore ik: error:") and message in err


def test_negative_numbers_in_any_notation_are_coordinates(capsys):
    """argparse alone reads ``-1e-3`` and ``-inf`` as options."""
    assert main(["ik", "0.01", "-1e-3", "0.19"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["L_m"] == [0.01, -0.001, 0.19]
    assert main(["ik", "0", "0", "-inf"]) == 2
    assert "lz must be a finite number, got -inf" in capsys.readouterr().err
