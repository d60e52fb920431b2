"""Issue 19's extended state: the platform camera's heading in the straight walk's state.

The sensor (seeded, its noise as stated, bins and their edges), the settings (``--state``,
``--heading-edges``, ``--heading-noise``: flags, TOML keys, saved and kept on ``--resume``,
passed through the sweep), bad edges refused by name, and the two states against the
committed s13 runs: ``--state cell`` is the paper state's run, ``--state cell-heading
--heading-noise 0`` the trial's (docs/results.md), both bit for bit.  The cores at 180
states: tests/test_loop.py (closed loop on every backend) and tests/test_controller_words.py
(the obs field's edge words).
"""

import json
from pathlib import Path

import numpy as np
import pytest
from episodes import assert_same_episodes, episode_rows

from gaitcore.cli import main
from gaitcore.cosim.experiments.straight_walk.config import read_config, resolve
from gaitcore.cosim.experiments.straight_walk.report import bin_labels, plot_qtable
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.experiments.straight_walk.settings import (PRESETS, check_settings,
                                                               controller_config,
                                                               heading_camera, n_states_of,
                                                               read_qtable, robot_instance,
                                                               rows_only, write_qtable)
from gaitcore.cosim.experiments.straight_walk.sweep import check, point_job
from gaitcore.golden.learner import LearnerConfig
from gaitcore.sim.humanoid.walker import WALK_GAIT
from gaitcore.sim.platform.heading import HeadingCamera

ROOT = Path(__file__).resolve().parents[1]
TRIAL = ROOT / "docs" / "results" / "strong_drift" / "heading_trial"
HEADING = dict(PRESETS["results"], state="cell-heading")
SHORT = ["--backend", "fixed", "--robot", "default", "--seed", "5", "--max-seconds", "2",
         "--no-carry-back", "--no-progress"]


def test_readings_are_seeded_noisy_as_stated_and_wrapped():
    cam = HeadingCamera(noise_deg=2.0)
    a = [cam.read(0.1, np.random.default_rng([4, 1])) for _ in range(3)]
    assert a == [cam.read(0.1, np.random.default_rng([4, 1])) for _ in range(3)]
    rng = np.random.default_rng(0)
    err = np.array([cam.read(0.3, rng) for _ in range(20000)]) - np.degrees(0.3)
    assert abs(err.mean()) < 0.05 and abs(err.std() - 2.0) < 0.05
    assert HeadingCamera(noise_deg=0).read(np.pi, rng) == -180.0      # [-180, 180)
    assert cam.n_bins == 3


def test_bins_a_heading_on_an_edge_belongs_to_the_bin_above():
    cam = HeadingCamera(edges_deg=(-8, 8))
    assert [cam.bin_of(d) for d in (-170, -8.001, -8, 0, 7.999, 8, 179)] == [0, 0, 1, 1, 1, 2, 2]
    assert bin_labels((-8, 8)) == ["heading < -8", "-8 <= heading < 8", "heading >= 8"]


def test_the_settings_make_the_table_and_the_sensor():
    assert heading_camera(PRESETS["results"]) is None and n_states_of(PRESETS["results"]) == 60
    # Settings that predate the option are the paper's.
    old = {k: v for k, v in PRESETS["results"].items() if not k.startswith(("state", "heading"))}
    assert controller_config(old, 0.1) == controller_config(PRESETS["results"], 0.1)
    assert controller_config(old, 0.1).learner_config == LearnerConfig()
    assert n_states_of(dict(HEADING, heading_edges_deg=[-20, -5, 5, 20])) == 300
    assert controller_config(HEADING, 0.1).learner_config.n_states == 180
    assert heading_camera(HEADING) == HeadingCamera((-8, 8), 2.0)


@pytest.mark.parametrize("edges", [[8, -8], [-8, -8], [-180, 0], [0, 180.5], []])
def test_bad_edges_are_refused_naming_the_option(edges):
    with pytest.raises(ValueError, match=r"--heading-edges must be one or more heading bin "
                                         r"edges in degrees, strictly increasing, each in "
                                         r"\(-180, 180\)"):
        check_settings(dict(HEADING, heading_edges_deg=edges))


@pytest.mark.parametrize("flags", [["--heading-edges", "8", "-8"], ["--heading-edges=-8,200"],
                                   ["--heading-edges="]])
def test_bad_edges_on_the_command_line(tmp_path, capsys, flags):
    assert main(["train", "--episodes", "1", "--out", str(tmp_path / "r"), *SHORT,
                 "--state", "cell-heading", *flags]) == 2
    assert "--heading-edges must be" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:     # argparse's own error
        main(["train", "--episodes", "1", "--out", str(tmp_path / "r"), *SHORT,
              "--heading-edges", "x"])
    assert exc.value.code == 2
    assert "--heading-edges: numbers in degrees, got 'x'" in capsys.readouterr().err


def test_other_bad_state_settings_name_their_option(tmp_path):
    with pytest.raises(ValueError, match=r"--heading-noise must be in \[0, 30\], got 31"):
        check_settings(dict(HEADING, heading_noise_deg=31))
    with pytest.raises(ValueError, match="--heading-edges: 68 edges make 4140 states"):
        check_settings(dict(HEADING, heading_edges_deg=list(range(-68, 68, 2))))
    toml = tmp_path / "c.toml"
    toml.write_text('state = "heading"\n')
    with pytest.raises(ValueError, match="state must be one of cell, cell-heading"):
        read_config(toml)
    toml.write_text("heading_edges = [1, 0]\n")
    with pytest.raises(ValueError, match=f"--config {toml}: heading_edges must be one or more"):
        resolve({"out": str(tmp_path / "r"), "episodes": 1}, read_config(toml), toml)


def test_the_toml_key_and_resume_keep_the_state(tmp_path, capsys):
    toml = tmp_path / "c.toml"
    toml.write_text('state = "cell-heading"\nheading_edges = [-5, 0, 5]\nheading_noise = 1.5\n')
    out = tmp_path / "run"
    assert main(["train", "--episodes", "1", "--out", str(out), "--config", str(toml),
                 *SHORT]) == 0
    saved = json.loads((out / "settings.json").read_text())
    assert (saved["state"], saved["heading_edges_deg"], saved["heading_noise_deg"]) == (
        "cell-heading", [-5.0, 0.0, 5.0], 1.5)
    assert read_qtable(out / "qtable.csv", 240).shape == (240, 9)
    assert "State: cell + 60 * heading bin, 240 states" in (out / "report.md").read_text()
    # Resumed without the flags, the run keeps its state; a contradicting one is refused.
    assert main(["train", "--episodes", "2", "--out", str(out), "--resume", *SHORT]) == 0
    assert json.loads((out / "settings.json").read_text()) == saved
    assert len(json.loads((out / "episodes.json").read_text())) == 2
    assert main(["train", "--episodes", "3", "--out", str(out), "--resume", *SHORT,
                 "--state", "cell"]) == 2
    assert 'state is "cell-heading" there' in capsys.readouterr().err


def test_the_sweep_passes_the_state_through(tmp_path):
    def where(table, key):
        return f"spec: {table}.{key}"
    fixed = {"episodes": 5, "state": "cell-heading", "heading_noise": 0.0}
    grid = {"heading_edges": [[-8, 8], [-4, 4]]}
    check(fixed, grid, where)
    job = point_job(fixed, {"heading_edges": [-4, 4], "robot": "default"}, 7, tmp_path, where)
    s = job["settings"]
    assert (s["state"], s["heading_edges_deg"], s["heading_noise_deg"]) == (
        "cell-heading", [-4.0, 4.0], 0.0)
    with pytest.raises(ValueError, match=r"spec: grid.heading_edges = \[4, -4\]: "
                                         r"must be one or more"):
        point_job(fixed, {"heading_edges": [4, -4]}, 7, tmp_path, where)


def test_the_heat_map_refuses_a_table_that_is_not_whole_bins(tmp_path):
    with pytest.raises(ValueError, match="a Q-table of 100 states is not 3 heading bins"):
        plot_qtable(np.zeros((100, 9), dtype=np.int64), tmp_path / "q.png", edges=(-8, 8))


@pytest.mark.parametrize("state,committed", [
    (["--state", "cell"], "s13_paper_state_episodes.csv"),
    (["--state", "cell-heading", "--heading-noise", "0"], "s13_cell_heading_episodes.csv")])
def test_both_states_rerun_the_committed_s13_episodes(tmp_path, state, committed):
    """``--state cell`` is paper 000's state, unchanged by the feature: the first two
    episodes of the committed paper-state run on s13, bit for bit.  The heading state with
    the true heading (noise 0) is the trial's (made by patching, before the feature).
    Both were recorded before the model's ``qpos0`` was stood on the floor, which moves
    MuJoCo's walks at round-off (``tests/episodes.py``)."""
    out = tmp_path / "s13"
    assert main(["train", "--episodes", "2", "--robot", "strong_drift/s13", "--out", str(out),
                 "--no-progress", *state]) == 0
    assert_same_episodes(episode_rows(out / "episodes.csv"),
                         episode_rows(TRIAL / committed)[:2])


def test_walk_takes_the_tables_own_state_and_refuses_a_mismatch(tmp_path, capsys):
    """``gaitcore walk`` on a heading table: the state settings come from the run folder's
    settings.json, the controller indexes the 240 rows by cell + 60 * bin (each row's one
    nonzero entry makes the greedy action the row's own mark), and a table whose rows do
    not match the state given is refused, naming the state."""
    run = tmp_path / "run"
    run.mkdir()
    q = np.zeros((240, 9), dtype=np.int64)
    q[np.arange(240), np.arange(240) % 9] = 1 << 16
    write_qtable(run, q)
    (run / "settings.json").write_text(json.dumps(
        {"state": "cell-heading", "heading_edges_deg": [-5, 0, 5], "heading_noise_deg": 1.0}))
    out = tmp_path / "walk"
    assert main(["walk", "--backend", "fixed", "--qtable", str(run / "qtable.csv"),
                 "--out", str(out), "--max-seconds", "3"]) == 0
    summary = json.loads((out / "walk.json").read_text())
    assert (summary["state"], summary["heading_edges_deg"], summary["heading_noise_deg"]) == (
        "cell-heading", [-5.0, 0.0, 5.0], 1.0)
    decisions = summary["actions"][0]
    assert len(decisions) >= 2 and any(s >= 60 for _, s, _, _ in decisions)
    assert all(a == s % 9 for _, s, a, _ in decisions)
    # Against the state given on the command line, both ways.
    assert main(["walk", "--backend", "fixed", "--qtable", str(run / "qtable.csv"),
                 "--out", str(tmp_path / "w2"), "--state", "cell"]) == 2
    assert "must hold 60 rows" in capsys.readouterr().err
    assert main(["walk", "--backend", "fixed", "--qtable", str(run / "qtable.csv"),
                 "--out", str(tmp_path / "w3"), "--heading-edges", "-8", "8"]) == 2
    err = capsys.readouterr().err
    assert "must hold 180 rows" in err and "--state cell-heading with 3 heading bins" in err
    assert main(["walk", "--backend", "fixed", "--qtable", str(run / "qtable.csv"),
                 "--out", str(tmp_path / "w4"), "--heading-noise", "99"]) == 2
    assert "--heading-noise must be in [0, 30]" in capsys.readouterr().err


def test_row_heading_is_the_cells_row_and_the_heading_bin(tmp_path):
    """``--state row-heading``: the state is the cell's row (0..4) plus 5 times the heading's
    bin, 15 states with the default edges; the plant composes it from the same cell and the
    same camera reading as ``cell-heading`` (noise 0: the torso's true yaw), a run trains
    and reports a 15-row table, and a row state without a camera is refused."""
    rows = dict(PRESETS["results"], state="row-heading")
    assert n_states_of(rows) == 15 and n_states_of(dict(rows, heading_edges_deg=[0])) == 10
    assert controller_config(rows, 0.1).learner_config.n_states == 15
    assert rows_only(rows) and not rows_only(HEADING) and not rows_only(PRESETS["results"])
    for edges in ((-8, 8), (0,)):
        cam = HeadingCamera(edges_deg=edges, noise_deg=0.0)
        plants = [Plant(robot_instance("default"), WALK_GAIT, heading=cam, rows_only=r)
                  for r in (True, False)]
        try:
            for seed in (4, 5, 6):
                a, b = (p.start_episode(seed, carry_back=False) for p in plants)
                cell, k = b.state % 60, b.state // 60
                assert k == cam.bin_of(np.degrees(plants[1].walker.torso_yaw()))
                assert a.state == cell // 12 + 5 * k and cell // 12 == 2    # the start row
        finally:
            for p in plants:
                p.close()
    with pytest.raises(ValueError, match="rows_only needs a heading camera"):
        Plant(robot_instance("default"), WALK_GAIT, rows_only=True)
    out = tmp_path / "run"
    assert main(["train", "--episodes", "1", "--out", str(out), "--state", "row-heading",
                 *SHORT]) == 0
    assert read_qtable(out / "qtable.csv", 15).shape == (15, 9)
    assert "State: row dy + 5 * heading bin, 15 states" in (out / "report.md").read_text()
