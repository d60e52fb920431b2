"""``gaitcore plot gait`` and the floor placement of walks behind it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.golden.gait import GaitParams, trajectory, world_frame


@pytest.mark.parametrize("phi", [0.0, 4.0, -7.0])
def test_world_frame_advance_and_heading(phi):
    p = GaitParams()
    n = 5
    w = world_frame(trajectory(p, [phi] * n))
    assert math.degrees(w["heading"][-1]) == pytest.approx(n * phi, abs=1e-9)
    # Feet side by side at the end, hip spacing apart, across the final heading.
    d = w["left"][-1, :2] - w["right"][-1, :2]
    h = w["heading"][-1]
    np.testing.assert_allclose(d, 2 * p.hip_y * np.array([-math.sin(h), math.cos(h)]),
                               atol=1e-12)
    assert len(w["footprints"]) == 2 + 2 * n + 2
    if phi == 0:
        # The body advances S^G per gait cycle plus the half steps of start and end.
        np.testing.assert_allclose(w["body"][-1], [n * p.stride + p.stride / 2, 0.0],
                                   atol=1e-12)


def test_plot_gait_writes_figures_and_data(tmp_path):
    out = tmp_path / "fig"
    assert main(["plot", "gait", "--phi", "0", "2", "-2", "--cycles", "3",
                 "--out", str(out)]) == 0
    for name in ("gait_fig14.png", "gait_timeseries.png", "gait_walks.json",
                 "gait_phi+0.csv", "gait_phi+2.csv", "gait_phi-2.csv"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "gait_fig14.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    walks = json.loads((out / "gait_walks.json").read_text())["walks"]
    assert [w["final_heading_deg"] for w in walks] == pytest.approx([0.0, 6.0, -6.0])
    rows = (out / "gait_phi+2.csv").read_text().splitlines()
    assert len(rows) == 1 + walks[1]["ticks"]


def test_plot_gait_bittrue_model(tmp_path):
    assert main(["plot", "gait", "--phi", "4", "--cycles", "1", "--model", "bittrue",
                 "--out", str(tmp_path)]) == 0
    w = json.loads((tmp_path / "gait_walks.json").read_text())["walks"][0]
    assert w["final_heading_deg"] == pytest.approx(4.0, abs=1e-3)


@pytest.mark.parametrize("argv, needle", [
    (["--phi", "20"], "--phi: phi must be in [-10, 10] deg"),
    (["--cycles", "-1"], "--cycles must be in [0, 200]"),
])
def test_plot_gait_bad_input(tmp_path, capsys, argv, needle):
    assert main(["plot", "gait", *argv, "--out", str(tmp_path)]) == 2
    assert needle in capsys.readouterr().err


def test_plot_gait_refuses_bad_toml(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("period = 0.45\nlift = 0.02\n")
    assert main(["plot", "gait", "--params", str(bad), "--out", str(tmp_path)]) == 2
    assert "unknown gait parameter(s) lift" in capsys.readouterr().err
    bad.write_text("period = 0.0\n")
    assert main(["plot", "gait", "--params", str(bad), "--out", str(tmp_path)]) == 2
    assert "period must be in (0, 2] s" in capsys.readouterr().err
