"""A learned policy walks the robot, with the hardware in the loop (``gaitcore walk``).

The backend — the controller core in the Amaranth simulator, its Verilog on Icarus or
Verilator under cocotb, or a model — loads the Q-table, runs greedily (or with
``--epsilon``) and drives the MuJoCo humanoid on the training platform, one control tick per
transaction.  Writes ``walk.json`` and ``walk.csv`` (per-episode figures, the backend and
its wall-clock time), ``walk_paths.png`` and, with ``--video``, a film of the walk.

The table's state and actions (``--state``, ``--heading-edges``, ``--heading-noise``,
``--actions``, as ``gaitcore train``'s) are, where not given, those it was learnt with:
the ``settings.json`` of the run folder that holds it, or the ``.json`` beside a shipped
policy; else paper 000's cell and nine actions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.jobs import walk_on
from gaitcore.cosim.experiments.straight_walk.report import draw_field
from gaitcore.cosim.experiments.straight_walk.settings import (
    ACTION_SETTINGS, LEGACY_TARGET_BAND_CM, RANGES, STATE_SETTINGS, STATES, field_of,
    n_states_of, read_qtable, robot_instance)
from gaitcore.files import atomic_write_json, ensure_out_dir
from gaitcore.golden.shared.actions import check_actions
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.platform.field import DEFAULT_FIELD
from gaitcore.sim.platform.heading import check_edges

__all__ = ["walk", "plot_walks", "learnt_state", "state_settings", "TABLE_SETTINGS"]

#: The settings that say what a Q-table's rows and columns mean, and their defaults.
TABLE_SETTINGS = {**STATE_SETTINGS, **ACTION_SETTINGS}


def learnt_state(qtable) -> dict:
    """The state settings a Q-table CSV was learnt with: from ``settings.json`` in its
    folder (a ``gaitcore train`` run folder) or the ``.json`` beside it (a shipped policy,
    ``{"settings": ...}``); ``{}`` where neither says (paper 000's cell)."""
    path = Path(qtable)
    for meta, key in ((path.parent / "settings.json", None), (path.with_suffix(".json"),
                                                              "settings")):
        if meta.is_file():
            try:
                data = json.loads(meta.read_text())
            except json.JSONDecodeError:
                raise ValueError(f"--qtable: {meta} beside the table is not JSON") from None
            data = data.get(key, {}) if key else data
            return {k: data[k] for k in TABLE_SETTINGS if k in data}
    return {}


def state_settings(qtable, state=None, heading_edges=None, heading_noise=None,
                   actions=None) -> dict:
    """The walk's state and action settings: those given, else the table's
    (:func:`learnt_state`), else paper 000's; checked, each error naming its option."""
    given = {k: v for k, v in (("state", state), ("heading_edges_deg", heading_edges),
                               ("heading_noise_deg", heading_noise), ("actions_deg", actions))
             if v is not None}
    learnt = learnt_state(qtable) if not isinstance(qtable, np.ndarray) else {}
    s = {**TABLE_SETTINGS, **learnt, **given}
    s["actions_deg"] = list(check_actions(s["actions_deg"], "--actions"))
    if s["state"] not in STATES:
        raise ValueError(f"--state must be one of {', '.join(STATES)}, got {s['state']!r}")
    s["heading_edges_deg"] = [float(v) for v in check_edges(s["heading_edges_deg"],
                                                            "--heading-edges")]
    lo, hi = RANGES["heading_noise_deg"]
    if not lo <= s["heading_noise_deg"] <= hi:
        raise ValueError(f"--heading-noise must be in [{lo}, {hi}], got "
                         f"{s['heading_noise_deg']}")
    return s


def walk(backend: str, qtable, out: Path, *, robot: str = "default", episodes: int = 1,
         seed: int = 1, epsilon: float = 0.0, max_seconds: float = 60.0,
         video: str | None = None, record_goals: bool = False,
         target_band=None, state: str | None = None, heading_edges=None,
         heading_noise: float | None = None, actions=None) -> dict:
    """Walk ``qtable`` (a CSV path or codes) on ``backend``; write the walk's figures and
    plot into ``out``; return the job's result.  ``state``, ``heading_edges``,
    ``heading_noise`` and ``actions`` default to the table's own (:func:`state_settings`)."""
    if not 1 <= episodes <= 100:
        raise ValueError(f"--episodes must be in [1, 100], got {episodes}")
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"--epsilon must be in [0, 1], got {epsilon}")
    if not 1.0 <= max_seconds <= 600.0:
        raise ValueError(f"--max-seconds must be in [1, 600], got {max_seconds}")
    if video is not None and not str(video).lower().endswith(".mp4"):
        raise ValueError(f"--video must name an .mp4 file, got {video}")
    robot_instance(robot)
    states = state_settings(qtable, state, heading_edges, heading_noise, actions)
    n_states = n_states_of(states)
    if isinstance(qtable, np.ndarray):
        q = qtable
    else:
        try:
            q = read_qtable(qtable, n_states, states["actions_deg"])
        except ValueError as exc:
            if "rows" not in str(exc):
                raise
            raise ValueError(f"{exc} (--state {states['state']}"
                             + (f" with {n_states // DEFAULT_FIELD.n_states} heading bins"
                                if states["state"] != "cell" else "")
                             + "; the table's own state is read from the settings.json of "
                               "its run folder, or give --state and --heading-edges)") from None
    out = ensure_out_dir(out, "--out")
    settings = {"robot": robot, "seed": int(seed), "alpha": 0.3, "gamma": 0.9, "lam": 0.0,
                "epsilon": float(epsilon), "algorithm": "q",
                "target_band_cm": [float(v) for v in (target_band or LEGACY_TARGET_BAND_CM)],
                **states}
    field = field_of(settings)
    job = {"kind": "walk", "settings": settings, "episodes": episodes,
           "epsilon": float(epsilon), "qtable": q.tolist(),
           "max_ticks": int(round(max_seconds * 100)), "record_goals": record_goals,
           "video": str(Path(video).resolve()) if video else None,
           "label": f"{backend}"}
    res = walk_on(backend, job)
    summary = {"backend": backend, "robot": robot, "seed": seed, "epsilon": epsilon,
               **states, "wall_s": res["wall_s"], "episodes": res["rows"],
               "actions": [a.tolist() for a in res["actions"]]}
    atomic_write_json(out / "walk.json", summary)
    keys = [k for k in res["rows"][0] if not isinstance(res["rows"][0][k], (list, dict))]
    runfolder.write_csv(out / "walk.csv", res["rows"], keys)
    plot_walks(res["rows"], res["paths"], out / "walk_paths.png", backend, field)
    return res


def plot_walks(rows, paths, path: Path, backend: str, field=None) -> None:
    fig, ax = pyplot().subplots(figsize=(8, 4.4))
    draw_field(ax, DEFAULT_FIELD if field is None else field)
    for r, p in zip(rows, paths):
        ax.plot(p[:, 0] * 100, p[:, 1] * 100, lw=1.0,
                label=f"ep {r['episode']}: {r['outcome']}, {r['walking_distance_m'] * 100:.0f} cm,"
                      f" offset {r['lateral_offset_m'] * 100:.1f} cm")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"learned policy, {backend} backend in the loop", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)
