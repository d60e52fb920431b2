"""The run's target band (``--target-band``): it reaches the field, the report and resumes."""

import json

import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.straight_walk.settings import LEGACY_TARGET_BAND_CM, field_of
from gaitcore.sim.platform.field import DEFAULT_FIELD, Region

TRAIN = ["--no-progress", "--max-seconds", "2", "--no-carry-back", "--seed", "5"]


def test_field_of_a_run():
    one = field_of({"target_band_cm": [51, 68]})
    assert one.target_y == pytest.approx((0.51, 0.68))
    # Past the line, 17 cm right of the start row's centre: target in the paper's
    # three-cell reading, danger in the one-cell one.
    x, y = DEFAULT_FIELD.target_line_x + 0.08, DEFAULT_FIELD.start[1] - 0.17
    assert field_of({}).region(x, y) == Region.TARGET
    assert one.region(x, y) == Region.DANGER
    assert one.region(x, DEFAULT_FIELD.start[1]) == Region.TARGET
    assert field_of({}).target_y == pytest.approx(tuple(v / 100 for v in
                                                        LEGACY_TARGET_BAND_CM))


@pytest.mark.parametrize("band", [["68", "51"], ["-1", "20"], ["60", "120"]])
def test_bad_band_refused(tmp_path, capsys, band):
    rc = main(["train", "--episodes", "1", "--out", str(tmp_path / "bad"), *TRAIN,
               "--target-band", *band])
    assert rc == 2
    assert "--target-band" in capsys.readouterr().err
    assert not (tmp_path / "bad" / "settings.json").exists()


def test_band_is_a_setting(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--episodes", "1", "--out", str(out), *TRAIN,
                 "--target-band", "40", "79"]) == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["target_band_cm"] == [40.0, 79.0]
    assert "40 <= y < 79 cm" in (out / "report.md").read_text()
    # Another band on resume is refused, not mixed; the run's own band goes on.
    assert main(["train", "--episodes", "2", "--out", str(out), *TRAIN, "--resume",
                 "--target-band", "51", "68"]) == 2
    assert "target_band is [40.0, 79.0] there, [51.0, 68.0] from --target-band" in \
        capsys.readouterr().err
    assert main(["train", "--episodes", "2", "--out", str(out), *TRAIN, "--resume"]) == 0
    assert json.loads((out / "settings.json").read_text()) == settings


def test_runs_from_before_the_option_resume(tmp_path):
    """A settings.json written before --target-band existed is the field's band, 34 85."""
    out = tmp_path / "old"
    assert main(["train", "--episodes", "1", "--out", str(out), *TRAIN,
                 "--target-band", *map(str, LEGACY_TARGET_BAND_CM)]) == 0
    settings = json.loads((out / "settings.json").read_text())
    del settings["target_band_cm"]
    (out / "settings.json").write_text(json.dumps(settings))
    assert main(["train", "--episodes", "2", "--out", str(out), *TRAIN, "--resume"]) == 0
    assert len(json.loads((out / "episodes.json").read_text())) == 2
    assert "34 <= y < 85 cm" in (out / "report.md").read_text()
