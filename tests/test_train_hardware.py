"""The hardware learns in the loop: ``gaitcore train`` on the core itself equals ``fixed``.

A short training run (Watkins Q(lambda), traces on, epsilon 0.6, a target line 35 cm ahead
of a start 4.5 cm inside the danger ring, so that within three episodes one walks onto the
target and one into the danger ring) runs on the bit-true model and on the controller's
Verilog on Icarus (in three legs, each resuming the run folder the last one left) and on
Verilator (in one go), and shorter on the Amaranth simulator.  On the hardware a bit-true
shadow is held to the core at every tick (servo goals, decisions, actions) and the table
after every episode; these tests compare the run folders with the independent ``fixed``
run: every episode's figures and the table after every episode.
"""

import json
import sys
import time

import numpy as np
import pytest
from midrun import kill_after_first_episode

from gaitcore.cli import main
from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.settings import read_qtable
from gaitcore.cosim.experiments.straight_walk.train import controller_config
from gaitcore.cosim.loop.hardware import run_in_amaranth
from gaitcore.cosim.loop.ports import ModelPort
from gaitcore.cosim.loop.shadow import ShadowedPort, ShadowMismatch
from gaitcore.golden.learner import Kind

SHORT = ["--robot", "default", "--seed", "1", "--algorithm", "watkins", "--lam", "0.8",
         "--gamma", "0.95", "--epsilon", "0.6", "--epsilon-final", "0.6",
         "--max-seconds", "8", "--target-line", "60", "--start", "25.5", "21.5",
         "--target-band", "0", "119", "--carry-back", "--no-progress"]
EPISODES = 3


def train(out, backend, episodes, *extra):
    return main(["train", "--backend", backend, "--episodes", str(episodes), "--out",
                 str(out), *SHORT, *extra])


def in_legs(out, backend, legs):
    """Train episode by episode (each leg resumes the last); the table after each."""
    tables = []
    for k in range(1, legs + 1):
        assert train(out, backend, k, *(["--resume"] if k > 1 else [])) == 0
        tables.append(read_qtable(out / "qtable.csv"))
    return tables


def rows_of(out):
    rows = json.loads((out / "episodes.json").read_text())
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


@pytest.fixture(scope="module")
def fixed_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("train_fixed") / "fixed"
    tables = in_legs(out, "fixed", EPISODES)
    return out, tables


def test_the_short_run_learns_reaches_the_target_and_danger(fixed_run):
    out, tables = fixed_run
    outcomes = [r["outcome"] for r in rows_of(out)]
    assert "target" in outcomes and ("danger" in outcomes or "fall" in outcomes), outcomes
    before = np.zeros_like(tables[0])
    for k, table in enumerate(tables):
        assert np.count_nonzero(table != before) > 0, f"episode {k} changed no entry"
        before = table


def assert_same_run(out, ref, name):
    assert rows_of(out) == rows_of(ref), name
    np.testing.assert_array_equal(read_qtable(out / "qtable.csv"),
                                  read_qtable(ref / "qtable.csv"), err_msg=name)
    a, b = runfolder.load_checkpoint(out)[0], runfolder.load_checkpoint(ref)[0]
    assert a["lfsr"] == b["lfsr"] and a["episodes_done"] == b["episodes_done"], name


def test_icarus_trains_in_legs_as_the_model(fixed_run, tmp_path):
    """Three legs on Icarus, each a new simulator resuming from the checkpoint (table into
    the core, LFSR into its seed register): after every episode the table is the fixed
    run's, and so is every episode."""
    ref, ref_tables = fixed_run
    tables = in_legs(tmp_path / "icarus", "icarus", EPISODES)
    for k, (got, want) in enumerate(zip(tables, ref_tables)):
        np.testing.assert_array_equal(got, want, err_msg=f"table after episode {k}")
    assert_same_run(tmp_path / "icarus", ref, "icarus")


def test_verilator_trains_as_the_model(fixed_run, tmp_path):
    ref, _ = fixed_run
    assert train(tmp_path / "verilator", "verilator", EPISODES) == 0
    assert_same_run(tmp_path / "verilator", ref, "verilator")
    assert (tmp_path / "verilator" / "report.md").is_file()


def test_amaranth_trains_as_the_model(tmp_path):
    """Two short episodes (1.5 s: the start mode and two decisions) in the Amaranth
    simulator against the same on the model."""
    extra = ["--max-seconds", "1.5"]
    assert train(tmp_path / "fixed", "fixed", 2, *extra) == 0
    assert train(tmp_path / "amaranth", "amaranth", 2, *extra) == 0
    assert_same_run(tmp_path / "amaranth", tmp_path / "fixed", "amaranth")


def test_the_shadow_stops_at_the_first_difference():
    """A shadow whose LFSR is not the core's: the first explored decision parts them, and
    the shadow names the tick and the field."""
    settings = json.loads(json.dumps({
        "robot": "default", "seed": 3, "alpha": 0.3, "gamma": 0.9, "lam": 0.0,
        "epsilon": 1.0, "algorithm": "q"}))
    job = {"settings": settings}
    other = ModelPort("fixed", controller_config(dict(job, lfsr=12345)))

    async def body(port):
        shadowed = ShadowedPort(port, other)
        await shadowed.configure()
        await shadowed.begin_episode()
        with pytest.raises(ShadowMismatch, match=r"tick \d+ of the episode.*(action|explored)"):
            for _ in range(200):
                await shadowed.tick(25, Kind.NORMAL)
        return shadowed.episode_ticks

    ticks = run_in_amaranth(controller_config(job), body, configure=False)
    assert ticks > 0   # the start mode went by, tick for tick the same, before the decision


def test_kill_minus_nine_on_verilator_resumes_to_the_model_run(fixed_run, tmp_path):
    """``kill -9`` of a Verilator training run strictly mid-run: its simulator ends with it
    (the checkpoint stops changing), and the resumed run equals the fixed run bit for bit."""
    ref, _ = fixed_run
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "gaitcore", "train", "--backend", "verilator", "--episodes",
           str(EPISODES), "--out", str(out), *SHORT]
    kill_after_first_episode(cmd, out, timeout_s=600)
    time.sleep(2.0)         # the orphaned simulator notices within half a second
    stamp = (out / "checkpoint.npz").stat().st_mtime_ns
    done = runfolder.load_checkpoint(out)[0]["episodes_done"]
    time.sleep(6.0)         # longer than an episode takes on Verilator
    assert (out / "checkpoint.npz").stat().st_mtime_ns == stamp, "the simulator lived on"
    assert 1 <= done < EPISODES
    assert train(out, "verilator", EPISODES, "--resume") == 0
    assert_same_run(out, ref, "verilator, killed and resumed")


@pytest.mark.slow
def test_verilator_trains_twenty_episodes_as_the_model(tmp_path):
    """Twenty episodes on the paper's field (20 s walks, epsilon decaying 0.3 -> 0.05):
    the run folder equals the fixed run's."""
    extra = ["--target-line", "221", "--start", "25.5", "59.5", "--max-seconds", "20",
             "--epsilon", "0.3", "--epsilon-final", "0.05", "--epsilon-decay", "20"]
    assert train(tmp_path / "fixed", "fixed", 20, *extra) == 0
    assert train(tmp_path / "verilator", "verilator", 20, *extra) == 0
    assert_same_run(tmp_path / "verilator", tmp_path / "fixed", "verilator, 20 episodes")
