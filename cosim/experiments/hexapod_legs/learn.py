"""Paper 003's leg level learning to walk: training runs over seeds, greedy evaluations and
the baselines they are measured against (``gaitcore hexapod learn``).

A run: fresh agents (:class:`~gaitcore.golden.hexapod.learning.LegLearners`, bit-true by
default), ``iterations`` of epsilon-greedy learning on the MuJoCo hexapod from a standing
start (falls reset the robot in place, Algorithms 1-2), then the robot is stood up again and
walks ``eval_iterations`` greedily with learning off.  Measured per run: the training
reward per leg and iteration in ten equal blocks, falls per block, and of the greedy walk
its reward per leg and iteration, falls, distance (centre of gravity along x, m) and
whether it is Table 5's tripod (every iteration after the second one of the two tripod rows,
alternating).  Baselines on the same evaluation length: the tripod reference, legs choosing
at random (numpy, seeded) and untrained agents (greedy on an empty table).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.hexapod.learning import LEG_PARAMS, LegLearners
from gaitcore.golden.learner import LearnerParams
from gaitcore.sim.hexapod.legs import (TRIPOD_ACTIONS, EpisodeRecord, LegPlant,
                                       run_iterations, tripod_policy)

__all__ = ["LearnRun", "is_tripod", "evaluation", "learning_run", "baselines",
           "learning_sweep"]

N_BLOCKS = 10


@dataclass(frozen=True)
class LearnRun:
    """Settings of one training run: learner parameters, training and evaluation lengths
    (iterations, multiples of 10 and at least 10 for the training), bit-true or float."""

    params: LearnerParams = LEG_PARAMS
    iterations: int = 2000
    eval_iterations: int = 40
    bit_true: bool = True

    def __post_init__(self):
        if not isinstance(self.params, LearnerParams):
            raise ValueError(f"params must be a LearnerParams, got {self.params!r}")
        for name, lo in (("iterations", N_BLOCKS), ("eval_iterations", 4)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= 1_000_000:
                raise ValueError(f"{name} must be an integer in [{lo}, 1000000], got {v!r}")
        if self.iterations % N_BLOCKS:
            raise ValueError(f"iterations must be a multiple of {N_BLOCKS}, "
                             f"got {self.iterations}")


def is_tripod(actions: np.ndarray) -> bool:
    """Table 5's alternation from the third iteration on (either row first)."""
    rows = [tuple(r) for r in np.asarray(actions)[2:]]
    return bool(rows) and all(r in TRIPOD_ACTIONS for r in rows) and all(
        a != b for a, b in zip(rows, rows[1:]))


def evaluation(rec: EpisodeRecord) -> dict:
    """A greedy walk's figures."""
    return {"reward_per_leg_iteration": float(rec.rewards.mean()),
            "falls": int(rec.fell.sum()), "distance_m": float(rec.poses[-1, 0]),
            "tripod": is_tripod(rec.actions)}


def learning_run(plant: LegPlant, run: LearnRun, seed: int) -> dict:
    """Train fresh agents on ``plant`` and evaluate them greedily."""
    t0 = time.perf_counter()
    plant.reset()
    agents = LegLearners(run.params, seed=seed, bit_true=run.bit_true)
    train = run_iterations(plant, run.iterations, agents)
    plant.reset()
    greedy = run_iterations(plant, run.eval_iterations, agents, learn=False)
    blocks = train.rewards.reshape(N_BLOCKS, -1, train.rewards.shape[1])
    return {"seed": seed, "seconds": round(time.perf_counter() - t0, 2),
            "train_reward_blocks": [round(float(b.mean()), 4) for b in blocks],
            "train_falls_blocks": [int(f.sum()) for f in train.fell.reshape(N_BLOCKS, -1)],
            "greedy": evaluation(greedy)}


def baselines(plant: LegPlant, eval_iterations: int, seed: int = 0) -> dict:
    """The tripod reference, random legs and untrained agents, ``eval_iterations`` each."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, kw in (("tripod", {"policy": tripod_policy}),
                     ("random", {"policy": lambda k, s: tuple(rng.integers(0, 2, 6))}),
                     ("untrained", {"learners": LegLearners(seed=seed), "learn": False})):
        plant.reset()
        out[name] = evaluation(run_iterations(plant, eval_iterations, **kw))
    return out


def _summary(runs: list[dict]) -> dict:
    g = [r["greedy"] for r in runs]
    rew = np.array([x["reward_per_leg_iteration"] for x in g])
    dist = np.array([x["distance_m"] for x in g])
    return {"runs": len(runs), "tripod_share": float(np.mean([x["tripod"] for x in g])),
            "no_fall_share": float(np.mean([x["falls"] == 0 for x in g])),
            "greedy_reward_mean": float(rew.mean()), "greedy_reward_sd": float(rew.std()),
            "greedy_reward_min": float(rew.min()), "distance_m_mean": float(dist.mean()),
            "distance_m_sd": float(dist.std())}


def learning_sweep(runs: dict[str, LearnRun], seeds, plant: LegPlant | None = None,
                   progress=None) -> dict:
    """Every named setting over every seed, with the baselines and a summary per setting."""
    plant = LegPlant() if plant is None else plant
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must name at least one seed")
    out = {"baselines": baselines(plant, next(iter(runs.values())).eval_iterations),
           "settings": {}}
    for name, run in runs.items():
        res = []
        for s in seeds:
            res.append(learning_run(plant, run, s))
            if progress is not None:
                progress(name, res[-1])
        p = run.params
        out["settings"][name] = {
            "algorithm": p.algorithm.name, "alpha": p.alpha, "gamma": p.gamma, "lambda": p.lam,
            "epsilon": p.epsilon, "trace_mode": p.trace_mode.name,
            "iterations": run.iterations, "eval_iterations": run.eval_iterations,
            "bit_true": run.bit_true, "summary": _summary(res), "runs": res}
    return out
