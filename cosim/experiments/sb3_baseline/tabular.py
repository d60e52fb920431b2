"""The tabular learner's side of the comparison, read from a ``gaitcore train`` run's
``episodes.csv`` (one row per training episode; ``decisions`` is its strides).

Its success is the share of the last ``window`` training episodes that reached the target,
against the strides walked so far.  Those episodes explore (epsilon falls from 0.2 to 0 over
the first 200 in the documented protocol), so before that the greedy policy would do at
least as well or better: the figure is what the learner did while learning.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

__all__ = ["trailing_curve", "read_curve", "strides_to_reach", "success_at", "final_stage"]


def trailing_curve(strides, outcomes, window: int) -> dict:
    """Strides walked after each episode (``strides``: cumulative) and the share of the last
    ``window`` episodes that reached the target (None before ``window`` episodes)."""
    hit = np.array([o == "target" for o in outcomes], dtype=np.float64)
    c = np.concatenate([[0.0], np.cumsum(hit)])
    rate = [None if i + 1 < window else float((c[i + 1] - c[i + 1 - window]) / window)
            for i in range(len(hit))]
    return {"window": int(window), "episodes": len(hit),
            "strides": [int(v) for v in strides], "success_rate": rate}


def read_curve(path, window: int) -> dict:
    """Cumulative strides after each episode and the trailing success rate over ``window``
    episodes (None where fewer than ``window`` episodes have run)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--tabular: no file {path}")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"decisions", "outcome"} <= set(rows[0]):
        raise ValueError(f"--tabular: {path} is not a gaitcore train episodes.csv "
                         f"(needs columns decisions, outcome)")
    strides = np.cumsum([int(r["decisions"]) for r in rows])
    return {"source": str(path),
            **trailing_curve(strides, [r["outcome"] for r in rows], window)}


def strides_to_reach(curve: dict, level: float) -> int | None:
    """The strides after which the trailing success rate first reached ``level`` (None if
    it never did)."""
    for s, r in zip(curve["strides"], curve["success_rate"]):
        if r is not None and r >= level - 1e-12:
            return s
    return None


def success_at(curve: dict, strides: int) -> float | None:
    """The trailing success rate after the last episode ended within ``strides`` (None past
    the run's end: what it would have done later is not known)."""
    if strides > curve["strides"][-1]:
        return None
    best = None
    for s, r in zip(curve["strides"], curve["success_rate"]):
        if s > strides:
            break
        best = r
    return best


def final_stage(path) -> dict:
    """The last third of the tabular run's episodes (docs/results.md's final stage): its
    share at the target and mean walking distance, lateral offset and path deviation."""
    with Path(path).open(newline="") as f:
        rows = list(csv.DictReader(f))
    last = rows[len(rows) - len(rows) // 3:]
    out = {"episodes": f"{len(rows) - len(last)}-{len(rows) - 1}", "count": len(last),
           "success_rate": sum(r["outcome"] == "target" for r in last) / len(last)}
    for k in ("walking_distance", "lateral_offset", "mean_path_deviation"):
        out[f"{k}_cm"] = 100 * float(np.mean([float(r[f"{k}_m"]) for r in last]))
    return out
