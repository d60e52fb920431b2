"""``gaitcore render``: an episode filmed offscreen to MP4, a JSON summary and a still."""

import json

import imageio.v2 as imageio
import numpy as np
import pytest

from gaitcore.cli import main


def test_render_writes_a_video_its_summary_and_a_still(tmp_path, capsys):
    out = tmp_path / "films" / "ep.mp4"
    still = tmp_path / "still.png"
    rc = main(["render", "--out", str(out), "--still", str(still), "--still-time", "0.5",
               "--size", "160x128", "--fps", "10", "--max-strides", "2", "--no-return"])
    assert rc == 0
    assert "wrote" in capsys.readouterr().out
    frames = imageio.mimread(out, memtest=False)
    summary = json.loads(out.with_suffix(".json").read_text())
    assert len(frames) == summary["frames"] > 10
    assert frames[0].shape == (128, 160, 3)
    # Two strides of the default gait (start mode + 2 cycles, 0.3 s settle before the walk).
    assert summary["episode"]["strides"] == 2
    assert summary["episode"]["end_reason"] == "truncated"
    assert summary["platform_events"][0]["to"] == "operation"
    picture = imageio.imread(still)
    assert picture.shape == (128, 160, 3)
    # The frames change as the robot walks and the gantry follows.
    assert np.mean(np.abs(frames[-1].astype(int) - frames[1].astype(int))) > 0.1
    assert not list(out.parent.glob(".*.tmp*")) and not list(out.parent.glob(".ep.mp4.*"))


@pytest.mark.parametrize("argv, words", [
    (["--out", "x.avi"], "mp4"),
    (["--out", "x.mp4", "--size", "100x100"], "--size"),
    (["--out", "x.mp4", "--fps", "0"], "--fps"),
    (["--out", "x.mp4", "--robot", "no_such_robot"], "no_such_robot"),
])
def test_bad_render_arguments_exit_2_with_a_message(argv, words, tmp_path, capsys,
                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["render", *argv]) == 2
    assert words in capsys.readouterr().err


def test_platform_page_pictures_exist():
    import re
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    page = (docs / "platform.md").read_text(encoding="utf-8")
    pictures = re.findall(r"\]\((img/[^)]+\.png)\)", page)
    assert "img/platform_frame.png" in pictures
    for rel in pictures:
        assert (docs / rel).is_file(), rel
