"""Learning to walk straight (paper 000): Q-learning in closed loop with the MuJoCo humanoid.

A run lives in its run folder (:mod:`gaitcore.cosim.experiments.runfolder`): the settings,
a one-file checkpoint after every episode (the learner's table, traces, timer and LFSR, and
the episodes done), ``episodes.csv`` / ``episodes.json`` (per-episode metrics), the final
``qtable.csv``, the plots and ``report.md`` (:mod:`.report`).  An interrupted run (Ctrl-C
or ``kill -9``) resumes and loses at most the episode in flight: every episode is a function
of the checkpoint and the episode's own seed, so a resumed run equals an uninterrupted one.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.episode import run_episode
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.experiments.straight_walk.report import write_report
from gaitcore.cosim.experiments.straight_walk.settings import (
    LEGACY_TARGET_BAND_CM, TRAIN_BACKENDS, controller_config, episode_seed, epsilon_at,
    field_of, robot_instance, write_qtable)
from gaitcore.cosim.loop.ports import ModelPort, run_sync
from gaitcore.sim.humanoid.walker import WALK_GAIT

__all__ = ["train", "METRIC_KEYS", "save_checkpoint", "load_checkpoint"]

#: Columns of ``episodes.csv`` (``episodes.json`` holds them too).
METRIC_KEYS = ("episode", "outcome", "walking_distance_m", "lateral_offset_m",
               "mean_path_deviation_m", "reward", "decisions", "duration_s", "ticks",
               "epsilon", "start_x_m", "start_y_m", "end_x_m", "end_y_m", "wall_s")


def save_checkpoint(out: Path, learner, episodes_done: int, rows: list[dict],
                    paths: list[np.ndarray]) -> None:
    trace = np.array(getattr(learner, "trace_list", []), dtype=np.float64).reshape(-1, 3)
    runfolder.save_checkpoint(out, {
        "episodes_done": episodes_done, "timer": int(learner.timer),
        "lfsr": int(learner.lfsr), "rows": rows}, {
        "q": np.asarray(learner.q), "trace": trace,
        "paths": np.array(paths, dtype=object) if paths else np.zeros(0)})


def load_checkpoint(out: Path, learner):
    meta, z = runfolder.load_checkpoint(out)
    learner.q = z["q"].astype(learner.q.dtype).copy()
    if hasattr(learner, "trace_list"):
        learner.trace_list = [[int(s), int(a), type(learner.q.flat[0].item())(e)]
                              for s, a, e in z["trace"]]
    paths = list(z["paths"]) if z["paths"].size else []
    learner.timer = meta["timer"]
    learner.lfsr = meta["lfsr"]
    return meta["episodes_done"], meta["rows"], paths


def train(settings: dict, episodes: int, out: Path, resume: bool = False,
          progress: bool = True, log=print) -> list[dict]:
    """Run (or resume) a training run of ``episodes`` episodes into the run folder ``out``;
    return the per-episode rows."""
    if settings["backend"] not in TRAIN_BACKENDS:
        raise ValueError(f"--backend: training runs on {', '.join(TRAIN_BACKENDS)} (the "
                         f"hardware backends are bit-identical to fixed and run with "
                         f"`gaitcore walk`); got {settings['backend']!r}")
    if not 1 <= episodes <= 100_000:
        raise ValueError(f"--episodes must be in [1, 100000], got {episodes}")
    out = Path(out)
    instance = robot_instance(settings["robot"])
    resuming = runfolder.prepare(out, settings, resume,
                                 defaults={"target_band_cm": LEGACY_TARGET_BAND_CM})
    port = ModelPort(settings["backend"], controller_config(settings, settings["epsilon"]))
    rows: list[dict] = []
    paths: list[np.ndarray] = []
    done = 0
    if resuming:
        done, rows, paths = load_checkpoint(out, port.learner)
        log(f"resuming {out} after episode {done}")
    plant = Plant(instance, WALK_GAIT, tracking=settings["tracking"], field=field_of(settings))
    tick_hz = WALK_GAIT.tick_rate
    bar = tqdm(total=episodes, initial=done, unit="episode", desc=f"train {out.name}",
               disable=not progress)
    try:
        for ep in range(done, episodes):
            eps = epsilon_at(settings, ep)
            port.learner.set_params(replace(port.learner.params, epsilon=eps))
            t0 = time.perf_counter()
            res = run_sync(run_episode(plant, port, ep, episode_seed(settings, ep),
                                       max_ticks=int(settings["max_seconds"] * tick_hz),
                                       carry_back=settings["carry_back"]))
            row = res.row()
            row["epsilon"] = eps
            row["wall_s"] = round(time.perf_counter() - t0, 3)
            rows.append(row)
            paths.append(res.path[::5].astype(np.float32))
            save_checkpoint(out, port.learner, ep + 1, rows, paths)
            runfolder.write_rows(out, rows, METRIC_KEYS)
            bar.set_postfix(outcome=row["outcome"], x=f"{row['walking_distance_m']:.2f}",
                            dy=f"{row['lateral_offset_m']:.3f}")
            bar.update(1)
    finally:
        bar.close()
        plant.close()
    write_qtable(out, port.q_codes())
    write_report(out, rows, paths, port.q_codes(), settings)
    return rows
