"""The deep-RL baseline: the shaped reward against the torso's positions, eq. 21 as the
default, the tabular side against hand counts, and a tiny PPO run end to end."""

import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO

from gaitcore.cosim.experiments.sb3_baseline import tabular
from gaitcore.cosim.experiments.sb3_baseline.settings import check_strides, make_settings
from gaitcore.cosim.experiments.sb3_baseline.train import train
from gaitcore.sim import ENV_ID  # importing gaitcore.sim registers the id

DOC_CSV = str(Path(__file__).resolve().parents[1] / "docs/results/default/episodes.csv")


def _eq21(info, reward_of_fall=0.0):
    """Eq. 21 from the step's info alone."""
    return {"target": 60.0 / info["t"], "danger": -1.0,
            "fall": reward_of_fall}.get(info["end_reason"] or "", 0.0)


def _walk(env, actions, seed):
    """(reset info, [(reward, info) of each step])."""
    _, info0 = env.reset(seed=seed)
    out = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((r, info))
        if term or trunc:
            break
    return info0, out


def test_eq21_stays_the_default_and_shaped_adds_the_potential_change():
    plain, shaped = gym.make(ENV_ID), gym.make(ENV_ID, reward="shaped")
    try:
        assert plain.unwrapped.reward == "eq21"
        field = plain.unwrapped.field
        # Hard right then straight: the robot leaves the line, so the offset term moves.
        actions = [0] * 4 + [4] * 60
        _, a = _walk(plain, actions, 3)
        info0, b = _walk(shaped, actions, 3)
        assert len(a) == len(b) > 5
        prev = info0["torso_xy"]
        offsets = []
        for (ra, ia), (rb, ib) in zip(a, b):
            # The reward changes nothing the robot does.
            assert ia["torso_xy"] == ib["torso_xy"] and ia["end_reason"] == ib["end_reason"]
            assert ra == pytest.approx(_eq21(ia), abs=1e-12)
            (x0, y0), (x1, y1) = prev, ib["torso_xy"]
            line = field.start[1]
            term = ((x1 - abs(y1 - line)) - (x0 - abs(y0 - line))) / field.cell
            assert rb == pytest.approx(_eq21(ib) + term, abs=1e-9)
            offsets.append(abs(y1 - line))
            prev = ib["torso_xy"]
        assert max(offsets) > 0.05  # the walk did leave the line: the offset term was tested
        assert any(r != 0 for r, _ in b[:-1])  # shaped is dense, eq. 21 is not
        assert all(r == 0 for r, _ in a[:-1])
    finally:
        plain.close()
        shaped.close()


def test_a_bad_reward_is_refused_naming_it():
    with pytest.raises(ValueError, match="reward must be one of"):
        gym.make(ENV_ID, reward="dense")
    with pytest.raises(ValueError, match="--reward must be one of"):
        make_settings(algo="ppo", seed=0, reward="dense", eval_every=5, eval_episodes=1)
    with pytest.raises(ValueError, match=r"--strides must be an integer in \[1, "):
        check_strides(0)
    with pytest.raises(ValueError, match=r"--eval-episodes must be an integer in \[1, 1000\]"):
        make_settings(algo="ppo", seed=0, reward="eq21", eval_every=5, eval_episodes=0)
    with pytest.raises(ValueError, match="--algo must be one of ppo, dqn"):
        make_settings(algo="a2c", seed=0, reward="eq21", eval_every=5,
                      eval_episodes=1)


def test_tabular_strides_to_a_success_rate(tmp_path):
    path = tmp_path / "episodes.csv"
    outcomes = ["danger", "target", "danger", "target", "target", "target"]
    decisions = [10, 20, 30, 40, 50, 60]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["episode", "outcome", "decisions"])
        w.writerows([i, o, d] for i, (o, d) in enumerate(zip(outcomes, decisions)))
    c = tabular.read_curve(path, window=2)
    assert c["strides"] == [10, 30, 60, 100, 150, 210]
    assert c["success_rate"] == [None, 0.5, 0.5, 0.5, 1.0, 1.0]
    assert tabular.strides_to_reach(c, 0.5) == 30
    assert tabular.strides_to_reach(c, 1.0) == 150
    assert tabular.strides_to_reach(c, 0.51) == 150
    assert tabular.success_at(c, 149) == 0.5 and tabular.success_at(c, 150) == 1.0
    assert tabular.success_at(c, 211) is None  # past the run's end
    with pytest.raises(ValueError, match="--tabular"):
        tabular.read_curve(tmp_path / "none.csv", window=2)


def test_a_tiny_ppo_run_writes_its_folder_and_resumes(tmp_path, monkeypatch):
    # Walks of at most 15 s (17 strides) keep the evaluations short.
    settings = make_settings(algo="ppo", seed=0, reward="shaped",
                             eval_every=64, eval_episodes=2, max_seconds=15.0,
                             tabular=DOC_CSV)
    out = tmp_path / "run"
    # Interrupt the run in its second stretch of training, after the checkpoint at 64.
    calls = []
    learn = PPO.learn

    def interrupted(self, *args, **kwargs):
        calls.append(self.num_timesteps)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return learn(self, *args, **kwargs)

    monkeypatch.setattr(PPO, "learn", interrupted)
    with pytest.raises(KeyboardInterrupt):
        train(settings, 128, out, progress=False)
    assert calls == [0, 64] and not (out / "summary.json").exists()
    with pytest.raises(ValueError, match="--resume"):
        train(settings, 128, out, progress=False)
    s = train(settings, 128, out, resume=True, progress=False)
    assert calls == [0, 64, 64]  # went on from the checkpoint
    for name in ("settings.json", "checkpoint.zip", "curve.json", "curve.csv",
                 "eval_episodes.csv", "train_episodes.csv", "summary.json", "report.md"):
        assert (out / name).is_file(), name
    assert (out / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    curve = json.loads((out / "curve.json").read_text())
    assert [r["strides"] for r in curve] == [0, 64, 128]
    with (out / "eval_episodes.csv").open(newline="") as f:
        evals = list(csv.DictReader(f))
    assert len(evals) == 6
    for row in curve:
        mine = [e for e in evals if int(e["trained_strides"]) == row["strides"]]
        assert len(mine) == 2
        # The same fixed seeds at every evaluation; the figures are the episodes' means.
        assert [int(e["seed"]) for e in mine] == [1_000_000, 1_000_001]
        assert row["success_rate"] == sum(e["outcome"] == "target" for e in mine) / 2
        assert row["walking_distance_cm"] == pytest.approx(
            100 * np.mean([float(e["walking_distance_m"]) for e in mine]))
        for e in mine:
            assert 0 < int(e["strides"]) <= 17 and 0 <= float(e["walking_distance_m"]) < 2.5
            # Evaluation is on eq. 21, whatever the training reward.
            assert float(e["reward"]) in (-1.0, 0.0) or e["outcome"] == "target"
    with (out / "train_episodes.csv").open(newline="") as f:
        trained = list(csv.DictReader(f))
    totals = [int(r["strides_total"]) for r in trained]
    assert totals == sorted(totals) and 0 < totals[-1] <= 128
    assert all(0 < int(r["strides"]) <= 17 for r in trained)
    # The walk under way at the interruption is not logged; every other stride is.
    assert totals[-1] - 17 < sum(int(r["strides"]) for r in trained) <= totals[-1]
    assert {r["outcome"] for r in trained} <= {"target", "danger", "fall", "timeout"}
    last_two = [r["outcome"] == "target" for r in trained[-2:]]
    assert s["training_episodes"]["success_last_window"] == sum(last_two) / 2

    # The tabular side comes from the documented run's CSV, counted here independently.
    with open(DOC_CSV, newline="") as f:
        doc = list(csv.DictReader(f))
    assert s["tabular"]["strides"] == sum(int(r["decisions"]) for r in doc)
    assert s["tabular"]["episodes"] == len(doc) == 300
    last = doc[200:]
    assert s["tabular"]["final_stage"]["success_rate"] == pytest.approx(
        sum(r["outcome"] == "target" for r in last) / len(last))
    assert s["strides_trained"] == 128 and s["final"] == curve[-1]
    assert "SB3 PPO" in (out / "report.md").read_text()

    # A finished run resumes to the same curve and trains no more; other settings are
    # refused.
    again = train(settings, 128, out, resume=True, progress=False)
    assert again["curve"] == s["curve"] and len(calls) == 3
    with pytest.raises(ValueError, match="other settings"):
        train({**settings, "seed": 1}, 128, out, resume=True, progress=False)
