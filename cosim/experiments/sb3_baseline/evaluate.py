"""Greedy evaluation episodes of a policy on the environment, with the figures of
docs/results.md: walking distance, lateral offset, mean path deviation, share at the target.

The figures are computed as the tabular learner's are (:mod:`...straight_walk.episode`): the
torso's path every control tick, its sideways position averaged over a gait cycle, distance
along x from start to end, offset from the line through the start along x.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from gaitcore.cosim.experiments.straight_walk.episode import sway_averaged

__all__ = ["OUTCOMES", "EVAL_SEED_BASE", "run_episode", "evaluate", "summarise"]

#: How an episode can end: the platform's end reasons, or the stride limit.
OUTCOMES = ("target", "danger", "fall", "timeout")
#: Evaluation episode i is reset with seed EVAL_SEED_BASE + i: every evaluation of a run
#: sees the same set-down errors and sensor noise, so its curve compares like with like.
EVAL_SEED_BASE = 1_000_000


def run_episode(env, act: Callable[[int], int], seed: int) -> dict:
    """One episode of ``env`` (a ``StraightWalkEnv``, wrapped or not) under ``act(obs)``."""
    base = env.unwrapped
    xy = []

    def record():
        xy.append(tuple(float(v) for v in base.walker.torso_xy()))

    obs, _ = env.reset(seed=int(seed))
    record()
    base.on_tick = record
    total, strides, outcome, terminated, truncated = 0.0, 0, "timeout", False, False
    try:
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(int(act(int(obs))))
            total += reward
            strides += 1
        if terminated:
            outcome = info["end_reason"] or "danger"
    finally:
        base.on_tick = None
    raw = np.asarray(xy, dtype=np.float64)
    path = np.column_stack([raw[:, 0], sway_averaged(raw, 2 * base.gait.ticks_gait)[:, 1]])
    line_y = base.field.start[1]
    return {"seed": int(seed), "outcome": outcome, "strides": strides,
            "t_s": float(info["t"]), "reward": float(total),
            "walking_distance_m": float(path[-1, 0] - path[0, 0]),
            "lateral_offset_m": float(abs(path[-1, 1] - line_y)),
            "mean_path_deviation_m": float(np.abs(path[:, 1] - line_y).mean()),
            "end_x_m": float(path[-1, 0]), "end_y_m": float(path[-1, 1])}


def evaluate(env, act: Callable[[int], int], episodes: int) -> list[dict]:
    """``episodes`` episodes with the run's fixed evaluation seeds."""
    return [run_episode(env, act, EVAL_SEED_BASE + i) for i in range(episodes)]


def summarise(rows: list[dict]) -> dict:
    """Success rate (share at the target) and the mean figures of evaluation episodes."""
    n = len(rows)
    out = {"episodes": n,
           "success_rate": sum(r["outcome"] == "target" for r in rows) / n}
    for o in OUTCOMES[1:]:
        out[f"{o}_rate"] = sum(r["outcome"] == o for r in rows) / n
    for k in ("walking_distance", "lateral_offset", "mean_path_deviation"):
        out[f"{k}_cm"] = 100 * float(np.mean([r[f"{k}_m"] for r in rows]))
    out["mean_strides"] = float(np.mean([r["strides"] for r in rows]))
    out["mean_reward"] = float(np.mean([r["reward"] for r in rows]))
    return out
