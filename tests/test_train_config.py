"""``gaitcore train``'s settings: presets, ``--config`` files, flags, ``run.toml`` (issue 18).

The references are the settings the documented runs recorded (``docs/results/*/
settings.json``, the shipped policy's ``default.json``), not the presets' own table: the
default of ``gaitcore train`` must be the protocol that docs/results.md reports.
"""

import argparse
import json
import re
import shlex
import tomllib
from pathlib import Path

import pytest

from gaitcore.cli import main
from gaitcore.commands import train as train_command
from gaitcore.cosim.experiments.straight_walk.config import resolve
from gaitcore.cosim.experiments.straight_walk.demo import shipped_qtable
from gaitcore.cosim.experiments.straight_walk.settings import LEGACY_SETTINGS

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
#: A short run: episodes end by timeout after 2 s of simulated time.
FAST = ["--max-seconds", "2", "--no-progress"]


def recorded(folder: Path) -> dict:
    """The settings a documented run folder recorded (keys they predate: their meaning);
    for the heading trial, which kept its summary JSON only, that JSON's settings with the
    state it ran (the true heading: no noise)."""
    if folder.suffix == ".json":
        d = json.loads(folder.read_text())
        return {**LEGACY_SETTINGS, **d["settings"], "state": "cell-heading",
                "heading_edges_deg": list(d["edges_deg"]), "heading_noise_deg": 0.0}
    return {**LEGACY_SETTINGS, **json.loads((folder / "settings.json").read_text())}


def settings_of_command(argv: list[str]) -> dict:
    """The settings ``gaitcore train ARGV`` runs with (parsed as the command line does)."""
    parser = argparse.ArgumentParser()
    train_command.configure(parser)
    args = parser.parse_args(argv)
    return resolve(train_command.flags_of(args))[0]


def test_the_default_is_the_documented_protocol(tmp_path):
    settings, episodes, _ = resolve({"episodes": 300, "out": str(tmp_path / "x")})
    assert settings == recorded(RESULTS / "default")
    shipped = json.loads(shipped_qtable().with_suffix(".json").read_text())
    assert settings == {**LEGACY_SETTINGS, **shipped["settings"]}
    # The command the shipped policy records still runs those settings.
    argv = shlex.split(shipped["command"])
    assert argv[:2] == ["gaitcore", "train"]
    assert settings_of_command(argv[2:]) == settings


def test_the_default_run_records_the_protocol(tmp_path):
    out = tmp_path / "x"
    assert main(["train", "--episodes", "1", "--out", str(out), *FAST]) == 0
    want = {**recorded(RESULTS / "default"), "max_seconds": 2.0}
    assert json.loads((out / "settings.json").read_text()) == want


@pytest.mark.parametrize("folder, preset", [
    ("default", "results"), ("default_seed2", "results"), ("seed1", "results"),
    ("seed2", "results"), ("seed8", "results"),
    ("first_protocol/default", "first-protocol"), ("first_protocol/seed1", "first-protocol"),
    ("first_protocol/seed2", "first-protocol"), ("first_protocol/seed8", "first-protocol"),
])
def test_each_documented_run_is_its_preset(tmp_path, folder, preset):
    """Every documented run folder is its preset with its own robot and seed; the first
    protocol's folders are the old defaults of gaitcore train (with --no-carry-back)."""
    want = recorded(RESULTS / folder)
    got = settings_of_command(["--preset", preset, "--robot", want["robot"], "--seed",
                               str(want["seed"]), "--episodes", "300", "--out",
                               str(tmp_path / "x")])
    assert got == want


#: docs/results.md's --out of each train command -> the folder of what it measured.
DOCUMENTED = {"runs/default": "default", "runs/seed1": "seed1",
              "runs/q3": "first_protocol/default", "runs/q3_seed1": "first_protocol/seed1",
              "runs/v300": "default", "runs/f300": "default",
              "runs/heading/s13": "strong_drift/heading_trial/s13_cell_heading.json",
              "runs/trim/s13": "strong_drift/trim/s13",
              "runs/rh/s28": "strong_drift/row_heading/s28",
              "runs/rht/s11": "strong_drift/row_heading_trim/s11"}


def test_the_commands_of_docs_results_run_what_they_report():
    text = (ROOT / "docs" / "results.md").read_text()
    commands = [shlex.split(c.replace("\\\n", " ")) for c in
                re.findall(r"^\.venv/bin/gaitcore train (.*?)(?<!\\)$", text, re.S | re.M)]
    assert len(commands) == len(DOCUMENTED)
    for argv in commands:
        out = argv[argv.index("--out") + 1]
        want = recorded(RESULTS / DOCUMENTED[out])
        if "--backend" in argv:
            want["backend"] = argv[argv.index("--backend") + 1]
        assert settings_of_command(argv) == want, out


def test_presets_differ_and_flags_override_them(tmp_path):
    base = ["--episodes", "1", "--out", str(tmp_path / "x")]
    first = settings_of_command(["--preset", "first-protocol", *base])
    assert first == recorded(RESULTS / "first_protocol" / "default")
    assert first != settings_of_command(base)
    got = settings_of_command(["--preset", "first-protocol", "--gamma", "0.5", "--carry-back",
                               *base])
    assert got == {**first, "gamma": 0.5, "carry_back": True}


def rows_of(out: Path) -> list[dict]:
    """A run's episodes, but for their wall time."""
    rows = json.loads((out / "episodes.json").read_text())
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def config_run(tmp_path_factory):
    """One short run from a config file, one of whose values a flag overrides."""
    tmp = tmp_path_factory.mktemp("config")
    config = write(tmp / "exp.toml", 'episodes = 1\nalgorithm = "sarsa"\nalpha = 0.25\n'
                                     'gamma = 0.8\ntarget_band = [40, 79.5]\nseed = 3\n'
                                     f'out = "{(tmp / "run").as_posix()}"\n')
    assert main(["train", "--config", str(config), "--gamma", "0.7", *FAST]) == 0
    return tmp / "run"


def test_config_values_are_used_and_flags_override_them(config_run):
    s = json.loads((config_run / "settings.json").read_text())
    assert (s["algorithm"], s["alpha"], s["gamma"], s["target_band_cm"], s["seed"]) == \
        ("sarsa", 0.25, 0.7, [40.0, 79.5], 3)
    # What the config does not set is the default preset's.
    default = recorded(RESULTS / "default")
    assert (s["lam"], s["epsilon"], s["carry_back"]) == \
        (default["lam"], default["epsilon"], default["carry_back"])
    assert len(json.loads((config_run / "episodes.json").read_text())) == 1


def test_run_toml_repeats_the_run(config_run, tmp_path):
    run_toml = config_run / "run.toml"
    saved = tomllib.loads(run_toml.read_text())
    assert saved["episodes"] == 1 and saved["gamma"] == 0.7
    again = tmp_path / "again"
    assert main(["train", "--config", str(run_toml), "--out", str(again), "--no-progress"]) == 0
    assert (json.loads((again / "settings.json").read_text())
            == json.loads((config_run / "settings.json").read_text()))
    assert rows_of(again) == rows_of(config_run)
    assert (again / "run.toml").read_text() == run_toml.read_text()


def test_resume_with_a_contradicting_config_is_refused(config_run, tmp_path, capsys):
    before = (config_run / "settings.json").read_text()
    bad = write(tmp_path / "other.toml", "gamma = 0.9\n")
    assert main(["train", "--out", str(config_run), "--resume", "--episodes", "2",
                 "--config", str(bad), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "other settings" in err and f"--config {bad}: gamma" in err and "0.7" in err, err
    assert main(["train", "--out", str(config_run), "--resume", "--episodes", "2",
                 "--preset", "first-protocol", "--no-progress"]) == 2
    assert "--preset first-protocol" in capsys.readouterr().err
    assert (config_run / "settings.json").read_text() == before
    assert len(json.loads((config_run / "episodes.json").read_text())) == 1


def test_resume_keeps_the_runs_own_settings(tmp_path):
    """A resume needs no option but --out: the settings are the run folder's (here not the
    default preset's) and the episodes its run.toml's, unless --episodes says more."""
    out = tmp_path / "run"
    assert main(["train", "--preset", "first-protocol", "--episodes", "1", "--out", str(out),
                 *FAST]) == 0
    settings = (out / "settings.json").read_text()
    assert main(["train", "--out", str(out), "--resume", "--episodes", "2",
                 "--no-progress"]) == 0
    assert (out / "settings.json").read_text() == settings
    assert tomllib.loads((out / "run.toml").read_text())["episodes"] == 2
    # Resuming with the run's own run.toml and nothing else is a no-op, not a refusal.
    assert main(["train", "--config", str(out / "run.toml"), "--out", str(out), "--resume",
                 "--no-progress"]) == 0
    assert len(json.loads((out / "episodes.json").read_text())) == 2


@pytest.mark.parametrize("text, words", [
    ("gama = 0.9\n", ["unknown key 'gama'", "gamma", "target_band"]),
    ("target-band = [51, 68]\n", ["'target-band'", "'target_band'"]),
    ('gamma = "0.9"\n', ["gamma must be a number", "'0.9'"]),
    ("episodes = 2.5\n", ["episodes must be an integer"]),
    ("carry_back = 1\n", ["carry_back must be true or false"]),
    ("target_band = [51]\n", ["target_band must be a list of two numbers"]),
    ('algorithm = "dqn"\n', ["algorithm must be one of", "watkins", "'dqn'"]),
    ('preset = "paper"\n', ["preset must be one of", "results", "first-protocol"]),
    ("gamma = 1.5\n", ["gamma must be in [0, 1], got 1.5"]),
    ("target_band = [68, 51]\n", ["target_band must be LO HI"]),
    ("start = [25.5, 200]\n", ["start must be X Y"]),
    ("episodes = 0\n", ["episodes must be in [1, 100000], got 0"]),
    ('robot = "no_such_robot"\n', ["robot: ", "no_such_robot"]),
    ("gamma = \n", ["is not TOML"]),
])
def test_bad_config_names_the_key(tmp_path, capsys, text, words):
    config = write(tmp_path / "bad.toml", text)
    out = tmp_path / "run"
    rc = main(["train", "--config", str(config), "--out", str(out),
               *(["--episodes", "1"] if "episodes" not in text else []), *FAST])
    err = capsys.readouterr().err
    assert rc == 2 and f"--config {config}" in err, err
    assert all(w in err for w in words), err
    assert not (out / "settings.json").exists()


def test_missing_config_file_names_the_option(tmp_path, capsys):
    assert main(["train", "--config", str(tmp_path / "none.toml"), "--episodes", "1",
                 "--out", str(tmp_path / "run")]) == 2
    assert "--config: no file" in capsys.readouterr().err


@pytest.mark.parametrize("argv, words", [
    (["--out", "x"], ["--episodes is required"]),
    (["--episodes", "1"], ["--out is required"]),
    (["--episodes", "1", "--out", "x", "--start", "25.5", "200"], ["--start must be X Y"]),
])
def test_missing_or_bad_flags_name_the_option(tmp_path, capsys, argv, words, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["train", *argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert not (tmp_path / "x").exists()
