"""Run a sweep's points on a Dask cluster, resumably.

The sweep folder holds ``sweep.json`` (the spec's identity and its points: a resume must
find the same) and one run folder per point, named by :func:`.spec.point_name`.  A point's
task (:func:`run_point`, run on a Dask worker) writes ``sweep-started.json`` when it
begins, runs the experiment into its folder, and writes ``sweep-done.json`` (its figures)
last, atomically: a point with that marker is finished and a resume skips it; a point
without it is run again, and the experiment resumes it from its own checkpoint.  A point
that raises writes ``sweep-error.txt`` (the traceback) and is a failed row of the
results; the other points go on.  A resume runs failed points again.

The cluster is a :class:`distributed.LocalCluster` (one single-threaded worker process
per core by default) or a running scheduler's address; both are driven by one
:class:`distributed.Client`.  A remote cluster's workers need gaitcore installed and the
sweep folder at the same path (a shared file system): they write the run folders.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import time
import traceback
import uuid
from pathlib import Path

from tqdm import tqdm

from gaitcore.cosim.experiments.sweep import registry
from gaitcore.cosim.experiments.sweep.results import write_results
from gaitcore.cosim.experiments.sweep.spec import Point, Sweep, read_spec
from gaitcore.files import atomic_write_json, atomic_write_text, ensure_out_dir

__all__ = ["run_sweep", "run_point", "SWEEP_FILE", "DONE_FILE", "STARTED_FILE",
           "ERROR_FILE", "default_workers"]

SWEEP_FILE = "sweep.json"
DONE_FILE = "sweep-done.json"
STARTED_FILE = "sweep-started.json"
ERROR_FILE = "sweep-error.txt"


def default_workers() -> int:
    """One worker per core this process may run on (every core where that is unknown)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def run_point(experiment: str, point: dict, sweep_dir: str) -> dict:
    """A Dask task: run one point into its run folder; return its result row's status,
    figures and wall time.  An exception is caught and recorded, never raised."""
    folder = Path(sweep_dir) / point["name"]
    t0 = time.time()
    base = {"name": point["name"], "values": point["values"], "run_seed": point["run_seed"]}
    try:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / ERROR_FILE).unlink(missing_ok=True)
        atomic_write_json(folder / STARTED_FILE, {**base, "started": t0,
                                                  "host": socket.gethostname(),
                                                  "pid": os.getpid()})
        adapter = registry.get(experiment)
        adapter.run(point["job"], folder)
        done = {**base, "status": "done", "figures": adapter.figures(folder),
                "wall_s": round(time.time() - t0, 3)}
        atomic_write_json(folder / DONE_FILE, done)
        return done
    except Exception as exc:
        return _failed(folder, base, exc, traceback.format_exc(), time.time() - t0)


def _failed(folder: Path, base: dict, exc: BaseException, trace: str, wall_s: float) -> dict:
    error = f"{type(exc).__name__}: {exc}"
    try:
        atomic_write_text(folder / ERROR_FILE, trace)
    except OSError:
        pass    # the row below still records the error
    return {**base, "status": "failed", "error": error, "wall_s": round(wall_s, 3)}


def _point_dict(p: Point) -> dict:
    return {"name": p.name, "values": p.values, "run_seed": p.run_seed, "job": p.job}


def _prepare(sweep: Sweep, out: Path, resume: bool) -> None:
    ensure_out_dir(out, "--out")
    record = {**sweep.identity(), "points": [_point_dict(p) for p in sweep.points]}
    path = out / SWEEP_FILE
    if path.is_file():
        old = json.loads(path.read_text())
        if not resume:
            raise ValueError(f"--out {out} already holds a sweep; pass --resume to go on "
                             f"with it, or choose another folder")
        if _upgraded(sweep.experiment, old, out) != json.loads(json.dumps(record)):
            raise ValueError(f"--resume: --out {out} holds another sweep (its {SWEEP_FILE} "
                             f"differs from this spec); choose another folder")
    elif resume:
        raise ValueError(f"--resume: {out} holds no sweep to resume")
    registry.get(sweep.experiment).setup(out, [p.job for p in sweep.points])
    atomic_write_json(path, record)


def _upgraded(experiment: str, record: dict, out: Path) -> dict:
    """A ``sweep.json`` record as this version writes it into ``out``: each point's job
    through the experiment's ``upgrade_job`` (a job an older version wrote, the settings it
    predates filled in as their meaning then) and ``relocate_job`` (paths into the sweep's
    own folder, recorded where the folder was before it was copied or moved, made
    ``out``'s), so a sweep started before a setting existed, or on another machine,
    resumes, while any setting that differs still refuses the resume."""
    adapter = registry.get(experiment)
    upgrade = getattr(adapter, "upgrade_job", None) or (lambda job: job)
    relocate = getattr(adapter, "relocate_job", None) or (lambda job, _: job)
    if not isinstance(record.get("points"), list):
        return record
    points = [dict(p, job=relocate(upgrade(p["job"]), out))
              if isinstance(p, dict) and "job" in p else p for p in record["points"]]
    return json.loads(json.dumps({**record, "points": points}))


def _finished(out: Path, p: Point) -> dict | None:
    path = out / p.name / DONE_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def _client(scheduler: str | None, workers: int):
    # Dask is the optional sweep extra and slow to import: only a sweep that runs needs it.
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_sweep(spec_path, out, scheduler: str | None = None, workers: int | None = None,
              resume: bool = False, progress: bool = True) -> dict:
    """Run (or resume) the sweep of ``spec_path`` into ``out``; write the results and
    return the summary."""
    out = Path(out)
    if workers is not None and scheduler:
        raise ValueError("--workers: a running cluster (--scheduler) has its own workers")
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    sweep = read_spec(spec_path, out)
    _prepare(sweep, out, resume)
    results = {p.name: _finished(out, p) for p in sweep.points}
    todo = [p for p in sweep.points if results[p.name] is None]
    if todo:
        _run_points(sweep, todo, out, results, scheduler, workers, progress)
    return write_results(out, sweep, [results[p.name] for p in sweep.points])


def _run_points(sweep, todo, out, results, scheduler, workers, progress) -> None:
    from distributed import wait  # the optional sweep extra (see _client)

    client, cluster = _client(scheduler, workers)
    t0 = time.time()
    bar = tqdm(total=len(sweep.points), initial=len(sweep.points) - len(todo), unit="point",
               desc=f"sweep {out.name}", disable=not progress)
    failed = 0
    try:
        # Keys unique to this run: a shared scheduler may hold another sweep of one spec.
        futures = {client.submit(run_point, sweep.experiment, _point_dict(p), str(out.resolve()),
                                 key=f"{p.name}-{uuid.uuid4().hex[:8]}"): p for p in todo}
        pending = set(futures)
        while pending:
            try:
                done, pending = wait(pending, timeout=0.5, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            for f in done:
                p = futures[f]
                try:
                    row = f.result()
                except Exception as exc:   # the worker died (KilledWorker) or was lost
                    row = _failed(out / p.name, {"name": p.name, "values": p.values,
                                                 "run_seed": p.run_seed}, exc,
                                  traceback.format_exc(), time.time() - t0)
                results[p.name] = row
                failed += row["status"] == "failed"
                bar.update(1)
            running = sum(_started_since(out / futures[f].name, t0) for f in pending)
            bar.set_postfix(running=running, failed=failed, refresh=True)
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()


def _started_since(folder: Path, t0: float) -> bool:
    path = folder / STARTED_FILE
    try:
        return json.loads(path.read_text())["started"] >= t0
    except (OSError, ValueError, KeyError):
        return False
