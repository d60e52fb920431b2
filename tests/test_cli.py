"""The command line as a user meets it: --version, listing, and errors that name their
option (issue 18, the command-line items)."""

import argparse
import importlib
import re

import pytest

from gaitcore.cli import COMMANDS, main, package_version
from gaitcore.commands import train
from gaitcore.cosim.experiments.straight_walk.settings import PRESETS


def run(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:       # argparse's own --version and refusals
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_version(capsys):
    rc, out, _ = run(["--version"], capsys)
    assert rc == 0 and out.strip() == f"gaitcore {package_version()}"
    assert package_version() != "unknown"


def test_bench_without_a_name_lists_them_and_succeeds(capsys):
    rc, out, _ = run(["bench"], capsys)
    assert rc == 0 and "loop" in out and "cordic" in out


@pytest.mark.parametrize("make, words", [
    (lambda tmp: str(tmp / "missing.toml"), ["--robot", "missing.toml", "no such file"]),
    (lambda tmp: (tmp / "robot.csv").write_text("a,b\n") and str(tmp / "robot.csv"),
     ["--robot", "robot.csv", "is not a TOML robot config"]),
])
def test_train_robot_errors_name_the_option(tmp_path, capsys, make, words):
    rc, _, err = run(["train", "--episodes", "1", "--out", str(tmp_path / "run"),
                      "--robot", make(tmp_path), "--no-progress"], capsys)
    assert rc == 2 and all(w in err for w in words), err
    assert "Errno" not in err


def test_formats_update_doc_missing_file_names_the_option(tmp_path, capsys):
    rc, _, err = run(["formats", "--update-doc", str(tmp_path / "none.md")], capsys)
    assert rc == 2 and "--update-doc" in err and "Errno" not in err


def test_render_max_strides_names_the_option(tmp_path, capsys):
    rc, _, err = run(["render", "--max-strides", "-1", "--out", str(tmp_path / "r.mp4")],
                     capsys)
    assert rc == 2 and "--max-strides must be in [1, 1000], got -1" in err


def test_train_help_shows_every_option_with_help(capsys):
    rc, out, _ = run(["train", "--help"], capsys)
    assert rc == 0
    parser = argparse.ArgumentParser()
    train.configure(parser)
    options = [a.option_strings[0] for a in parser._actions if a.option_strings
               and a.dest != "help"]
    assert "--carry-back" in options and "--carry-back, --no-carry-back" in out
    for option in options:
        start = re.search(rf"^  {option}[ ,\n]", out, re.M).start()
        entry = out[start:].split("\n  -")[0]   # its help, to the next option
        assert "default" in entry or "required" in entry, (option, entry)
    assert "verilator" in out and "icarus" in out
    # The presets, and what each sets, are listed.
    for name, preset in PRESETS.items():
        listed = out[out.index(f"\n{name}"):]
        assert f"gamma {preset['gamma']:g}" in listed and f"algorithm {preset['algorithm']}" \
            in listed, name


def _parsers():
    """Every command's parser, and every plot target's: (name, parser)."""
    for name, (module, _, _) in COMMANDS.items():
        parser = argparse.ArgumentParser(prog=f"gaitcore {name}")
        importlib.import_module(module).configure(parser)
        yield name, parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                yield from ((f"{name} {n}", p) for n, p in action.choices.items())


def test_every_option_of_every_command_has_help_and_its_default():
    missing = []
    for name, parser in _parsers():
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)) \
                    or action.help == argparse.SUPPRESS:
                continue
            label = f"gaitcore {name} {(action.option_strings or [action.dest])[-1]}"
            if not action.help:
                missing.append(f"{label}: no help")
            elif action.default not in (None, False) and "default" not in action.help:
                missing.append(f"{label}: default {action.default!r} not in its help")
    assert not missing, missing
