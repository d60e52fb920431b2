"""``gaitcore hexapod film``: the navigation filmed on MuJoCo, its joint angles recorded."""

import csv
import json
import math

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.hexapod_nav.film import film_navigation
from gaitcore.golden.hexapod.navigation import NavigationParams
from gaitcore.cosim.experiments.hexapod_nav.navigate import NavSettings
from gaitcore.sim.hexapod.joints import JOINTS
from gaitcore.sim.hexapod.robot import build_hexapod_mjcf, with_floor


@pytest.fixture(scope="module")
def film(tmp_path_factory):
    out = tmp_path_factory.mktemp("film")
    assert main(["hexapod", "film", "--out", str(out), "--poses", "2", "--pretrain", "300",
                 "--fps", "10", "--max-iterations", "6", "--window", "1"]) == 0
    return out


def test_the_film_has_a_frame_every_tenth_of_a_simulated_second(film):
    summary = json.loads((film / "film.json").read_text())
    frames = imageio.mimread(film / "film.mp4", memtest=False)
    # One at the first tick, then one every 0.1 s of simulated time.
    assert len(frames) == summary["film"]["frames"] == math.floor(summary["simulated_s"] * 10
                                                                   + 1e-6) + 1
    assert frames[0].shape == (240, 320, 3)
    # Not a blank picture: the robot is in it, and it moves.
    assert frames[0].std() > 5
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 1


def test_joints_csv_has_every_tick_and_the_servos_follow_their_goals(film):
    summary = json.loads((film / "film.json").read_text())
    with open(film / "joints.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary["ticks"] == sum(
        p["iterations"] for p in summary["poses"]) * 25  # no fall: whole iterations
    assert all(p["falls"] == 0 for p in summary["poses"])
    goals = np.array([[float(r[f"goal_{j}"]) for j in JOINTS] for r in rows])
    q = np.array([[float(r[f"q_{j}"]) for j in JOINTS] for r in rows])
    # The joints move (a walk, not a stand) and track their goals within a few degrees.
    assert np.ptp(goals, axis=0).min() > math.radians(5)
    assert np.abs(q - goals).mean() < math.radians(2)
    # The CoG track goes forward from pose 2's start (y = 0.5 m, facing +45 degrees).
    x = np.array([float(r["cog_x_m"]) for r in rows])
    assert x[-1] - x[0] > 0.1
    for name in ("joint_angles.png", "cog.png"):
        assert (film / name).stat().st_size > 10_000


def test_the_camera_changes_no_physics():
    """The hexapod with and without the film's camera and checked floor: the same 0.5 s
    of physics, bit for bit, from the same disturbed start."""
    xml = with_floor(build_hexapod_mjcf())
    bare = with_floor(build_hexapod_mjcf(), visuals=False)
    assert "<camera" in xml and "<camera" not in bare and "floor_checks" not in bare
    runs = []
    for text in (xml, bare):
        m = mujoco.MjModel.from_xml_string(text)
        d = mujoco.MjData(m)
        d.qvel[:] = np.linspace(-0.5, 0.5, m.nv)
        for _ in range(250):
            mujoco.mj_step(m, d)
        runs.append(d.qpos.copy())
    assert mujoco.MjModel.from_xml_string(xml).camera("track").mode == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    assert np.array_equal(runs[0], runs[1])


def test_bad_settings_are_named(tmp_path):
    s = NavSettings(nav=NavigationParams(max_iterations=2))
    for kw, msg in (({"poses": []}, "poses must name"), ({"fps": 0}, "fps must be"),
                    ({"experiment": 6}, "experiment must be"),
                    ({"algorithm": "q"}, "algorithm must be")):
        with pytest.raises(ValueError, match=msg):
            film_navigation(tmp_path, pretrain=0, settings=s, **kw)
    assert not (tmp_path / "film.mp4").exists()
