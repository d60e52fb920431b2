"""The command line as a user meets it: --version, listing, and errors that name their
option (issue 18, the command-line items)."""

import pytest

from gaitcore.cli import main, package_version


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
    for option in ("--alpha", "--gamma", "--lam", "--epsilon-final", "--algorithm",
                   "--tracking", "--target-line", "--start", "--backend"):
        entry = out[out.index(f"  {option} "):].split("\n  -")[0]   # its help, to the next
        assert "default" in entry, (option, entry)
    assert "verilator" in out and "icarus" in out
