"""Issue 19's wider action sets: ``gaitcore train --actions`` (and the TOML key, the sweep,
``--resume``, ``gaitcore walk``), the check of an action table, and the models' config.

The core with another table (its phi ROM) in the loop against the bit-true model:
tests/test_loop.py (``test_wide_actions_*``).
"""

import json

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.straight_walk.config import read_config, resolve
from gaitcore.cosim.experiments.straight_walk.settings import (ACTION_SETTINGS, PRESETS,
                                                               actions_of, controller_config,
                                                               gait_for, read_qtable,
                                                               write_qtable)
from gaitcore.cosim.experiments.straight_walk.sweep import point_job
from gaitcore.golden.controller import ControllerConfig
from gaitcore.golden.learner import LearnerConfig
from gaitcore.golden.shared.actions import ACTION_PHI, check_actions
from gaitcore.hdl.controller import Controller
from gaitcore.sim.humanoid.walker import WALK_GAIT

WIDE = [-12, -7, -4, -2, -1, 0, 1, 2, 4, 7, 12]
SHORT = ["--backend", "fixed", "--robot", "default", "--seed", "5", "--max-seconds", "2",
         "--no-carry-back", "--no-progress"]


@pytest.mark.parametrize("actions, message", [
    ([0], "must hold 2..16 values"),
    (list(range(17)), "must hold 2..16 values"),
    ([-1, 0.5, 1], "must be whole degrees"),
    ([-31, 0, 1], r"must each be in \[-30, 30\]"),
    ([0, 1, 1], "must be strictly increasing"),
    ([2, 1], "must be strictly increasing"),
    ("abc", "must be a list of whole degrees"),
])
def test_a_bad_action_table_is_refused_by_name(actions, message):
    with pytest.raises(ValueError, match=f"--actions {message}"):
        check_actions(actions, "--actions")


def test_the_paper_table_is_the_default_everywhere():
    assert check_actions(ACTION_PHI) == ACTION_PHI == tuple(ACTION_SETTINGS["actions_deg"])
    assert all(p["actions_deg"] == list(ACTION_PHI) for p in PRESETS.values())
    old = {k: v for k, v in PRESETS["results"].items() if k != "actions_deg"}
    assert actions_of(old) == ACTION_PHI
    assert controller_config(old, 0.1) == controller_config(PRESETS["results"], 0.1)
    assert gait_for(ACTION_PHI) is WALK_GAIT


def test_a_wide_table_widens_the_gait_and_the_learner():
    cfg = controller_config(dict(PRESETS["results"], actions_deg=WIDE), 0.1)
    assert cfg.actions == tuple(WIDE) and cfg.learner_config.n_actions == 11
    assert cfg.gait.phi_max == 12.0 and WALK_GAIT.phi_max == 10.0
    assert cfg.gait == gait_for(WIDE)
    with pytest.raises(ValueError, match=r"actions \[-12, 12\] exceed the gait's phi_max"):
        ControllerConfig(gait=WALK_GAIT, learner_config=LearnerConfig(n_actions=11),
                         actions=tuple(WIDE))
    with pytest.raises(ValueError, match="n_actions must be 11"):
        ControllerConfig(gait=gait_for(WIDE), actions=tuple(WIDE))
    with pytest.raises(ValueError, match="learner_config.n_actions must be 11"):
        Controller(actions=WIDE)
    with pytest.raises(ValueError, match="actions must be strictly increasing"):
        Controller(actions=[1, 0])


def test_train_saves_the_actions_resumes_with_them_and_refuses_others(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--episodes", "1", "--out", str(out), "--actions=" +
                 ",".join(map(str, WIDE)), *SHORT]) == 0
    saved = json.loads((out / "settings.json").read_text())
    assert saved["actions_deg"] == WIDE
    q = read_qtable(out / "qtable.csv", 60, WIDE)
    assert q.shape == (60, 11)
    header = (out / "qtable.csv").read_text().splitlines()[0].split(",")
    assert header[1] == "phi-12" and header[11] == "phi+12" and header[12] == "code_phi-12"
    assert "Actions: phi = -12, -7" in (out / "report.md").read_text()
    assert "actions = [-12, -7," in (out / "run.toml").read_text()
    with pytest.raises(ValueError, match="is not a gaitcore Q-table"):
        read_qtable(out / "qtable.csv")        # the paper's nine actions: another header
    # Resumed without the flag it keeps them; a contradicting table is refused.
    assert main(["train", "--episodes", "2", "--out", str(out), "--resume", *SHORT]) == 0
    assert json.loads((out / "settings.json").read_text()) == saved
    assert main(["train", "--episodes", "3", "--out", str(out), "--resume", *SHORT,
                 "--actions=-7,0,7"]) == 2
    assert "actions is [-12, -7, -4, -2, -1, 0, 1, 2, 4, 7, 12] there" in capsys.readouterr().err


def test_bad_actions_on_the_command_line_and_in_toml(tmp_path, capsys):
    assert main(["train", "--episodes", "1", "--out", str(tmp_path / "r"),
                 "--actions=3,2", *SHORT]) == 2
    assert "--actions must be strictly increasing, got [3, 2]" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
    toml = tmp_path / "c.toml"
    toml.write_text("actions = [-40, 0, 40]\n")
    with pytest.raises(ValueError, match=rf"--config {toml}: actions must each be in"):
        resolve({"out": str(tmp_path / "r2"), "episodes": 1}, read_config(toml), toml)


def test_the_sweep_passes_the_actions_through_and_names_a_bad_one(tmp_path):
    def where(table, key):
        return f"spec: {table}.{key}"
    job = point_job({"episodes": 5}, {"actions": WIDE, "robot": "default"}, 7, tmp_path, where)
    assert job["settings"]["actions_deg"] == WIDE
    with pytest.raises(ValueError, match=r"spec: grid.actions = \[0, 0\]: must be strictly"):
        point_job({"episodes": 5}, {"actions": [0, 0]}, 7, tmp_path, where)


def test_walk_takes_the_tables_own_actions(tmp_path, capsys):
    """A table of eleven actions, each row's greedy action its own mark, walked with the
    actions read from its run folder: every decision is that mark; the paper's nine given
    instead are refused by the header."""
    run = tmp_path / "run"
    run.mkdir()
    q = np.zeros((60, 11), dtype=np.int64)
    q[np.arange(60), np.arange(60) % 11] = 1 << 16
    write_qtable(run, q, WIDE)
    (run / "settings.json").write_text(json.dumps({"actions_deg": WIDE}))
    out = tmp_path / "walk"
    assert main(["walk", "--backend", "fixed", "--qtable", str(run / "qtable.csv"),
                 "--out", str(out), "--max-seconds", "3"]) == 0
    summary = json.loads((out / "walk.json").read_text())
    assert summary["actions_deg"] == WIDE
    decisions = summary["actions"][0]
    assert len(decisions) >= 2 and all(a == s % 11 for _, s, a, _ in decisions)
    assert main(["walk", "--backend", "fixed", "--qtable", str(run / "qtable.csv"),
                 "--out", str(tmp_path / "w2"), "--actions=-7,-4,-2,-1,0,1,2,4,7"]) == 2
    assert "is not a gaitcore Q-table" in capsys.readouterr().err
