"""The leg level of paper 003 on the MuJoCo hexapod: iterations, falls, resets, episodes.

One **iteration** is one decision of all six leg agents and lasts the gait's transfer time
``t_T = (1 - beta) T`` (0.25 s with Table 11's T = 0.5 s, beta = 0.5): a protraction is a
whole swing (Table 10's penalty for a protraction lasting "more than one time unit" makes
the swing the time unit), and with beta = 1/2 a stance from the front of the stroke to its
rear takes the same time.  The paper never says what its "iterations" are; this is ours
(docs/hexapod.md, "Learning").

In an iteration each leg follows :func:`gaitcore.golden.hexapod.leg_motion.foot_offset`
for its action (swing ``F_C sin(pi t / t_T)``, or stance at ``V_R``), the float IK turns
the feet into 18 joint angles every control tick and the instance's servos drive MuJoCo.

A **fall** (:meth:`LegPlant.fallen`), checked every control tick, is the loss of static
stability of Sect. 4.2 and Fig. 8: the robot's centre of gravity (MuJoCo's) projects
outside the support polygon of the retracting legs' feet (MuJoCo's foot positions), or
closer than ``min_margin`` to its edge; or, as a backstop, the body tipping more than
``fall_tilt`` or its origin dropping below ``fall_height``.  Our robot does not topple
within one 0.25 s iteration even with all six legs lifted (it sinks by the clearance,
docs/hexapod.md), so the physical test alone would never fire; the paper's quasi-static
robot would tip, and the support polygon is its criterion.  With the feet at neutral 18 of
the 64 configurations hold the body (:func:`~gaitcore.golden.hexapod.stability.
stable_configurations`), the paper's count.  The iteration stops at the fall.  Table
10 gives its -1 to the legs that protracted in it (the ones that lifted and let the body
tip), after which the robot is **reset** in place: set down standing (every foot at
neutral, the ``home`` angles) with its body over where its centre of gravity was, facing
as it did, and left to settle (Algorithms 1-2: "reset to any stable configuration").

:class:`LegPlant` is the robot and this logic (the environments of :mod:`.env` step it);
:func:`run_iterations` is Algorithms 1-2's inner loop on it with a
:class:`~gaitcore.golden.hexapod.learning.LegLearners` (or a fixed policy), for the tests
and the learning experiment (`gaitcore hexapod learn`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import mujoco
import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TRIPOD_TABLE, TripodGait
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, LEGS, HexapodGeometry
from gaitcore.golden.hexapod.ik import body_to_leg, leg_ik, leg_to_body
from gaitcore.golden.hexapod.leg_motion import foot_offset
from gaitcore.golden.hexapod.stability import support_margin
from gaitcore.golden.hexapod.learning import (ALL_GROUND, PROTRACTION, REST, RETRACTION,
                                              LegLearners, LegMemory, RetractionLimits,
                                              configuration, leg_rewards, next_memory)
from gaitcore.sim.hexapod.instances import perfect_instance
from gaitcore.sim.hexapod.joints import JOINTS
from gaitcore.sim.hexapod.robot import HexapodServos, HexapodView, home_joint_angles
from gaitcore.sim.hexapod.walker import hexapod_model
from gaitcore.sim.humanoid.robot import SIM_DT

__all__ = ["LegEpisodeConfig", "Iteration", "LegPlant", "TRIPOD_ACTIONS", "tripod_policy",
           "EpisodeRecord", "run_iterations"]


@dataclass(frozen=True)
class LegEpisodeConfig:
    """Timing, falls and the retraction limits of the leg level.

    Parameters
    ----------
    ctrl_dt : float
        Control tick (s), a whole multiple of ``sim_dt`` that divides the iteration.
    sim_dt : float
        Physics step (s); the model's timestep.
    settle : float
        Standing time after every reset (s), 0..2.
    fall_tilt : float
        Fallen beyond this tilt of the body from upright (rad), (0, pi/2].
    fall_height : float
        Fallen when the body origin is lower than this above the floor (m), [0, 0.5].
    min_margin : float
        Fallen when the centre of gravity is less than this inside the support polygon of
        the retracting feet (m), [-0.5, 0.5]; ``-inf`` turns the support test off.
    limits : RetractionLimits
        Table 10's minimum and maximum retraction, in iterations.
    """

    ctrl_dt: float = 0.01
    sim_dt: float = SIM_DT
    settle: float = 0.2
    fall_tilt: float = 0.3
    fall_height: float = 0.12
    min_margin: float = 0.01
    limits: RetractionLimits = field(default_factory=RetractionLimits)

    def __post_init__(self):
        check_range("LegEpisodeConfig.ctrl_dt", self.ctrl_dt, 1e-4, 0.1, unit="s")
        check_range("LegEpisodeConfig.sim_dt", self.sim_dt, 1e-5, 0.01, unit="s")
        check_range("LegEpisodeConfig.settle", self.settle, 0.0, 2.0, unit="s")
        check_range("LegEpisodeConfig.fall_tilt", self.fall_tilt, 0.0, math.pi / 2,
                    lo_open=True, unit="rad")
        check_range("LegEpisodeConfig.fall_height", self.fall_height, 0.0, 0.5, unit="m")
        if self.min_margin != -math.inf:
            check_range("LegEpisodeConfig.min_margin", self.min_margin, -0.5, 0.5, unit="m")
        if not isinstance(self.limits, RetractionLimits):
            raise ValueError(f"LegEpisodeConfig.limits must be a RetractionLimits, "
                             f"got {self.limits!r}")
        n = round(self.ctrl_dt / self.sim_dt)
        if n < 1 or abs(n * self.sim_dt - self.ctrl_dt) > 1e-9:
            raise ValueError(f"LegEpisodeConfig.ctrl_dt ({self.ctrl_dt}) must be a whole "
                             f"multiple of sim_dt ({self.sim_dt})")

    @property
    def n_substeps(self) -> int:
        return round(self.ctrl_dt / self.sim_dt)


class Iteration(NamedTuple):
    """What one iteration did.

    ``rewards`` per leg (Table 10); ``state`` the configuration word now (after a reset,
    :data:`ALL_GROUND`); ``fell``; ``ticks`` control ticks run (fewer than a full
    iteration after a fall); ``xy_yaw`` the body's position and heading at its end,
    before any reset.
    """

    actions: tuple[int, ...]
    rewards: tuple[float, ...]
    state: int
    fell: bool
    ticks: int
    xy_yaw: tuple[float, float, float]


#: The tripod gait of Table 5 as actions: its rows T1, T2 are the action codes (1 on the
#: ground: legs 1, 3, 5 retract in T1 while 2, 4, 6 protract).
TRIPOD_ACTIONS = TRIPOD_TABLE


def tripod_policy(k: int, state: int) -> tuple[int, ...]:
    """Table 5's alternation (iteration ``k``), whatever the state: the reference gait."""
    return TRIPOD_ACTIONS[k % 2]


class LegPlant:
    """The MuJoCo hexapod run one iteration of six leg decisions at a time.

    Parameters
    ----------
    instance : RobotInstance, optional
        Mechanism error (default none).
    gait : TripodGait
        Cycle, duty factor, stride and foot clearance (Table 11, our F_C).
    config : LegEpisodeConfig
    geom : HexapodGeometry
    """

    def __init__(self, instance=None, gait: TripodGait = DEFAULT_GAIT,
                 config: LegEpisodeConfig = LegEpisodeConfig(),
                 geom: HexapodGeometry = DEFAULT_HEXAPOD):
        if not isinstance(gait, TripodGait):
            raise ValueError(f"gait must be a TripodGait, got {gait!r}")
        if not isinstance(config, LegEpisodeConfig):
            raise ValueError(f"config must be a LegEpisodeConfig, got {config!r}")
        ticks = gait.transfer_time / config.ctrl_dt
        if round(ticks) < 2 or abs(ticks - round(ticks)) > 1e-9:
            raise ValueError(f"the iteration (t_T = {gait.transfer_time} s) must be a whole "
                             f"number (>= 2) of control ticks ({config.ctrl_dt} s)")
        self.gait, self.config, self.geom = gait, config, geom
        self.instance = perfect_instance() if instance is None else instance
        self.model = hexapod_model(self.instance, geom)
        if abs(self.model.opt.timestep - config.sim_dt) > 1e-12:
            raise ValueError(f"config.sim_dt ({config.sim_dt}) must equal the model's "
                             f"timestep ({self.model.opt.timestep})")
        self.data = mujoco.MjData(self.model)
        self.view = HexapodView(self.model)
        self.servos = HexapodServos(self.instance)
        self.ticks_per_iteration = round(ticks)
        home = home_joint_angles(geom)
        self._home = np.array([home[j] for j in JOINTS])
        # Each leg's neutral foot and forward direction in its own frame (forward is the
        # body's +x; for legs square to the body it is +-y).
        self._neutral = np.array([geom.neutral_foot(leg) for leg in LEGS])
        self._forward = np.array([
            body_to_leg(leg_to_body(np.array(geom.neutral_foot(leg)), leg, geom)
                        + (1.0, 0.0, 0.0), leg, geom) - np.array(geom.neutral_foot(leg))
            for leg in LEGS])
        self.reset()

    # -- robot --------------------------------------------------------------------------

    def xy_yaw(self) -> tuple[float, float, float]:
        """Centre of gravity in the floor plane (m) and body heading (rad)."""
        c = self.view.cog(self.data)
        return float(c[0]), float(c[1]), self.view.torso_yaw(self.data)

    def support_margin(self, stance) -> float:
        """The centre of gravity's margin (m) inside the support polygon of the feet of
        the legs where ``stance`` (six flags) is true."""
        feet = self.view.foot_pos(self.data)[np.asarray(stance, dtype=bool), :2]
        return support_margin(feet, self.view.cog(self.data)[:2])

    def fallen(self, stance) -> bool:
        """Has the robot fallen, with the legs where ``stance`` is true on the ground?"""
        z = self.view.torso_pos(self.data)[2]
        return bool(z < self.config.fall_height
                    or self.view.torso_up(self.data) < math.cos(self.config.fall_tilt)
                    or self.support_margin(stance) < self.config.min_margin)

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        """Stand the robot at ``(x, y)`` facing ``yaw``, feet at neutral, legs at rest."""
        for name, v in (("x", x), ("y", y), ("yaw", yaw)):
            check_range(name, v, -1e3, 1e3)
        mujoco.mj_resetData(self.model, self.data)
        self.view.set_pose(self.data, self._home + self.servos.offsets, x=x, y=y, yaw=yaw,
                           z=self.geom.body_height)
        mujoco.mj_forward(self.model, self.data)
        self.view.set_ctrl(self.data, self.servos.ctrl(self._home))
        for _ in range(round(self.config.settle / self.config.sim_dt)):
            mujoco.mj_step(self.model, self.data)
        self.dx = np.zeros(len(LEGS))
        self.memories: list[LegMemory] = [REST] * len(LEGS)
        self.state = ALL_GROUND

    def _targets(self, dx: np.ndarray, dz: np.ndarray) -> np.ndarray:
        up = np.array([0.0, 0.0, 1.0])
        return self._neutral + self._forward * dx[:, None] + up * dz[:, None]

    # -- one iteration ------------------------------------------------------------------

    def step(self, actions) -> Iteration:
        """Run one iteration of the six legs' ``actions`` (legs 1-6)."""
        acts = tuple(int(a) for a in actions)
        if len(acts) != len(LEGS) or any(a not in (PROTRACTION, RETRACTION) for a in acts):
            raise ValueError(f"actions must be {len(LEGS)} codes, each PROTRACTION "
                             f"({PROTRACTION}) or RETRACTION ({RETRACTION}), got {actions!r}")
        protract = np.array(acts) == PROTRACTION
        n = self.ticks_per_iteration
        fell, k = False, 0
        for k in range(1, n + 1):
            dx, dz = foot_offset(self.gait, protract, self.dx, k / n)
            angles, _ = leg_ik(self._targets(dx, dz), self.geom)   # the stroke is in reach
            self.view.set_ctrl(self.data, self.servos.ctrl(angles.reshape(-1)))
            for _ in range(self.config.n_substeps):
                mujoco.mj_step(self.model, self.data)
            if self.fallen(~protract):
                fell = True
                break
        rewards = leg_rewards(acts, self.memories, fell=fell, limits=self.config.limits)
        pose = self.xy_yaw()
        if fell:
            self.reset(*pose)
        else:
            self.dx = dx
            self.memories = [next_memory(a, m) for a, m in zip(acts, self.memories)]
            self.state = configuration([a == RETRACTION for a in acts])
        return Iteration(acts, rewards, self.state, fell, k, pose)


@dataclass
class EpisodeRecord:
    """Iterations of a run: per-iteration actions (N, 6), rewards (N, 6), falls (N,),
    states (N,), body pose at each end (N, 3: x, y, yaw)."""

    actions: np.ndarray
    rewards: np.ndarray
    fell: np.ndarray
    states: np.ndarray
    poses: np.ndarray


def run_iterations(plant: LegPlant, n: int, learners: LegLearners | None = None, *,
                   policy: Callable[[int, int], tuple[int, ...]] | None = None,
                   learn: bool = True) -> EpisodeRecord:
    """Algorithms 1-2's inner loop for ``n`` iterations from the plant's present state.

    With ``learners`` and ``learn``: each agent acts epsilon-greedily and learns after
    every iteration (a fall is terminal; the plant has reset the robot).  With ``learners``
    and not ``learn``: greedy actions, no update, no LFSR draw.  With ``policy(k, state)``
    instead: a fixed policy (the tripod reference, a random baseline).
    """
    if (learners is None) == (policy is None):
        raise ValueError("give exactly one of learners and policy")
    n = int(n)
    if not 1 <= n <= 1_000_000:
        raise ValueError(f"n must be in [1, 1000000] iterations, got {n}")
    acts = np.empty((n, len(LEGS)), dtype=np.int64)
    rews = np.empty((n, len(LEGS)))
    fell = np.empty(n, dtype=bool)
    states = np.empty(n, dtype=np.int64)
    poses = np.empty((n, 3))
    if learners is not None and learn:
        a = learners.begin(plant.state)
    for k in range(n):
        if learners is None:
            a = policy(k, plant.state)
        elif not learn:
            a = learners.greedy(plant.state)
        it = plant.step(a)
        acts[k], rews[k], fell[k], states[k], poses[k] = (it.actions, it.rewards, it.fell,
                                                          it.state, it.xy_yaw)
        if learners is not None and learn:
            a = learners.observe(it.rewards, it.state, it.fell)
    return EpisodeRecord(acts, rews, fell, states, poses)
