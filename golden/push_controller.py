"""Paper 002's controller, sensors to servo goals, as two models: float and bit-true.

One control tick of the push-recovery loop (docs/push-recovery.md)::

    IMU (gyro, a_x, a_z) -> pitch estimator -> (theta, dtheta)
    x = (theta, dtheta, S_cmd)               the balance map's state, recorded each tick
    at a step start: close the step before (eq. 4, 5), then A_p = S_cmd + B_p(x),
                     saturated to +-limit, latched by the oscillator as the step's stride
    oscillator tick -> leg IK -> twelve servo goals

:class:`FloatPushController` is the float reference (:class:`~gaitcore.golden.pitch.
PitchFloat`, :class:`~gaitcore.golden.balance.BalanceLearner`, :class:`~gaitcore.golden.
gait.FloatGait`, the float IK).  :class:`BitTruePushController` is the same chain on integer
codes, the specification of the push controller's hardware: :class:`~gaitcore.golden.
pitch_bittrue.PitchBitTrue`, :class:`~gaitcore.golden.balance_bittrue.BalanceBitTrue`,
:class:`~gaitcore.golden.gait_bittrue.BitTrueGait` and :func:`~gaitcore.golden.ik_bittrue.
ik_bittrue`, joined by the integer glue below.  Both take floats from the plant (the IMU's
reading, the step size measured at a step's end) and return servo goals (integers).

The glue (bit-true)
-------------------
* **State words.**  Input ``j`` of the map is a code of format ``F_j`` (``pitch``,
  ``imu_gyro``, ``gait_pos``) divided by ``norm_in[j]`` into ``lwpr_x``:
  ``x_j = sat(round_half_up(code * k_j / 2**STATE_FRAC))`` with the constant
  ``k_j = round(lsb(F_j) / (norm_in[j] lsb(lwpr_x)) 2**STATE_FRAC)``.  With norm_in a
  power of two (0.5 rad, 2 rad/s: the defaults) ``k_j`` is exact and this is a shift.
* **Step size.**  The plant's measured step size ``S_E`` arrives as a ``gait_pos`` word
  (rounded half up, saturated: a sensor's ADC); ``S~ = sat(S_E - S_cmd)`` in
  ``balance_step_err`` (the same LSB).
* **Stride.**  ``A_p = sat_limit(S_cmd + B)`` with ``B`` (``lwpr_y``) moved to ``gait_pos``
  (``<< 4``, exact) and ``limit = round(max_stride_frac max_stride)`` in ``gait_pos``.
* **Order at a step start.**  The step before is closed and *all* of its learning is done
  before the new step's stride is read from the map, as the float model does (it learns at
  once).  The hardware's balance core answers a query between two LWPR commands
  (hdl/balance/core.py), so a controller core waits for the step's learning to end before
  it reads the stride; how many clocks that takes, against the 10 ms control tick, is
  measured and reported by the hardware backends (an LWPR update is 1116 clocks a field
  taking part, :attr:`gaitcore.hdl.lwpr.Lwpr.latency`).
* Each tick's state is recorded in the balance core's store (64 states a step; a step
  longer than that learns its first 64, :class:`~gaitcore.golden.balance_bittrue.
  BalanceBitTrue`); the float model keeps every state.

The float model's experiment options ``g_floor`` and ``recent`` (docs/push-recovery.md)
are not in the balance core: the bit-true controller refuses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gaitcore.golden.balance import BalanceLearner, BalanceParams, gradient
from gaitcore.golden.balance_bittrue import (GRAD, STEP_ERR, STORE_CAPACITY, BalanceBitTrue,
                                             gradient_bittrue)
from gaitcore.golden.controller import float_leg_goals, gait_to_ik_codes, stride_ends
from gaitcore.golden.fixedpoint import round_shift
from gaitcore.golden.gait import PHASES, FloatGait, GaitParams
from gaitcore.golden.lateral import LateralConfig, LateralReflex
from gaitcore.golden.lateral_bittrue import LateralBitTrue
from gaitcore.golden.gait_bittrue import POS, BitTrueGait
from gaitcore.golden.ik_bittrue import DEFAULT_IK, ik_bittrue
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import X, Y
from gaitcore.golden.pitch import PitchConfig, PitchFloat
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO, PITCH, PitchBitTrue

__all__ = ["STATE_FRAC", "state_constants", "state_codes", "stride_code", "PushSettings",
           "StepEnd", "PushCmd",
           "FloatPushController", "BitTruePushController", "FloatMapView", "CONTROLLERS", "starts_step"]

#: Fraction bits of the state words' scale constants.
STATE_FRAC = 24
#: The formats of the map's three inputs: pitch, pitch rate, commanded step size.
STATE_FORMATS = (PITCH, GYRO, POS)
_Y_TO_POS = POS.frac_bits - Y.frac_bits
if _Y_TO_POS < 0 or STEP_ERR.frac_bits != POS.frac_bits:
    raise ImportError("push controller formats: gait_pos must hold lwpr_y exactly and "
                      "balance_step_err must have gait_pos's LSB")


def state_constants(norm_in) -> tuple[int, ...]:
    """``k_j`` of the state words (module docstring), one per input."""
    if len(norm_in) != len(STATE_FORMATS):
        raise ValueError(f"norm_in must have {len(STATE_FORMATS)} numbers, got {norm_in}")
    return tuple(math.floor(f.lsb / (float(n) * X.lsb) * 2 ** STATE_FRAC + 0.5)
                 for f, n in zip(STATE_FORMATS, norm_in))


def state_codes(pitch: int, rate: int, s_cmd: int, k) -> list[int]:
    """The map's ``lwpr_x`` words from the pitch, rate and commanded step codes."""
    return [int(X.saturate(round_shift(int(c) * kj, STATE_FRAC)))
            for c, kj in zip((pitch, rate, s_cmd), k)]


def stride_code(b: int, s_cmd: int, limit: int) -> int:
    """``A_p = S_cmd + B`` in ``gait_pos``, saturated to ``+-limit``."""
    a = int(s_cmd) + (int(b) << _Y_TO_POS)
    return max(-limit, min(limit, a))


@dataclass(frozen=True)
class PushSettings:
    """What a push controller is built from (the loop's configuration, resolved)."""
    gait: GaitParams
    lwpr: LwprConfig
    balance: BalanceParams
    limit: float              # |A_p| bound, m
    s_cmd: float = 0.0        # commanded step size, m (paper 002: walking in place)
    learn: bool = True        # False: B_p stays 0 (the untrained robot)
    learn_falling_step: bool = True   # the step a fall ends is learnt from (else dropped)
    capacity: int = STORE_CAPACITY   # states the bit-true balance store keeps a step
    #: The float gait's mid-swing re-plan (None: off; "both" or "swing", FloatGait): every
    #: tick's A_p that differs from the running gait step's stride re-plans that step.
    replan: str | None = None
    #: With ``replan``: the re-planned step ends this many ticks after the re-plan, if that
    #: is sooner (the support exchange brought forward); None: at its planned end.
    replan_ticks: int | None = None
    #: With ``replan``: re-plan only when the new stride differs by at least this (m).
    replan_min: float = 0.0
    #: The lateral reflex (:mod:`gaitcore.golden.lateral`, bit-true
    #: :mod:`gaitcore.golden.lateral_bittrue`), or None (off).
    lateral: LateralConfig | None = None


class StepEnd(NamedTuple):
    """A step closed at this tick: eq. 4's gradient (rad), the states trained, the step's
    states (n, 3: theta, dtheta, S_cmd in float units), the pitch at its end (rad), the
    step size measured (m), whether it ended fallen (learns nothing)."""
    gradient: float
    learnt: int
    states: np.ndarray
    theta_end: float
    size: float
    fallen: bool


class PushCmd(NamedTuple):
    """One tick's answer.  ``goals``: twelve servo goals (None on a fall); ``theta``,
    ``rate``: the estimate (rad, rad/s); ``a``: ``S_cmd + B_p(x)`` at this tick (m);
    ``started``: this tick latched a step, of stride ``stride`` (m; the running step's
    otherwise); ``closed``: the step this tick closed, or None; ``words``: the bit-true
    controller's codes (pitch, rate, b, stride, grad), None for the float one."""
    goals: np.ndarray | None
    theta: float
    rate: float
    a: float
    started: bool
    stride: float
    closed: StepEnd | None
    words: dict | None = None


class FloatMapView:
    """A bit-true map seen in float units (for plots): ``predict(x)`` in the map's output
    units and ``fields``."""

    def __init__(self, lwpr_bittrue):
        self.codes = lwpr_bittrue

    @property
    def fields(self):
        return self.codes.fields

    def predict(self, x) -> float:
        return float(Y.to_float(self.codes.predict(self.codes.encode(x))))


class FloatPushController:
    """The float chain.  ``learner`` replaces the balance learner (a scripted one, for
    the feasibility search of :mod:`gaitcore.cosim.experiments.push_recovery.oracle`)."""

    kind = "float"

    def __init__(self, settings: PushSettings, learner=None):
        self.settings = settings
        self.learner = learner or BalanceLearner(settings.lwpr, settings.balance)
        self.est = PitchFloat(PitchConfig(tick_hz=settings.gait.tick_rate))
        #: The lateral reflex (``settings.lateral``), or None.
        self.lateral = (None if settings.lateral is None
                        else LateralReflex(settings.lateral, settings.gait))
        #: Mid-swing re-plans made (replan mode): (gait tick, phase, old stride, new stride).
        self.replans: list[tuple[int, int, float, float]] = []
        self.reset()

    @property
    def map(self):
        return self.learner.map

    @property
    def balance_learner(self):
        """The object that holds the balance map and its settings (what a checkpoint
        keeps); set it to restore one."""
        return self.learner

    @balance_learner.setter
    def balance_learner(self, obj) -> None:
        self.learner = obj

    def cycle_follows(self) -> bool:
        """The next tick starts a gait cycle (where a turning learner decides)."""
        return stride_ends(self.gait._seq)

    def reset(self) -> None:
        """The estimator and the gait restart (a walk starts: after a fall, the robot set
        back standing); the map keeps what it learnt."""
        self.est.reset()
        if self.lateral is not None:
            self.lateral.reset()
        self.gait = FloatGait(self.settings.gait, replan=self.settings.replan)
        self.learner.step_states = []
        self.theta = self.rate = 0.0
        self.step_open = False
        self.walking = True
        self.stride = 0.0

    # --- the plant's readings, in this controller's units --------------------------------
    def imu_reading(self, imu, gyro_xyz, acc_xyz):
        """``(gyro, a_x, a_z)`` from the IMU (:class:`gaitcore.sim.imu.Imu`): floats; with
        the lateral reflex on, followed by the roll axis's ``(gyro_x, a_y, a_z)``."""
        if self.lateral is None:
            return imu.read(gyro_xyz, acc_xyz)
        return (*imu.read(gyro_xyz, acc_xyz), *imu.read_roll(gyro_xyz, acc_xyz))

    def lead_reading(self, lead: float):
        """The feet's lead (m, module docstring): a float."""
        return float(lead)

    # --- one control tick ----------------------------------------------------------------
    def tick(self, imu_words, lead, fell: bool) -> PushCmd:
        """One control tick (module docstring).  ``imu_words`` and ``lead`` come from
        :meth:`imu_reading` and :meth:`lead_reading`: ``lead = 2 (p_left - p_right) .
        heading``, the step size is ``lead`` when the left foot swung and ``-lead`` when
        the right did.  ``fell``: the plant saw a fall; the running step ends there and
        the controller waits for :meth:`reset`."""
        self._sense(*imu_words)
        closed = None
        if fell:
            if self.step_open:
                closed = self._close(lead, fallen=not self.settings.learn_falling_step)
            self.drop_step()
            self.step_open, self.walking = False, False
            return self._cmd(None, 0.0, False, closed)
        if not self.walking:
            raise RuntimeError("the controller saw a fall: reset() before the next tick")
        starts = self.starts_step()
        if starts and self.step_open:
            closed = self._close(lead, fallen=False)
        a = self.query(self.settings.learn)
        if starts:
            self.stride = self.latch(a)
            self.step_open = True
        elif self.settings.replan is not None:
            self._replan(a)
        return self._cmd(self.goals(), a, starts, closed)

    def _replan(self, a: float) -> None:
        """Mid-swing re-plan (``settings.replan``): the running gait step takes this tick's
        ``A_p`` (saturated) when it differs from its stride."""
        lim = self.settings.limit
        stride = float(np.clip(a, -lim, lim))
        if (stride != self.stride and abs(stride - self.stride) >= self.settings.replan_min
                and self.gait.can_replan()):
            self.gait.replan_stride(stride, self.settings.replan_ticks)
            self.replans.append((self.gait._n, self.gait._seq.phase, self.stride, stride))
            self.stride = stride

    def _cmd(self, goals, a, started, closed) -> PushCmd:
        return PushCmd(goals, self.theta, self.rate, a, started, self.stride, closed)

    def _close(self, lead, fallen: bool) -> StepEnd:
        size = lead if self.swing() == "L" else -lead
        g, n, states = self.close_step(size, fallen, self.settings.learn)
        return StepEnd(g, n, states, self.theta, self._size_float(size), fallen)

    def _size_float(self, size) -> float:
        return float(size)

    # --- the parts of a tick -------------------------------------------------------------
    def _sense(self, gyro, ax, az, *roll) -> None:
        self.theta, self.rate = self.est.step(gyro, ax, az)
        if self.lateral is not None:
            self.lateral.sense(*roll)

    def state(self) -> tuple[float, float, float]:
        return (self.theta, self.rate, self.settings.s_cmd)

    def starts_step(self) -> bool:
        return starts_step(self.gait)

    def swing(self) -> str:
        return PHASES[self.gait._seq.phase].swing

    def close_step(self, size, fallen: bool, learn: bool):
        """End the running step at the pitch now with the measured step size ``size`` (m):
        ``(G, states trained, the step's states)``."""
        states = np.array(self.learner.step_states, float).reshape(-1, 3)
        s_cmd = self.settings.s_cmd
        if learn:
            g, targets = self.learner.end_step(self.theta, size, s_cmd, fallen)
        else:
            g, targets = gradient(self.theta, size, s_cmd, self.learner.params), []
            self.learner.step_states = []
        return g, len(targets), states

    def drop_step(self) -> None:
        self.learner.step_states = []

    def query(self, learn: bool) -> float:
        """``S_cmd + B_p(x)`` at this tick's state, which joins the step's states."""
        x = self.state()
        if not learn:
            self.learner.step_states.append(tuple(x))
            return self.settings.s_cmd
        return self.settings.s_cmd + self.learner.activation(x)

    def latch(self, a: float) -> float:
        """``A_p`` saturated to the limit becomes the step's stride; returns it (m)."""
        lim = self.settings.limit
        stride = float(np.clip(a, -lim, lim))
        self.gait.set_stride(stride, self.settings.gait.lift_gait)
        return stride

    def goals(self) -> np.ndarray:
        """The gait's tick (through the lateral reflex, when on) and the IK: twelve servo
        goals."""
        sample = self.gait.tick()
        if self.lateral is not None:
            sample = self.lateral.apply(sample)
        goals, _ = float_leg_goals([sample])
        return goals[0]


class BitTruePushController(FloatPushController):
    """The same chain on integer codes (module docstring): the hardware's specification."""

    kind = "fixed"

    def __init__(self, settings: PushSettings, learner=None):
        if learner is not None:
            raise ValueError("the bit-true controller has its own balance learner")
        if settings.replan is not None:
            raise ValueError("the mid-swing re-plan is a float-gait experiment: the "
                             "oscillator (bit-true model and core) latches a stride only "
                             "at a step's start")
        b = settings.balance
        if b.g_floor or b.recent is not None:
            raise ValueError("g_floor and recent_s are float-model options the balance core "
                             "does not have (the paper's rule only): leave them unset "
                             "for the bit-true controller")
        self.settings = settings
        #: The lateral reflex's bit-true model (``settings.lateral``), or None.
        self.lateral = (None if settings.lateral is None
                        else LateralBitTrue(settings.lateral, settings.gait))
        self.balance = BalanceBitTrue(settings.lwpr, b, capacity=settings.capacity)
        self.k = state_constants(settings.lwpr.norm_in)
        self.s_cmd_code = int(POS.to_int(settings.s_cmd))
        self.limit_code = int(POS.to_int(settings.limit))
        self.lift_code = int(POS.to_int(settings.gait.lift_gait))
        self.est = PitchBitTrue(PitchConfig(tick_hz=settings.gait.tick_rate))
        self._view = FloatMapView(self.balance.map)
        self._states: list[tuple[float, float, float]] = []
        self.reset()

    @property
    def map(self):
        return self._view

    @property
    def balance_learner(self):
        return self.balance

    @balance_learner.setter
    def balance_learner(self, obj) -> None:
        self.balance = obj
        self._view = FloatMapView(obj.map)

    def cycle_follows(self) -> bool:
        # a gait step's ticks are made in one block: the cycle starts once it is used up
        return not self._block and stride_ends(self.gait._seq)

    def reset(self) -> None:
        self.est.reset()
        if self.lateral is not None:
            self.lateral.reset()
        self.gait = BitTrueGait(self.settings.gait)
        self._block: list[tuple[int, np.ndarray]] = []
        self._phase = self.gait._seq.phase
        self.balance._states = []
        self._states = []
        self.theta = self.rate = 0.0
        self.pitch_code = self.rate_code = 0
        self.b_code = 0
        self.stride_code = 0
        self.grad_code = None
        self.step_open = False
        self.walking = True
        self.stride = 0.0

    def imu_reading(self, imu, gyro_xyz, acc_xyz):
        """The IMU's words (:meth:`gaitcore.sim.imu.Imu.words`); with the lateral reflex
        on, followed by the roll axis's (:meth:`~gaitcore.sim.imu.Imu.roll_words`)."""
        if self.lateral is None:
            return imu.words(gyro_xyz, acc_xyz)
        return (*imu.words(gyro_xyz, acc_xyz), *imu.roll_words(gyro_xyz, acc_xyz))

    def lead_reading(self, lead: float):
        """The feet's lead as a ``gait_pos`` word (rounded half up, saturated)."""
        return int(POS.to_int(lead))

    def tick(self, imu_words, lead, fell: bool) -> PushCmd:
        names = ("gyro", "ax", "az") + (("gyro_x", "ay", "az_roll") if self.lateral else ())
        if len(imu_words) != len(names):
            raise ValueError(f"imu_words: {len(names)} words expected ({', '.join(names)}), "
                             f"got {len(imu_words)}")
        for name, v, f in zip(names, imu_words, (GYRO, ACCEL, ACCEL) * 2):
            f.check_code(v, name)
        POS.check_code(lead, "lead")
        self.grad_code = None
        return super().tick(imu_words, int(lead), fell)

    def _cmd(self, goals, a, started, closed) -> PushCmd:
        words = {"pitch": self.pitch_code, "rate": self.rate_code, "b": self.b_code,
                 "stride": self.stride_code, "grad": self.grad_code}
        return PushCmd(goals, self.theta, self.rate, a, started, self.stride, closed, words)

    def _close(self, lead: int, fallen: bool) -> StepEnd:
        # The right foot's step is the lead negated, saturated (the word's -min).
        size = lead if self.swing() == "L" else int(POS.saturate(-lead))
        g, n, states = self.close_step(size, fallen, self.settings.learn)
        return StepEnd(g, n, states, self.theta, self._size_float(size), fallen)

    def _size_float(self, size) -> float:
        return float(POS.to_float(size))

    def _sense(self, gyro, ax, az, *roll) -> None:
        self.pitch_code, self.rate_code = self.est.step(gyro, ax, az)
        if self.lateral is not None:
            self.lateral.sense(*roll)
        self.theta = float(PITCH.to_float(self.pitch_code))
        self.rate = float(GYRO.to_float(self.rate_code))

    def state_words(self) -> list[int]:
        return state_codes(self.pitch_code, self.rate_code, self.s_cmd_code, self.k)

    def close_step(self, size: int, fallen: bool, learn: bool):
        """``size``: the step size's ``gait_pos`` word."""
        states = np.array(self._states, float).reshape(-1, 3)
        self._states = []
        s_err = int(STEP_ERR.saturate(int(size) - self.s_cmd_code))
        if learn:
            g, _, targets = self.balance.end_step(self.pitch_code, s_err, fallen)
            self.balance.learn()        # the step's learning ends before the next query
            n = len(targets)
        else:
            g, _ = gradient_bittrue(self.pitch_code, s_err, self.balance.codes)
            self.balance._states = []
            n = 0
        self.grad_code = int(g)
        return float(GRAD.to_float(g)), n, states

    def drop_step(self) -> None:
        self.balance._states = []
        self._states = []

    def query(self, learn: bool) -> float:
        x = self.state_words()
        self.balance.record(x)
        self._states.append(self.state())
        self.b_code = self.balance.activation(x) if learn else 0
        return float(POS.to_float(self.s_cmd_code + (self.b_code << _Y_TO_POS)))

    def starts_step(self) -> bool:
        return not self._block and starts_step(self.gait)

    def swing(self) -> str:
        return PHASES[self._phase].swing

    def latch(self, a: float) -> float:
        self.stride_code = stride_code(self.b_code, self.s_cmd_code, self.limit_code)
        self.gait.set_step_codes(self.stride_code, self.lift_code)
        return float(POS.to_float(self.stride_code))

    def goals(self) -> np.ndarray:
        """Within a step the gait is open loop: its ticks up to the next step start are
        generated and put through the IK in one go (the same codes, fewer numpy calls)."""
        if not self._block:
            samples = []
            while len(samples) < _BLOCK_MAX:
                sample = self.gait.tick_codes()
                if sample is None:
                    raise RuntimeError("the in-place gait ended (it walks until the run "
                                       "stops)")
                # The reflex latches only at a block's first sample (a gait step's start,
                # this tick's roll); the block's other samples are its blend.
                samples.append(sample if self.lateral is None else self.lateral.apply(sample))
                if starts_step(self.gait):
                    break
            n = len(samples)
            lx, ly, lz, yaw = gait_to_ik_codes([s.codes for s in samples], DEFAULT_IK)
            res = ik_bittrue(DEFAULT_IK, lx, ly, lz, yaw, side=np.tile([0, 1], n))
            goals = res["goals"].reshape(n, 12)
            self._block = [(s.phase, g) for s, g in zip(samples, goals)]
        self._phase, g = self._block.pop(0)
        return g


#: The longest block of gait ticks put through the IK at once.
_BLOCK_MAX = 128

#: The controllers by backend name.
CONTROLLERS = {"float": FloatPushController, "fixed": BitTruePushController}


def starts_step(gait) -> bool:
    """The gait's next tick starts a step (where the oscillator latches the stride)."""
    seq = gait._seq
    if seq.done:
        return False
    if seq.phase == 0:
        return True
    return seq.index + 1 >= seq.phase_ticks() and seq.phase in (2, 3, 4)
