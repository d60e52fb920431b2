"""A simple grid model of the training field of paper 000 (section 5), for learning runs.

Field 238 x 119 cm in cells of 17 cm: 14 x 7 cells.  The outer ring is the boundary, the
inner 12 x 5 cells are the 60 states.  **Hardware numbering is zero-based**:
``s = 12 * dy + dx`` with ``dx = 0..11``, ``dy = 0..4`` (the paper's eq. 20 adds one, so
its state 25, the start cell, is our 24).  The robot starts at (25.5, 59.5) cm facing +x;
the target region is the boundary past x = 221 cm with 34 <= y < 85 cm; every other
boundary cell is danger.

The robot is a point with a heading.  Each decision (one gait cycle of ``period_s``) the
heading turns by the action's phi (degrees, :data:`ACTION_PHI`) plus a constant drift that
stands for the mechanism error and backlash of the real robot, plus Gaussian noise; then
the robot walks ``stride_cm`` along the new heading.  Without correction the drift curves
the robot into the side boundary before it reaches the target line, so there is something
to learn.  An episode that reaches ``max_steps`` decisions ends as danger (the platform
lifts a robot that wanders).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from gaitcore.golden.learner import Experience, Kind
from gaitcore.golden.shared.actions import ACTION_PHI

__all__ = ["CELL_CM", "FIELD_CELLS", "START_CM", "TARGET_X_CM", "TARGET_Y_CM",
           "state_of_cell", "cell_of_state", "GridField", "Episode", "record_learning_run"]

CELL_CM = 17.0
FIELD_CELLS = (14, 7)
START_CM = (25.5, 59.5)
TARGET_X_CM = 221.0
TARGET_Y_CM = (34.0, 85.0)
INNER = (FIELD_CELLS[0] - 2, FIELD_CELLS[1] - 2)


def state_of_cell(cx: int, cy: int) -> int:
    """Zero-based state of an inner cell given by field cell indices (1..12, 1..5)."""
    if not (1 <= cx <= INNER[0] and 1 <= cy <= INNER[1]):
        raise ValueError(f"cell ({cx}, {cy}) is not an inner cell: cx must be in "
                         f"[1, {INNER[0]}] and cy in [1, {INNER[1]}]")
    return INNER[0] * (cy - 1) + (cx - 1)


def cell_of_state(s: int) -> tuple[int, int]:
    """``(dx, dy)`` of a zero-based state."""
    if not 0 <= s < INNER[0] * INNER[1]:
        raise ValueError(f"s must be in [0, {INNER[0] * INNER[1] - 1}], got {s}")
    return s % INNER[0], s // INNER[0]


@dataclass
class GridField:
    """The field and a drifting point robot.

    Parameters
    ----------
    drift_deg : float
        Heading change per decision that the robot makes on its own (negative: to the right).
    noise_deg : float
        Standard deviation of the heading noise per decision.
    stride_cm : float
        Distance walked per decision.
    period_s : float
        Duration of one decision (the episode timer advances by this much).
    max_steps : int
        Decisions after which an episode ends as danger.
    """

    drift_deg: float = -3.0
    noise_deg: float = 1.0
    stride_cm: float = 8.5
    period_s: float = 1.0
    max_steps: int = 120

    def __post_init__(self):
        for name in ("drift_deg", "noise_deg", "stride_cm", "period_s"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite")
        if self.stride_cm <= 0 or self.stride_cm > CELL_CM:
            raise ValueError(f"stride_cm must be in (0, {CELL_CM}], got {self.stride_cm}")
        if self.period_s <= 0:
            raise ValueError(f"period_s must be > 0, got {self.period_s}")
        if self.noise_deg < 0:
            raise ValueError(f"noise_deg must be >= 0, got {self.noise_deg}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")

    @staticmethod
    def classify(x: float, y: float) -> tuple[Kind, int | None]:
        """Region of a position: ``(Kind.NORMAL, s)``, ``(Kind.TARGET, None)`` or danger."""
        cx, cy = int(math.floor(x / CELL_CM)), int(math.floor(y / CELL_CM))
        if 1 <= cx <= INNER[0] and 1 <= cy <= INNER[1]:
            return Kind.NORMAL, state_of_cell(cx, cy)
        if x >= TARGET_X_CM and TARGET_Y_CM[0] <= y < TARGET_Y_CM[1]:
            return Kind.TARGET, None
        return Kind.DANGER, None

    def reset(self, rng: np.random.Generator) -> int:
        self.x, self.y = START_CM
        self.heading_deg = 0.0
        self.steps = 0
        self.path = [(self.x, self.y)]
        self._rng = rng
        return self.classify(self.x, self.y)[1]

    def step(self, action: int) -> tuple[Kind, int | None]:
        """Walk one decision with action index ``action``; the region reached."""
        self.heading_deg += (ACTION_PHI[action] + self.drift_deg
                             + self.noise_deg * self._rng.standard_normal())
        h = math.radians(self.heading_deg)
        self.x += self.stride_cm * math.cos(h)
        self.y += self.stride_cm * math.sin(h)
        self.steps += 1
        self.path.append((self.x, self.y))
        kind, s = self.classify(self.x, self.y)
        if kind == Kind.NORMAL and self.steps >= self.max_steps:
            return Kind.DANGER, None
        return kind, s


@dataclass
class Episode:
    outcome: Kind
    steps: int
    distance_cm: float
    lateral_cm: float
    path: list


def record_learning_run(learner, field: GridField, episodes: int, seed: int = 0,
                        progress: bool = False):
    """Let ``learner`` (a float or bit-true model) learn on ``field`` and record it all.

    Order per decision (SARSA's): the learner picks ``a'`` for the new state, then takes the
    experience ``(s, a, r, s', a')``.  Returns ``(ops, episodes)``: ``ops`` is the list of
    calls in order, ``("act", s, a, explored)`` and ``("exp", Experience)``, enough to
    replay the run into another model or the core and check every action it picks.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    ticks_per_step = round(field.period_s * learner.config.tick_hz)
    if ticks_per_step < 1:
        raise ValueError("period_s * tick_hz must be at least one tick")
    rng = np.random.default_rng(seed)
    ops, stats = [], []
    loop = range(episodes)
    if progress:
        loop = tqdm(loop, desc="episodes", unit="ep")
    for _ in loop:
        s = field.reset(rng)
        a, explored = learner.act(s)
        ops.append(("act", s, a, explored))
        while True:
            kind, s_next = field.step(a)
            if kind == Kind.NORMAL:
                a_next, explored = learner.act(s_next)
                ops.append(("act", s_next, a_next, explored))
                x = Experience(s, a, kind, s_next, a_next, ticks=ticks_per_step)
            else:
                x = Experience(s, a, kind, s, 0, ticks=ticks_per_step)
            learner.update(x)
            ops.append(("exp", x))
            if kind != Kind.NORMAL:
                break
            s, a = s_next, a_next
        stats.append(Episode(kind, field.steps, field.x - START_CM[0],
                             abs(field.y - START_CM[1]), list(field.path)))
    return ops, stats
