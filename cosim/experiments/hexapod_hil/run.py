"""One navigation job on several backends, each run held to the bit-true model's
(``gaitcore hexapod hil``): per backend ``equal_bittrue`` (the core's every cmd and table
word the shadow model's), ``same_as_fixed`` (every cmd word, the CoG tracks, the actions
and the final Q-tables equal to the run on ``fixed``), wall time, ticks a second and the
clocks per tick."""

from __future__ import annotations

import numpy as np

from .jobs import job_of, run_on_backend

__all__ = ["hil_runs", "same_run"]

#: What two runs must share to be the same run.
SAME = ("goals", "fields", "tables")


def same_run(a: dict, b: dict) -> bool:
    """Two results of one job: every cmd word, the tracks, the actions and the tables."""
    return (all(np.array_equal(a[k], b[k]) for k in SAME)
            and all(np.array_equal(x, y) for key in ("tracks", "actions")
                    for x, y in zip(a[key], b[key], strict=True)))


def _figures(res: dict, ref: dict) -> dict:
    out = {k: res[k] for k in ("backend", "wall_s", "ticks", "ticks_per_s")}
    out["equal_bittrue"] = res.get("equal_bittrue", True if res["backend"] == "fixed"
                                   else None)
    out["same_as_fixed"] = same_run(res, ref)
    if "tick_cycles" in res:
        c = np.asarray(res["tick_cycles"])
        step = np.asarray(res["fields"])[:, 7].astype(bool)      # decided: a step's tick
        out.update(mismatches=int(res["mismatches"]), first_mismatch=res["first_mismatch"],
                   clocks_per_tick={"sample_median": float(np.median(c[~step])),
                                    "sample_max": int(c[~step].max()),
                                    "step_max": int(c[step].max())})
        for k in ("sim_clocks", "wakeups"):
            if k in res:
                out[k] = int(res[k])
    return out


def hil_runs(backends, *, show_progress: bool = True, **job) -> dict:
    """The job (:func:`.jobs.job_of`'s keywords) on each of ``backends`` and on ``fixed``
    (the reference); the figures per backend, ``equal_bittrue`` per backend and the poses'
    outcome."""
    job = job_of(show_progress=show_progress, **job)
    ref = run_on_backend("fixed", job)
    runs = {"fixed": ref}
    for b in backends:
        if b not in runs:
            runs[b] = run_on_backend(b, job)
    summary = {b: _figures(runs[b], ref) for b in backends}
    # Per backend (the key): the core equal to its shadow model at every tick and
    # the run the fixed run, word for word.
    eq = {b: bool(s["equal_bittrue"] and s["same_as_fixed"]) for b, s in summary.items()}
    return {"summary": summary, "equal_bittrue": eq,
            "job": {k: v for k, v in job.items() if k not in ("tables", "module")},
            "poses": ref["poses"],
            "tracks": [np.round(t, 5).tolist() for t in ref["tracks"]]}
