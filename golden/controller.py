"""The whole gait controller as a model: learner -> oscillator -> leg IK -> servo goals.

Two models share one sequence of operations per control tick, the sequence the top-level
core (:mod:`gaitcore.hdl.controller`) performs:

1. The tick brings the platform's observation: the state ``s`` of the robot's cell
   (0..59, ``12 * dy + dx``) and the event (``Kind.NORMAL``, ``TARGET`` or ``DANGER``; a
   fall is reported as ``DANGER``).  The episode timer counts the tick.
2. A terminal event ends the episode: the last decision ``(s, a)`` is updated with the
   reward of eq. 21 (60/t at the target, -1 in danger) and nothing walks any more.
3. If this tick starts a new gait cycle (the previous sample was the last of a stride), the
   learner decides: Q-learning first updates the previous decision with ``r = 0`` and
   ``s' = s``, then chooses ``a`` epsilon-greedily in ``s``; SARSA, Watkins Q(lambda) and
   SARSA(lambda) choose first, since their update needs ``a'``.  ``phi = ACTION_PHI[a]`` goes to the
   oscillator, which latches it at this very tick.
4. The oscillator steps; its waist and ankle samples become the leg-frame targets of the
   IK; the IK gives six goal positions per leg.

:class:`BitTrueController` uses the bit-true models (integer codes end to end) and is what
the hardware must equal bit for bit; :class:`FloatController` uses the float models and is
compared within bounds.  Both expose the same :meth:`tick`.  The float half without the
learner, gait to IK to goal positions with phi given from outside, is
:class:`FloatGoalSource`: the open-loop walker of :mod:`gaitcore.sim.humanoid.walker` drives the
robot from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .fixedpoint import Fixed, register, round_shift
from .gait import FloatGait, GaitParams, GaitSample
from .gait_bittrue import POS, YAW, BitTrueGait
from .ik import legs_from_gait
from .ik_bittrue import DEFAULT_IK, IKConfig, ik_bittrue
from .learner import Algorithm, Experience, Kind, LearnerConfig, LearnerFloat, LearnerParams
from .learner_bittrue import LearnerBitTrue
from .shared.actions import ACTION_PHI
from .shared.geometry import DEFAULT_LEG
from .shared.servo import angle_to_goal

__all__ = ["ControllerConfig", "TickOut", "BitTrueController", "FloatController",
           "GoalBlock", "FloatGoalSource", "float_leg_goals", "gait_to_ik_codes",
           "YAW_TO_ANGLE", "YAW_TO_ANGLE_FMT", "ticks_in_stride"]

#: rad (gait_yaw code) -> binary angle code of the IK: 2**(angle_width-1) / pi per rad.
YAW_TO_ANGLE_FMT = register(Fixed(False, 2, 16, name="ctl_yaw_to_angle", unit="code/code",
                                  meaning="gait yaw code to IK binary-angle code: "
                                          "2**(w-1) / (pi * 2**20)"))


def _yaw_constant(ik: IKConfig) -> int:
    ratio = 2.0 ** ik.angle.frac_bits / (math.pi * 2.0 ** YAW.frac_bits)
    return YAW_TO_ANGLE_FMT.to_int(ratio)


YAW_TO_ANGLE = _yaw_constant(DEFAULT_IK)


@dataclass(frozen=True)
class ControllerConfig:
    """Everything that fixes the controller's behaviour, for models and hardware alike.

    Parameters
    ----------
    gait : GaitParams
        Oscillator parameters (registers of the oscillator core).
    learner : LearnerParams
        alpha, gamma, lambda, epsilon, algorithm (registers of the learner core).
    learner_config : LearnerConfig
        Table size and timer rate (fixed at elaboration).
    ik : IKConfig
        IK core configuration.
    lfsr_seed : int
        Seed of the learner's LFSR (epsilon-greedy draws).
    """

    gait: GaitParams = field(default_factory=GaitParams)
    learner: LearnerParams = LearnerParams(alpha=0.2, gamma=0.9, epsilon=0.1)
    learner_config: LearnerConfig = LearnerConfig()
    ik: IKConfig = DEFAULT_IK
    lfsr_seed: int = 0x1234_5678

    def __post_init__(self):
        if not isinstance(self.gait, GaitParams):
            raise ValueError(f"ControllerConfig.gait must be a GaitParams, got {self.gait!r}")
        if self.learner_config.n_actions != len(ACTION_PHI):
            raise ValueError(f"ControllerConfig.learner_config.n_actions must be "
                             f"{len(ACTION_PHI)} (one per turning direction), got "
                             f"{self.learner_config.n_actions}")
        if self.learner_config.tick_hz != self.gait.tick_rate:
            raise ValueError(f"the learner's timer rate ({self.learner_config.tick_hz} Hz) "
                             f"must equal the gait's control tick ({self.gait.tick_rate} Hz)")


class TickOut(NamedTuple):
    """What the controller sends after one tick."""

    goals: np.ndarray            # 12 goal positions: left leg then right leg, JOINTS order
    walking: bool                # False once the episode has ended
    decided: bool                # a decision was made at this tick
    state: int                   # the state it was made in (or -1)
    action: int                  # the action index chosen (or -1)
    explored: bool               # the action was a random (epsilon) one
    unreachable: bool            # an IK target was out of reach (saturated)


def gait_to_ik_codes(codes, ik: IKConfig = DEFAULT_IK, yaw_k: int = YAW_TO_ANGLE):
    """Bit-true glue: oscillator sample codes to the IK inputs of both legs.

    ``codes`` are the 11 ``gait_pos``/``gait_yaw`` codes of a sample (waist x y z, left
    ankle x y z yaw, right ankle x y z yaw).  The hip of each leg is ``hip_spacing / 2`` to
    the side of the waist (the constant in ``gait_pos``); lengths gain the fraction bits of
    the IK's length format by a left shift (exact) and saturate to it; the yaw becomes a
    binary angle by one constant multiplication, rounded half up.

    Returns ``(lx, ly, lz, yaw)``, each an int64 array of shape (2,): left, right.
    """
    w = np.asarray(codes[0:3], dtype=np.int64)
    legs = (np.asarray(codes[3:7], dtype=np.int64), np.asarray(codes[7:11], dtype=np.int64))
    hip = POS.to_int(DEFAULT_LEG.hip_spacing / 2)
    shift = ik.length.frac_bits - POS.frac_bits
    out = [[], [], [], []]
    for side, a in enumerate(legs):
        hy = hip if side == 0 else -hip
        vals = (a[0] - w[0], a[1] - w[1] - hy, w[2] - a[2])
        for k, v in enumerate(vals):
            out[k].append(ik.length.saturate(int(v) << shift))
        out[3].append(ik.angle.wrap(round_shift(int(a[3]) * yaw_k, YAW_TO_ANGLE_FMT.frac_bits)))
    return tuple(np.array(v, dtype=np.int64) for v in out)


def float_leg_goals(samples) -> tuple[np.ndarray, np.ndarray]:
    """Float glue: gait samples to the twelve leg goal positions of each (left leg, then
    right, :data:`~gaitcore.golden.shared.geometry.JOINTS` order) and its unreachable flag."""
    waist = np.array([smp.waist for smp in samples])
    left = np.array([smp.left for smp in samples])
    right = np.array([smp.right for smp in samples])
    angles, unreachable = legs_from_gait(waist, left[:, :3], right[:, :3], left[:, 3],
                                         right[:, 3])
    goals = np.concatenate([angle_to_goal(angles[:, 0], "L"),
                            angle_to_goal(angles[:, 1], "R")], axis=1)
    return goals, np.any(unreachable, axis=1)


class GoalBlock(NamedTuple):
    """The control ticks up to the end of a stride, planned in one go."""

    samples: tuple[GaitSample, ...]   # the gait's sample of each tick
    goals: np.ndarray                 # (n, 12) leg goal positions
    unreachable: np.ndarray           # (n,) an IK target was out of reach (saturated)


class FloatGoalSource:
    """Float gait, float IK and the servo map: leg goal positions for a turning command.

    Phi and a stop take effect only at a stride boundary, so the ticks up to the end of the
    running stride are fixed once it starts: :meth:`next_block` hands them out in one go
    (one vectorised IK call instead of one per tick).

    Parameters
    ----------
    params : GaitParams
    """

    def __init__(self, params: GaitParams):
        self.params = params
        self.gait = FloatGait(params)

    def set_phi(self, phi: float) -> None:
        """Turning direction (deg of hip yaw) from the next stride boundary."""
        self.gait.set_phi(phi)

    def request_stop(self) -> None:
        """Finish the running stride, then walk the end mode."""
        self.gait.request_stop()

    @property
    def done(self) -> bool:
        """The end mode has been planned to its last tick."""
        return self.gait.done

    @property
    def at_gait_cycle(self) -> bool:
        """The next block starts a gait cycle (where a controller decides its next phi)."""
        return _stride_ends(self.gait._seq)

    def next_block(self) -> GoalBlock:
        """The ticks from here to the end of the running stride (or of the walk)."""
        samples = []
        while True:
            samples.append(self.gait.tick())
            seq = self.gait._seq
            # The last tick of phase 2 or 4: a new stride (gait cycle or end mode) follows.
            if self.gait.done or (seq.phase in (2, 4) and seq.index == seq.ticks(seq.phase) - 1):
                break
        return GoalBlock(tuple(samples), *float_leg_goals(samples))


def ticks_in_stride(params: GaitParams) -> int:
    """Control ticks of one gait cycle (phases 3 and 4)."""
    return 2 * params.ticks_gait


class _ControllerBase:
    """The tick sequence of the module docstring; subclasses supply gait, IK and learner."""

    def __init__(self, config: ControllerConfig):
        self.config = config
        self.learner = self._make_learner()
        self.begin_episode()

    # --- episode -------------------------------------------------------------------------
    def begin_episode(self) -> None:
        """A fresh walk from the rest pose; the Q-table (and LFSR) carry over, the episode
        timer restarts (the core's ``start`` strobe restarts the learner's)."""
        self.learner.restart_timer()
        self._begin_walk()
        self._prev: tuple[int, int] | None = None
        self._goals = np.empty((0, 12), dtype=np.int64)
        self._unreachable = np.empty(0, dtype=bool)
        self._k = 0
        self._at_boundary = False
        self.walking = True
        self.decisions = 0

    def tick(self, state: int, event: Kind = Kind.NORMAL) -> TickOut:
        cfg = self.config.learner_config
        cfg.check_state(state, "state")
        event = Kind(event)
        if event == Kind.GIVEN:
            raise ValueError("event must be NORMAL, TARGET or DANGER, got GIVEN")
        if not self.walking:
            return TickOut(self._last_goals, False, False, -1, -1, False, False)
        self.learner.tick(1)
        if event != Kind.NORMAL:
            if self._prev is not None:
                s, a = self._prev
                self.learner.update(Experience(s, a, event, s_next=state))
            self.walking = False
            return TickOut(self._last_goals, False, False, -1, -1, False, False)
        decided, action, explored = False, -1, False
        if self._k >= len(self._goals):
            # The ticks up to the next stride boundary do not depend on what the robot
            # does (phi only changes at a boundary), so they are planned in one go.
            if self._at_boundary:
                action, explored = self._decide(state)
                decided = True
                self.decisions += 1
            self._plan_block()
        k = self._k
        self._k += 1
        self._last_goals = self._goals[k]
        return TickOut(self._goals[k], True, decided, state if decided else -1, action,
                       explored, bool(self._unreachable[k]))

    def _plan_block(self) -> None:
        self._goals, self._unreachable, self._at_boundary = self._next_block()
        self._k = 0

    def _decide(self, state: int) -> tuple[int, bool]:
        alg = self.config.learner.algorithm
        act_first = alg != Algorithm.Q
        if act_first:
            a, explored = self.learner.act(state)
        if self._prev is not None:
            s, pa = self._prev
            self.learner.update(Experience(s, pa, Kind.NORMAL, s_next=state,
                                           a_next=a if act_first else 0))
        if not act_first:
            a, explored = self.learner.act(state)
        self._prev = (state, a)
        self._set_phi(ACTION_PHI[a])
        return a, explored

    @property
    def q_table(self) -> np.ndarray:
        return self.learner.q


class BitTrueController(_ControllerBase):
    """Integer codes end to end: what the top-level core must equal bit for bit."""

    def _make_learner(self):
        return LearnerBitTrue(self.config.learner_config, self.config.learner,
                              seed=self.config.lfsr_seed)

    def _begin_walk(self) -> None:
        self._last_goals = self._ik_block([BitTrueGait(self.config.gait).tick_codes()])[0][0]
        self.gait = BitTrueGait(self.config.gait)

    def _set_phi(self, phi: float) -> None:
        self.gait.set_phi(phi)

    def _next_block(self):
        samples = []
        while True:
            samples.append(self.gait.tick_codes())
            if _stride_ends(self.gait._seq) or self.gait.done:
                break
        return (*self._ik_block(samples), _stride_ends(self.gait._seq))

    def _ik_block(self, samples):
        n = len(samples)
        legs = [gait_to_ik_codes(smp.codes, self.config.ik) for smp in samples]
        lx, ly, lz, yaw = (np.concatenate(v) for v in zip(*legs))
        res = ik_bittrue(self.config.ik, lx, ly, lz, yaw, side=np.tile([0, 1], n))
        return (res["goals"].reshape(n, 12),
                np.any(res["unreachable"].reshape(n, 2), axis=1))


class FloatController(_ControllerBase):
    """Float models end to end (golden), compared with the bit-true one within bounds."""

    def _make_learner(self):
        return LearnerFloat(self.config.learner_config, self.config.learner,
                            seed=self.config.lfsr_seed)

    def _begin_walk(self) -> None:
        self._last_goals = float_leg_goals([FloatGait(self.config.gait).tick()])[0][0]
        self.source = FloatGoalSource(self.config.gait)

    def _set_phi(self, phi: float) -> None:
        self.source.set_phi(phi)

    def _next_block(self):
        block = self.source.next_block()
        return block.goals, block.unreachable, self.source.at_gait_cycle


def _stride_ends(seq) -> bool:
    """The sequencer's current tick is the last of a stride that a gait cycle follows."""
    return (seq.phase in (2, 4) and seq.index == seq.ticks(seq.phase) - 1
            and not seq.stop_requested)
