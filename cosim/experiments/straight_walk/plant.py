"""The plant of the closed loop: the MuJoCo humanoid on the training field under the platform.

The controller (a model or the hardware) sends twelve leg goal positions each control tick;
the plant applies them through the robot's servos (with its mechanism error), steps the
physics for one tick, lets the platform follow the robot and read its two infrared sensors,
and answers with the observation the controller needs: the state of the robot's cell (and,
with a heading camera, ``cell + 60 * bin`` of the heading it reads:
:mod:`gaitcore.sim.platform.heading`) and the event (normal, target, danger; a fall counts
as danger).  Between episodes the platform
lifts the robot, carries it back and sets it down on the start cell (the paper's cycle).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gaitcore.golden.learner import Kind
from gaitcore.sim.humanoid.env import StraightWalkEnv
from gaitcore.sim.platform.field import DEFAULT_FIELD
from gaitcore.sim.platform.heading import HeadingCamera

__all__ = ["Plant", "Observation", "EpisodeTrace", "HEADING_STREAM"]

#: The heading noise's stream: its generator is seeded with ``[episode seed, this]``, apart
#: from the episode's other streams (``seed`` for the set-down, ``seed + 1`` for the servos).
HEADING_STREAM = 0x48454144


@dataclass
class Observation:
    state: int          # 0..59: 12 * dy + dx of the cell the sensors place the robot in
    #                     (with the heading: + 60 * the bin of the camera's heading)
    event: Kind
    end_reason: str     # "", "target", "danger" or "fall"


@dataclass
class EpisodeTrace:
    """What one episode did, tick by tick (torso positions are the simulator's truth)."""

    xy: list = field(default_factory=list)
    yaw: list = field(default_factory=list)

    def arrays(self):
        return np.array(self.xy, dtype=np.float64).reshape(-1, 2), np.array(self.yaw)


class Plant:
    """Robot, field and platform, stepped one control tick at a time.

    Parameters
    ----------
    instance : RobotInstance
        Mechanism error of the robot.
    gait : GaitParams
        The gait the controller runs (its height sets the robot's home pose, its tick the
        control period).
    tracking : str
        Platform tracking mode, ``"ideal"`` (default) or ``"camera"``.
    field : FieldConfig, optional
        The training field (its target band); the paper's field by default.
    heading : HeadingCamera, optional
        The camera's heading in the state (``cell + n_cells * bin``); None (default): the
        cell alone, paper 000's state.  Its noise has a generator of its own, seeded from
        the episode's seed (:data:`HEADING_STREAM`), so the other streams are untouched.
    rows_only : bool
        With ``heading``: the state is the cell's row and the bin (``dy + n_rows * bin``,
        ``--state row-heading``) instead of the cell and the bin.
    """

    def __init__(self, instance, gait, tracking: str = "ideal", render_size=None, field=None,
                 heading: HeadingCamera | None = None, rows_only: bool = False):
        if rows_only and heading is None:
            raise ValueError("rows_only needs a heading camera (the row and the heading's bin)")
        self.env = StraightWalkEnv(instance=instance, gait=gait, tracking=tracking,
                                   field=DEFAULT_FIELD if field is None else field,
                                   reset_mode="place",
                                   render_mode="rgb_array" if render_size else None,
                                   render_size=render_size or (480, 640))
        self.world = self.env.world
        self.walker = self.world.driver
        self.platform = self.world.platform
        self.field = self.world.field
        self.model, self.data = self.world.model, self.world.data
        self._rng = np.random.default_rng(0)
        self.heading = heading
        self.rows_only = bool(rows_only)
        self._heading_rng = np.random.default_rng([0, HEADING_STREAM])
        self.trace = EpisodeTrace()
        self.on_tick = None

    # --- episodes -------------------------------------------------------------------------
    def start_episode(self, seed: int, carry_back: bool = True) -> Observation:
        """Bring the robot to the start cell (by the platform, after the first episode) and
        set it down; ``seed`` fixes the set-down error, sensor noise and servo dither."""
        if carry_back and self.world.placed:
            self.world.carry_back()
        self.env.reset(seed=int(seed))
        self._rng = np.random.default_rng(int(seed) + 1)
        self._heading_rng = np.random.default_rng([int(seed), HEADING_STREAM])
        self.trace = EpisodeTrace()
        self._record()
        return self.observe()

    def step(self, leg_goals) -> Observation:
        """Apply 12 leg goal positions for one control tick and observe."""
        self.world.tick(leg_goals, self._rng)
        self._record()
        if self.on_tick is not None:
            self.on_tick()
        return self.observe()

    def observe(self) -> Observation:
        state = self.world.state() - 1
        if self.heading is not None:
            deg = self.heading.read(self.walker.torso_yaw(), self._heading_rng)
            if self.rows_only:
                state = (state // self.field.n_states_x
                         + self.field.n_states_y * self.heading.bin_of(deg))
            else:
                state += self.field.n_states * self.heading.bin_of(deg)
        if self.world.operating:
            return Observation(state, Kind.NORMAL, "")
        reason = self.platform.end_reason or "danger"
        return Observation(state, Kind.TARGET if reason == "target" else Kind.DANGER, reason)

    def _record(self) -> None:
        self.trace.xy.append(tuple(float(v) for v in self.walker.torso_xy()))
        self.trace.yaw.append(float(self.walker.torso_yaw()))

    def frame(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()
