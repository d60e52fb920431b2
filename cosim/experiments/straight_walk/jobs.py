"""Walks of the straight-walk experiment as closed-loop jobs: one coroutine, every backend.

A job is plain data (JSON): which robot, how many episodes, which seed, which Q-table and
exploration rate.  This module is the job module of :mod:`gaitcore.cosim.loop.backends`:
:func:`run` runs a job on any port — a model, the Amaranth simulator of the top-level core,
or its Verilog under cocotb, where it runs inside the cocotb test with MuJoCo in the same
process — and returns per-episode metrics, the actions, optionally every servo command, and
the final Q-table (with ``record_tables``, the table after every episode too), so that
backends can be compared bit for bit.  :func:`walk_on` runs a
job on a backend by name.
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np

from gaitcore.cosim.experiments.straight_walk import settings as run_settings
from gaitcore.cosim.experiments.straight_walk.episode import run_episode
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.loop.backends import run_backend
from gaitcore.sim.humanoid.render import caption
from gaitcore.sim.humanoid.walker import WALK_GAIT

__all__ = ["walk_on", "run", "controller_config", "VideoRecorder"]


def walk_on(backend: str, job: dict) -> dict:
    """Run the walk ``job`` on ``backend`` (``float``, ``fixed``, ``amaranth``, ``icarus``,
    ``verilator``); return :func:`run`'s result."""
    return run_backend(backend, dict(job, module=__name__))


def controller_config(job: dict):
    """The controller a job runs: its run settings, at the job's exploration rate."""
    return run_settings.controller_config(job["settings"], job.get("epsilon", 0.0))


async def run(port, job: dict) -> dict:
    """The job on ``port``: its episodes, then the final table."""
    t0 = time.perf_counter()
    await port.configure()
    if job.get("qtable") is not None:
        await port.load_table(np.array(job["qtable"], dtype=np.int64))
    await port.set_epsilon(float(job.get("epsilon", 0.0)))
    video = job.get("video")
    plant = Plant(run_settings.robot_instance(job["settings"]["robot"]), WALK_GAIT,
                  render_size=(480, 640) if video else None,
                  field=run_settings.field_of(job["settings"]),
                  **run_settings.plant_state(job["settings"]))
    recorder = VideoRecorder(plant, video, label=job.get("label", "")) if video else None
    rows, actions, goals, paths, tables = [], [], [], [], []
    progress = job.get("progress")
    if progress:
        # The simulator process writes how far it is, for the launching process's bar.
        def report():
            if plant.walker.ticks % 50 == 0:
                with open(progress, "w") as f:
                    f.write(str(plant.walker.ticks))
        previous = plant.on_tick

        def on_tick():
            report()
            if previous is not None:
                previous()
        plant.on_tick = on_tick
    t_walk = time.perf_counter()
    try:
        for ep in range(int(job.get("episodes", 1))):
            seed = run_settings.episode_seed(job["settings"], ep)
            res = await run_episode(plant, port, ep, seed,
                                    max_ticks=int(job.get("max_ticks", 6000)),
                                    carry_back=bool(job.get("carry_back", False)),
                                    record_goals=bool(job.get("record_goals", False)))
            rows.append(res.row())
            actions.append(np.array(res.actions, dtype=np.int64).reshape(-1, 4))
            paths.append(res.path)
            if res.goals is not None:
                goals.append(res.goals)
            if job.get("record_tables"):
                tables.append(np.asarray(await port.dump_table(), dtype=np.int64))
    finally:
        episodes_s = time.perf_counter() - t_walk
        if recorder is not None:
            recorder.close()
        plant.close()
    q = await port.dump_table()
    return {"rows": rows, "actions": actions, "goals": goals, "paths": paths,
            "tables": tables, "q": np.asarray(q, dtype=np.int64),
            "tick_cycles": np.array(getattr(port, "tick_cycles", []), dtype=np.int64),
            "wall_s": time.perf_counter() - t0, "episodes_s": episodes_s}


class VideoRecorder:
    """Films the plant's overview camera at ``fps`` frames per simulated second (MP4,
    written to a temporary file and renamed when complete)."""

    def __init__(self, plant, path, fps: int = 30, label: str = ""):
        import imageio.v2 as imageio  # the optional plots extra, needed only to film

        self.plant, self.path, self.label = plant, str(path), label
        folder = os.path.dirname(self.path) or "."
        fd, self.tmp = tempfile.mkstemp(prefix=".walk.", suffix=".mp4", dir=folder)
        os.close(fd)
        self.writer = imageio.get_writer(self.tmp, fps=fps, codec="libx264", quality=7,
                                         macro_block_size=16)
        self.dt = 1.0 / fps
        self.next = 0.0
        plant.on_tick = self.shoot

    def shoot(self) -> None:
        data = self.plant.data
        if data.time + 1e-9 < self.next:
            return
        self.next = data.time + self.dt
        p = self.plant.platform
        s = self.plant.field.nearest_state(*p.reading)
        text = (f"{self.label}  t={p.elapsed:5.1f} s  s={s:2d}  x={p.reading[0] * 100:5.1f} cm"
                f"  y={p.reading[1] * 100:5.1f} cm")
        self.writer.append_data(caption(self.plant.frame().copy(), text))

    def close(self) -> None:
        self.writer.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, 0o666 & ~umask)     # mkstemp made it private
        os.replace(self.tmp, self.path)
        self.plant.on_tick = None
