"""Paper 000's turning learner over paper 002's balance controller: the field walk with the
balance learner on (issue 15's third goal).

One control tick, the straight walk's sequence (:mod:`gaitcore.golden.controller`) with
the push controller (:mod:`gaitcore.golden.push_controller`) in place of its oscillator and
IK:

1. the platform's observation (the cell state and the event) and the robot's sensors (the
   torso IMU's words, the feet's lead, whether the plant saw a fall) come in;
2. a terminal event ends the episode as in the straight walk (the last decision is updated
   with eq. 21's reward); if the episode ends in a fall, the push controller is given the
   fall, so the balance learner closes the falling step as in the push loop
   (``learn_falling_step``); at the target line or a danger cell the running step is
   dropped (it has no end: nothing is learnt from it);
3. at the first tick of a gait cycle the Q-learner decides ``a`` in the cell's state and
   ``phi = actions[a]`` goes to the push controller's gait, which latches it at this tick
   (the straight walk's step 3);
4. the push controller's tick: pitch estimate, the balance learner's query and, at a step
   start, the latched stride ``A_p = S_cmd + B_p(x)`` (``S_cmd`` the forward stride, not 0),
   the lateral reflex when on, the gait (with phi) and the IK.

The map (``B_p``) and the Q-table both carry over between episodes; the estimator, the
gait and the reflex restart with each episode.  Two models, float and bit-true
(:data:`FIELD_CONTROLLERS`), on the same sequence; the core is
:class:`gaitcore.hdl.push.field.FieldController`.
"""

from __future__ import annotations

import numpy as np

from .controller import ControllerConfig, TickOut, ControllerBase
from .learner import Kind, LearnerFloat
from .learner_bittrue import LearnerBitTrue
from .push_controller import CONTROLLERS, PushCmd, PushSettings

__all__ = ["FieldPushController", "FloatFieldController", "BitTrueFieldController",
           "FIELD_CONTROLLERS"]


class FieldPushController(ControllerBase):
    """The sequence of the module docstring.  ``walk``: the turning learner's configuration
    (its gait is not used: the push controller's is); ``push``: the balance controller's
    settings; ``turning``: whether phi reaches the gait.  :meth:`sense` gives the tick's sensor readings before :meth:`tick`."""

    kind = "float"

    def __init__(self, walk: ControllerConfig, push: PushSettings, turning: bool = True):
        if push.gait.tick_rate != walk.gait.tick_rate:
            raise ValueError(f"the push gait's tick ({push.gait.tick_rate} Hz) must be the "
                             f"turning learner's ({walk.gait.tick_rate} Hz)")
        wide = [p for p in walk.actions if abs(p) > push.gait.phi_max]
        if wide:
            raise ValueError(f"actions {wide} exceed the push gait's phi_max "
                             f"({push.gait.phi_max} deg)")
        self.push = CONTROLLERS[self.kind](push)
        #: False: the Q-learner's decisions do not reach the gait (phi stays 0: the walk
        #: of the push controller's core, which has no phi input).
        self.turning = bool(turning)
        self._reading = None
        #: The push controller's answer of the last tick (None before the first).
        self.last_cmd: PushCmd | None = None
        #: Steps the balance learner closed in this episode (StepEnd: the measured step
        #: size is its ``size``) and the strides A_p latched (m).
        self.steps: list = []
        self.strides: list[float] = []
        super().__init__(walk)

    @property
    def map(self):
        """The balance learner's map (B_p)."""
        return self.push.map

    # --- the plant's readings ------------------------------------------------------------
    def imu_reading(self, imu, gyro_xyz, acc_xyz):
        return self.push.imu_reading(imu, gyro_xyz, acc_xyz)

    def lead_reading(self, lead: float):
        return self.push.lead_reading(lead)

    def sense(self, imu_words, lead, fell: bool) -> None:
        """This tick's readings (:meth:`imu_reading`, :meth:`lead_reading`, the fall)."""
        self._reading = (imu_words, lead, bool(fell))

    # --- the straight walk's tick, with the push controller as its gait ------------------
    def begin_episode(self) -> None:
        self.steps, self.strides = [], []
        self.last_cmd = None
        super().begin_episode()

    def tick(self, state: int, event: int = Kind.NORMAL) -> TickOut:
        if self._reading is None:
            raise RuntimeError("sense() the tick's readings before tick()")
        walking = self.walking
        out = super().tick(state, event)
        if walking and not out.walking and self.push.walking:
            imu_words, lead, fell = self._reading
            if fell:
                self._push_tick(imu_words, lead, True)
            else:
                self.push.drop_step()
                self.push.step_open = False
        self._reading = None
        return out

    def _make_learner(self):
        cls = LearnerFloat if self.kind == "float" else LearnerBitTrue
        return cls(self.config.learner_config, self.config.learner,
                   seed=self.config.lfsr_seed)

    def _begin_walk(self) -> None:
        self.push.reset()

    def _set_phi(self, phi: float) -> None:
        if self.turning:
            self.push.gait.set_phi(phi)

    def _push_tick(self, imu_words, lead, fell: bool) -> PushCmd:
        cmd = self.push.tick(imu_words, lead, fell)
        if cmd.closed is not None:
            self.steps.append(cmd.closed)
        if cmd.started:
            self.strides.append(float(cmd.stride))
        self.last_cmd = cmd
        return cmd

    def _next_block(self):
        """One tick: the push controller's goals, no IK target out of reach flagged (the
        push controller's IK saturates as the straight walk's does), and whether the next
        tick starts a gait cycle."""
        imu_words, lead, _ = self._reading
        cmd = self._push_tick(imu_words, lead, False)
        goals = np.asarray(cmd.goals).reshape(1, 12)
        return goals, np.zeros(1, dtype=bool), self.push.cycle_follows()


class FloatFieldController(FieldPushController):
    """The float models: the float turning learner and :class:`FloatPushController`."""

    kind = "float"


class BitTrueFieldController(FieldPushController):
    """The bit-true models: :class:`LearnerBitTrue` and :class:`BitTruePushController`."""

    kind = "fixed"


#: The field controllers by backend name.
FIELD_CONTROLLERS = {"float": FloatFieldController, "fixed": BitTrueFieldController}
