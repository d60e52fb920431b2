"""Committed episodes against a re-run: what "the same run" means across the standing
``qpos0`` (docs/robot.md, "Checked against the documented results").

Runs recorded before the model's ``qpos0`` was stood on the floor re-run today with every
discrete figure equal (outcome, decisions, ticks, reward, epsilon) and their metres moved at
round-off; :func:`assert_same_episodes` holds them to that.
"""

from __future__ import annotations

import csv

import pytest

#: Metres a re-run may differ from a run recorded before the standing ``qpos0``.
ABS_M = 1e-6


def episode_rows(path) -> list[dict]:
    """The rows of an ``episodes.csv`` but their wall time."""
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def assert_same_episodes(got: list[dict], want: list[dict]) -> None:
    """``got`` and ``want`` (rows of :func:`episode_rows`) are the same episodes: the same
    columns, every column but the metres (``*_m``) equal, the metres within :data:`ABS_M`."""
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.keys() == w.keys()
        for k in g:
            if k.endswith("_m"):
                assert float(g[k]) == pytest.approx(float(w[k]), abs=ABS_M), (g["episode"], k)
            else:
                assert g[k] == w[k], (g["episode"], k)
