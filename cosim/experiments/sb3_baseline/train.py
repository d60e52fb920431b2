"""A baseline run: train an SB3 agent for a budget of strides, evaluate its greedy policy
periodically, checkpoint after every evaluation, and report beside the tabular learner.

The run folder (``--out``) holds ``settings.json`` (a resume with other settings is
refused), ``checkpoint.zip`` (one file, written atomically after every evaluation: the SB3
model and, as ``state.json``, the curve so far and the training episodes), ``curve.json`` and
``curve.csv`` (one row per evaluation), ``eval_episodes.csv``, ``train_episodes.csv``,
``summary.json``, ``learning_curve.png`` and ``report.md``.

Evaluation runs on eq. 21 whatever the training reward, with the same seeds every time
(:data:`.evaluate.EVAL_SEED_BASE`); PPO evaluates when a rollout ends past the next
evaluation point, so its evaluations fall on multiples of its rollout length.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.sb3_baseline import report, tabular
from gaitcore.cosim.experiments.sb3_baseline.evaluate import evaluate, summarise
from gaitcore.cosim.experiments.sb3_baseline.settings import check_strides, make_env
from gaitcore.files import atomic_write_bytes, atomic_write_json

__all__ = ["CHECKPOINT", "hyperparameters", "train"]

CHECKPOINT = "checkpoint.zip"
#: PPO's rollout length: about ten walks of the protocol a rollout.
PPO_N_STEPS = 512


def hyperparameters(settings: dict) -> dict:
    """The agent's SB3 arguments (SB3's defaults but for the rollout and replay sizes, which
    suit a budget of some thousands of strides)."""
    if settings["algo"] == "ppo":
        n_steps = max(2, min(PPO_N_STEPS, settings["eval_every"]))
        return {"n_steps": n_steps, "batch_size": min(64, n_steps), "n_epochs": 10,
                "gamma": 0.99, "learning_rate": 3e-4, "ent_coef": 0.0}
    return {"buffer_size": 100_000, "learning_starts": 500,
            "exploration_fraction": 0.3, "exploration_final_eps": 0.05,
            "target_update_interval": 1000, "train_freq": 4, "gamma": 0.99,
            "learning_rate": 1e-4}


class _Progress(BaseCallback):
    """Counts strides on the bar and logs every training episode's end."""

    def __init__(self, bar, episodes: list):
        super().__init__()
        self.bar, self.episodes = bar, episodes

    def _on_step(self) -> bool:
        self.bar.update(1)
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done:
                timeout = info.get("TimeLimit.truncated", False)
                self.episodes.append({
                    "episode": len(self.episodes), "strides_total": int(self.num_timesteps),
                    "strides": int(info["strides"]),
                    "outcome": "timeout" if timeout else (info["end_reason"] or "danger")})
        return True


def _save(out: Path, model, state: dict) -> None:
    buf = io.BytesIO()
    model.save(buf)
    z = io.BytesIO()
    with zipfile.ZipFile(z, "w", zipfile.ZIP_DEFLATED) as f:
        f.writestr("model.zip", buf.getvalue())
        f.writestr("state.json", json.dumps(state))
    atomic_write_bytes(out / CHECKPOINT, z.getvalue())


def _load(out: Path, env, algo: str):
    with zipfile.ZipFile(out / CHECKPOINT) as f:
        state = json.loads(f.read("state.json"))
        model = {"ppo": PPO, "dqn": DQN}[algo].load(io.BytesIO(f.read("model.zip")),
                                                     env=env, device="cpu")
    return model, state


def train(settings: dict, strides: int, out: Path, *, resume: bool = False,
          progress: bool = True) -> dict:
    """Run (or go on with) the baseline in ``out`` up to ``strides`` strides of training (a
    resumed run past them trains no more); returns the summary."""
    out = Path(out)
    budget = check_strides(strides)
    # Read the tabular run first: a bad --tabular fails before any training.
    curve_tab = tabular.read_curve(settings["tabular"], settings["eval_episodes"])
    runfolder.prepare(out, settings, resume)
    resuming = (out / CHECKPOINT).exists()
    # One thread: the machine is shared, and the networks are small.
    torch.set_num_threads(1)
    env, eval_env = make_env(settings), make_env(settings, reward="eq21")
    try:
        if resuming:
            model, state = _load(out, env, settings["algo"])
            # Deterministic from the checkpoint on, though not the uninterrupted run.
            model.set_random_seed(settings["seed"] + model.num_timesteps)
        else:
            cls = {"ppo": PPO, "dqn": DQN}[settings["algo"]]
            model = cls("MlpPolicy", env, seed=settings["seed"], device="cpu", verbose=0,
                        **hyperparameters(settings))
            state = {"curve": [], "eval_episodes": [], "train_episodes": [], "wall_s": 0.0}
        bar = tqdm(total=budget, initial=min(model.num_timesteps, budget), unit="stride",
                   desc=f"{settings['algo']} {settings['reward']}", disable=not progress)
        callback = _Progress(bar, state["train_episodes"])
        t0 = time.monotonic() - state["wall_s"]

        def act(obs: int) -> int:
            action, _ = model.predict(np.array(obs), deterministic=True)
            return int(action)

        with bar:
            while True:
                n = int(model.num_timesteps)
                if not state["curve"] or state["curve"][-1]["strides"] < n:
                    rows = evaluate(eval_env, act, settings["eval_episodes"])
                    state["eval_episodes"] += [{"trained_strides": n, **r} for r in rows]
                    state["curve"].append({"strides": n,
                                           "train_episodes": len(state["train_episodes"]),
                                           "wall_s": round(time.monotonic() - t0, 1),
                                           **summarise(rows)})
                    state["wall_s"] = time.monotonic() - t0
                    _save(out, model, state)
                    _write_tables(out, state)
                    bar.set_postfix(success=f"{state['curve'][-1]['success_rate']:.0%}")
                if n >= budget:
                    break
                nxt = min(budget, (n // settings["eval_every"] + 1) * settings["eval_every"])
                model.learn(total_timesteps=nxt - n, reset_num_timesteps=False,
                            callback=callback)
    finally:
        env.close()
        eval_env.close()
    summary = report.summary(settings, budget, state, curve_tab, hyperparameters(settings))
    atomic_write_json(out / "summary.json", summary)
    report.plot(out / "learning_curve.png", state, curve_tab, settings)
    report.write_report(out, summary)
    return summary


def _write_tables(out: Path, state: dict) -> None:
    runfolder.write_rows(out, state["curve"], list(state["curve"][0]), stem="curve")
    for stem in ("eval_episodes", "train_episodes"):
        if state[stem]:
            runfolder.write_csv(out / f"{stem}.csv", state[stem], list(state[stem][0]))
