"""The whole gait controller as a model: learner -> oscillator -> leg IK -> servo goals.

Two models share one sequence of operations per control tick, the sequence the top-level
core (:mod:`gaitcore.hdl.controller`) performs:

1. The tick brings the platform's observation: the state ``s`` of the robot's cell
   (0..59, ``12 * dy + dx``; with the heading in the state, ``cell + 60 * bin``, any
   ``0..n_states - 1``) and the event (``Kind.NORMAL``, ``TARGET`` or ``DANGER``; a
   fall is reported as ``DANGER``).  The episode timer counts the tick.
2. A terminal event ends the episode: the last decision ``(s, a)`` is updated with the
   reward of eq. 21 (60/t at the target, -1 in danger) and nothing walks any more.
3. If this tick starts a new gait cycle (the previous sample was the last of a stride), the
   learner decides: Q-learning first updates the previous decision with ``r = 0`` and
   ``s' = s``, then chooses ``a`` epsilon-greedily in ``s``; SARSA, Watkins Q(lambda) and
   SARSA(lambda) choose first, since their update needs ``a'``.  ``phi = actions[a]``
   (``ControllerConfig.actions``, paper 000's ``ACTION_PHI`` by default) goes to the
   oscillator, which latches it at this very tick.
4. The oscillator steps; its waist and ankle samples become the leg-frame targets of the
   IK; the IK gives six goal positions per leg.

Every input word is defined, as in the core.  :meth:`~BitTrueController.tick` takes the
raw ``obs`` fields (state 0..2**w - 1, :func:`obs_state_bits` ``w``, 6 for the paper's
60 states; event 0..3): an observation out of range (state beyond
the table, event 3) is consumed and changes nothing (no timer tick, no update, no
oscillator step); it sets :attr:`ControllerError.OBS` in ``error`` and answers the last
goals with ``walking`` unchanged and nothing decided.  :meth:`~BitTrueController.
write_learner_cfg` and :meth:`~BitTrueController.write_osc_cfg` take raw register writes;
a value out of range is refused (nothing changes) and sets ``CONFIG`` or ``OSC_CONFIG``.
A value that does not fit its field at all, or a ``Kind.GIVEN`` passed as an event, is
an error of the calling program, not a word the core can receive: ``ValueError``.

:class:`BitTrueController` uses the bit-true models (integer codes end to end) and is what
the hardware must equal bit for bit; :class:`FloatController` uses the float models and is
compared within bounds.  Both expose the same :meth:`tick`.  The float half without the
learner, gait to IK to goal positions with phi given from outside, is
:class:`FloatGoalSource`: the open-loop walker of :mod:`gaitcore.sim.humanoid.walker` drives the
robot from it.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field, replace
from enum import IntFlag
from typing import NamedTuple

import numpy as np

from .fixedpoint import Fixed, register, round_shift
from .gait import FloatGait, GaitParams, GaitSample
from .gait_bittrue import DIV_BITS, PHASE, POS, TICK_BITS, YAW, BitTrueGait, encode_params
from .ik import legs_from_gait
from .ik_bittrue import DEFAULT_IK, IKConfig, ik_bittrue
from .learner import (ERR_ACTION, ERR_CONFIG, ERR_STATE, PARAM_FMT, PARAM_ONE, Algorithm,
                      Experience, Kind, LearnerConfig, LearnerFloat, LearnerParams, Reg,
                      TraceMode)
from .lfsr import check_seed
from .learner_bittrue import LearnerBitTrue
from .shared.actions import ACTION_PHI, check_actions
from .shared.geometry import DEFAULT_LEG
from .shared.servo import angle_to_goal

__all__ = ["ControllerConfig", "TickOut", "BitTrueController", "FloatController",
           "GoalBlock", "FloatGoalSource", "float_leg_goals", "gait_to_ik_codes",
           "YAW_TO_ANGLE", "YAW_TO_ANGLE_FMT", "ticks_in_stride", "ControllerError",
           "OBS_STATE_BITS", "obs_state_bits", "OBS_EVENT_BITS", "LEARNER_REGISTERS",
           "OSC_IMAGE_FIELDS", "ControllerBase", "stride_ends",           "OSC_MIN_TICKS_HALF", "osc_image", "osc_image_taken"]

#: Width of the ``obs`` fields: the state field's least width, the paper's 6 bits (states
#: 0..63, the table has ``n_states`` of them; :func:`obs_state_bits` is the width of a given
#: table), and the event, 0..3 (``Kind.NORMAL``, ``TARGET``, ``DANGER``; 3 is out of range).
OBS_STATE_BITS = 6
OBS_EVENT_BITS = 2


def obs_state_bits(config: LearnerConfig) -> int:
    """Width of the ``obs`` state field for a table of ``config.n_states`` states: the
    table's own state width (``ceil_log2(n_states)``), but never less than the paper's
    6 bits, so that every table up to 64 states keeps the word of paper 000 (60 states:
    6 bits; the 180 states of the cell and three heading bins: 8 bits, 0..255).  A state
    ``>= n_states`` in the field is refused (:attr:`ControllerError.OBS`)."""
    return max(OBS_STATE_BITS, config.state_bits)

#: The learner's register names by address (``learner_cfg.payload.addr``, :class:`Reg`),
#: as the parameters name them.
LEARNER_REGISTERS = tuple({"LAMBDA": "lam"}.get(r.name, r.name.lower()) for r in Reg)
_PARAM_REGISTERS = ("alpha", "gamma", "lam", "epsilon")

#: Fields of the oscillator's register image (``osc_cfg``) and their widths: unsigned
#: ticks, phase steps and clock divider, signed ``gait_pos`` codes.
OSC_IMAGE_FIELDS = {"ticks_half": (False, TICK_BITS - 1), "inc_half": (False, PHASE.width),
                    "inc_gait": (False, PHASE.width), "tick_div": (False, DIV_BITS),
                    **{name: (True, POS.width) for name in (
                        "sway_x", "sway_y", "bob_z", "lift_start", "lift_end", "hip_y",
                        "height")}}
#: The shortest start/end phase the core's counters take (as ``encode_params`` requires).
OSC_MIN_TICKS_HALF = 2


class ControllerError(IntFlag):
    """Sticky error flags of the controller (its ``error`` output, the models' ``error``).

    The low three are the learner's (:mod:`gaitcore.golden.learner` ``ERR_STATE``,
    ``ERR_ACTION``, ``ERR_CONFIG``); ``OBS`` and ``OSC_CONFIG`` are the controller's own.
    A learner register write to ``error_clear`` and the ``clear`` strobe clear them all.
    """

    STATE = ERR_STATE      # the learner got a state out of range (load or dump request)
    ACTION = ERR_ACTION    # the learner got an action out of range
    CONFIG = ERR_CONFIG    # a learner register write was refused
    OBS = 8            # an obs out of range was consumed and ignored
    OSC_CONFIG = 16    # an oscillator register image was refused


def _field(value, signed: bool, bits: int, what: str) -> int:
    """``value`` as an int that fits a raw field, else ``ValueError`` (a host-side error:
    such a word cannot be put on the port)."""
    try:
        v = operator.index(value)
    except TypeError:
        raise ValueError(f"{what} must be an integer, got {value!r}") from None
    lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    if not lo <= v <= hi:
        raise ValueError(f"{what} must fit its {bits}-bit field, [{lo}, {hi}], got {value!r}")
    return v


def osc_image(params: GaitParams) -> dict:
    """The oscillator register image (``osc_cfg`` payload) of ``params`` on the external
    tick (``tick_div = 0``), as the controller needs it."""
    return {**encode_params(params)._asdict(), "tick_div": 0}


def osc_image_taken(image: dict) -> bool:
    """Whether the controller takes the register image ``image`` (raw field codes): its
    start/end phase at least :data:`OSC_MIN_TICKS_HALF` ticks and the external tick
    (``tick_div = 0``: the controller ticks the oscillator).  Every other field code is a
    valid value.  A missing field or a code beyond its field is ``ValueError``."""
    if set(image) != set(OSC_IMAGE_FIELDS):
        raise ValueError(f"an oscillator image has the fields {sorted(OSC_IMAGE_FIELDS)}, "
                         f"got {sorted(image)}")
    codes = {k: _field(image[k], *OSC_IMAGE_FIELDS[k], f"osc_cfg {k}") for k in image}
    return codes["ticks_half"] >= OSC_MIN_TICKS_HALF and codes["tick_div"] == 0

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
    actions : tuple of int
        phi (degrees) of each action index (default paper 000's :data:`ACTION_PHI`):
        :func:`~gaitcore.golden.shared.actions.check_actions`, one per
        ``learner_config.n_actions``, each within ``gait.phi_max``.
    """

    gait: GaitParams = field(default_factory=GaitParams)
    learner: LearnerParams = LearnerParams(alpha=0.2, gamma=0.9, epsilon=0.1)
    learner_config: LearnerConfig = LearnerConfig()
    ik: IKConfig = DEFAULT_IK
    lfsr_seed: int = 0x1234_5678
    actions: tuple = ACTION_PHI

    def __post_init__(self):
        if not isinstance(self.gait, GaitParams):
            raise ValueError(f"ControllerConfig.gait must be a GaitParams, got {self.gait!r}")
        object.__setattr__(self, "actions", check_actions(self.actions,
                                                          "ControllerConfig.actions"))
        if self.learner_config.n_actions != len(self.actions):
            raise ValueError(f"ControllerConfig.learner_config.n_actions must be "
                             f"{len(self.actions)} (one per action's turning direction), got "
                             f"{self.learner_config.n_actions}")
        wide = [p for p in self.actions if abs(p) > self.gait.phi_max]
        if wide:
            raise ValueError(f"ControllerConfig.actions {wide} exceed the gait's phi_max "
                             f"({self.gait.phi_max} deg)")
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

    Returns ``(lx, ly, lz, yaw)``, each an int64 array of shape (2,): left, right.  Given
    the codes of ``n`` samples (shape ``(n, 11)``), each array has shape ``(2 n,)``: left
    then right leg of the first sample, then of the next.
    """
    c = np.asarray(codes, dtype=np.int64)
    c = c.reshape(-1, c.shape[-1])
    w = c[:, None, 0:3]                                        # (n, 1, 3)
    legs = np.stack([c[:, 3:7], c[:, 7:11]], axis=1)           # (n, 2, 4): left, right
    hip = POS.to_int(DEFAULT_LEG.hip_spacing / 2)
    shift = ik.length.frac_bits - POS.frac_bits
    vals = (legs[..., 0] - w[..., 0], legs[..., 1] - w[..., 1] - np.array([hip, -hip]),
            w[..., 2] - legs[..., 2])
    lx, ly, lz = (ik.length.saturate(v << shift).reshape(-1) for v in vals)
    yaw = ik.angle.wrap(round_shift(legs[..., 3] * yaw_k, YAW_TO_ANGLE_FMT.frac_bits))
    return lx, ly, lz, np.asarray(yaw, dtype=np.int64).reshape(-1)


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

    Phi and a stop take effect only at a stride boundary (and the stride, held constant
    here, at a step), so the ticks up to the end of the running stride are fixed once it
    starts: :meth:`next_block` hands them out in one go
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
        return stride_ends(self.gait._seq)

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


class ControllerBase:
    """The tick sequence of the module docstring; subclasses supply gait, IK and learner."""

    def __init__(self, config: ControllerConfig):
        self.config = config
        self.learner = self._make_learner()
        #: Sticky :class:`ControllerError` flags.
        self.error = 0
        # The goals of the last cmd (the core's response register: 0 after reset), held
        # across episodes as the core holds them.
        self._last_goals = np.zeros(12, dtype=np.int64)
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

    def tick(self, state: int, event: int = Kind.NORMAL) -> TickOut:
        """One control tick with the raw ``obs`` fields: ``state`` 0..2**w - 1 (``w`` =
        :func:`obs_state_bits`, 6 for 60 states), ``event`` 0..3
        (or a :class:`Kind` other than ``GIVEN``).  An observation out of range (state
        beyond the table, event 3) changes nothing, sets :attr:`ControllerError.OBS` and
        answers the last goals, ``walking`` as it was, nothing decided."""
        if isinstance(event, Kind) and event == Kind.GIVEN:
            raise ValueError("event must be NORMAL, TARGET or DANGER, got Kind.GIVEN (the "
                             "learner's kind for a given reward, never an observation)")
        state = _field(state, False, obs_state_bits(self.config.learner_config), "state")
        event = _field(event, False, OBS_EVENT_BITS, "event")
        if state >= self.config.learner_config.n_states or event > Kind.DANGER:
            self.error |= ControllerError.OBS
            return TickOut(self._last_goals, self.walking, False, -1, -1, False, False)
        event = Kind(event)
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
        alg = self.learner.params.algorithm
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
        self._set_phi(self.config.actions[a])
        return a, explored

    def clear(self) -> None:
        """The core's ``clear`` strobe: empty the table and the traces, restart the
        learner's timer, clear every error flag (the episode goes on)."""
        self.learner.clear()
        self.error = 0

    # --- raw configuration words ------------------------------------------------------
    def write_learner_cfg(self, addr: int, data: int) -> bool:
        """A raw learner register write (``learner_cfg``: ``addr`` 0..7, ``data`` 32 bits,
        :data:`LEARNER_REGISTERS`).  A value out of range is refused: nothing changes and
        :attr:`ControllerError.CONFIG` is set.  Returns whether the value was taken."""
        name = LEARNER_REGISTERS[_field(addr, False, 3, "learner_cfg addr")]
        data = _field(data, False, 32, "learner_cfg data")
        params = self.learner.params
        if name == "error_clear":
            self.error = 0
            return True
        if name in _PARAM_REGISTERS and data <= PARAM_ONE:
            self.learner.set_params(replace(params, **{name: PARAM_FMT.to_float(data)}))
        elif name == "algorithm" and data < len(Algorithm):
            self.learner.set_params(replace(params, algorithm=Algorithm(data)))
        elif name == "trace_mode" and data < len(TraceMode):
            self.learner.set_params(replace(params, trace_mode=TraceMode(data)))
        elif name == "seed" and data != 0:
            self.learner.lfsr = check_seed(data)
        else:
            self.error |= ControllerError.CONFIG
            return False
        return True

    def write_osc_cfg(self, image: dict) -> bool:
        """A raw oscillator register image (``osc_cfg``, :data:`OSC_IMAGE_FIELDS`).  One
        the core refuses (:func:`osc_image_taken`) changes nothing and sets
        :attr:`ControllerError.OSC_CONFIG`; returns whether it was taken.

        The model's gait is its :class:`ControllerConfig`'s, so the only image it takes is
        that one (:func:`osc_image`); another is a ``ValueError``.  (The core takes a new
        image only while its oscillator is idle, before the first ``start``.)"""
        if not osc_image_taken(image):
            self.error |= ControllerError.OSC_CONFIG
            return False
        if {k: int(v) for k, v in image.items()} != osc_image(self.config.gait):
            raise ValueError("the model's gait is its ControllerConfig's: it takes only "
                             "that register image")
        return True

    @property
    def q_table(self) -> np.ndarray:
        return self.learner.q


class BitTrueController(ControllerBase):
    """Integer codes end to end: what the top-level core must equal bit for bit."""

    def _make_learner(self):
        return LearnerBitTrue(self.config.learner_config, self.config.learner,
                              seed=self.config.lfsr_seed)

    def _begin_walk(self) -> None:
        self.gait = BitTrueGait(self.config.gait)

    def _set_phi(self, phi: float) -> None:
        self.gait.set_phi(phi)

    def _next_block(self):
        samples = []
        while True:
            samples.append(self.gait.tick_codes())
            if stride_ends(self.gait._seq) or self.gait.done:
                break
        return (*self._ik_block(samples), stride_ends(self.gait._seq))

    def _ik_block(self, samples):
        n = len(samples)
        lx, ly, lz, yaw = gait_to_ik_codes([smp.codes for smp in samples], self.config.ik)
        res = ik_bittrue(self.config.ik, lx, ly, lz, yaw, side=np.tile([0, 1], n))
        return (res["goals"].reshape(n, 12),
                np.any(res["unreachable"].reshape(n, 2), axis=1))


class FloatController(ControllerBase):
    """Float models end to end (golden), compared with the bit-true one within bounds."""

    def _make_learner(self):
        return LearnerFloat(self.config.learner_config, self.config.learner,
                            seed=self.config.lfsr_seed)

    def _begin_walk(self) -> None:
        self.source = FloatGoalSource(self.config.gait)

    def _set_phi(self, phi: float) -> None:
        self.source.set_phi(phi)

    def _next_block(self):
        block = self.source.next_block()
        return block.goals, block.unreachable, self.source.at_gait_cycle


def stride_ends(seq) -> bool:
    """The sequencer's current tick is the last of a stride that a gait cycle follows."""
    return (seq.phase in (2, 4) and seq.index == seq.ticks(seq.phase) - 1
            and not seq.stop_requested)
