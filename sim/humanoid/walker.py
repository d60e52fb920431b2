"""The humanoid's driver: goal positions from a controller into the robot's servos.

The :class:`Walker` is the plant side of a walk: it sets the robot down (with its seeded
error), lets it settle, sends each control tick's goal positions through the robot
instance's servos (:class:`~gaitcore.sim.servo.ServoBank`), runs the physics for
``n_substeps = round(ctrl_dt / sim_dt)`` steps and tells when the robot has fallen.  Arms,
head and waist hold their home goals.  The twelve leg goals come from one controller:

* open loop (:meth:`Walker.tick`), from golden's
  :class:`~gaitcore.golden.controller.FloatGoalSource` (the float gait, the float IK and the
  servo map of :class:`~gaitcore.golden.controller.FloatController`, phi given from outside);
* closed loop (:meth:`Walker.step_goals`), from any controller (a model or the hardware).

A *stride* is one gait cycle (phases p3 and p4, 2 T): the body advances S^G and turns by
about phi degrees.  The first stride also walks the start mode (p1, p2).

Run-to-run variation (``seed``): the robot is set down with a small random error in
position and heading, and each servo's goal is dithered by up to ``goal_noise_ticks``
positions every tick (the readout noise and deadband of a real servo).  ``seed=None`` turns
both off: the walk is then a pure function of instance, gait and phis.  (A closed-loop
controller's goals are dithered with the caller's generator, :meth:`Walker.step_goals`.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from gaitcore.golden.controller import FloatGoalSource
from gaitcore.golden.gait import GaitParams
from gaitcore.golden.shared.geometry import DEFAULT_LEG
from gaitcore.golden.shared.servo import SERVO_TICKS_PER_TURN
from gaitcore.sim.humanoid.joints import JOINTS, servo_bank
from gaitcore.sim.humanoid.robot import (SIM_DT, RobotView, add_floor, build_robot_mjcf,
                                         home_joint_angles)

__all__ = ["WalkerConfig", "Walker", "WalkResult", "walk", "robot_alone", "WALK_GAIT",
           "WALK_GAIT_TOML"]

#: The gait the robot walks by default (see the file for why it differs from the golden
#: model's default).
WALK_GAIT_TOML = Path(__file__).resolve().parent / "walk_gait.toml"
WALK_GAIT = GaitParams.from_toml(WALK_GAIT_TOML)


@dataclass(frozen=True)
class WalkerConfig:
    """Timing, set-down noise and fall detection of a walk.

    Parameters
    ----------
    ctrl_dt : float
        Control tick (s); must equal the gait's ``1 / tick_rate``.
    sim_dt : float
        Physics step (s); must equal the model's ``opt.timestep``.
    settle : float
        Time the robot stands in its home pose after being set down, before the walk (s).
    start_xy_std : float
        Set-down position error, standard deviation per axis (m), when seeded.
    start_yaw_std : float
        Set-down heading error, standard deviation (rad), when seeded.
    goal_noise_ticks : int
        Goal dither: each tick every servo goal moves by a uniform integer in
        ``[-n, n]``, when seeded.
    fall_height : float
        Fallen when the torso origin is lower than this above the floor (m).
    fall_tilt : float
        Fallen when the torso tilts more than this from upright (rad).
    """

    ctrl_dt: float = 0.01
    sim_dt: float = SIM_DT
    settle: float = 0.3
    start_xy_std: float = 0.003
    start_yaw_std: float = 0.005
    goal_noise_ticks: int = 1
    fall_height: float = 0.14
    fall_tilt: float = 0.8

    def __post_init__(self):
        for name in ("ctrl_dt", "sim_dt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= 0.1):
                raise ValueError(f"WalkerConfig.{name} must be in (0, 0.1] s, got {v!r}")
        if self.n_substeps < 1 or abs(self.n_substeps * self.sim_dt - self.ctrl_dt) > 1e-9:
            raise ValueError(f"WalkerConfig: ctrl_dt ({self.ctrl_dt}) must be a whole "
                             f"multiple of sim_dt ({self.sim_dt})")
        for name in ("settle", "start_xy_std", "start_yaw_std"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"WalkerConfig.{name} must be finite and >= 0, got {v!r}")
        if isinstance(self.goal_noise_ticks, bool) or not isinstance(self.goal_noise_ticks, int) \
                or not 0 <= self.goal_noise_ticks <= 20:
            raise ValueError(f"WalkerConfig.goal_noise_ticks must be an integer in [0, 20], "
                             f"got {self.goal_noise_ticks!r}")
        if not (0 < self.fall_height < 0.5):
            raise ValueError(f"WalkerConfig.fall_height must be in (0, 0.5) m, "
                             f"got {self.fall_height!r}")
        if not (0 < self.fall_tilt < math.pi):
            raise ValueError(f"WalkerConfig.fall_tilt must be in (0, pi) rad, "
                             f"got {self.fall_tilt!r}")

    @property
    def n_substeps(self) -> int:
        return round(self.ctrl_dt / self.sim_dt)


class Walker:
    """Drives the robot one control tick at a time: open loop, or with a controller's goals.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        A model holding the robot (alone or in a scene).
    instance : RobotInstance
        The robot's mechanism error (the one the model was built from).
    gait_params : GaitParams
        Gait; its tick rate must match ``config.ctrl_dt``.
    config : WalkerConfig
    seed : int or None
        Seed of the run-to-run variation; None for none.
    prefix : str
        Prefix of the robot's names in ``model``.
    """

    def __init__(self, model, data, instance, gait_params: GaitParams,
                 config: WalkerConfig = WalkerConfig(), *, seed: int | None = None,
                 prefix: str = ""):
        if not isinstance(gait_params, GaitParams):
            raise TypeError(f"gait_params must be a GaitParams, got "
                            f"{type(gait_params).__name__}")
        if abs(gait_params.dt - config.ctrl_dt) > 1e-12:
            raise ValueError(f"config.ctrl_dt ({config.ctrl_dt} s) must equal the gait's "
                             f"control tick 1/tick_rate ({gait_params.dt} s)")
        if abs(model.opt.timestep - config.sim_dt) > 1e-12:
            raise ValueError(f"config.sim_dt ({config.sim_dt} s) must equal the model's "
                             f"timestep ({model.opt.timestep} s)")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)
                                 or seed < 0):
            raise ValueError(f"seed must be None or an integer >= 0, got {seed!r}")
        self.model, self.data, self.instance = model, data, instance
        self.params, self.config, self.seed = gait_params, config, seed
        self.view = RobotView(model, prefix)
        self.servos = servo_bank(instance)
        home = home_joint_angles(gait_params.height)
        self._home_angles = np.array([home[j] for j in JOINTS])
        self.home_goals = self.servos.goals(self._home_angles)
        self._leg = np.concatenate([self.servos.left, self.servos.right])
        self.reset()

    # --- state ---------------------------------------------------------------------------
    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        """Set the robot down at ``(x, y)`` facing ``yaw`` in its home pose, let it settle
        for ``config.settle`` s, and get a fresh goal source ready (the walk starts at the
        next tick).  The seeded set-down error is added to the pose."""
        cfg = self.config
        self._rng = np.random.default_rng(self.seed) if self.seed is not None else None
        if self._rng is not None:
            dx, dy = self._rng.normal(0.0, cfg.start_xy_std, 2)
            x, y = x + dx, y + dy
            yaw += self._rng.normal(0.0, cfg.start_yaw_std)
        mujoco.mj_resetData(self.model, self.data)
        ctrl = self.servos.ctrl(self.home_goals)
        self.view.set_pose(self.data, dict(zip(JOINTS, ctrl)), x=x, y=y, yaw=yaw,
                           z=self.params.height + DEFAULT_LEG.ankle_to_sole + 0.002)
        self.view.set_ctrl(self.data, ctrl)
        mujoco.mj_forward(self.model, self.data)
        n = round(cfg.settle / cfg.sim_dt)
        if n:
            mujoco.mj_step(self.model, self.data, nstep=n)
        self.source = FloatGoalSource(self.params)
        self._block_ctrl, self._k = (), 0
        self.goals = self.home_goals.copy()
        self.unreachable = False
        self.sample = None
        self.ticks = 0
        self.strides_done = 0
        self._latched = False

    @property
    def time(self) -> float:
        """Walking time since the last reset (s)."""
        return self.ticks * self.config.ctrl_dt

    @property
    def done(self) -> bool:
        """The open-loop walk has sent the last tick of its end mode."""
        return self.source.done and self._k >= len(self._block_ctrl)

    def set_phi(self, phi: float) -> None:
        """Turning direction (deg) that the next stride boundary latches."""
        self.source.set_phi(phi)

    def request_stop(self) -> None:
        """Finish the running stride, then walk the end mode."""
        self.source.request_stop()

    # --- stepping ------------------------------------------------------------------------
    def tick(self, phi: float | None = None) -> None:
        """One control tick open loop.  ``phi`` (deg), if given, is the turning direction the
        next stride boundary latches (the gait never changes it mid-stride)."""
        if phi is not None:
            self.source.set_phi(phi)
        if self._k >= len(self._block_ctrl):
            self._next_block()
        k = self._k
        self._k += 1
        self.sample = self._block_samples[k]
        self.goals = self._block_goals[k]
        self.unreachable = bool(self._block_unreachable[k])
        self._step(self._block_ctrl[k])

    def step_goals(self, leg_goals, rng: np.random.Generator | None = None,
                   on_substep=None) -> None:
        """One control tick with twelve leg goal positions from a controller (left leg then
        right, :data:`~gaitcore.golden.shared.geometry.JOINTS` order); ``rng``, if given,
        dithers them by up to ``config.goal_noise_ticks``.  ``on_substep()``, if given, is
        called after every physics step of the tick (to integrate contact forces)."""
        goals = self.home_goals.copy()
        goals[self._leg] = np.asarray(leg_goals, dtype=np.int64)
        n = self.config.goal_noise_ticks
        if rng is not None and n:
            goals[self._leg] = np.clip(goals[self._leg]
                                       + rng.integers(-n, n + 1, len(self._leg)), 0,
                                       SERVO_TICKS_PER_TURN - 1)
        self.goals = goals
        self._step(self.servos.ctrl(goals), on_substep)

    def hold_home(self) -> None:
        """The servos hold the home pose for one control tick (the robot hangs or stands)."""
        self.view.set_ctrl(self.data, self.servos.ctrl(self.home_goals))
        mujoco.mj_step(self.model, self.data, nstep=self.config.n_substeps)

    def _step(self, ctrl, on_substep=None) -> None:
        self.view.set_ctrl(self.data, ctrl)
        if on_substep is None:
            mujoco.mj_step(self.model, self.data, nstep=self.config.n_substeps)
        else:
            for _ in range(self.config.n_substeps):
                mujoco.mj_step(self.model, self.data)
                on_substep()
        self.ticks += 1

    def _next_block(self) -> None:
        """Servo controls for the source's next block of ticks (up to a stride boundary),
        dithered and mapped in one go (per-tick calls would cost more than the physics)."""
        block = self.source.next_block()
        goals = np.tile(self.home_goals, (len(block.samples), 1))
        goals[:, self._leg] = block.goals
        if self._rng is not None and self.config.goal_noise_ticks:
            n = self.config.goal_noise_ticks
            goals = np.clip(goals + self._rng.integers(-n, n + 1, goals.shape), 0,
                            SERVO_TICKS_PER_TURN - 1)
        self._block_samples = block.samples
        self._block_goals = goals
        self._block_unreachable = block.unreachable
        self._block_ctrl = self.servos.ctrl(goals)
        self._k = 0

    def stride(self, phi: float = 0.0) -> None:
        """Walk one whole gait cycle with turning direction ``phi`` (deg of hip yaw).

        The first call also walks the start mode.  Stops early if the robot falls.
        """
        self.source.set_phi(phi)
        # Tick up to and including the boundary tick that latches phi ...
        while True:
            self.tick()
            if self.sample.stride_boundary and self.sample.mode == "gait":
                break
            if self.fallen():
                return
        # ... then the rest of the cycle, so that the next tick is the next boundary.
        for _ in range(2 * self.params.ticks_gait - 1):
            self.tick()
            if self.fallen():
                return
        self.strides_done += 1

    def finish(self) -> None:
        """Walk the end mode (the feet come together) and stop."""
        self.source.request_stop()
        while not self.done and not self.fallen():
            self.tick()

    # --- observation ---------------------------------------------------------------------
    def fallen(self) -> bool:
        """Torso lower than ``fall_height`` or tilted more than ``fall_tilt``."""
        z = self.view.torso_pos(self.data)[2]
        return bool(z < self.config.fall_height
                    or self.view.torso_up(self.data) < math.cos(self.config.fall_tilt))

    def torso_xy(self) -> np.ndarray:
        return self.view.torso_pos(self.data)[:2]

    def torso_yaw(self) -> float:
        return self.view.torso_yaw(self.data)


@dataclass
class WalkResult:
    """A walk's outcome.  Positions are the torso origin's, in the floor plane (m).

    Attributes
    ----------
    t : ndarray (N,)
        Time of each control tick since the walk began (s).
    torso : ndarray (N, 3)
        Torso origin per tick (m).
    yaw : ndarray (N,)
        Torso heading per tick (rad).
    stride_xy : ndarray (K + 1, 2)
        Torso position at the walk's start and at the end of each stride completed.
    fell : bool
    strides : int
        Gait cycles completed.
    distance : float
        Path length of ``stride_xy`` (m): how far the robot walked (the sway averages out
        over a stride).
    """

    t: np.ndarray
    torso: np.ndarray
    yaw: np.ndarray
    stride_xy: np.ndarray
    fell: bool
    strides: int
    distance: float = field(init=False)

    def __post_init__(self):
        d = np.diff(self.stride_xy, axis=0)
        self.distance = float(np.sum(np.hypot(d[:, 0], d[:, 1])))

    def smoothed_xy(self, window: int) -> np.ndarray:
        """Torso ``(x, y)`` per tick, averaged over ``window`` ticks centred on each (fewer
        at the ends): with ``window`` one gait cycle, the side-to-side sway averages out
        and what is left is where the robot is going."""
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"window must be an integer >= 1 (ticks), got {window!r}")
        xy = self.torso[:, :2]
        c = np.concatenate([np.zeros((1, 2)), np.cumsum(xy, axis=0)])
        n = len(xy)
        lo = np.clip(np.arange(n) - window // 2, 0, n)
        hi = np.clip(np.arange(n) + (window - window // 2), 0, n)
        return (c[hi] - c[lo]) / (hi - lo)[:, None]


def robot_alone(instance, gait_params: GaitParams | None = None):
    """The robot on a flat floor: ``(model, data)``."""
    model = mujoco.MjModel.from_xml_string(add_floor(build_robot_mjcf(
        instance, stand_height=(gait_params or WALK_GAIT).height)))
    return model, mujoco.MjData(model)


def walk(instance, gait_params: GaitParams, phis, *, seed: int | None = None,
         config: WalkerConfig = WalkerConfig(), x: float = 0.0, y: float = 0.0,
         yaw: float = 0.0, stop_x: float | None = None, model_data=None) -> WalkResult:
    """Walk one stride per entry of ``phis`` (deg) on a flat floor, then the end mode.

    Stops early when the robot falls or its torso passes ``x = stop_x``.  ``model_data``
    reuses a ``(model, data)`` pair from :func:`robot_alone` (built for ``instance``).
    """
    model, data = model_data or robot_alone(instance, gait_params)
    w = Walker(model, data, instance, gait_params, config, seed=seed)
    w.reset(x, y, yaw)
    t, torso, yaws = [], [], []
    stride_xy = [w.torso_xy()]

    def record():
        t.append(w.time)
        torso.append(w.view.torso_pos(data))
        yaws.append(w.torso_yaw())

    record()
    n, seen, completed, fell = len(phis), 0, 0, False
    if n == 0:
        w.request_stop()
    while not w.done:
        w.tick(phis[seen] if seen < n else None)
        record()
        s = w.sample
        if s.stride_boundary:
            if seen:
                completed += 1
                stride_xy.append(torso[-1][:2])
            if s.mode == "gait":
                seen += 1
                if seen == n or (stop_x is not None and torso[-1][0] >= stop_x):
                    w.request_stop()
        if w.fallen():
            fell = True
            break
    if not fell:
        stride_xy.append(torso[-1][:2])
    w.strides_done = completed
    return WalkResult(t=np.array(t), torso=np.array(torso), yaw=np.array(yaws),
                      stride_xy=np.array(stride_xy), fell=fell, strides=completed)
