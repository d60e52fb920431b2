"""Learning to walk straight (paper 000): Q-learning in closed loop with the MuJoCo humanoid.

A run lives in its run folder (:mod:`gaitcore.cosim.experiments.runfolder`): the settings
(``settings.json``, and ``run.toml`` to repeat the run: :mod:`.config`),
a one-file checkpoint after every episode (the learner's table and LFSR, and the episodes
done), ``episodes.csv`` / ``episodes.json`` (per-episode metrics), the final ``qtable.csv``,
the plots and ``report.md`` (:mod:`.report`).  An interrupted run (Ctrl-C or ``kill -9``)
resumes and loses at most the episode in flight: every episode is a function of the
checkpoint and the episode's own seed (an episode begins with the timer at 0 and no
traces), so a resumed run equals an uninterrupted one.

The training loop is a closed-loop job (:mod:`gaitcore.cosim.loop.backends`; this module is
its job module), so it runs on every backend: the models, the Amaranth simulator of the
top-level core, or its Verilog on Icarus or Verilator, where the loop, the plant and the
checkpoints run inside the cocotb test.  On the hardware backends the core learns and a
bit-true shadow (:class:`gaitcore.cosim.loop.shadow.ShadowedPort`) is held to it at every
tick and at every table read; the checkpoint's LFSR comes from the shadow, and a resumed
run writes it back into the core's seed register with the table.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.config import write_run_toml
from gaitcore.cosim.experiments.straight_walk.episode import run_episode
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.experiments.straight_walk.report import write_report
from gaitcore.cosim.experiments.straight_walk.settings import (
    LEGACY_SETTINGS, MAX_EPISODES, check_settings, episode_seed, epsilon_at, field_of,
    actions_of, plant_state, robot_instance, write_qtable)
from gaitcore.cosim.experiments.straight_walk.settings import \
    controller_config as run_controller
from gaitcore.cosim.loop.backends import run_backend
from gaitcore.cosim.loop.ports import ModelPort
from gaitcore.cosim.loop.shadow import ShadowedPort
from gaitcore.sim.humanoid.walker import WALK_GAIT

__all__ = ["train", "METRIC_KEYS", "save_checkpoint", "controller_config", "run"]

#: Columns of ``episodes.csv`` (``episodes.json`` holds them too).
METRIC_KEYS = ("episode", "outcome", "walking_distance_m", "lateral_offset_m",
               "mean_path_deviation_m", "reward", "decisions", "duration_s", "ticks",
               "epsilon", "start_x_m", "start_y_m", "end_x_m", "end_y_m", "wall_s")


def save_checkpoint(out: Path, learner, episodes_done: int, rows: list[dict],
                    paths: list[np.ndarray]) -> None:
    """The checkpoint after ``episodes_done`` episodes: the learner's table and LFSR (what
    the next episode starts from), with its timer and traces for the record."""
    trace = np.array(getattr(learner, "trace_list", []), dtype=np.float64).reshape(-1, 3)
    runfolder.save_checkpoint(out, {
        "episodes_done": episodes_done, "timer": int(learner.timer),
        "lfsr": int(learner.lfsr), "rows": rows}, {
        "q": np.asarray(learner.q), "trace": trace,
        "paths": np.array(paths, dtype=object) if paths else np.zeros(0)})


def train(settings: dict, episodes: int, out: Path, resume: bool = False,
          progress: bool = True, log=print) -> list[dict]:
    """Run (or resume) a training run of ``episodes`` episodes into the run folder ``out``
    on the run's backend; return the per-episode rows."""
    check_settings(settings)
    if not 1 <= episodes <= MAX_EPISODES:
        raise ValueError(f"--episodes must be in [1, {MAX_EPISODES}], got {episodes}")
    out = Path(out)
    resuming = runfolder.prepare(out, settings, resume, defaults=LEGACY_SETTINGS)
    write_run_toml(out, settings, episodes)
    job = {"module": __name__, "settings": settings, "episodes": int(episodes),
           "out": str(out.resolve()), "show_progress": bool(progress),
           "max_ticks": int(settings["max_seconds"] * WALK_GAIT.tick_rate),
           "progress_total": int(episodes), "progress_unit": "episode"}
    if resuming:
        meta, _ = runfolder.load_checkpoint(out)
        job.update(resume=True, lfsr=int(meta["lfsr"]), progress_initial=meta["episodes_done"])
        log(f"resuming {out} after episode {meta['episodes_done']}")
    result = run_backend(settings["backend"], job)
    meta, z = runfolder.load_checkpoint(out)
    rows = meta["rows"]
    paths = list(z["paths"]) if z["paths"].size else []
    q = np.asarray(result["q"], dtype=np.int64)
    write_qtable(out, q, actions_of(settings))
    write_report(out, rows, paths, q, settings)
    return rows


def controller_config(job: dict):
    """The run's controller; on a resume, its LFSR where the checkpoint left it."""
    return run_controller(job["settings"], job["settings"]["epsilon"], lfsr=job.get("lfsr"))


async def run(port, job: dict) -> dict:
    """The training job on ``port``: the episodes not yet in the run folder, each
    checkpointed as it ends; returns the final table (``q``)."""
    settings, out = job["settings"], Path(job["out"])
    if isinstance(port, ModelPort):
        learning = port
    else:
        # Hundreds of episodes of thousands of ticks: no per-tick clock list.
        port.keep_tick_cycles = False
        learning = ShadowedPort(port, ModelPort("fixed", controller_config(job)))
    await learning.configure()
    rows, paths, done = [], [], 0
    if job.get("resume"):
        meta, z = runfolder.load_checkpoint(out)
        done, rows = meta["episodes_done"], meta["rows"]
        paths = list(z["paths"]) if z["paths"].size else []
        if isinstance(port, ModelPort):
            # The model's own table, exactly (the float model's is not quantised).
            port.learner.q = z["q"].astype(port.learner.q.dtype).copy()
        else:
            await learning.load_table(z["q"].astype(np.int64))
    plant = Plant(robot_instance(settings["robot"]), WALK_GAIT, tracking=settings["tracking"],
                  field=field_of(settings), **plant_state(settings))
    reporter = _Progress(job, done, out.name)
    try:
        for ep in range(done, int(job["episodes"])):
            eps = epsilon_at(settings, ep)
            await learning.set_epsilon(eps)
            t0 = time.perf_counter()
            res = await run_episode(plant, learning, ep, episode_seed(settings, ep),
                                    max_ticks=int(job["max_ticks"]),
                                    carry_back=settings["carry_back"])
            if learning is not port:
                await learning.dump_table()      # held to the shadow's after every episode
            row = res.row()
            row["epsilon"] = eps
            row["wall_s"] = round(time.perf_counter() - t0, 3)
            rows.append(row)
            paths.append(res.path[::5].astype(np.float32))
            save_checkpoint(out, learning.learner, ep + 1, rows, paths)
            runfolder.write_rows(out, rows, METRIC_KEYS)
            reporter.episode_done(row)
    finally:
        reporter.close()
        plant.close()
    return {"rows": rows, "q": np.asarray(await learning.dump_table(), dtype=np.int64)}


class _Progress:
    """Episodes done: a bar here (a model, the Amaranth simulator), or the count in the
    job's progress file for the launcher's bar (a simulator process)."""

    def __init__(self, job: dict, done: int, name: str):
        self.file = job.get("progress")
        self.done = done
        self.bar = tqdm(total=int(job["episodes"]), initial=done, unit="episode",
                        desc=f"train {name}",
                        disable=bool(self.file) or not job.get("show_progress", True))

    def episode_done(self, row: dict) -> None:
        self.done += 1
        if self.file:
            Path(self.file).write_text(str(self.done))
        self.bar.set_postfix(outcome=row["outcome"], x=f"{row['walking_distance_m']:.2f}",
                             dy=f"{row['lateral_offset_m']:.3f}")
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()
