"""Hardware-in-the-loop jobs: the same coroutine on every backend.

A job is plain data (JSON): which robot, how many episodes, which seed, which Q-table and
exploration rate.  :func:`walk_job` runs it on any port — a model (:class:`ModelPort`), the
Amaranth simulator of the top-level core, or its Verilog under cocotb, where it runs inside
the cocotb test with MuJoCo in the same process — and returns per-episode metrics, the
actions, optionally every servo command, and the final Q-table, so that backends can be
compared bit for bit.
"""

from __future__ import annotations

import io
import json
import time

import numpy as np

from gaitcore.files import atomic_write_bytes

__all__ = ["walk_job", "run_backend", "save_result", "load_result", "BACKENDS",
           "job_config"]

BACKENDS = ("float", "fixed", "amaranth", "icarus", "verilator")


def job_config(job: dict):
    from gaitcore.cosim.train import controller_config
    return controller_config(job["settings"], job.get("epsilon", 0.0))


async def walk_job(port, job: dict) -> dict:
    from gaitcore.cosim.loop import run_episode
    from gaitcore.cosim.plant import Plant
    from gaitcore.cosim.train import episode_seed, field_of, robot_instance
    from gaitcore.sim.humanoid.walker import WALK_GAIT

    t0 = time.perf_counter()
    await port.configure()
    if job.get("qtable") is not None:
        await port.load_table(np.array(job["qtable"], dtype=np.int64))
    await port.set_epsilon(float(job.get("epsilon", 0.0)))
    video = job.get("video")
    plant = Plant(robot_instance(job["settings"]["robot"]), WALK_GAIT,
                  render_size=(480, 640) if video else None, field=field_of(job["settings"]))
    recorder = VideoRecorder(plant, video, label=job.get("label", "")) if video else None
    rows, actions, goals, paths = [], [], [], []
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
    try:
        for ep in range(int(job.get("episodes", 1))):
            res = await run_episode(plant, port, ep, episode_seed(job["settings"], ep),
                                    max_ticks=int(job.get("max_ticks", 6000)),
                                    carry_back=bool(job.get("carry_back", False)),
                                    record_goals=bool(job.get("record_goals", False)))
            rows.append(res.row())
            actions.append(np.array(res.actions, dtype=np.int64).reshape(-1, 4))
            paths.append(res.path)
            if res.goals is not None:
                goals.append(res.goals)
    finally:
        if recorder is not None:
            recorder.close()
        plant.close()
    q = await port.dump_table()
    return {"rows": rows, "actions": actions, "goals": goals, "paths": paths,
            "q": np.asarray(q, dtype=np.int64), "wall_s": time.perf_counter() - t0}


class VideoRecorder:
    """Films the plant's overview camera at ``fps`` frames per simulated second (MP4,
    written to a temporary file and renamed when complete)."""

    def __init__(self, plant, path, fps: int = 30, label: str = ""):
        import os
        import tempfile

        import imageio.v2 as imageio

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
        from gaitcore.sim.render import _caption

        data = self.plant.data
        if data.time + 1e-9 < self.next:
            return
        self.next = data.time + self.dt
        p = self.plant.platform
        s = self.plant.field.nearest_state(*p.reading)
        text = (f"{self.label}  t={p.elapsed:5.1f} s  s={s:2d}  x={p.reading[0] * 100:5.1f} cm"
                f"  y={p.reading[1] * 100:5.1f} cm")
        self.writer.append_data(_caption(self.plant.frame().copy(), text))

    def close(self) -> None:
        import os
        self.writer.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, 0o666 & ~umask)     # mkstemp made it private
        os.replace(self.tmp, self.path)
        self.plant.on_tick = None


def run_backend(backend: str, job: dict) -> dict:
    """Run ``job`` on a backend by name; return :func:`walk_job`'s result."""
    from gaitcore.cosim.loop import ModelPort, run_sync

    if backend not in BACKENDS:
        raise ValueError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend in ("float", "fixed"):
        return run_sync(walk_job(ModelPort(backend, job_config(job)), job))
    if backend == "amaranth":
        from gaitcore.cosim.hw_port import run_in_amaranth
        return run_in_amaranth(job_config(job), lambda port: walk_job(port, job),
                               configure=False)
    from gaitcore.cosim.hw_cocotb import run_job
    return run_job(backend, job)


def save_result(path, result: dict) -> None:
    buf = io.BytesIO()
    arrays = {"q": result["q"]}
    for key in ("actions", "goals", "paths"):
        for k, a in enumerate(result[key]):
            arrays[f"{key}_{k}"] = np.asarray(a)
    meta = {"rows": result["rows"], "wall_s": result["wall_s"],
            "counts": {key: len(result[key]) for key in ("actions", "goals", "paths")}}
    np.savez(buf, meta=np.array(json.dumps(meta)), **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_result(path) -> dict:
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        out = {"rows": meta["rows"], "wall_s": meta["wall_s"], "q": z["q"]}
        for key, n in meta["counts"].items():
            out[key] = [z[f"{key}_{k}"] for k in range(n)]
    return out
