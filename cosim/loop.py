"""The closed loop: a controller backend drives the plant, one control tick at a time.

Every backend is reached through a *port* with the same two coroutines,
``begin_episode()`` and ``tick(state, event) -> TickOut``.  The episode loop below is a
coroutine too, so it runs unchanged inside an Amaranth testbench or a cocotb test (where a
port's ``tick`` awaits the hardware's transaction: it wakes once per tick, not per clock)
and, through :func:`run_sync`, with the models.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from gaitcore.golden.controller import BitTrueController, ControllerConfig, FloatController
from gaitcore.golden.learner import Kind
from gaitcore.golden.shared.actions import ACTION_PHI

__all__ = ["ModelPort", "EpisodeResult", "run_episode", "run_sync", "sway_averaged",
           "MODEL_BACKENDS"]

class ModelPort:
    """A model controller (``float`` or ``fixed``) behind the port interface."""

    def __init__(self, kind: str, config: ControllerConfig):
        if kind not in MODEL_BACKENDS:
            raise ValueError(f"backend must be one of {sorted(MODEL_BACKENDS)} here, "
                             f"got {kind!r}")
        self.kind = kind
        self.controller = MODEL_BACKENDS[kind](config)

    @property
    def learner(self):
        return self.controller.learner

    async def configure(self) -> None:
        """The model was configured on creation (the hardware ports write registers)."""

    async def set_epsilon(self, epsilon: float) -> None:
        from dataclasses import replace
        self.learner.set_params(replace(self.learner.params, epsilon=epsilon))

    async def load_table(self, q_codes) -> None:
        from gaitcore.golden.learner import Q_FMT
        q = np.asarray(q_codes, dtype=np.int64)
        Q_FMT.check_code(q, "Q-table")
        if self.kind == "fixed":
            self.learner.load_table(q)
        else:
            self.learner.q = Q_FMT.to_float(q)

    async def dump_table(self) -> np.ndarray:
        return self.q_codes()

    async def begin_episode(self) -> None:
        self.controller.begin_episode()

    async def tick(self, state: int, event: Kind):
        return self.controller.tick(state, event)

    def q_codes(self) -> np.ndarray:
        """The Q-table as integer codes (the float model's values are quantised)."""
        from gaitcore.golden.learner import Q_FMT
        q = np.asarray(self.controller.learner.q)
        return q.astype(np.int64) if np.issubdtype(q.dtype, np.integer) else Q_FMT.to_int(q)


MODEL_BACKENDS = {"fixed": BitTrueController, "float": FloatController}


@dataclass
class EpisodeResult:
    episode: int
    outcome: str                 # "target", "danger", "fall" or "timeout"
    ticks: int
    duration_s: float
    decisions: int
    reward: float
    start_xy: tuple
    end_xy: tuple
    walking_distance_m: float
    lateral_offset_m: float
    mean_path_deviation_m: float
    actions: list = field(default_factory=list)     # (tick, state, action, explored)
    path: np.ndarray | None = None                  # (n, 2) torso x, y every tick
    goals: np.ndarray | None = None                 # (n, 12) when recorded

    def row(self) -> dict:
        d = asdict(self)
        for k in ("path", "goals", "actions"):
            d.pop(k)
        d["start_x_m"], d["start_y_m"] = d.pop("start_xy")
        d["end_x_m"], d["end_y_m"] = d.pop("end_xy")
        return d


def reward_of(outcome: str, ticks: int, tick_hz: int) -> float:
    """Eq. 21 as the learner applies it (a fall counts as danger)."""
    if outcome == "target":
        return 60.0 * tick_hz / max(ticks, 1)
    if outcome in ("danger", "fall"):
        return -1.0
    return 0.0


async def run_episode(plant, port, episode: int, seed: int, *, max_ticks: int = 6000,
                      carry_back: bool = True, record_goals: bool = False,
                      line_y: float | None = None) -> EpisodeResult:
    """One episode: set the robot down, walk until target, danger, a fall or ``max_ticks``.

    Positions are the torso's; its sideways position is averaged over a gait cycle
    (:func:`sway_averaged`), the sway being the balance oscillator's, not a drift.  Walking
    distance is along x from the start to the end position (paper 000, Table 6); the lateral
    offset is the end position's distance from the straight line through the start cell's
    centre along x (``line_y``, default the field's start y); the mean path deviation
    averages that distance over every tick of the walk.
    """
    obs = plant.start_episode(seed, carry_back=carry_back)
    await port.begin_episode()
    line_y = plant.field.start[1] if line_y is None else line_y
    actions, goals = [], []
    ticks = 0
    outcome = "timeout"
    while ticks < max_ticks:
        out = await port.tick(obs.state, obs.event)
        if not out.walking:
            outcome = obs.end_reason or "danger"
            break
        if out.decided:
            actions.append((ticks, out.state, out.action, bool(out.explored)))
        if record_goals:
            goals.append(np.asarray(out.goals, dtype=np.int64))
        obs = plant.step(out.goals)
        ticks += 1
    raw, _ = plant.trace.arrays()
    # Sideways, the walking position is the sway's mean; along x the raw position (a
    # trailing mean would lag the forward walk by half a gait cycle).
    path = np.column_stack([raw[:, 0],
                            sway_averaged(raw, 4 * plant.walker.params.ticks_half)[:, 1]])
    start, end = path[0], path[-1]
    dev = np.abs(path[:, 1] - line_y)
    tick_hz = int(round(1.0 / plant.walker.config.ctrl_dt))
    return EpisodeResult(
        episode=episode, outcome=outcome, ticks=ticks, duration_s=ticks / tick_hz,
        decisions=len(actions), reward=reward_of(outcome, ticks, tick_hz),
        start_xy=(float(start[0]), float(start[1])), end_xy=(float(end[0]), float(end[1])),
        walking_distance_m=float(end[0] - start[0]),
        lateral_offset_m=float(abs(end[1] - line_y)),
        mean_path_deviation_m=float(dev.mean()),
        actions=actions, path=path,
        goals=np.array(goals) if record_goals else None)


def sway_averaged(xy: np.ndarray, window: int) -> np.ndarray:
    """The torso path averaged over the last gait cycle at every tick (trailing window).

    The waist sways sideways by a few centimetres within each gait cycle (the balance
    oscillator); the robot's walking position is that sway's mean, so offsets are read on
    this path, as the drift figures of docs/robot.md are.  Where less than a cycle has been
    walked the average runs over what there is.
    """
    xy = np.asarray(xy, dtype=np.float64)
    c = np.cumsum(np.vstack([np.zeros((1, 2)), xy]), axis=0)
    idx = np.arange(1, len(xy) + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)[:, None]


def run_sync(coro):
    """Run a coroutine that never really suspends (the model ports) to completion."""
    try:
        coro.send(None)
    except StopIteration as stop:
        return stop.value
    coro.close()
    raise RuntimeError("a model port suspended: use an event loop or a simulator")
