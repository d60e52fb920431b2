"""Paper 003's navigation level (golden/hexapod/navigation*.py) and its experiment
(cosim/experiments/hexapod_nav): eq. 9-11 against independent geometry, the bit-true law
against the float one, success detection, bad inputs, the command's run folder."""

import json
import math

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.hexapod_nav.agreement import path_distance, plant_agreement
from gaitcore.cosim.experiments.hexapod_nav.navigate import (NavSettings, Navigator,
                                                            best_experiment, navigate_pose,
                                                            permutation_p, summarise)
from gaitcore.cosim.experiments.hexapod_nav.paper import EXPERIMENTS, PAPER
from gaitcore.golden.fixedpoint import registered_formats
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT
from gaitcore.golden.hexapod.navigation import (DEFAULT_NAVIGATION, START_POSES,
                                                NavigationParams, check_pose, in_band,
                                                kinematic_pose_update, nav_command,
                                                nav_errors, rotation)
from gaitcore.golden.hexapod.navigation_bittrue import (ANGLE, NAV_STEP, NAV_TURN, NAV_Y,
                                                        STROKE_BOUND_M, NavConstants,
                                                        foot_strokes_bittrue,
                                                        nav_command_bittrue)
from gaitcore.golden.hexapod.steering import check_reachable, foot_strokes, max_foot_radius
from gaitcore.sim.hexapod.legs import tripod_policy
from gaitcore.sim.hexapod.steered import KinematicLegPlant

LAM = DEFAULT_GAIT.stroke


def test_errors_are_the_signed_distance_and_angle_to_the_path():
    """E_y and E_theta against plane geometry: the path is the line through the origin
    along +x; E_y is minus the point's signed distance from it (left positive), E_theta
    the angle from the heading vector to the path's direction (atan2 of cross and dot)."""
    rng = np.random.default_rng(1)
    d = np.array([1.0, 0.0])
    for _ in range(500):
        p = rng.uniform(-3, 3, 2)
        th = rng.uniform(-20, 20)
        h = np.array([math.cos(th), math.sin(th)])
        signed = d[0] * p[1] - d[1] * p[0]
        ang = math.atan2(h[0] * d[1] - h[1] * d[0], h @ d)
        ey, eth = nav_errors(p[1], th)
        assert ey == pytest.approx(-signed, abs=1e-12)
        assert math.cos(eth - ang) == pytest.approx(1.0, abs=1e-12)
        assert -math.pi <= eth < math.pi
    assert nav_errors(0.0, math.pi)[1] == pytest.approx(-math.pi)


def test_eq_11_is_a_rotation_about_z():
    rng = np.random.default_rng(2)
    for a, b in rng.uniform(-4, 4, (50, 2)):
        r = rotation(a)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0)
        np.testing.assert_allclose(r @ [1, 0, 0], [math.cos(a), math.sin(a), 0], atol=1e-14)
        np.testing.assert_allclose(rotation(a) @ rotation(b), rotation(a + b), atol=1e-12)
        np.testing.assert_allclose(r @ [0, 0, 1], [0, 0, 1])
    # A body-frame step forward facing +y moves the CoG along +y.
    x, y, th = kinematic_pose_update(1.0, 2.0, math.pi / 2, 0.1, 0.0, 0.0)
    assert (x, y, th) == pytest.approx((1.0, 2.1, math.pi / 2))


def test_the_command_turns_towards_the_heading_and_steps_towards_the_path():
    rng = np.random.default_rng(3)
    p = DEFAULT_NAVIGATION
    for _ in range(300):
        y, th = rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi)
        cmd = nav_command(y, th, DEFAULT_GAIT)
        ey, eth = nav_errors(y, th)
        assert cmd.turn * eth >= 0 and abs(cmd.turn) <= p.turn_max
        length = math.hypot(cmd.forward, cmd.lateral)
        assert length + abs(cmd.turn) * max_foot_radius() == pytest.approx(LAM)
        world = rotation(th)[:2, :2] @ [cmd.forward, cmd.lateral]
        assert world[0] > 0                         # towards the target's x
        assert world[1] * ey >= -1e-15              # towards the path
        check_reachable(foot_strokes(cmd), DEFAULT_GAIT)


def test_bit_true_navigation_matches_the_float_model():
    const = NavConstants.of(DEFAULT_GAIT)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(400):
        y, th = rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)
        yc, tc = int(NAV_Y.to_int(y)), int(ANGLE.to_int(th / math.pi))
        f = nav_command(NAV_Y.to_float(yc), ANGLE.to_float(tc) * math.pi, DEFAULT_GAIT)
        cmd = nav_command_bittrue(yc, tc, const)
        s = NAV_STEP.to_float(foot_strokes_bittrue(*cmd, const))
        worst = max(worst, float(np.abs(s - foot_strokes(f)).max()))
        assert NAV_TURN.to_float(cmd[2]) == pytest.approx(f.turn, abs=2 * NAV_TURN.lsb)
        check_reachable(s, DEFAULT_GAIT)
    assert worst < STROKE_BOUND_M
    names = registered_formats()
    for fmt in (NAV_Y, NAV_STEP, NAV_TURN):
        assert names[fmt.name] == fmt
    with pytest.raises(ValueError, match="y_code"):
        nav_command_bittrue(NAV_Y.max_int + 1, 0, const)


def test_success_detection():
    p = DEFAULT_NAVIGATION
    assert in_band(0.1, -0.1, p) and in_band(0.0, 0.0, p)
    assert not in_band(0.1001, 0.0, p) and not in_band(0.0, -0.1001, p)
    # Every Table 9 pose reaches the target in the band with Table 5's tripod on the
    # kinematic body; with too few iterations the run has failed.
    nav = Navigator(DEFAULT_GAIT, p, bit_true=True)
    plant = KinematicLegPlant()
    for pose in START_POSES:
        r = navigate_pose(plant, None, pose, nav, p, policy=tripod_policy)
        assert r["reached"] and r["success"], r
        assert r["track"][0, 1] == START_POSES[pose][1]
        assert abs(r["track"][-1, 1]) <= 0.1 and r["iterations"] == len(r["track"]) - 1
    short = NavigationParams(max_iterations=20)
    r = navigate_pose(plant, None, 5, nav, short, policy=tripod_policy)
    assert r["iterations"] == 20 and not r["reached"] and not r["success"]


def test_legs_that_never_step_never_arrive():
    nav = Navigator(DEFAULT_GAIT, DEFAULT_NAVIGATION, bit_true=False)
    r = navigate_pose(KinematicLegPlant(), None, 1, nav, NavigationParams(max_iterations=30),
                      policy=lambda k, s: (1,) * 6)
    # All six feet push back once, to the rear of their stroke, then nothing moves.
    assert not r["success"] and r["track"][-1][0] == pytest.approx(LAM / 2)
    assert r["track"][1][0] == pytest.approx(LAM / 2)


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="NavigationParams.turn_max"):
        NavigationParams(turn_max=0.3)
    with pytest.raises(ValueError, match="NavigationParams.max_iterations"):
        NavigationParams(max_iterations=0)
    with pytest.raises(ValueError, match="NavigationParams.target_distance"):
        NavigationParams(target_distance=0.0)
    with pytest.raises(ValueError, match="pose must be one of Table 9"):
        check_pose(9)
    with pytest.raises(ValueError, match="theta must be in"):
        nav_errors(0.0, float("inf"))
    with pytest.raises(ValueError, match="plant must be one of"):
        NavSettings(plant="matlab")
    with pytest.raises(ValueError, match="nav_epsilon must be in"):
        NavSettings(nav_epsilon=1.5)


def test_path_distance_against_a_hand_case():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = np.array([[0.5, 0.2], [1.3, 0.5], [2.0, 2.0]])
    np.testing.assert_allclose(path_distance(pts, path), [0.2, 0.3, math.sqrt(2)])


def test_the_paper_tables_are_transcribed_whole():
    for alg in ("sarsa-lambda", "watkins"):
        assert set(EXPERIMENTS[alg]) == {1, 2, 3, 4, 5}
        for key in ("ey", "etheta", "iterations"):
            assert all(len(PAPER[alg][key][e]) == 8 for e in range(1, 6))
    # Table 14, Experiment 1, Pose 7: the entry outside the paper's own band.
    assert PAPER["sarsa-lambda"]["ey"][1][6] == 0.1165
    assert PAPER["watkins"]["iterations"][4][0] == 57


def test_navigate_writes_its_run_folder(tmp_path, capsys):
    out = tmp_path / "run"
    summary = tmp_path / "summary.json"
    assert main(["hexapod", "navigate", "--out", str(out), "--json", str(summary),
                 "--algorithm", "watkins", "--experiments", "3", "--seeds", "1",
                 "--pretrain", "100", "--target", "1.0", "--max-iterations", "60"]) == 0
    got = json.loads((out / "navigate.json").read_text())
    s = got["summary"]["watkins"]["3"]
    for key in ("success_rate", "ey_abs_mean_m", "etheta_abs_mean_rad", "iterations_median"):
        assert key in s
    assert (s["alpha"], s["gamma"], s["lambda"]) == EXPERIMENTS["watkins"][3]
    assert set(s["poses"]) == {str(p) for p in START_POSES}
    runs = json.loads((out / "runs.json").read_text())
    assert len(runs) == 1 and len(runs[0]["poses"]) == 8 and "track" in runs[0]["poses"][0]
    rows = (out / "poses.csv").read_text().splitlines()
    assert len(rows) == 9 and rows[0].startswith("algorithm,experiment,seed,pose")
    assert summarise(runs)["watkins"]["3"]["success_rate"] == s["success_rate"]
    assert json.loads(summary.read_text())["summary"] == got["summary"]
    report = (out / "report.md").read_text()
    assert "Table 17" in report and "Table 19" in report
    assert (out / "cog_watkins_exp3.png").stat().st_size > 10_000
    assert '"success_rate"' in capsys.readouterr().out


@pytest.mark.parametrize("argv, name", [
    (["--experiments", "6"], "experiment must be in 1..5"),
    (["--seeds", "0"], "--seeds"),
    (["--jobs", "0"], "--jobs"),
    (["--nav-epsilon", "2"], "nav_epsilon"),
])
def test_navigate_bad_options_are_refused(tmp_path, capsys, argv, name):
    assert main(["hexapod", "navigate", "--out", str(tmp_path), "--pretrain", "10",
                 *argv]) != 0
    assert name in capsys.readouterr().err


def test_mujoco_navigates_a_pose_as_the_kinematic_body_does():
    """Pose 3 (facing +y, 0.5 m off) with Table 5's tripod and the bit-true navigation
    level on MuJoCo: it reaches the target in the band, along the kinematic body's path
    (measured: within 1.5 cm, 55 iterations against 59)."""
    r = plant_agreement(NavSettings(), poses=(3,))["3"]
    assert r["mujoco_success"] and r["kinematic_success"]
    assert r["path_distance_max_m"] < 0.03
    assert abs(r["mujoco_ey"]) < 0.01 and abs(r["mujoco_etheta"]) < 0.01
    assert 0.85 * r["kinematic_iterations"] <= r["mujoco_iterations"] <= r["kinematic_iterations"]


def test_the_permutation_test_and_the_best_set():
    rng = np.random.default_rng(0)
    a = rng.normal(0, 1, 10)
    assert permutation_p(a, a.copy(), n=2000) == 1.0
    assert permutation_p(a, a + 10, n=2000) == pytest.approx(1 / 2001)
    s = {"1": {"success_rate": 0.9, "iterations_median": 50, "ey_abs_mean_m": 0.0,
               "etheta_abs_mean_rad": 0.0},
         "2": {"success_rate": 1.0, "iterations_median": 70, "ey_abs_mean_m": 0.0,
               "etheta_abs_mean_rad": 0.0},
         "3": {"success_rate": 1.0, "iterations_median": 60, "ey_abs_mean_m": 0.0,
               "etheta_abs_mean_rad": 0.0}}
    assert best_experiment(s) == "3"


def test_the_documented_navigation_run_is_the_committed_file():
    """docs/hexapod.md quotes docs/results/hexapod/navigate/navigate.json, which holds the
    navigate command's default settings (the full grid)."""
    import argparse
    from pathlib import Path

    from gaitcore.commands import hexapod

    root = Path(__file__).resolve().parents[1]
    got = json.loads((root / "docs/results/hexapod/navigate/navigate.json").read_text())
    parser = argparse.ArgumentParser()
    hexapod.configure(parser)
    args = parser.parse_args(["navigate", "--out", "x"])
    st = got["settings"]
    assert (st["pretrain_iterations"], st["epsilon"], st["nav_epsilon"], st["bit_true"],
            st["plant"]) == (args.pretrain, args.epsilon, args.nav_epsilon, not args.float,
                             args.plant)
    assert st["seeds"] == list(range(args.first_seed, args.first_seed + args.seeds))
    assert st["nav"] == repr(NavigationParams(target_distance=args.target,
                                              max_iterations=args.max_iterations))
    summary = got["summary"]
    assert set(summary) == set(args.algorithm)
    doc = (root / "docs/hexapod.md").read_text()
    for alg, exps in summary.items():
        assert sorted(exps, key=int) == [str(e) for e in args.experiments]
        for s in exps.values():
            assert f"| {s['success_rate'] * 100:.1f} % | {s['ey_abs_mean_m']:.4f} | " \
                   f"{s['etheta_abs_mean_rad']:.4f} | {s['iterations_median']:.0f} |" in doc
    c = got["comparison"]
    assert c["best_experiment"] == {"watkins": "4", "sarsa-lambda": "4"}
    assert f"| {c['pooled']['iterations']['watkins_mean']:.1f} ± " \
           f"{c['pooled']['iterations']['watkins_sd']:.1f} | " \
           f"{c['pooled']['iterations']['sarsa_mean']:.1f} ± " \
           f"{c['pooled']['iterations']['sarsa_sd']:.1f} | " \
           f"{c['pooled']['iterations']['p_value']:.3f} |" in doc


@pytest.mark.parametrize("folder, argv", [
    ("mujoco_exp4", ["--plant", "mujoco", "--experiments", "4", "--seeds", "1"]),
    ("eps01_exp4", ["--nav-epsilon", "0.1", "--experiments", "4", "--seeds", "5"]),
])
def test_the_documented_navigation_variants_are_the_committed_files(folder, argv):
    import argparse
    from pathlib import Path

    from gaitcore.commands import hexapod

    root = Path(__file__).resolve().parents[1]
    got = json.loads((root / "docs/results/hexapod/navigate" / folder / "navigate.json")
                     .read_text())
    parser = argparse.ArgumentParser()
    hexapod.configure(parser)
    args = parser.parse_args(["navigate", "--out", "x", *argv])
    st = got["settings"]
    assert (st["pretrain_iterations"], st["nav_epsilon"], st["plant"], st["seeds"]) == (
        args.pretrain, args.nav_epsilon, args.plant, list(range(args.seeds)))
    doc = (root / "docs/hexapod.md").read_text()
    row = next(ln for ln in doc.splitlines() if f"`{folder}/`" in ln)
    for alg in ("watkins", "sarsa-lambda"):
        s = got["summary"][alg]["4"]
        n = len(s["seeds"]) * 8
        share = (f"{round(s['success_rate'] * n)} / {n}" if n == 8
                 else f"{s['success_rate'] * 100:.1f} %")
        assert f"{share}, {s['iterations_median']:.0f}, " in row, (folder, alg, share)
