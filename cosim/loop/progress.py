"""A progress bar over a job that runs in a thread and reports through a file.

The job modules write how far they are (ticks, or their own unit) into the file the job
names (``job["progress"]``); the simulator's process, or the thread of an in-process
simulator, writes it, and :func:`with_progress` shows it as a tqdm bar in the launching
thread.
"""

from __future__ import annotations

import threading
from pathlib import Path

from tqdm import tqdm

__all__ = ["with_progress"]


def with_progress(fn, progress: Path, job: dict) -> None:
    """Run ``fn`` (the simulator) in a worker thread with a bar over what the job reports:
    ticks, or the job's own ``progress_unit`` out of ``progress_total`` (from
    ``progress_initial``).  An exception of ``fn`` is raised here; the worker is a daemon,
    so an interrupt of the caller ends the process rather than waiting for the job."""
    total = int(job.get("progress_total",
                        int(job.get("max_ticks", 6000)) * int(job.get("episodes", 1))))
    failed = []

    def work():
        try:
            fn()
        except BaseException as exc:  # re-raised in the caller's thread
            failed.append(exc)

    worker = threading.Thread(target=work, daemon=True)
    worker.start()
    with tqdm(total=total, initial=int(job.get("progress_initial", 0)),
              unit=job.get("progress_unit", "tick"), desc=f"{job.get('simulator')} in the loop",
              disable=not job.get("show_progress", True), mininterval=1.0) as bar:
        while worker.is_alive():
            worker.join(timeout=1.0)
            try:
                done = int(progress.read_text() or 0)
            except (OSError, ValueError):
                continue
            bar.update(max(0, min(done, total) - bar.n))
    if failed:
        raise failed[0]
