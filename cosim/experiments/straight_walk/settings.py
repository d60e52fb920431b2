"""The settings of a straight-walk run, and what follows from them.

A run's settings are a plain dict (``settings.json`` of its run folder): controller backend,
robot, seed, learning parameters and schedule, episode length, tracking, target band.
Everything an episode needs is derived from them here: the robot instance, the field, the
controller configuration, the exploration rate and the seed of every episode, so that an
episode is a function of the settings, the checkpoint and its number.
"""

from __future__ import annotations

import csv
import io
from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitcore.files import atomic_write_text
from gaitcore.golden.controller import ControllerConfig
from gaitcore.golden.learner import Q_FMT, Algorithm, LearnerConfig, LearnerParams
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT
from gaitcore.sim.platform.field import (DEFAULT_FIELD, START_X, START_Y, TARGET_LINE_X,
                                         TARGET_Y_MAX, TARGET_Y_MIN)

__all__ = ["ALGORITHMS", "LEGACY_TARGET_BAND_CM", "LEGACY_SETTINGS", "TARGET_LINE_CM",
           "START_CM", "settings_from_args",
           "robot_instance", "field_of", "controller_config", "epsilon_at", "episode_seed",
           "algorithm_of", "write_qtable", "read_qtable"]

#: ``--algorithm`` names: the learner's update rules (:class:`Algorithm`), in lower case.
ALGORITHMS = tuple(a.name.lower() for a in Algorithm)
#: The field's own target band in cm (the three boundary cells centred on the start row):
#: ``--target-band``'s default, and the band of runs whose settings predate the option.
LEGACY_TARGET_BAND_CM = [round(TARGET_Y_MIN * 100, 6), round(TARGET_Y_MAX * 100, 6)]
#: The field's own target line and start position in cm (``--target-line``, ``--start``).
TARGET_LINE_CM = round(TARGET_LINE_X * 100, 6)
START_CM = [round(START_X * 100, 6), round(START_Y * 100, 6)]
#: What the settings of a run folder mean where they predate an option.
LEGACY_SETTINGS = {"target_band_cm": LEGACY_TARGET_BAND_CM,
                   "target_line_cm": TARGET_LINE_CM, "start_cm": START_CM}


def settings_from_args(args) -> dict:
    """A run's settings from parsed options (``gaitcore train``'s), checked."""
    s = {
        "backend": args.backend, "robot": args.robot, "seed": int(args.seed),
        "alpha": float(args.alpha), "gamma": float(args.gamma),
        "epsilon": float(args.epsilon), "epsilon_final": float(args.epsilon_final),
        "epsilon_decay": int(args.epsilon_decay),
        "algorithm": args.algorithm, "lam": float(args.lam),
        "max_seconds": float(args.max_seconds), "carry_back": not args.no_carry_back,
        "tracking": args.tracking,
        "target_band_cm": [float(v) for v in args.target_band],
        "target_line_cm": float(args.target_line),
        "start_cm": [float(v) for v in args.start],
    }
    for k, lo, hi in (("alpha", 0, 1), ("gamma", 0, 1), ("epsilon", 0, 1),
                      ("epsilon_final", 0, 1), ("lam", 0, 1), ("max_seconds", 1, 600)):
        if not lo <= s[k] <= hi:
            raise ValueError(f"--{k.replace('_', '-')} must be in [{lo}, {hi}], got {s[k]}")
    if not 1 <= s["epsilon_decay"] <= 100_000:
        raise ValueError(f"--epsilon-decay must be in [1, 100000], got {s['epsilon_decay']}")
    if s["seed"] < 0:
        raise ValueError(f"--seed must be >= 0, got {s['seed']}")
    algorithm_of(s)
    field_of(s)  # checks --target-band, --target-line and --start
    return s


def algorithm_of(settings: dict) -> Algorithm:
    name = settings["algorithm"]
    if name not in ALGORITHMS:
        raise ValueError(f"--algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    return Algorithm[name.upper()]


def robot_instance(name: str):
    """A robot instance from a shipped config name (``default``, ``seed1``, ...) or a TOML
    path; the error names --robot."""
    try:
        return load_instance(name)
    except ValueError as exc:
        raise ValueError(f"--robot: {exc}") from None


def field_of(settings: dict):
    """The training field of a run: the paper's, with the run's target band, target line
    and start position (a target line near the start makes short episodes)."""
    lo, hi = settings.get("target_band_cm", LEGACY_TARGET_BAND_CM)
    width, length, cell = (DEFAULT_FIELD.width * 100, DEFAULT_FIELD.length * 100,
                           DEFAULT_FIELD.cell * 100)
    if not (0 <= lo < hi <= width):
        raise ValueError(f"--target-band must be LO HI in cm with 0 <= LO < HI <= "
                         f"{width:.0f}, got {lo} {hi}")
    sx, sy = settings.get("start_cm", START_CM)
    if not (cell <= sx < length - cell and cell <= sy < width - cell):
        raise ValueError(f"--start must be X Y in cm inside the state cells, {cell:.0f} <= X "
                         f"< {length - cell:.0f} and {cell:.0f} <= Y < {width - cell:.0f}, "
                         f"got {sx} {sy}")
    line = settings.get("target_line_cm", TARGET_LINE_CM)
    if not (sx < line <= length):
        raise ValueError(f"--target-line must be in ({sx}, {length:.0f}] cm (past the start, "
                         f"on the field), got {line}")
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
    return ControllerConfig(gait=WALK_GAIT, learner=lp, lfsr_seed=int(lfsr))


def epsilon_at(settings: dict, episode: int) -> float:
    """Linear decay from --epsilon to --epsilon-final over --epsilon-decay episodes (not
    tied to --episodes, so a run resumed with more episodes keeps its schedule)."""
    e0, e1 = settings["epsilon"], settings["epsilon_final"]
    span = max(1, settings["epsilon_decay"])
    return e1 if episode >= span else e0 + (e1 - e0) * episode / span


def episode_seed(settings: dict, episode: int) -> int:
    return (settings["seed"] * 1_000_003 + episode * 7919 + 17) % (2**31 - 1)


def _qtable_header() -> list[str]:
    return (["state"] + [f"phi{p:+d}" for p in ACTION_PHI]
            + [f"code_phi{p:+d}" for p in ACTION_PHI])


def write_qtable(out: Path, q_codes: np.ndarray) -> None:
    """The final Q-table as CSV: one row per state (0..59), values as numbers and codes."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(_qtable_header())
    for s, row in enumerate(q_codes):
        w.writerow([s] + [f"{Q_FMT.to_float(int(c)):.6f}" for c in row] + [int(c) for c in row])
    atomic_write_text(Path(out) / "qtable.csv", buf.getvalue())


def read_qtable(path) -> np.ndarray:
    """Q-table codes from a ``qtable.csv`` (refuses a file of the wrong shape or format)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--qtable: no file {path}")
    n_s, n_a = LearnerConfig().n_states, len(ACTION_PHI)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    want = _qtable_header()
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
