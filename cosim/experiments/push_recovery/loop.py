"""Paper 002's closed loop: torso IMU -> pitch estimator -> balance learner -> oscillator ->
leg IK -> servos, walking in place, pushed from behind by the pendulum.

The controller is a model of :mod:`gaitcore.golden.push_controller` (``config.backend``:
the float chain, or the bit-true one the hardware must equal).  One control tick (100 Hz,
the gait's tick; the paper's loop ran at 83.3 Hz):

1. the pendulum is held behind the robot, or swinging (:class:`Pusher`);
2. the torso IMU's reading (:mod:`gaitcore.sim.imu`) goes through the pitch estimator:
   ``(theta_p, dtheta_p)``;
3. the balance function is queried at ``x = (theta_p, dtheta_p, S_x)`` and ``x`` is kept
   as a state of the running step.  If this tick starts a step, the step before is closed
   first (eq. 4 and 5 with the pitch now and the step size measured from the feet now, its
   learning done) and ``A_p = S_x + B_p(x)``, saturated to the gait's stride range,
   becomes the new step's stride (latched at this very tick);
4. the gait ticks; the IK gives the twelve leg goals; the walker steps the physics,
   summing the pendulum's contact force on the robot at every physics step.

A fall (the walker's test: torso tilted over 0.8 rad or low) ends the running step there
(learnt from, ``learn_falling_step``, or dropped), leaves the robot lying for ``lie_s``,
then sets it back standing (the walker's reset) and restarts the estimator and the gait;
the map keeps what it learnt.  The settling of a reset (0.3 s) is outside the run's clock.
"""

from __future__ import annotations

import collections
import copy
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.checks import check_range
from gaitcore.golden.gait import REPLAN_MODES
from gaitcore.golden.lateral import LateralConfig
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.cosim.loop.ports import HARDWARE_BACKENDS, run_sync
from gaitcore.golden.push_controller import CONTROLLERS, PushSettings
from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import add_floor, build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker
from gaitcore.sim.imu import Imu, ImuNoise
from gaitcore.sim.push import PAPER_PENDULUM, Pendulum, add_pendulum

from .lateral import nominal_roll
from .scene import back_point

__all__ = ["LoopConfig", "Pusher", "BalanceRun", "StepRecord", "run_balance",
           "run_balance_async", "PushModelPort", "make_controller", "push_settings", "feet_lead",
           "IN_PLACE_GAIT", "robot_mass"]

#: Where the pendulum's anchor waits between pushes (world, m).
PARK = (-5.0, 0.0, 2.0)

#: The experiments' settings (LoopConfig: the mid-step re-plan, the lateral reflex): written
#: into a run folder's settings and report only when set, so folders from before them stay
#: resumable.
OPTIONAL_KEYS = ("replan", "replan_ticks", "replan_min", "lateral_gain")

#: Paper 000's walking gait, commanded to walk in place (S_x = 0).
IN_PLACE_GAIT = WALK_GAIT.replace(stride=0.0)


@dataclass(frozen=True)
class LoopConfig:
    """One run of the closed loop.

    Parameters
    ----------
    duration : float
        Run length, s, (0, 120].
    push_times : tuple of float
        When the sphere reaches the bottom of its swing (the hit), s from the run's start,
        each in [2, duration).
    mass_scale : float
        The pendulum's mass over the robot-scaled paper pendulum's, (0, 5] (0.5: our robot
        cannot recover from the full push with any one stride, docs/push-recovery.md).
    eta : float
        Eq. 5's learning rate, m of stride per rad of end-of-step pitch, > 0 (the paper's
        2.0 is in its CPG's activation units; docs/push-recovery.md).
    p_theta, p_s : float
        Eq. 4's constants (the paper's 0.1 rad and 30 / m).
    init_d : float
        The LWPR kernel's metric, > 0 (the library's default is 25; 100 halves the
        kernel's width, docs/push-recovery.md).
    norm_in : tuple of float
        LWPR input scales (rad, rad/s, m), each > 0.
    learn : bool
        False: B_p stays zero (the untrained robot).
    lie_s : float
        How long a fallen robot lies before it is set back standing, s, [0, 10].
    max_stride_frac : float
        A_p is saturated to this fraction of the gait's ``max_stride``, (0, 1).
    learn_falling_step : bool
        The step in which a fall is detected ends at the detection and is learnt from
        (True), or is dropped (False); nothing is learnt after it until the robot stands.
    imu_noise : ImuNoise
    g_floor : float
        No learning from a step whose ``|G|`` is below this, rad, >= 0 (0: the paper's).
    recent_s : float or None
        Train only the states of a step's last ``recent_s`` s, (0, 1]; None: all (paper).
    period : float or None
        The in-place gait's step period T, s, [0.2, 0.6]; None: paper 000's (0.44 s).  An
        experiment-level setting: a shorter step lands the step after a hit sooner
        (docs/push-recovery.md, the feasibility search).
    capacity : int
        States the balance core stores a step, [1, 1024] (the bit-true model and the core;
        default 64, balance_bittrue.py says why): a step longer than that learns its first
        ``capacity`` states.  The float model keeps every state (only 64 is allowed there).
    replan : {None, "both", "swing"}
        The float gait's mid-swing re-plan (:class:`~gaitcore.golden.gait.FloatGait`):
        a tick's A_p that differs from the running step's stride re-plans the step's
        sagittal foot trajectories from where they are (docs/push-recovery.md).  None
        (default): the oscillator's latch at a step's start only.  Float backend only.
    replan_ticks : int or None
        With ``replan``: the re-planned step is cut to end this many ticks after the
        re-plan (the support exchange brought forward), >= 2; None: at its planned end.
    replan_min : float
        With ``replan``: a tick's A_p re-plans only when it differs from the running stride
        by at least this, m, >= 0 (0: any change).
    lateral_gain : float
        The lateral reflex (:mod:`gaitcore.golden.lateral`): waist offset per
        rad of the torso roll's deviation from the make's nominal roll
        (:func:`.lateral.nominal_roll` of the run's gait), m/rad, [0, 0.5]; 0 (default):
        off.  Every backend: the models, and the push controller's core with the reflex's
        core (:mod:`gaitcore.hdl.lateral`) built for the gain (docs/push-recovery.md, "The
        lateral reflex").
    backend : {"float", "fixed", "amaranth", "icarus", "verilator"}
        The controller: a model (:mod:`gaitcore.golden.push_controller`), float or bit-true
        (the hardware's codes; g_floor and recent_s unset), or the push controller's core
        in a simulator, every tick checked against the bit-true model (:mod:`.jobs`).
    """
    duration: float = 30.0
    push_times: tuple[float, ...] = (14.0, 24.0)
    mass_scale: float = 0.5
    eta: float = 0.3
    p_theta: float = 0.1
    p_s: float = 30.0
    init_d: float = 100.0
    norm_in: tuple[float, float, float] = (0.5, 2.0, 0.1)
    learn: bool = True
    lie_s: float = 1.0
    max_stride_frac: float = 0.9
    learn_falling_step: bool = True
    imu_noise: ImuNoise = field(default_factory=ImuNoise)
    g_floor: float = 0.0
    recent_s: float | None = None
    period: float | None = None
    capacity: int = 64
    backend: str = "float"
    replan: str | None = None
    replan_ticks: int | None = None
    replan_min: float = 0.0
    lateral_gain: float = 0.0

    def __post_init__(self):
        if isinstance(self.capacity, bool) or not isinstance(self.capacity, int) \
                or not 1 <= self.capacity <= 1024:
            raise ValueError(f"capacity must be an integer in [1, 1024], got "
                             f"{self.capacity!r}")
        if self.backend == "float" and self.capacity != 64:
            raise ValueError("capacity is the balance core's store: the float model keeps "
                             "every state (capacity 64 only)")
        if self.backend not in (*CONTROLLERS, *HARDWARE_BACKENDS):
            raise ValueError(f"backend must be one of "
                             f"{', '.join((*CONTROLLERS, *HARDWARE_BACKENDS))}, "
                             f"got {self.backend!r}")
        if self.replan not in REPLAN_MODES:
            raise ValueError(f"replan must be one of {REPLAN_MODES}, got {self.replan!r}")
        if self.replan is not None and self.backend != "float":
            raise ValueError("replan is a float-gait experiment: backend float only")
        if self.replan_ticks is not None and (self.replan is None or isinstance(
                self.replan_ticks, bool) or not isinstance(self.replan_ticks, int)
                or self.replan_ticks < 2):
            raise ValueError(f"replan_ticks must be an integer >= 2 with replan set, got "
                             f"{self.replan_ticks!r}")
        check_range("replan_min", self.replan_min, 0.0, 1.0, unit="m")
        if self.replan_min and self.replan is None:
            raise ValueError("replan_min needs replan set")
        check_range("lateral_gain", self.lateral_gain, 0.0, 0.5, unit="m/rad")
        if self.recent_s is not None:
            check_range("recent_s", self.recent_s, 0.0, 1.0, lo_open=True, unit="s")
        if self.period is not None:
            check_range("period", self.period, 0.2, 0.6, unit="s")
        check_range("duration", self.duration, 0.0, 120.0, lo_open=True, unit="s")
        object.__setattr__(self, "push_times", tuple(float(t) for t in self.push_times))
        for t in self.push_times:
            check_range("push_times", t, 2.0, self.duration, hi_open=True, unit="s")
        check_range("mass_scale", self.mass_scale, 0.0, 5.0, lo_open=True)
        check_range("init_d", self.init_d, 0.0, math.inf, lo_open=True)
        check_range("lie_s", self.lie_s, 0.0, 10.0, unit="s")
        check_range("max_stride_frac", self.max_stride_frac, 0.0, 1.0, lo_open=True,
                    hi_open=True)
        if len(self.norm_in) != 3:
            raise ValueError(f"norm_in must have 3 numbers (rad, rad/s, m), got {self.norm_in}")
        self.balance()   # checks eta, p_theta, p_s, g_floor

    def lwpr(self) -> LwprConfig:
        return LwprConfig(n_in=3, init_d=self.init_d, norm_in=tuple(self.norm_in))

    def balance(self) -> BalanceParams:
        recent = (None if self.recent_s is None
                  else max(1, round(self.recent_s / self.gait().dt)))
        return BalanceParams(self.p_theta, self.p_s, self.eta, self.g_floor, recent)

    def gait(self):
        """The in-place gait of the run (paper 000's, its period replaced if set)."""
        return IN_PLACE_GAIT if self.period is None else IN_PLACE_GAIT.replace(
            period=self.period)


def robot_mass(model) -> float:
    """The robot's mass in a model that holds only the robot and the floor, kg."""
    return float(np.sum(model.body_mass))


class Pusher:
    """The pendulum of :func:`~gaitcore.sim.push.add_pendulum`, pushing at given run times.

    Held at its release angle behind the robot, except from the release (a quarter swing
    before the hit) to ``after_s`` past the hit.  At the release its anchor is moved so that
    the sphere's lowest point is where the robot's back will be at the hit: walking in place
    is periodic, so that is where the back was one gait cycle (``cycle_s``) before the hit
    (the back sways 0.13 m from side to side within a cycle: aimed at the back as it is at
    the release, the sphere met the chest's side edge, with impulses of 2 N s across and
    down).  Without that record (the first cycle after a reset) the back as it is at the
    release is the aim.  After the swing the pendulum is parked far behind.
    """

    def __init__(self, model, pendulum: Pendulum, hits, *, name: str = "push",
                 after_s: float = 0.6,
                 cycle_s: float = 2 * IN_PLACE_GAIT.ticks_gait * IN_PLACE_GAIT.dt,
                 dt: float = IN_PLACE_GAIT.dt):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}_hinge")
        if jid < 0:
            raise ValueError(f"the model has no joint {name}_hinge (add_pendulum)")
        self.model, self.pendulum = model, pendulum
        self.hits = tuple(float(h) for h in hits)
        self.quarter = pendulum.quarter_swing()
        self.after_s = after_s
        self._qpos, self._dof = model.jnt_qposadr[jid], model.jnt_dofadr[jid]
        self._anchor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{name}_anchor")
        self.sphere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_sphere")
        self._swinging = None
        self._cancelled: set[int] = set()
        self.cycle_s, self.dt = cycle_s, dt
        self._backs = collections.deque(maxlen=round(cycle_s / dt) + 2)   # (t, point)
        self.aims: list[np.ndarray] = []     # per release: the point aimed at

    def active(self, t: float) -> int | None:
        """The index of the push whose swing is on at run time ``t``, or None."""
        for k, h in enumerate(self.hits):
            if h - self.quarter <= t < h + self.after_s and k not in self._cancelled:
                return k
        return None

    def park(self, data) -> None:
        """End the running swing now (before the robot is set back standing)."""
        if self._swinging is not None:
            self._cancelled.add(self._swinging)
        self._swinging = None
        self._backs.clear()     # the reset restarts the gait: its sway's phase is new
        self.model.body_pos[self._anchor] = PARK
        data.qpos[self._qpos] = self.pendulum.release_angle
        data.qvel[self._dof] = 0.0

    def _aim(self, t_hit: float, data) -> np.ndarray:
        want = t_hit - self.cycle_s
        for t, p in self._backs:
            if abs(t - want) < self.dt / 2:
                return p
        return back_point(data, self.model)

    def before_tick(self, t: float, data) -> None:
        self._backs.append((t, back_point(data, self.model)))
        k = self.active(t)
        if k is not None and self._swinging != k:
            target = self._aim(self.hits[k], data)
            self.aims.append(target)
            self.model.body_pos[self._anchor] = (target[0] - self.pendulum.radius, target[1],
                                                 target[2] + self.pendulum.length)
            data.qpos[self._qpos] = self.pendulum.release_angle
            data.qvel[self._dof] = 0.0
        self._swinging = k
        if k is None:
            # Parked far behind: a reset of the robot (its settling, with the pendulum
            # hanging at the bottom of its swing) must not meet it.
            self.model.body_pos[self._anchor] = PARK
            data.qpos[self._qpos] = self.pendulum.release_angle
            data.qvel[self._dof] = 0.0

    def force_on_robot(self, data) -> np.ndarray:
        """The sphere's contact force on the robot now (world frame, N)."""
        f6, total = np.zeros(6), np.zeros(3)
        for i in range(data.ncon):
            c = data.contact[i]
            if self.sphere not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(self.model, data, i, f6)
            # In the contact frame, whose normal (first row) points from geom1 to geom2:
            # the force geom1 exerts on geom2.
            f = c.frame.reshape(3, 3).T @ f6[:3]
            total += f if c.geom1 == self.sphere else -f
        return total


@dataclass
class StepRecord:
    """One closed step."""
    index: int
    t_start: float
    t_end: float
    stride: float          # A_p latched for the step (m)
    theta_end: float       # estimated pitch at its end (rad)
    step_size: float       # S_Ex measured from the feet (m of stride)
    gradient: float        # eq. 4
    fallen: bool
    learnt: int            # states trained (0 when fallen or not learning)
    states: np.ndarray     # (n, 3) the states queried during the step


@dataclass
class BalanceRun:
    """A run's record: per tick, per step, per push."""
    config: LoopConfig
    seed: int
    t: np.ndarray = None
    theta: np.ndarray = None        # estimated pitch (rad)
    theta_true: np.ndarray = None   # the torso's pitch from MuJoCo (rad)
    rate: np.ndarray = None         # estimated pitch rate (rad/s)
    activation: np.ndarray = None   # A_p latched for the running step (m)
    query: np.ndarray = None        # S_x + B_p(x) at this tick (m)
    steps: list = field(default_factory=list)
    falls: list = field(default_factory=list)      # run times of fall detections
    impulses: list = field(default_factory=list)   # per push: (x, y, z) N s on the robot
    maps: list = field(default_factory=list)       # (step index, map copy) after each step
    robot_mass: float = 0.0
    n_fields: int = 0                              # the map's fields at the end
    equal_bittrue: bool | None = None              # hardware: every cmd the model's
    map_equal: bool | None = None                  # hardware: the dumped map the model's

    def push_fell(self, k: int, window: float = 3.0) -> bool:
        """A fall within ``window`` s after push ``k``'s hit."""
        h = self.config.push_times[k]
        return any(h <= f < h + window for f in self.falls)

    def return_to_zero(self, k: int, threshold: float = 0.01) -> float | None:
        """Seconds from push ``k``'s hit until the latched step size ``|A_p|`` stays below
        ``threshold`` (m) up to the next push (or the run's end); None if it fell or never
        settled."""
        if self.push_fell(k):
            return None
        h = self.config.push_times[k]
        end = (self.config.push_times[k + 1] if k + 1 < len(self.config.push_times)
               else self.config.duration)
        sel = (self.t >= h) & (self.t < end)
        above = np.flatnonzero(sel & (np.abs(self.activation) >= threshold))
        if len(above) == 0:
            return 0.0
        last = above[-1]
        if last + 1 >= len(self.t) or self.t[last + 1] >= end:
            return None
        return float(self.t[last + 1] - h)


def _scene(instance) -> str:
    xml = add_floor(build_robot_mjcf(instance, stand_height=IN_PLACE_GAIT.height))
    # A side camera for the film (cameras change no physics).
    return xml.replace("</worldbody>", '<camera name="side" pos="-0.1 -1.3 0.35" '
                       'xyaxes="1 0 0 0 0.2 1"/></worldbody>', 1)


def feet_lead(model, data, walker) -> float:
    """The left foot's lead over the right along the torso's heading, times 2: the stride a
    step realised is this when the left foot swung, minus this when the right did (a
    stride S ends the swing foot S/2 ahead of the stance foot)."""
    left = data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "left_foot")]
    right = data.xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "right_foot")]
    yaw = walker.torso_yaw()
    d = left - right
    return 2.0 * float(d[0] * math.cos(yaw) + d[1] * math.sin(yaw))


def push_settings(config: LoopConfig) -> PushSettings:
    """What the run's controller (a model or the core) is built from."""
    gp = config.gait()
    return PushSettings(gp, config.lwpr(), config.balance(),
                        config.max_stride_frac * gp.max_stride, learn=config.learn,
                        learn_falling_step=config.learn_falling_step,
                        capacity=config.capacity, replan=config.replan,
                        replan_ticks=config.replan_ticks, replan_min=config.replan_min,
                        lateral=(LateralConfig(config.lateral_gain, nominal_roll(gp))
                                 if config.lateral_gain else None))


def make_controller(config: LoopConfig, learner=None):
    """The run's controller model (:mod:`gaitcore.golden.push_controller`) on
    ``config.backend``."""
    return CONTROLLERS[config.backend](push_settings(config), learner)


class PushModelPort:
    """A controller model (:mod:`gaitcore.golden.push_controller`) behind the awaitable
    interface the loop drives, which a hardware port (:mod:`.jobs`) shares."""

    def __init__(self, controller):
        self.controller = controller
        self.kind = controller.kind

    @property
    def map(self):
        return self.controller.map

    def imu_reading(self, imu, gyro_xyz, acc_xyz):
        return self.controller.imu_reading(imu, gyro_xyz, acc_xyz)

    def lead_reading(self, lead: float):
        return self.controller.lead_reading(lead)

    async def configure(self) -> None:
        """A model is configured when made."""

    async def reset(self) -> None:
        self.controller.reset()

    async def tick(self, imu_words, lead, fell: bool):
        return self.controller.tick(imu_words, lead, fell)


def run_balance(config: LoopConfig = LoopConfig(), seed: int = 0, *, learner=None,
                instance=None, on_tick=None, keep_maps: bool = True,
                controller=None) -> BalanceRun:
    """Run the closed loop of the module docstring for ``config.duration`` s.

    ``seed`` sets the IMU's noise and bias and the set-down error and goal dither;
    ``learner`` continues a :class:`~gaitcore.golden.balance.BalanceLearner` (float backend;
    default: a new one, B_p = 0); ``controller`` continues a controller of
    :func:`make_controller`.  ``on_tick(model, data, t)`` is called after every tick
    (filming).  The models only: :func:`.runner.run_config` runs any backend.
    """
    if config.backend in HARDWARE_BACKENDS:
        raise ValueError(f"run_balance runs the float and fixed models; backend "
                         f"{config.backend} runs through push_recovery.runner.run_config")
    ctl = controller or make_controller(config, learner)
    run = run_sync(run_balance_async(config, seed, PushModelPort(ctl), instance=instance,
                                     on_tick=on_tick, keep_maps=keep_maps))
    run.controller = ctl
    run.learner = getattr(ctl, "learner", None) or ctl
    return run


async def run_balance_async(config: LoopConfig, seed: int, port, *, instance=None,
                            on_tick=None, keep_maps: bool = True) -> BalanceRun:
    """:func:`run_balance` on a port (:class:`PushModelPort`, or a hardware port of
    :mod:`.jobs`): the same loop, each controller tick awaited."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    instance = instance or default_instance()
    xml = _scene(instance)
    mass = robot_mass(mujoco.MjModel.from_xml_string(xml))
    pendulum = PAPER_PENDULUM.scaled_to(mass)
    pendulum = Pendulum(pendulum.length, pendulum.mass * config.mass_scale,
                        pendulum.release_behind, pendulum.radius)
    # The anchor starts parked; each release moves it (Pusher).
    model = mujoco.MjModel.from_xml_string(add_pendulum(xml, pendulum, (PARK[0], 0.0, 0.3)))
    data = mujoco.MjData(model)
    gp = config.gait()
    walker = Walker(model, data, instance, gp, seed=seed)
    pusher = Pusher(model, pendulum, config.push_times, cycle_s=2 * gp.ticks_gait * gp.dt,
                    dt=gp.dt)
    imu = Imu(config.imu_noise, seed=seed)
    ctl = port
    rng = np.random.default_rng(seed + 1_000_003)
    run = BalanceRun(config, seed, robot_mass=mass)
    impulses = [np.zeros(3) for _ in config.push_times]
    rows = []

    def substep():
        k = pusher._swinging
        if k is not None:
            impulses[k] += pusher.force_on_robot(data) * model.opt.timestep

    def record(closed, t_end):
        t0, stride = step_open
        run.steps.append(StepRecord(len(run.steps), t0, t_end, stride, closed.theta_end,
                                    closed.size, closed.gradient, closed.fallen,
                                    closed.learnt, closed.states))

    n_ticks = round(config.duration / gp.dt)
    walker.reset()
    await ctl.reset()
    step_open = None          # (t_start, stride) of the running step
    stride_now = 0.0
    tick = 0
    while tick < n_ticks:
        t = tick * gp.dt
        pusher.before_tick(t, data)
        words = ctl.imu_reading(imu, walker.view.sensor(data, "imu_gyro"),
                                walker.view.sensor(data, "imu_acc"))
        lead = ctl.lead_reading(feet_lead(model, data, walker))
        fell = walker.fallen()
        cmd = await ctl.tick(words, lead, fell)
        if cmd.closed is not None:
            record(cmd.closed, t)
        if fell:
            run.falls.append(t)
            step_open = None
            lie = round(config.lie_s / gp.dt)
            for _ in range(lie):
                pusher.before_tick(tick * gp.dt, data)
                walker.hold_home()
                rows.append((tick * gp.dt, math.nan, math.nan, math.nan, 0.0, math.nan))
                tick += 1
            pusher.park(data)
            walker.reset()
            await ctl.reset()
            stride_now = 0.0
            continue
        if cmd.closed is not None and keep_maps:
            run.maps.append((run.steps[-1].index, copy.deepcopy(ctl.map)))
        if cmd.started:
            stride_now = cmd.stride
            step_open = (t, stride_now)
        walker.step_goals(cmd.goals, rng, on_substep=substep)
        rows.append((t, cmd.theta, cmd.rate, stride_now, cmd.a, _true_pitch(data, walker)))
        if on_tick is not None:
            on_tick(model, data, t)
        tick += 1
    arr = np.array(rows)
    run.t, run.theta, run.rate, run.activation, run.query, run.theta_true = arr.T
    run.impulses = [tuple(float(v) for v in imp) for imp in impulses]
    run.n_fields = len(ctl.map.fields)
    run.aims = [tuple(float(v) for v in a) for a in pusher.aims]
    return run


def _true_pitch(data, walker) -> float:
    m = data.xmat[walker.view.torso_id]
    return math.atan2(-m[6], m[8])

