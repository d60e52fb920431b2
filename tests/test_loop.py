"""Closed loop: the controller backends against each other, training with checkpoints, the
walk command, and bad input.

Equivalence: with the same seed, ``fixed`` (bit-true models), ``amaranth`` (the top-level
core in the Amaranth simulator), ``icarus`` and ``verilator`` (its Verilog under cocotb, the
MuJoCo loop inside the cocotb test) give bit-identical servo commands, actions and Q-table;
``float`` stays within one servo position of ``fixed``.  ``verilator`` is the Verilog
compiled into a library the loop calls in process (gaitcore.cosim.loop.verilated_run); the
same Verilog under cocotb (job key ``harness``) is held to the same.
"""

import io
import json
import sys

import numpy as np
import pytest
from midrun import kill_after_first_episode

from gaitcore.cli import main
from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.jobs import walk_on
from gaitcore.cosim.experiments.straight_walk.settings import read_qtable, write_qtable
from gaitcore.cosim.loop.hardware import run_in_amaranth
from gaitcore.golden.controller import BitTrueController, ControllerConfig, FloatController
from gaitcore.golden.learner import Q_FMT, Algorithm, Kind, LearnerConfig, LearnerParams
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.hdl.controller import Controller
from gaitcore.sim.humanoid.walker import WALK_GAIT

# One episode long enough for the start mode and one learner decision (tick 44) with
# exploration on, and a random Q-table so the greedy choice is not a tie.
TICKS = 100


def walk_job(seed=3, epsilon=0.5, ticks=TICKS, heading=False, actions=None):
    """The walk job; ``heading``: the extended state (issue 19), cell + 60 * heading bin,
    three bins, a 180-state table; ``actions``: another action table (issue 19's wider
    sets), the random table's start-cell row then made to prefer the last action."""
    rng = np.random.default_rng(seed)
    n_a = 9 if actions is None else len(actions)
    q = Q_FMT.to_int(rng.uniform(-0.5, 0.5, (180 if heading else 60, n_a)))
    state = ({"state": "cell-heading", "heading_edges_deg": [-8.0, 8.0],
              "heading_noise_deg": 2.0} if heading else {})
    if actions is not None:
        state["actions_deg"] = list(actions)
        q[24, -1] = Q_FMT.to_int(1.0)
    return {"kind": "walk",
            "settings": {"robot": "default", "seed": seed, "alpha": 0.3, "gamma": 0.9,
                         "lam": 0.0, "epsilon": epsilon, "algorithm": "q", **state},
            "episodes": 1, "epsilon": epsilon, "qtable": q.tolist(), "max_ticks": ticks,
            "record_goals": True}


@pytest.fixture(scope="module")
def fixed_run():
    return walk_on("fixed", walk_job())


def assert_same_run(ref, got, name, ticks=TICKS):
    assert len(got["goals"][0]) == len(ref["goals"][0]) == ticks, name
    np.testing.assert_array_equal(got["goals"][0], ref["goals"][0], err_msg=name)
    np.testing.assert_array_equal(got["actions"][0], ref["actions"][0], err_msg=name)
    np.testing.assert_array_equal(got["q"], ref["q"], err_msg=name)


def test_fixed_run_makes_a_decision_and_learns(fixed_run):
    acts = fixed_run["actions"][0]
    assert len(acts) == 1 and acts[0][0] == 2 * WALK_GAIT.ticks_half
    q0 = np.array(walk_job()["qtable"])
    # The walk loads the table and the robot moves: goals change tick to tick.
    assert np.any(np.diff(fixed_run["goals"][0], axis=0) != 0)
    assert fixed_run["q"].shape == q0.shape


def test_float_within_one_servo_position(fixed_run):
    got = walk_on("float", walk_job())
    np.testing.assert_array_equal(got["actions"][0], fixed_run["actions"][0])
    diff = np.abs(got["goals"][0] - fixed_run["goals"][0])
    assert diff.max() <= 1 and (diff > 0).mean() < 0.02


def test_amaranth_equals_fixed(fixed_run):
    assert_same_run(fixed_run, walk_on("amaranth", walk_job()), "amaranth")


def test_icarus_equals_fixed(fixed_run):
    assert_same_run(fixed_run, walk_on("icarus", walk_job()), "icarus")


def test_verilator_equals_fixed(fixed_run):
    assert_same_run(fixed_run, walk_on("verilator", walk_job()), "verilator")


def test_verilator_under_cocotb_equals_fixed(fixed_run):
    got = walk_on("verilator", dict(walk_job(), harness="cocotb"))
    assert_same_run(fixed_run, got, "verilator under cocotb")
    # The cocotb harness counts its returns into the simulator per handshake edge; the
    # library is called once per transaction (two a tick, plus configuration).
    direct = walk_on("verilator", walk_job())
    assert direct["sim_clocks"] == got["sim_clocks"]
    assert direct["wakeups"] < got["wakeups"] / 2


# The extended state (issue 19): a 180-state core, its obs state field 8 bits wide.

@pytest.fixture(scope="module")
def heading_run():
    return walk_on("fixed", walk_job(heading=True))


def test_heading_run_decides_in_a_state_beyond_the_paper_field(heading_run):
    """The robot starts facing +x: the decision is in the middle bin, cell 24 + 60."""
    acts = heading_run["actions"][0]
    assert len(acts) == 1 and acts[0][1] == 24 + 60
    assert heading_run["q"].shape == (180, 9)


@pytest.mark.parametrize("backend", [pytest.param("amaranth", marks=pytest.mark.slow),
                                     "verilator"])
def test_heading_state_core_equals_fixed(heading_run, backend):
    assert_same_run(heading_run, walk_on(backend, walk_job(heading=True)),
                    f"{backend}, 180 states")


def test_heading_state_icarus_equals_fixed():
    """Icarus, shorter: the start mode and the decision (tick 44) in state 84."""
    job = walk_job(heading=True, ticks=50)
    ref, got = walk_on("fixed", job), walk_on("icarus", job)
    assert_same_run(ref, got, "icarus, 180 states", ticks=50)
    assert ref["actions"][0][0][1] == 84


# A wider action set (issue 19): eleven actions, phi up to +-12 degrees, a ROM of the core.
WIDE = (-12, -7, -4, -2, -1, 0, 1, 2, 4, 7, 12)


@pytest.fixture(scope="module")
def wide_run():
    return walk_on("fixed", walk_job(epsilon=0.0, actions=WIDE))


def test_wide_actions_turn_further_than_the_paper_set(wide_run):
    """Greedy in the start cell the last action is taken: index 10, phi +12 (beyond the
    paper's +7 and its gait's former phi_max 10); its stride yaws the hips further than
    the paper table's last action (+7) does from the same start: by about 12 / 7."""
    acts = wide_run["actions"][0]
    assert len(acts) == 1 and (acts[0][1], acts[0][2]) == (24, 10)
    assert wide_run["q"].shape == (60, 11)
    paper = walk_job(epsilon=0.0)
    paper["qtable"] = np.array(paper["qtable"])
    paper["qtable"][24, -1] = Q_FMT.to_int(1.0)
    paper["qtable"] = paper["qtable"].tolist()
    ref = walk_on("fixed", paper)
    assert (ref["actions"][0][0][1], ref["actions"][0][0][2]) == (24, 8)
    after = slice(acts[0][0] + 1, None)
    yaw = [0, 6]     # left and right hip yaw goals
    wide = np.ptp(wide_run["goals"][0][after][:, yaw], axis=0)
    seven = np.ptp(ref["goals"][0][after][:, yaw], axis=0)
    assert np.all(np.abs(wide / seven - 12 / 7) < 0.15), (wide, seven)


@pytest.mark.parametrize("backend", [pytest.param("amaranth", marks=pytest.mark.slow),
                                     pytest.param("icarus", marks=pytest.mark.slow),
                                     "verilator"])
def test_wide_actions_core_equals_fixed(wide_run, backend):
    assert_same_run(wide_run, walk_on(backend, walk_job(epsilon=0.0, actions=WIDE)),
                    f"{backend}, 11 actions")


def test_a_bad_harness_is_an_error():
    with pytest.raises(ValueError, match="harness must be one of verilated, cocotb"):
        walk_on("verilator", dict(walk_job(), harness="vpi"))


def test_tick_cycles_equal_on_every_hardware_backend():
    """Cycle by cycle in the loop: the clocks from obs taken to cmd taken, tick by tick,
    are the same in the Amaranth simulator, on Icarus and on Verilator (50 ticks: the
    start mode and the first decision).  Every tick takes at least the oscillator's sample
    and one leg's IK alone (the port map's figures); the decision's tick takes longer (the
    learner's experience and action come first)."""
    job = walk_job(ticks=50)
    runs = {b: walk_on(b, job) for b in ("amaranth", "icarus", "verilator")}
    runs["verilator-cocotb"] = walk_on("verilator", dict(job, harness="cocotb"))
    ref = runs["amaranth"]["tick_cycles"]
    assert len(ref) == 50
    for b in ("icarus", "verilator", "verilator-cocotb"):
        np.testing.assert_array_equal(runs[b]["tick_cycles"], ref, err_msg=b)
    core = Controller()
    floor = core.osc.max_cycles_per_sample + int(core.ik.latency.split()[0])
    assert ref.min() >= floor, (ref.min(), floor)
    decided = runs["amaranth"]["actions"][0][:, 0]
    assert len(decided) == 1
    others = np.delete(ref, decided)
    assert ref[decided[0]] > others.max()


# --- the hardware learns in the loop, bit for bit -----------------------------------------
# Learning in the loop on every backend, a training run with target and danger endings:
# tests/test_train_hardware.py.


@pytest.mark.parametrize("algorithm", [Algorithm.Q, Algorithm.SARSA_LAMBDA])
def test_core_equals_model_on_synthetic_observations(algorithm):
    """Decisions, terminal update and the table, driven by random states and a target."""
    cfg = ControllerConfig(gait=WALK_GAIT, learner=LearnerParams(
        alpha=0.5, gamma=0.9, lam=0.8, epsilon=0.3, algorithm=algorithm))
    rng = np.random.default_rng(int(algorithm))
    n = 2 * WALK_GAIT.ticks_half + 4 * WALK_GAIT.ticks_half + 4
    states = rng.integers(0, 60, n)
    events = np.zeros(n, dtype=int)
    events[-2] = Kind.TARGET
    model = BitTrueController(cfg)
    want = [model.tick(int(s), Kind(int(e))) for s, e in zip(states, events)]

    async def body(port):
        await port.begin_episode()
        outs = [await port.tick(int(s), Kind(int(e))) for s, e in zip(states, events)]
        return outs, await port.dump_table()

    got, q = run_in_amaranth(cfg, body)
    assert sum(w.decided for w in want) == 2
    assert not want[-1].walking and not got[-1].walking
    for k, (g, w) in enumerate(zip(got, want)):
        assert np.array_equal(g.goals, w.goals) and g[1:] == w[1:], k
    np.testing.assert_array_equal(q, model.q_table)
    # The target's reward reached the last decision; with traces also the one before it.
    assert np.count_nonzero(q) == (2 if algorithm.uses_traces else 1)


@pytest.mark.parametrize("n_states,state", [(60, 24), (180, 24 + 120)])
def test_float_and_fixed_controllers_agree_on_a_stride(n_states, state):
    cfg = ControllerConfig(gait=WALK_GAIT, learner_config=LearnerConfig(n_states=n_states))
    a, b = BitTrueController(cfg), FloatController(cfg)
    for k in range(200):
        x, y = a.tick(state), b.tick(state)
        assert np.abs(x.goals - y.goals).max() <= 1, k
        assert x.decided == y.decided and x.action == y.action


# --- training --------------------------------------------------------------------------------

TRAIN = ["--backend", "fixed", "--robot", "default", "--seed", "5", "--max-seconds", "2",
         "--no-carry-back", "--no-progress"]


def train_cli(out, episodes, *extra):
    return main(["train", "--episodes", str(episodes), "--out", str(out), *TRAIN, *extra])


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "ref"
    assert train_cli(out, 3) == 0
    return out


def test_run_folder_contents(reference_run):
    for name in ("episodes.json", "episodes.csv", "qtable.csv", "report.md",
                 "paths_by_stage.png", "learning_curves.png", "qtable_heatmap.png",
                 "checkpoint.npz", "settings.json", "stages.json"):
        assert (reference_run / name).is_file(), name
    # One checkpoint file: its meta travels inside it, so a kill cannot split the two.
    assert not (reference_run / "checkpoint.json").exists()
    meta, arrays = runfolder.load_checkpoint(reference_run)
    assert meta["episodes_done"] == 3 and len(meta["rows"]) == 3
    np.testing.assert_array_equal(Q_FMT.to_int(arrays["q"]) if arrays["q"].dtype.kind == "f"
                                  else arrays["q"], read_qtable(reference_run / "qtable.csv"))
    rows = json.loads((reference_run / "episodes.json").read_text())
    assert [r["episode"] for r in rows] == [0, 1, 2]
    assert all(r["outcome"] == "timeout" and r["ticks"] == 200 for r in rows)
    assert "| final |" in (reference_run / "report.md").read_text()
    q = read_qtable(reference_run / "qtable.csv")
    assert q.shape == (60, len(ACTION_PHI))


def test_resume_equals_uninterrupted(reference_run, tmp_path):
    out = tmp_path / "resumed"
    assert train_cli(out, 2) == 0
    assert train_cli(out, 3, "--resume") == 0
    ref = json.loads((reference_run / "episodes.json").read_text())
    got = json.loads((out / "episodes.json").read_text())
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    assert strip(got) == strip(ref)
    np.testing.assert_array_equal(read_qtable(out / "qtable.csv"),
                                  read_qtable(reference_run / "qtable.csv"))


def _strip_wall(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_kill_minus_nine_mid_run_resumes_to_the_uninterrupted_run(reference_run, tmp_path):
    """Killed strictly mid-run (after an episode, before the last), the resumed run equals
    the uninterrupted one bit for bit: every episode's figures and the final Q-table."""
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "gaitcore", "train", "--episodes", "3", "--out", str(out),
           *TRAIN]
    kill_after_first_episode(cmd, out, timeout_s=300)
    done = runfolder.load_checkpoint(out)[0]["episodes_done"]
    assert 1 <= done < 3
    assert train_cli(out, 3, "--resume") == 0
    ref = json.loads((reference_run / "episodes.json").read_text())
    got = json.loads((out / "episodes.json").read_text())
    assert _strip_wall(got) == _strip_wall(ref)
    np.testing.assert_array_equal(read_qtable(out / "qtable.csv"),
                                  read_qtable(reference_run / "qtable.csv"))


def test_a_two_file_checkpoint_of_an_older_run_resumes(reference_run, tmp_path):
    """Run folders from before the one-file checkpoint (meta in checkpoint.json) resume."""
    out = tmp_path / "legacy"
    assert train_cli(out, 2) == 0
    meta, arrays = runfolder.load_checkpoint(out)
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=True, **arrays)
    (out / "checkpoint.npz").write_bytes(buf.getvalue())
    (out / "checkpoint.json").write_text(json.dumps(meta))
    assert train_cli(out, 3, "--resume") == 0
    assert not (out / "checkpoint.json").exists()
    ref = json.loads((reference_run / "episodes.json").read_text())
    assert _strip_wall(json.loads((out / "episodes.json").read_text())) == _strip_wall(ref)
    np.testing.assert_array_equal(read_qtable(out / "qtable.csv"),
                                  read_qtable(reference_run / "qtable.csv"))


def test_resume_with_other_settings_refused(reference_run, capsys):
    assert main(["train", "--episodes", "4", "--out", str(reference_run), *TRAIN,
                 "--alpha", "0.5", "--resume"]) == 2
    assert "other settings" in capsys.readouterr().err


def test_same_folder_without_resume_refused(reference_run, capsys):
    assert train_cli(reference_run, 4) == 2
    assert "--resume" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--backend", "nonsense"], "invalid choice"),
    (["--robot", "no_such_robot"], "--robot"),
    (["--alpha", "1.5"], "--alpha"),
    (["--episodes", "0"], "--episodes"),
])
def test_train_bad_input(tmp_path, capsys, args, message):
    base = {"--backend": "fixed", "--robot": "default", "--alpha": "0.3", "--episodes": "2"}
    base.update(dict(zip(args[::2], args[1::2])))
    argv = ["train", "--out", str(tmp_path / "bad"), "--no-progress", "--max-seconds", "2"]
    for k, v in base.items():
        argv += [k, v]
    try:
        rc = main(argv)
    except SystemExit as exc:   # argparse's own refusal of a choice
        rc = exc.code
    assert rc == 2
    assert message in capsys.readouterr().err


# --- walk ------------------------------------------------------------------------------------

def test_walk_with_a_learned_table(reference_run, tmp_path):
    out = tmp_path / "walk"
    assert main(["walk", "--backend", "fixed", "--qtable", str(reference_run / "qtable.csv"),
                 "--out", str(out), "--max-seconds", "2"]) == 0
    summary = json.loads((out / "walk.json").read_text())
    assert summary["backend"] == "fixed" and len(summary["episodes"]) == 1
    assert (out / "walk_paths.png").is_file() and (out / "walk.csv").is_file()


@pytest.mark.parametrize("content, message", [
    ("state,phi-7\n0,1\n", "not a gaitcore Q-table"),
    (None, "must hold 60 rows"),
    ("", "not a gaitcore Q-table"),
])
def test_walk_refuses_a_bad_qtable(tmp_path, capsys, content, message):
    path = tmp_path / "q.csv"
    if content is None:
        write_qtable(tmp_path, np.zeros((60, 9), dtype=np.int64))
        lines = (tmp_path / "qtable.csv").read_text().splitlines()
        path.write_text("\n".join(lines[:30]) + "\n")
    else:
        path.write_text(content)
    assert main(["walk", "--backend", "fixed", "--qtable", str(path),
                 "--out", str(tmp_path / "w")]) == 2
    assert message in capsys.readouterr().err


def test_walk_unknown_backend_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["walk", "--backend", "fpga", "--qtable", "x.csv", "--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--backend" in err and "invalid choice: 'fpga'" in err
    assert all(b in err for b in ("float", "fixed", "amaranth", "icarus", "verilator"))
    assert not any(tmp_path.iterdir())   # refused before anything was written


def test_walk_films(tmp_path, reference_run):
    import imageio.v3 as iio
    video = tmp_path / "w" / "walk.mp4"
    assert main(["walk", "--backend", "fixed", "--qtable", str(reference_run / "qtable.csv"),
                 "--out", str(tmp_path / "w"), "--max-seconds", "1", "--video",
                 str(video)]) == 0
    frames = iio.imread(video, index=None)
    # 30 frames per simulated second, 480 x 640, the robot's field in view.
    assert frames.shape[0] >= 25 and frames.shape[1:3] == (480, 640)
    assert frames[0].std() > 10
