"""Gymnasium environment of paper 000's learning task: walk straight to the target region.

``gaitcore/StraightWalk-v0`` (registered by ``import gaitcore``):

* **observation** ``Discrete(60)``: the paper's state s = 12 dy + dx + 1 (eq. 20) from the
  platform's two infrared sensors, minus one (Gymnasium counts from 0: observation 24 is
  the start state 25).  On the step that ends an episode in the boundary ring, it is the
  state cell nearest to the reading (the one the robot left);
* **action** ``Discrete(9)``: the turning direction phi in
  :data:`~gaitcore.golden.shared.actions.ACTION_PHI` ``= (-7, -4, -2, -1, 0, +1, +2, +4, +7)``
  degrees of hip yaw (paper Table 5: urgent, major, middle, minor right; straight; minor ...
  urgent left);
* **one step = one stride** (one gait cycle) of the walker; the first also walks the gait's
  start mode;
* **reward** eq. 21: ``60 / t`` on reaching the target region (t = seconds since the
  episode's walk began), ``-1`` on entering the danger region, 0 otherwise (a fall in a
  normal cell gives ``fall_reward``, 0 by default as eq. 21 has no term for it);
  ``reward="shaped"`` adds to it, every stride, the change of the potential
  ``(x - |y - y_line|) / cell`` of the torso's position (simulator truth, metres; ``y_line``
  the start's y, ``cell`` the field's cell): progress along the line minus the growth of the
  lateral offset, in cells.  It is potential-based, so it telescopes over an episode to the
  end position's potential minus the start's, and does not change which policy is best
  (Ng, Harada and Russell 1999, for an undiscounted return);
* the episode **terminates** at the target, in danger or on a fall (the platform's end
  state), and is **truncated** after ``max_strides`` strides.

The robot walks in the training scene under the platform (ideal tracking by default), a
:class:`~gaitcore.sim.platform.world.TrainingWorld` (:attr:`StraightWalkEnv.world`, which the
closed-loop plant drives too).  Reset
``"place"`` (default) stands the robot on the start cell directly with the gantry over it;
reset ``"platform"`` has the platform lift the robot where the last episode ended, carry it
back and lower it onto the start cell, the paper's cycle, and the walk restarts from where
the robot was set down.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from gaitcore.golden.gait import GaitParams
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.sim import ENV_ID
from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, WalkerConfig
from gaitcore.sim.offscreen import make_renderer
from gaitcore.sim.platform.field import DEFAULT_FIELD, FieldConfig, RangeSensorConfig
from gaitcore.sim.platform.gantry import PlatformConfig
from gaitcore.sim.platform.scene import DEFAULT_GANTRY, GantryConfig
from gaitcore.sim.platform.tracking import CameraConfig
from gaitcore.sim.platform.world import TrainingWorld

__all__ = ["ENV_ID", "RESET_MODES", "REWARDS", "StraightWalkEnv"]

RESET_MODES = ("place", "platform")
#: ``reward=`` choices: eq. 21 alone (the default), or eq. 21 plus the shaping term.
REWARDS = ("eq21", "shaped")


class StraightWalkEnv(gym.Env):
    """Walk-straight task on the simulated training platform.

    Parameters
    ----------
    instance : RobotInstance, optional
        The robot's mechanism error (default: part A's default instance).
    gait : GaitParams, optional
        Gait parameters (default: the walker's ``WALK_GAIT``).
    field : FieldConfig
        Field geometry.
    sensors : RangeSensorConfig
        Infrared sensor noise.
    platform : PlatformConfig
        Platform controller gains.
    gantry : GantryConfig
        Gantry geometry and drives.
    tracking : str
        ``"ideal"`` (default) or ``"camera"``.
    camera : CameraConfig
        Gantry camera resolution and frame rate.
    reset_mode : str
        ``"place"`` or ``"platform"``.
    max_strides : int
        Truncation limit, 1..1000 strides.
    fall_reward : float
        Reward for a fall outside the target and danger regions.
    reward : str
        ``"eq21"`` (default) or ``"shaped"`` (eq. 21 plus the potential-based shaping term
        above).
    render_mode : str, optional
        ``"rgb_array"``: :meth:`render` returns the overview camera's image.
    render_size : tuple of int
        (height, width) of rendered frames.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, instance=None, gait: GaitParams | None = None,
                 field: FieldConfig = DEFAULT_FIELD,
                 sensors: RangeSensorConfig = RangeSensorConfig(),
                 platform: PlatformConfig = PlatformConfig(),
                 gantry: GantryConfig = DEFAULT_GANTRY, tracking: str = "ideal",
                 camera: CameraConfig = CameraConfig(), reset_mode: str = "place",
                 max_strides: int = 60, fall_reward: float = 0.0, reward: str = "eq21",
                 render_mode: str | None = None, render_size: tuple[int, int] = (480, 640)):
        if reset_mode not in RESET_MODES:
            raise ValueError(f"reset_mode must be one of {RESET_MODES}, got {reset_mode!r}")
        if isinstance(max_strides, bool) or not isinstance(max_strides, int) \
                or not 1 <= max_strides <= 1000:
            raise ValueError(f"max_strides must be an integer in 1..1000, got {max_strides!r}")
        if not (isinstance(fall_reward, (int, float)) and math.isfinite(fall_reward)):
            raise ValueError(f"fall_reward must be a finite number, got {fall_reward!r}")
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        if len(render_size) != 2 or not all(isinstance(v, int) and 16 <= v <= 960
                                            for v in render_size):
            raise ValueError(f"render_size must be (height, width), integers in 16..960, "
                             f"got {render_size!r}")
        self.instance = default_instance() if instance is None else instance
        self.gait = WALK_GAIT if gait is None else gait
        self.field = field
        self.reset_mode = reset_mode
        self.max_strides = max_strides
        self.fall_reward = float(fall_reward)
        self.reward = reward
        self.render_mode = render_mode
        self.render_size = render_size

        instance, gait = self.instance, self.gait

        def make_walker(model, data):
            return Walker(model, data, instance, gait, WalkerConfig(ctrl_dt=gait.dt), seed=0)

        self.world = TrainingWorld(build_robot_mjcf(instance, stand_height=gait.height),
                                   make_walker, field=field, sensors=sensors,
                                   platform=platform, gantry=gantry, tracking=tracking,
                                   camera=camera)
        self.model, self.data = self.world.model, self.world.data
        self.walker, self.platform = self.world.driver, self.world.platform
        self.handles = self.world.handles

        self.observation_space = spaces.Discrete(field.n_states)
        self.action_space = spaces.Discrete(len(ACTION_PHI))
        self._renderer = None
        self._strides = 0
        self._done = True

    @property
    def on_tick(self):
        """Called with no arguments after every control tick of step() and carry_back()
        (filming, logging); None for nothing."""
        return self.world.on_tick

    @on_tick.setter
    def on_tick(self, fn) -> None:
        self.world.on_tick = fn

    def carry_back(self) -> None:
        """Run the platform until it has lifted the robot, carried it to the start cell and
        set it down (state ``OPERATION`` again)."""
        self.world.carry_back()

    def _potential(self) -> float:
        x, y = self.walker.torso_xy()
        return float(x - abs(y - self.field.start[1])) / self.field.cell

    def _observation(self) -> np.int64:
        return np.int64(self.world.state() - 1)

    def _info(self) -> dict:
        p = self.platform
        return {
            "state": int(self._observation()) + 1,
            "region": p.region.name.lower(),
            "reading": p.reading,
            "t": p.elapsed,
            "torso_xy": tuple(float(v) for v in self.walker.torso_xy()),
            "torso_yaw": float(self.walker.torso_yaw()),
            "strides": self._strides,
            "end_reason": p.end_reason,
        }

    # -- Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        walker_seed, sensor_seed = (int(v) for v in self.np_random.integers(0, 2**31 - 1, 2))
        self.world.set_down(walker_seed, sensor_seed, by_platform=self.reset_mode == "platform")
        self._strides = 0
        self._done = False
        return self._observation(), self._info()

    def step(self, action):
        if self._done:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in 0..{len(ACTION_PHI) - 1} "
                             f"(index into ACTION_PHI), got {action!r}")
        phi = float(ACTION_PHI[int(action)])
        w, p = self.walker, self.platform
        potential = self._potential()
        w.set_phi(phi)
        fell = False
        # One stride: up to and including the boundary tick that latches phi, then the
        # rest of the cycle (the next tick is the next stride's boundary), as Walker.stride.
        latched, left = False, 2 * self.gait.ticks_gait - 1
        while self.world.operating:
            fell = self.world.tick()
            if not latched:
                latched = bool(w.sample.stride_boundary and w.sample.mode == "gait")
                continue
            left -= 1
            if left == 0:
                break
        self._strides += 1
        terminated = not self.world.operating
        if not terminated:
            reward = 0.0
        elif p.end_reason == "target":
            reward = 60.0 / max(p.elapsed, 1e-9)
        elif p.end_reason == "danger":
            reward = -1.0
        else:
            reward = self.fall_reward
        if self.reward == "shaped":
            reward += self._potential() - potential
        truncated = not terminated and self._strides >= self.max_strides
        self._done = terminated or truncated
        info = self._info()
        info.update(phi=phi, fell=fell)
        return self._observation(), float(reward), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = make_renderer(self.model, *self.render_size)
        self._renderer.update_scene(self.data, camera="overview")
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.world.close()
