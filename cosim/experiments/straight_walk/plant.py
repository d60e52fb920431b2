"""The plant of the closed loop: the MuJoCo humanoid on the training field under the platform.

The controller (a model or the hardware) sends twelve leg goal positions each control tick;
the plant applies them through the robot's servos (with its mechanism error), steps the
physics for one tick, lets the platform follow the robot and read its two infrared sensors,
and answers with the observation the controller needs: the state of the robot's cell and
the event (normal, target, danger; a fall counts as danger).  Between episodes the platform
lifts the robot, carries it back and sets it down on the start cell (the paper's cycle).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from gaitcore.golden.learner import Kind

__all__ = ["Plant", "Observation", "EpisodeTrace"]


@dataclass
class Observation:
    state: int          # 0..59: 12 * dy + dx of the cell the sensors place the robot in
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
    """

    def __init__(self, instance, gait, tracking: str = "ideal", render_size=None, field=None):
        from gaitcore.sim.env import StraightWalkEnv
        from gaitcore.sim.field import DEFAULT_FIELD

        self.env = StraightWalkEnv(instance=instance, gait=gait, tracking=tracking,
                                   field=DEFAULT_FIELD if field is None else field,
                                   reset_mode="place",
                                   render_mode="rgb_array" if render_size else None,
                                   render_size=render_size or (480, 640))
        self.walker = self.env.walker
        self.platform = self.env.platform
        self.field = self.env.field
        self.model, self.data = self.env.model, self.env.data
        servos = self.walker.servos
        self._leg = np.concatenate([servos.left, servos.right])
        self._rng = np.random.default_rng(0)
        self.trace = EpisodeTrace()
        self.on_tick = None

    # --- episodes -------------------------------------------------------------------------
    def start_episode(self, seed: int, carry_back: bool = True) -> Observation:
        """Bring the robot to the start cell (by the platform, after the first episode) and
        set it down; ``seed`` fixes the set-down error, sensor noise and servo dither."""
        if carry_back and self.env._placed_once:
            self.env.carry_back()
        self.env.reset(seed=int(seed))
        self._rng = np.random.default_rng(int(seed) + 1)
        self.trace = EpisodeTrace()
        self._record()
        return self.observe()

    def step(self, leg_goals) -> Observation:
        """Apply 12 leg goal positions for one control tick and observe."""
        w = self.walker
        goals = w.home_goals.copy()
        goals[self._leg] = np.asarray(leg_goals, dtype=np.int64)
        n = w.config.goal_noise_ticks
        if n:
            goals[self._leg] = np.clip(goals[self._leg]
                                       + self._rng.integers(-n, n + 1, 12), 0, 4095)
        w.view.set_ctrl(self.data, w.servos.ctrl(goals))
        mujoco.mj_step(self.model, self.data, nstep=w.config.n_substeps)
        w.ticks += 1
        self.platform.update(fallen=w.fallen())
        self._record()
        if self.on_tick is not None:
            self.on_tick()
        return self.observe()

    def observe(self) -> Observation:
        from gaitcore.sim.platform import PlatformState

        p = self.platform
        state = self.field.nearest_state(*p.reading) - 1
        if p.state is PlatformState.OPERATION:
            return Observation(state, Kind.NORMAL, "")
        reason = p.end_reason or "danger"
        return Observation(state, Kind.TARGET if reason == "target" else Kind.DANGER, reason)

    def _record(self) -> None:
        self.trace.xy.append(tuple(float(v) for v in self.walker.torso_xy()))
        self.trace.yaw.append(float(self.walker.torso_yaw()))

    def frame(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()
