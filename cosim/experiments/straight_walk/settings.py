"""The settings of a straight-walk run, and what follows from them.

A run's settings are a plain dict (``settings.json`` of its run folder): controller backend,
robot, seed, learning parameters and schedule, episode length, tracking, target band, and
the state the learner sees (``state``: ``cell``, paper 000's 60 cells, or ``cell-heading``,
the cell and a bin of the heading the platform's camera reads, issue 19:
:mod:`gaitcore.sim.platform.heading`).  Everything an episode needs is derived from them
here: the robot instance, the field, the heading sensor, the controller configuration (its
table of ``60`` or ``60 * bins`` states), the exploration rate and the seed of every
episode, so that an episode is a function of the settings, the checkpoint and its number.
"""

from __future__ import annotations

import csv
import io
from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitcore.cosim.loop.ports import BACKENDS
from gaitcore.files import atomic_write_text
from gaitcore.golden.controller import ControllerConfig
from gaitcore.golden.gait import GaitParams
from gaitcore.golden.learner import Q_FMT, Algorithm, LearnerConfig, LearnerParams
from gaitcore.golden.shared.actions import ACTION_PHI, check_actions
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT
from gaitcore.sim.platform.heading import (DEFAULT_EDGES_DEG, DEFAULT_NOISE_DEG,
                                           MAX_NOISE_DEG, HeadingCamera, check_edges)
from gaitcore.sim.platform.field import (DEFAULT_FIELD, START_X, START_Y, TARGET_LINE_X,
                                         TARGET_Y_MAX, TARGET_Y_MIN)

__all__ = ["ALGORITHMS", "LEGACY_TARGET_BAND_CM", "LEGACY_SETTINGS", "TARGET_LINE_CM",
           "START_CM", "PRESETS", "DEFAULT_PRESET", "MAX_EPISODES", "TRACKINGS", "RANGES",
           "STATES", "option_name", "check_settings", "heading_camera", "n_states_of",
           "rows_only", "plant_state",
           "robot_instance", "field_of", "controller_config", "epsilon_at", "episode_seed",
           "algorithm_of", "write_qtable", "read_qtable", "ACTION_SETTINGS", "actions_of",
           "gait_for"]

#: ``--algorithm`` names: the learner's update rules (:class:`Algorithm`), in lower case.
ALGORITHMS = tuple(a.name.lower() for a in Algorithm)
#: The field's own target band in cm (the three boundary cells centred on the start row):
#: ``--target-band``'s default, and the band of runs whose settings predate the option.
LEGACY_TARGET_BAND_CM = [round(TARGET_Y_MIN * 100, 6), round(TARGET_Y_MAX * 100, 6)]
#: The field's own target line and start position in cm (``--target-line``, ``--start``).
TARGET_LINE_CM = round(TARGET_LINE_X * 100, 6)
START_CM = [round(START_X * 100, 6), round(START_Y * 100, 6)]
#: The field's state cells: the states of paper 000, and the states of one heading bin.
_CELLS = DEFAULT_FIELD.n_states
#: ``--state`` names: the cell alone (paper 000), the cell and the heading's bin, or the
#: cell's row and the heading's bin (the column dropped: 5 rows a bin).
STATES = ("cell", "cell-heading", "row-heading")
#: The state settings of paper 000 (and their defaults): the cell alone; the heading's bins
#: and noise are those of ``--state cell-heading``.
STATE_SETTINGS = {"state": "cell", "heading_edges_deg": list(DEFAULT_EDGES_DEG),
                  "heading_noise_deg": DEFAULT_NOISE_DEG}
#: The action settings of paper 000 (and their default): phi of each action, Table 5's nine.
ACTION_SETTINGS = {"actions_deg": list(ACTION_PHI)}
#: What the settings of a run folder mean where they predate an option.
LEGACY_SETTINGS = {"target_band_cm": LEGACY_TARGET_BAND_CM,
                   "target_line_cm": TARGET_LINE_CM, "start_cm": START_CM, **STATE_SETTINGS,
                   **ACTION_SETTINGS}


#: The settings of each ``gaitcore train --preset``: the protocols of docs/results.md.
PRESETS = {
    # docs/results.md, "Protocol": the run whose final stage meets the goals.
    "results": {
        "backend": "fixed", "robot": "default", "seed": 1,
        "alpha": 0.3, "gamma": 0.95, "epsilon": 0.2, "epsilon_final": 0.0,
        "epsilon_decay": 200, "algorithm": "watkins", "lam": 0.8, "max_seconds": 60.0,
        "carry_back": False, "tracking": "ideal", "target_band_cm": [51.0, 68.0],
        "target_line_cm": TARGET_LINE_CM, "start_cm": START_CM, **STATE_SETTINGS,
        **ACTION_SETTINGS,
    },
    # docs/results.md, "The first protocol": one-step Q, gamma 0.9, the three-cell band.
    "first-protocol": {
        "backend": "fixed", "robot": "default", "seed": 1,
        "alpha": 0.3, "gamma": 0.9, "epsilon": 0.2, "epsilon_final": 0.0,
        "epsilon_decay": 200, "algorithm": "q", "lam": 0.0, "max_seconds": 60.0,
        "carry_back": False, "tracking": "ideal", "target_band_cm": LEGACY_TARGET_BAND_CM,
        "target_line_cm": TARGET_LINE_CM, "start_cm": START_CM, **STATE_SETTINGS,
        **ACTION_SETTINGS,
    },
}
#: The most episodes of a run.
MAX_EPISODES = 100_000
#: ``gaitcore train``'s preset when none is named.
DEFAULT_PRESET = "results"
#: ``--tracking`` names.
TRACKINGS = ("ideal", "camera")
#: The settings' numeric ranges, inclusive.
RANGES = {"alpha": (0, 1), "gamma": (0, 1), "epsilon": (0, 1), "epsilon_final": (0, 1),
          "lam": (0, 1), "max_seconds": (1, 600), "epsilon_decay": (1, 100_000),
          "heading_noise_deg": (0, MAX_NOISE_DEG)}


def option_name(key: str) -> str:
    """The ``gaitcore train`` option of a settings key (``target_band_cm`` -> ``--target-band``,
    ``heading_edges_deg`` -> ``--heading-edges``)."""
    return "--" + key.removesuffix("_cm").removesuffix("_deg").replace("_", "-")


def check_settings(settings: dict, name=option_name) -> dict:
    """Check a run's settings and return them; an error names the setting as ``name(key)``
    does (by default its option, ``--alpha``)."""
    s = settings
    missing = [k for k in PRESETS[DEFAULT_PRESET] if k not in s]
    if missing:
        raise ValueError(f"settings lack {', '.join(missing)}")
    if s["state"] not in STATES:
        raise ValueError(f"{name('state')} must be one of {', '.join(STATES)}, "
                         f"got {s['state']!r}")
    for k, (lo, hi) in RANGES.items():
        if not lo <= s[k] <= hi:
            raise ValueError(f"{name(k)} must be in [{lo}, {hi}], got {s[k]}")
    if s["seed"] < 0:
        raise ValueError(f"{name('seed')} must be >= 0, got {s['seed']}")
    if s["backend"] not in BACKENDS:
        raise ValueError(f"{name('backend')} must be one of {', '.join(BACKENDS)}, "
                         f"got {s['backend']!r}")
    if s["tracking"] not in TRACKINGS:
        raise ValueError(f"{name('tracking')} must be one of {', '.join(TRACKINGS)}, "
                         f"got {s['tracking']!r}")
    if s["algorithm"] not in ALGORITHMS:
        raise ValueError(f"{name('algorithm')} must be one of {', '.join(ALGORITHMS)}, "
                         f"got {s['algorithm']!r}")
    field_of(s, name)
    s["actions_deg"] = list(check_actions(s["actions_deg"], name("actions_deg")))
    edges = check_edges(s["heading_edges_deg"], name("heading_edges_deg"))
    try:
        LearnerConfig(n_states=_CELLS * (len(edges) + 1))
    except ValueError as exc:
        raise ValueError(f"{name('heading_edges_deg')}: {len(edges)} edges make "
                         f"{_CELLS * (len(edges) + 1)} states, too many for the Q-table "
                         f"({exc})") from None
    robot_instance(s["robot"], name("robot"))
    return s


def actions_of(settings: dict) -> tuple[int, ...]:
    """phi (degrees) of each of the run's actions (``--actions``); settings that predate
    the option have paper 000's nine (:data:`ACTION_PHI`)."""
    return check_actions({**ACTION_SETTINGS, **settings}["actions_deg"], "--actions")


def heading_camera(settings: dict) -> HeadingCamera | None:
    """The run's heading sensor (``--state cell-heading``), or None (``--state cell``:
    the plant reads no heading).  Settings that predate the option are ``cell``."""
    s = {**STATE_SETTINGS, **settings}
    if s["state"] == "cell":
        return None
    return HeadingCamera(edges_deg=tuple(s["heading_edges_deg"]),
                         noise_deg=s["heading_noise_deg"])


def n_states_of(settings: dict) -> int:
    """The states of the run's Q-table: the field's 60 cells (its 5 rows with ``--state
    row-heading``), times the heading's bins."""
    camera = heading_camera(settings)
    if camera is None:
        return _CELLS
    return (DEFAULT_FIELD.n_states_y if rows_only(settings) else _CELLS) * camera.n_bins


def rows_only(settings: dict) -> bool:
    """The state drops the cell's column (``--state row-heading``)."""
    return {**STATE_SETTINGS, **settings}["state"] == "row-heading"


def plant_state(settings: dict) -> dict:
    """The plant's state options of the run (:class:`.plant.Plant`'s ``heading`` and
    ``rows_only``)."""
    return {"heading": heading_camera(settings), "rows_only": rows_only(settings)}


def algorithm_of(settings: dict) -> Algorithm:
    name = settings["algorithm"]
    if name not in ALGORITHMS:
        raise ValueError(f"--algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    return Algorithm[name.upper()]


def robot_instance(robot: str, option: str = "--robot"):
    """A robot instance from a shipped config name (``default``, ``seed1``, ...) or a TOML
    path; the error names ``option``."""
    try:
        return load_instance(robot)
    except ValueError as exc:
        raise ValueError(f"{option}: {exc}") from None


def field_of(settings: dict, name=option_name):
    """The training field of a run: the paper's, with the run's target band, target line
    and start position (a target line near the start makes short episodes); an error names
    the setting as ``name(key)`` does."""
    lo, hi = settings.get("target_band_cm", LEGACY_TARGET_BAND_CM)
    width, length, cell = (DEFAULT_FIELD.width * 100, DEFAULT_FIELD.length * 100,
                           DEFAULT_FIELD.cell * 100)
    if not (0 <= lo < hi <= width):
        raise ValueError(f"{name('target_band_cm')} must be LO HI in cm with 0 <= LO < HI "
                         f"<= {width:.0f}, got {lo} {hi}")
    sx, sy = settings.get("start_cm", START_CM)
    if not (cell <= sx < length - cell and cell <= sy < width - cell):
        raise ValueError(f"{name('start_cm')} must be X Y in cm inside the state cells, "
                         f"{cell:.0f} <= X < {length - cell:.0f} and {cell:.0f} <= Y < "
                         f"{width - cell:.0f}, got {sx} {sy}")
    line = settings.get("target_line_cm", TARGET_LINE_CM)
    if not (sx < line <= length):
        raise ValueError(f"{name('target_line_cm')} must be in ({sx}, {length:.0f}] cm (past "
                         f"the start, on the field), got {line}")
    return replace(DEFAULT_FIELD, target_y=(lo / 100, hi / 100), target_line_x=line / 100,
                   start=(sx / 100, sy / 100))


def controller_config(settings: dict, epsilon: float,
                      lfsr: int | None = None) -> ControllerConfig:
    """The run's controller at exploration rate ``epsilon``; its LFSR seeded from the run
    seed, or at ``lfsr`` (a checkpoint's LFSR state, to resume)."""
    lp = LearnerParams(alpha=settings["alpha"], gamma=settings["gamma"], lam=settings["lam"],
                       epsilon=epsilon, algorithm=algorithm_of(settings))
    if lfsr is None:
        lfsr = (settings["seed"] * 2654435761 + 1) % (2**32 - 1) + 1
    actions = actions_of(settings)
    return ControllerConfig(gait=gait_for(actions), learner=lp, lfsr_seed=int(lfsr),
                            learner_config=LearnerConfig(n_states=n_states_of(settings),
                                                         n_actions=len(actions)),
                            actions=actions)


def gait_for(actions) -> GaitParams:
    """The walking gait (``WALK_GAIT``), its ``phi_max`` widened to the largest |phi| of
    ``actions`` where they go beyond it (phi_max only bounds the phi the gait accepts)."""
    widest = max(abs(p) for p in actions)
    return WALK_GAIT if widest <= WALK_GAIT.phi_max else replace(WALK_GAIT,
                                                                 phi_max=float(widest))


def epsilon_at(settings: dict, episode: int) -> float:
    """Linear decay from --epsilon to --epsilon-final over --epsilon-decay episodes (not
    tied to --episodes, so a run resumed with more episodes keeps its schedule)."""
    e0, e1 = settings["epsilon"], settings["epsilon_final"]
    span = max(1, settings["epsilon_decay"])
    return e1 if episode >= span else e0 + (e1 - e0) * episode / span


def episode_seed(settings: dict, episode: int) -> int:
    return (settings["seed"] * 1_000_003 + episode * 7919 + 17) % (2**31 - 1)


def _qtable_header(actions=ACTION_PHI) -> list[str]:
    return (["state"] + [f"phi{p:+d}" for p in actions]
            + [f"code_phi{p:+d}" for p in actions])


def write_qtable(out: Path, q_codes: np.ndarray, actions=ACTION_PHI) -> None:
    """The final Q-table as CSV: one row per state (0..59, or 0..60 * bins - 1 with the
    heading: ``cell + 60 * bin``), one column per action (its phi in the header), values
    as numbers and codes."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(_qtable_header(actions))
    for s, row in enumerate(q_codes):
        w.writerow([s] + [f"{Q_FMT.to_float(int(c)):.6f}" for c in row] + [int(c) for c in row])
    atomic_write_text(Path(out) / "qtable.csv", buf.getvalue())


def read_qtable(path, n_states: int = _CELLS, actions=ACTION_PHI) -> np.ndarray:
    """Q-table codes from a ``qtable.csv`` of ``n_states`` rows and one column per action
    of ``actions`` (refuses a file of the wrong shape or format)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--qtable: no file {path}")
    n_s, n_a = int(n_states), len(actions)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    want = _qtable_header(actions)
    if not rows or rows[0] != want:
        raise ValueError(f"--qtable: {path} is not a gaitcore Q-table (header must be "
                         f"{','.join(want)})")
    if len(rows) - 1 != n_s or any(len(r) != len(want) for r in rows[1:]):
        raise ValueError(f"--qtable: {path} must hold {n_s} rows of {len(want)} columns")
    try:
        codes = np.array([[int(v) for v in r[1 + n_a:]] for r in rows[1:]], dtype=np.int64)
    except ValueError:
        raise ValueError(f"--qtable: {path} has a non-integer code") from None
    Q_FMT.check_code(codes, "--qtable code")
    return codes
