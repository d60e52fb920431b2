"""``gaitcore sweep`` (issue 17): specs, seeds, a LocalCluster sweep killed and resumed.

The references: an uninterrupted sweep of the same spec (a resumed sweep must give every
point the same figures), ``gaitcore train`` run on a point's own ``run.toml`` (a point is an
ordinary training run), the shipped ``seed1`` robot (an instance seed of the default
config), and ``gaitcore train``'s own resolution of the same options.
"""

import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import dask
import pytest
from distributed import Client, LocalCluster

from gaitcore.cli import main
from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.config import resolve
from gaitcore.cosim.experiments.straight_walk.sweep import GOALS
from gaitcore.cosim.experiments.sweep import registry
from gaitcore.cosim.experiments.sweep.engine import (DONE_FILE, ERROR_FILE, SWEEP_FILE, _prepare,
                                                    run_sweep)
from gaitcore.cosim.experiments.sweep.results import goal_flags, worst, write_results
from gaitcore.cosim.experiments.sweep.spec import parse_spec, read_spec
from gaitcore.sim.humanoid.instances import load_instance

#: Four points, six short episodes each (each ends by timeout after 1 s simulated).
SPEC = """\
experiment = "straight_walk"
seed = 17

[fixed]
episodes = 6
max_seconds = 1.0

[grid]
robot = ["default", 1]
seed = [0, 1]
"""
EPISODES = 6


def write_spec(folder: Path, text: str = SPEC) -> Path:
    path = folder / "spec.toml"
    path.write_text(text)
    return path


def figures_by_point(out: Path) -> dict:
    rows = json.loads((out / "results.json").read_text())
    return {r["name"]: {k: v for k, v in r.items() if k not in ("wall_s",)} for r in rows}


def episodes_without_wall_time(folder: Path) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_s"}
            for r in json.loads((folder / "episodes.json").read_text())]


@pytest.fixture(scope="module")
def scheduler():
    """A two-worker LocalCluster the sweeps of this module share through its address (as
    ``--scheduler`` does), so its workers start once; the killed sweep makes its own."""
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    yield cluster.scheduler_address
    cluster.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory, scheduler):
    """The spec swept without interruption."""
    folder = tmp_path_factory.mktemp("reference")
    spec = write_spec(folder)
    summary = run_sweep(spec, folder / "out", scheduler=scheduler, progress=False)
    return spec, folder / "out", summary


def test_an_uninterrupted_sweep_writes_every_point_as_a_training_run(reference, tmp_path):
    spec, out, summary = reference
    assert (summary["points"], summary["done"], summary["failed"]) == (4, 4, 0)
    rows = json.loads((out / "results.json").read_text())
    assert sorted((str(r["robot"]), r["seed"]) for r in rows) == \
        [("1", 0), ("1", 1), ("default", 0), ("default", 1)]
    for r in rows:
        stages = json.loads((out / r["name"] / "stages.json").read_text())
        assert r["walking_distance_cm"] == stages[-1]["walking_distance_cm"]
        assert r["target_fraction"] == stages[-1]["target_fraction"]
        assert len(json.loads((out / r["name"] / "episodes.json").read_text())) == EPISODES
    assert (out / "results.csv").read_text().count("\n") == 5
    assert (out / "plots" / "robot.png").stat().st_size > 0
    # A point's folder is the run gaitcore train makes from the point's own run.toml.
    point = out / rows[2]["name"]
    again = tmp_path / "again"
    assert main(["train", "--config", str(point / "run.toml"), "--out", str(again),
                 "--no-progress"]) == 0
    assert episodes_without_wall_time(again) == episodes_without_wall_time(point)
    assert (again / "qtable.csv").read_text() == (point / "qtable.csv").read_text()


def test_a_killed_sweep_resumes_to_the_uninterrupted_one(reference, scheduler, tmp_path):
    spec, ref_out, _ = reference
    spec = write_spec(tmp_path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "gaitcore.cli", "sweep", str(spec), "--out", str(out),
           "--workers", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    finished, in_flight = None, None
    deadline = time.time() + 150
    try:
        while time.time() < deadline and proc.poll() is None and in_flight is None:
            points = [p for p in out.glob("*__*") if p.is_dir()] if out.is_dir() else []
            done = [p for p in points if (p / DONE_FILE).is_file()]
            for p in points:
                if done and p not in done and runfolder.has_checkpoint(p):
                    n = runfolder.load_checkpoint(p)[0]["episodes_done"]
                    if 1 <= n < EPISODES:
                        finished, in_flight = done[0], p
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep ended before it could be killed part-way"
        assert in_flight is not None, "no point was seen finished beside one in flight"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)   # the sweep, its cluster and its workers
        proc.wait()
    assert not (in_flight / DONE_FILE).exists()
    kept_rows = runfolder.load_checkpoint(in_flight)[0]["rows"]
    done_marker = (finished / DONE_FILE).read_text()
    done_checkpoint = (finished / runfolder.CHECKPOINT_FILE).stat().st_mtime_ns

    summary = run_sweep(spec, out, scheduler=scheduler, resume=True, progress=False)
    assert (summary["done"], summary["failed"]) == (4, 0)
    assert figures_by_point(out) == figures_by_point(ref_out)
    # The finished point was skipped, the one in flight went on from its checkpoint (its
    # first episodes kept, their wall times included).
    assert (finished / DONE_FILE).read_text() == done_marker
    assert (finished / runfolder.CHECKPOINT_FILE).stat().st_mtime_ns == done_checkpoint
    resumed = json.loads((in_flight / "episodes.json").read_text())
    assert resumed[:len(kept_rows)] == kept_rows
    assert episodes_without_wall_time(in_flight) == \
        episodes_without_wall_time(ref_out / in_flight.name)


def test_resume_refuses_another_spec_and_a_rerun_needs_resume(reference):
    spec, out, _ = reference
    with pytest.raises(ValueError, match="already holds a sweep; pass --resume"):
        run_sweep(spec, out, workers=1, progress=False)
    other = spec.parent / "other.toml"
    other.write_text(SPEC.replace("seed = 17", "seed = 18"))
    with pytest.raises(ValueError, match="holds another sweep"):
        run_sweep(other, out, workers=1, resume=True, progress=False)
    with pytest.raises(ValueError, match="--workers: a running cluster"):
        run_sweep(spec, out, scheduler="tcp://127.0.0.1:1", workers=2, progress=False)
    with pytest.raises(ValueError, match="holds no sweep to resume"):
        run_sweep(spec, spec.parent / "empty", workers=1, resume=True, progress=False)


def test_resume_accepts_a_sweep_recorded_before_a_setting_existed(tmp_path):
    """A sweep.json written by a version without the action table (issue 19's
    ``actions_deg``) resumes: the setting it predates means paper 000's nine, as in a run
    folder; a setting that really differs still refuses the resume."""
    spec, out = write_spec(tmp_path), tmp_path / "out"
    sweep = read_spec(spec, out)
    _prepare(sweep, out, resume=False)
    record = json.loads((out / SWEEP_FILE).read_text())
    for p in record["points"]:
        del p["job"]["settings"]["actions_deg"]
    (out / SWEEP_FILE).write_text(json.dumps(record))
    _prepare(sweep, out, resume=True)
    rewritten = json.loads((out / SWEEP_FILE).read_text())
    assert all(p["job"]["settings"]["actions_deg"] == [-7, -4, -2, -1, 0, 1, 2, 4, 7]
               for p in rewritten["points"])
    rewritten["points"][0]["job"]["settings"]["alpha"] = 0.5
    (out / SWEEP_FILE).write_text(json.dumps(rewritten))
    with pytest.raises(ValueError, match="holds another sweep"):
        _prepare(sweep, out, resume=True)


def test_a_sweep_folder_copied_elsewhere_resumes_there(reference, scheduler, tmp_path):
    """A sweep's folder carried to another path or machine (docs/sweeps.md commits one):
    its sweep.json and its points' settings name the instance configs the sweep wrote
    into its own robots/ where it was; ``--resume`` takes them as the new folder's, skips
    the finished points and resumes a started one; its figures are the reference's."""
    spec, out, _ = reference
    moved = tmp_path / "moved"
    shutil.copytree(out, moved)
    names = [p.name for p in read_spec(spec, moved).points]
    instance = next(n for n in names if n.startswith("robot-1_"))
    # That point was running when the folder was copied: its run is there, not finished.
    (moved / instance / DONE_FILE).unlink()
    old = json.loads((moved / instance / runfolder.SETTINGS_FILE).read_text())["robot"]
    assert Path(old).parent == (out / "robots").resolve()
    summary = run_sweep(spec, moved, scheduler=scheduler, resume=True, progress=False)
    assert (summary["done"], summary["failed"]) == (4, 0)
    record = json.loads((moved / SWEEP_FILE).read_text())
    robots = {p["job"]["settings"]["robot"] for p in record["points"]}
    assert robots == {"default", str((moved / "robots" / Path(old).name).resolve())}
    settings = json.loads((moved / instance / runfolder.SETTINGS_FILE).read_text())
    assert settings["robot"] == str((moved / "robots" / Path(old).name).resolve())
    assert figures_by_point(moved) == figures_by_point(out)
    # Another sweep's folder still refuses: a robot that is not its own instance config.
    record["points"][0]["job"]["settings"]["robot"] = "/elsewhere/robots/seed1.toml"
    (moved / SWEEP_FILE).write_text(json.dumps(record))
    with pytest.raises(ValueError, match="holds another sweep"):
        _prepare(read_spec(spec, moved), moved, resume=True)


def test_a_failing_point_is_recorded_and_the_others_run(scheduler, tmp_path):
    spec = write_spec(tmp_path, SPEC.replace('robot = ["default", 1]', "")
                      .replace("episodes = 6", "episodes = 1"))
    out = tmp_path / "out"
    points = parse_spec(tomllib.loads(spec.read_text()), out).points
    # The second point's folder already holds another run: train refuses it at run time.
    bad = out / points[1].name
    bad.mkdir(parents=True)
    (bad / "settings.json").write_text(json.dumps({"robot": "elsewhere"}))
    summary = run_sweep(spec, out, scheduler=scheduler, progress=False)
    assert (summary["done"], summary["failed"]) == (1, 1)
    assert summary["failed_points"][0]["name"] == points[1].name
    assert "holds a run with other settings" in summary["failed_points"][0]["error"]
    assert summary["worst_point"]["name"] == points[1].name
    assert "Traceback" in (bad / ERROR_FILE).read_text()
    rows = {r["name"]: r for r in json.loads((out / "results.json").read_text())}
    assert rows[points[1].name]["status"] == "failed"
    assert rows[points[0].name]["status"] == "done"
    assert (out / points[0].name / DONE_FILE).is_file()


def test_a_point_whose_worker_dies_is_recorded_and_the_others_run(reference, scheduler,
                                                                  tmp_path):
    """The worker running a point is killed (as a crash or the kernel's OOM killer would):
    Dask's nanny restarts it, and with ``allowed-failures`` 0 the scheduler gives the point
    up at once with ``KilledWorker``; the sweep records it as failed and the other points
    run on the new worker.  Points the scheduler had already sent to the dead worker die
    with it (Dask counts them as running there); a resumed sweep runs the failed points
    again and ends as the uninterrupted one."""
    spec = write_spec(tmp_path)
    out = tmp_path / "out"
    summary = {}
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
        try:
            client = Client(cluster)
            sweep = threading.Thread(target=lambda: summary.update(run_sweep(
                spec, out, scheduler=cluster.scheduler_address, progress=False)))
            sweep.start()
            victim = in_flight_point(out, sweep)
            for pid in client.run(os.getpid).values():
                os.kill(pid, signal.SIGKILL)
            sweep.join(timeout=300)
            assert not sweep.is_alive()
            client.close()
        finally:
            cluster.close()
    failed = {f["name"]: f["error"] for f in summary["failed_points"]}
    assert victim.name in failed
    assert all(e.startswith("KilledWorker") for e in failed.values()), failed
    assert summary["done"] >= 1 and summary["done"] + summary["failed"] == 4
    rows = {r["name"]: r for r in json.loads((out / "results.json").read_text())}
    assert {n for n, r in rows.items() if r["status"] == "failed"} == set(failed)
    assert not any((out / n / DONE_FILE).exists() for n in failed)
    assert all((out / n / DONE_FILE).is_file() for n in rows if n not in failed)
    again = run_sweep(spec, out, scheduler=scheduler, resume=True, progress=False)
    assert (again["done"], again["failed"]) == (4, 0)
    assert figures_by_point(out) == figures_by_point(reference[1])


def in_flight_point(out: Path, sweep: threading.Thread, timeout: float = 150) -> Path:
    """The first point folder seen with a checkpointed episode but not finished."""
    deadline = time.time() + timeout
    while time.time() < deadline and sweep.is_alive():
        for p in (out.glob("*__*") if out.is_dir() else ()):
            if (runfolder.has_checkpoint(p) and not (p / DONE_FILE).exists()
                    and runfolder.load_checkpoint(p)[0]["episodes_done"] >= 1):
                return p
        time.sleep(0.05)
    raise AssertionError("no point was seen in flight")


def points_of(text: str, folder: Path) -> dict:
    return {p.name: p for p in parse_spec(tomllib.loads(text), folder).points}


def test_seeds_follow_the_point_not_its_place_in_the_grid(tmp_path):
    base = points_of(SPEC, tmp_path)
    shuffled = points_of(SPEC.replace('robot = ["default", 1]\nseed = [0, 1]',
                                      'seed = [5, 1, 0]\nrobot = [4, 1, "default"]'), tmp_path)
    assert len(shuffled) == 9
    for name, p in base.items():
        assert shuffled[name].run_seed == p.run_seed
        assert shuffled[name].job == p.job
    seeds = [p.run_seed for p in shuffled.values()]
    assert len(set(seeds)) == len(seeds)
    other = points_of(SPEC.replace("seed = 17", "seed = 18"), tmp_path)
    assert not {p.run_seed for p in other.values()} & set(seeds)


def test_a_point_is_the_run_gaitcore_train_resolves(tmp_path):
    text = SPEC.replace('robot = ["default", 1]', 'robot = ["seed2"]\nalpha = [0.25]')
    (p,) = points_of(text.replace("seed = [0, 1]", "seed = [3]"), tmp_path).values()
    settings, episodes, _ = resolve({"robot": "seed2", "alpha": 0.25, "seed": p.run_seed,
                                     "max_seconds": 1.0, "episodes": 6, "out": "x"})
    assert p.job == {"settings": settings, "episodes": episodes}


def test_an_instance_seed_is_the_default_robot_drawn_with_it(tmp_path):
    text = SPEC.replace('robot = ["default", 1]', "robot = [1]").replace("seed = [0, 1]",
                                                                       "seed = [0]")
    (p,) = points_of(text, tmp_path).values()
    registry.get("straight_walk").setup(tmp_path, [p.job])
    drawn, shipped = load_instance(p.job["settings"]["robot"]), load_instance("seed1")
    assert drawn.name == "default-seed1"
    for f in ("seed", "offsets", "backlash", "kp_scale", "friction_scale"):
        assert dict(getattr(drawn, f)) == dict(getattr(shipped, f)) if f != "seed" else \
            drawn.seed == shipped.seed == 1


@pytest.mark.parametrize("edit, words", [
    (('experiment = "straight_walk"', 'colour = 1\nexperiment = "straight_walk"'),
     "spec: colour: unknown key"),
    (('experiment = "straight_walk"', 'experiment = "cartpole"'),
     "spec: experiment must be one of"),
    (("seed = 17", "seed = -1"), "spec: seed (the sweep seed) must be an integer >= 0"),
    (("max_seconds = 1.0", "max_seconds = 2.0\nseed = 4"), "spec: fixed.seed"),
    (("max_seconds = 1.0", "max_seconds = 2.0\nout = 'x'"), "spec: fixed.out: not a sweep"),
    (("episodes = 6", "episodes = 0"), "spec: fixed.episodes must be in [1, 100000], got 0"),
    (("episodes = 6\n", ""), "spec: fixed.episodes is required"),
    (("seed = [0, 1]", "seed = [0, 1]\nalpha = [0.3, 1.5]"),
     "spec: grid.alpha = 1.5: must be in [0, 1]"),
    (("seed = [0, 1]", "seed = [0, 1]\nalgorithm = ['watkins', 'td']"),
     "spec: grid.algorithm[1] must be one of"),
    (("seed = [0, 1]", "seed = [0, 1]\nepisodes = [3, 4]"), "spec: grid.episodes: not a run"),
    (("seed = [0, 1]", "seed = [0, 1]\nmax_seconds = [2.0]"), "spec: grid.max_seconds: also"),
    (('robot = ["default", 1]', 'robot = ["nosuch"]'), "spec: grid.robot = \"nosuch\":"),
    (('robot = ["default", 1]', "robot = [-2]"), "spec: grid.robot[0]: an instance seed"),
    (("max_seconds = 1.0", "max_seconds = 2.0\nrobot = -1"), "spec: fixed.robot: an instance"),
    (('robot = ["default", 1]', "robot = []"), "spec: grid.robot must be a non-empty list"),
    (("seed = [0, 1]", "seed = [0, 0]"), "spec: grid.seed holds a value twice"),
    (("seed = [0, 1]", "seed = [0, 'a']"), "spec: grid.seed[1] (a replicate label"),
])
def test_spec_errors_name_the_key(tmp_path, edit, words):
    text = SPEC.replace(*edit)
    assert text != SPEC
    with pytest.raises(ValueError) as exc:
        parse_spec(tomllib.loads(text), tmp_path)
    assert words in str(exc.value)


def test_a_bad_spec_fails_before_anything_runs(tmp_path, capsys):
    spec = write_spec(tmp_path, SPEC.replace("seed = [0, 1]", "seed = [0, 1]\ngamma = [2]"))
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--no-progress"]) == 2
    assert f"{spec}: grid.gamma = 2: must be in [0, 1]" in capsys.readouterr().err
    assert not out.exists()


def test_goals_and_the_worst_point():
    met = {"walking_distance_cm": 195.3, "lateral_offset_cm": 2.9, "target_fraction": 0.95}
    one = dict(met, target_fraction=0.88)
    two = dict(met, walking_distance_cm=192.9, lateral_offset_cm=7.3)
    assert all(goal_flags(met, GOALS).values())
    assert goal_flags(one, GOALS) == {"walking_distance_cm_goal_met": True,
                                      "lateral_offset_cm_goal_met": True,
                                      "target_fraction_goal_met": False}
    rows = [{"name": n, "status": "done", "figures": f} for n, f in
            (("met", met), ("one", one), ("two", two))]
    assert worst(rows, GOALS)["name"] == "two"
    assert worst(rows + [{"name": "x", "status": "failed"}], GOALS)["name"] == "x"


def test_the_example_spec_is_the_documented_protocol_on_ten_robots(tmp_path):
    """docs/sweeps/robots.toml: 10 robot instances x 3 replicates, each point the settings
    of `gaitcore train --episodes 300` (the protocol of docs/results.md) but for its robot
    and derived run seed."""
    root = Path(__file__).resolve().parents[1]
    points = points_of((root / "docs" / "sweeps" / "robots.toml").read_text(), tmp_path)
    assert len(points) == 30
    robots = {p.values["robot"] for p in points.values()}
    assert len(robots) == 10 and 6 not in robots      # 6 is the default's own seed
    registry.get("straight_walk").setup(tmp_path, [p.job for p in points.values()])
    for p in points.values():
        robot = p.job["settings"]["robot"]
        settings, episodes, _ = resolve({"episodes": 300, "out": "x", "robot": robot,
                                         "seed": p.run_seed})
        assert p.job == {"settings": settings, "episodes": episodes}


def test_results_table_summary_and_a_plot_per_swept_parameter(tmp_path):
    """The results of made-up figures: one of four points meets the three goals."""
    text = SPEC.replace('robot = ["default", 1]', 'robot = ["default"]\nalpha = [0.2, 0.3]')
    sweep = parse_spec(tomllib.loads(text), tmp_path)
    met = {"walking_distance_cm": 195.3, "lateral_offset_cm": 2.9, "target_fraction": 0.95,
           "mean_path_deviation_cm": 3.6, "fall_fraction": 0.0}
    results = []
    for i, p in enumerate(sweep.points):
        figures = dict(met, lateral_offset_cm=2.9 + 3 * i)   # points 1-3 miss the offset
        results.append({"name": p.name, "values": p.values, "run_seed": p.run_seed,
                         "status": "done", "figures": figures, "wall_s": 1.0})
    summary = write_results(tmp_path, sweep, results)
    assert summary["share_meeting_goals"] == 0.25
    assert summary["worst_point"]["name"] == sweep.points[-1].name
    rows = json.loads((tmp_path / "results.json").read_text())
    assert [r["goals_met"] for r in rows] == [True, False, False, False]
    assert rows[1]["lateral_offset_cm_goal_met"] is False
    assert rows[1]["target_fraction_goal_met"] is True
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["alpha.png", "robot.png"]


def test_the_strong_drift_spec_is_the_protocol_on_the_family(tmp_path):
    """docs/sweeps/strong_drift.toml: issue 19's ten committed robots x 3 replicates of the
    documented protocol."""
    root = Path(__file__).resolve().parents[1]
    points = points_of((root / "docs" / "sweeps" / "strong_drift.toml").read_text(), tmp_path)
    assert len(points) == 30
    family = sorted(f"strong_drift/{p.stem}" for p in
                    (root / "sim" / "humanoid" / "robots" / "strong_drift").glob("*.toml"))
    assert sorted({p.values["robot"] for p in points.values()}) == family
    registry.get("straight_walk").setup(tmp_path, [p.job for p in points.values()])
    for p in points.values():
        settings, episodes, _ = resolve({"episodes": 300, "out": "x",
                                         "robot": p.job["settings"]["robot"],
                                         "seed": p.run_seed})
        assert p.job == {"settings": settings, "episodes": episodes}
