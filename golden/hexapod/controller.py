"""The hexapod's controller as one bit-true model, per control tick: what the core
:mod:`gaitcore.hdl.hexapod.controller` computes, word for word.

It composes the bit-true models of the cores it joins and nothing else: the six leg
learners (:class:`~gaitcore.golden.hexapod.learning.LegLearners`, ``bit_true=True``), the
navigation law (:func:`~gaitcore.golden.hexapod.navigation_bittrue.nav_command_bittrue`,
:func:`~gaitcore.golden.hexapod.navigation_bittrue.foot_strokes_bittrue`), the steered gait
(:func:`~gaitcore.golden.hexapod.steering_bittrue.steered_sample_bittrue`,
:func:`~gaitcore.golden.hexapod.steering_bittrue.foot_targets_bittrue`) and the leg IK
(:func:`~gaitcore.golden.hexapod.ik_bittrue.leg_ik_bittrue`).

One tick in (:meth:`BitTrueHexapodController.tick`): ``event``, the air/ground state word
``s`` and the six reward codes ``r`` of the iteration just ended (the learners' words;
Table 10's rewards are the host's), the pose words ``y`` (``hexnav_y``) and ``theta``
(``angle24``).  An iteration is ``n`` ticks (``samples``, 25 at the 10 ms tick); a step
(an iteration) begins

* at ``EVENT_START``: a new episode, every foot at neutral; the learners begin in ``s``;
* at ``EVENT_FELL`` (while walking, at any tick): the running iteration stops, the robot
  stands reset; the learners learn from it with ``fell`` (terminal) and ``s``, every foot
  at neutral;
* at ``EVENT_NORMAL`` once the running iteration's ``n`` samples are out: the learners
  learn from it (``r``, ``s``), the feet start where they are.

Then the actions are the learners' answer (a leg swings where its action is
``PROTRACTION``), the strokes the navigation law's on ``(y, theta)``, and the tick gives
the iteration's first sample; every other ``EVENT_NORMAL`` tick gives the next sample.
``r``, ``y`` and ``theta`` are read only where a step begins (``r`` not at a start).

Out (:class:`HexTick`): the 18 joint goal codes of the tick's sample (``angle24``, the
leg IK's binary angle, leg 1 coxa, femur, tibia, then leg 2 ...: the hexapod's servos take
radians, :func:`~gaitcore.golden.hexapod.ik_bittrue.angle_codes_to_rad`), the six reach
flags, the iteration's actions (bit ``j - 1`` leg ``j``: 1 retraction), its step command,
the sample's number and the tick's flags.

Every input word has a defined answer, the core's: any ``s``, reward, ``y`` and ``theta``
code is a value.  ``EVENT_BAD`` (3) is consumed and changes nothing: the last answer with
``decided`` 0 and ``refused`` 1.  Before the first start (the reset state) an
``EVENT_NORMAL`` or ``EVENT_FELL`` changes nothing: the last answer (all 0 after reset)
with ``walking`` 0 and ``decided`` 0.  A word beyond its field is the calling program's
error: ``ValueError``.

Between ticks the host reads or writes one Q-table row of one leg
(:meth:`BitTrueHexapodController.table`, the core's ``table_cmd`` / ``table_row``): a read
answers the row's two codes, a write stores them (the learners' ``load_row``) and answers
0; a leg of 6 or 7 (the field's 3 bits) is answered ``error`` and changes nothing.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.ik_bittrue import leg_ik_bittrue
from gaitcore.golden.hexapod.learning import (LEG_PARAMS, N_STATES, PROTRACTION,
                                              LegLearners)
from gaitcore.golden.hexapod.navigation import DEFAULT_NAVIGATION
from gaitcore.golden.hexapod.navigation_bittrue import (ANGLE, NAV_Y, NavConstants,
                                                        foot_strokes_bittrue,
                                                        nav_command_bittrue)
from gaitcore.golden.hexapod.steering_bittrue import (DEFAULT_STEERED_GAIT, SteeredGaitConfig,
                                                      foot_targets_bittrue, phase_codes,
                                                      steered_sample_bittrue)
from gaitcore.golden.learner import Q_FMT, REWARD_FMT, LearnerParams

__all__ = ["EVENT_NORMAL", "EVENT_FELL", "EVENT_START", "EVENT_BAD", "EVENT_BITS",
           "N_JOINTS", "HexapodControllerConfig", "HexTick", "TableRow", "BitTrueHexapodController",
           "action_word"]

#: ``obs`` events (2 bits).
EVENT_NORMAL = 0
EVENT_FELL = 1
EVENT_START = 2
EVENT_BAD = 3
EVENT_BITS = 2
N_JOINTS = 3 * len(LEGS)


@dataclass(frozen=True)
class HexapodControllerConfig:
    """What fixes the controller's behaviour, for the model and the core alike.

    Parameters
    ----------
    gait : SteeredGaitConfig
        The steered gait and, through it, the leg IK's configuration.
    nav : NavConstants
        The navigation law's constants; by default those of ``gait``'s tripod gait and
        the default law.
    learner : LearnerParams
        The six learners' parameters (the learners' core's reset values).
    seed : int
        Run seed of the legs' LFSRs (:func:`~gaitcore.golden.hexapod.learning.leg_seeds`).
    """

    gait: SteeredGaitConfig = DEFAULT_STEERED_GAIT
    nav: NavConstants | None = None
    learner: LearnerParams = LEG_PARAMS
    seed: int = 0
    consts: NavConstants = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.gait, SteeredGaitConfig):
            raise ValueError(f"HexapodControllerConfig.gait must be a SteeredGaitConfig, "
                             f"got {self.gait!r}")
        if not isinstance(self.learner, LearnerParams):
            raise ValueError(f"HexapodControllerConfig.learner must be a LearnerParams, "
                             f"got {self.learner!r}")
        nav = NavConstants.of(self.gait.gait, DEFAULT_NAVIGATION) if self.nav is None \
            else self.nav
        if not isinstance(nav, NavConstants):
            raise ValueError(f"HexapodControllerConfig.nav must be a NavConstants, got {nav!r}")
        object.__setattr__(self, "consts", nav)
        if operator.index(self.seed) < 0:
            raise ValueError(f"HexapodControllerConfig.seed must be >= 0, got {self.seed}")


class HexTick(NamedTuple):
    """What the controller answers a tick with (the core's ``cmd`` words)."""

    goals: tuple          # 18 angle24 codes, leg 1 coxa femur tibia, leg 2 ...
    unreachable: int      # bit j - 1: leg j's target was beyond reach (this sample)
    actions: int          # the iteration's actions, bit j - 1 leg j (1 retraction)
    forward: int          # the iteration's step command (hexnav_step, hexnav_turn)
    lateral: int
    turn: int
    sample: int           # the sample's number in its iteration, 1 .. n (0 before any)
    walking: bool
    decided: bool         # a step began at this tick (learners and navigation ran)
    refused: bool         # the obs was EVENT_BAD


class TableRow(NamedTuple):
    """The answer to a Q-table row command (the core's ``table_row`` words)."""

    q: tuple              # the row's two Q codes (0, 0 for a write or a bad leg)
    error: bool           # leg 6 or 7: nothing read or written


_RESET = HexTick((0,) * N_JOINTS, 0, 0, 0, 0, 0, 0, False, False, False)


def action_word(actions) -> int:
    """Six action codes (legs 1-6) as one word, bit ``j - 1`` leg ``j``."""
    return sum(int(a) << j for j, a in enumerate(actions))


def _field(value, bits: int, signed: bool, what: str) -> int:
    v = operator.index(value)
    lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    if not lo <= v <= hi:
        raise ValueError(f"{what} must fit its {bits}-bit field, [{lo}, {hi}], got {value!r}")
    return v


class BitTrueHexapodController:
    """Learners, navigation, steered gait and leg IK per control tick (module docstring).

    Parameters
    ----------
    config : HexapodControllerConfig
    """

    def __init__(self, config: HexapodControllerConfig = HexapodControllerConfig()):
        if not isinstance(config, HexapodControllerConfig):
            raise ValueError(f"config must be a HexapodControllerConfig, got {config!r}")
        self.config = config
        self.learners = LegLearners(config.learner, seed=config.seed, bit_true=True)
        self._u = [int(u) for u in phase_codes(config.gait)]
        self.p0 = np.zeros((len(LEGS), 2), dtype=np.int64)
        self.strokes = np.zeros((len(LEGS), 2), dtype=np.int64)
        self._protract = np.zeros(len(LEGS), dtype=bool)
        self.last = _RESET

    @property
    def samples(self) -> int:
        return self.config.gait.samples

    def tick(self, event: int, s: int = 0, r=(0,) * 6, y: int = 0, theta: int = 0
             ) -> HexTick:
        """One control tick on the raw ``obs`` words (module docstring)."""
        event = _field(event, EVENT_BITS, False, "event")
        s = _field(s, N_STATES.bit_length() - 1, False, "s")
        if len(r) != len(LEGS):
            raise ValueError(f"r must hold {len(LEGS)} reward codes, got {len(r)}")
        r = [_field(c, REWARD_FMT.width, True, f"r[{j}]") for j, c in enumerate(r)]
        y = _field(y, NAV_Y.width, True, "y")
        theta = _field(theta, ANGLE.width, True, "theta")
        last = self.last
        if event == EVENT_BAD:
            self.last = last._replace(decided=False, refused=True)
        elif event != EVENT_START and not last.walking:
            self.last = last._replace(decided=False, refused=False)
        elif event == EVENT_NORMAL and last.sample < self.samples:
            self.last = self._sample(last.sample + 1, last._replace(decided=False,
                                                                   refused=False))
        else:
            self.last = self._sample(1, self._begin_step(event, s, r, y, theta))
        return self.last

    def table(self, write: int, leg: int, s: int, q=(0, 0)) -> TableRow:
        """A host's Q-table row command between ticks (module docstring)."""
        write = _field(write, 1, False, "write")
        leg = _field(leg, 3, False, "leg")
        s = _field(s, N_STATES.bit_length() - 1, False, "s")
        if len(q) != 2:
            raise ValueError(f"q must hold 2 codes (a row), got {len(q)}")
        q = [_field(c, Q_FMT.width, True, f"q[{a}]") for a, c in enumerate(q)]
        if leg >= len(LEGS):
            return TableRow((0, 0), True)
        agent = self.learners.agents[leg]
        if write:
            agent.load_row(s, q)
            return TableRow((0, 0), False)
        return TableRow(tuple(int(v) for v in agent.q[s]), False)

    def _begin_step(self, event: int, s: int, r, y: int, theta: int) -> HexTick:
        """The learners' answer and the navigation law's strokes for a new iteration."""
        if event == EVENT_START:
            actions = self.learners.begin(s)
        else:
            rewards = [float(REWARD_FMT.to_float(c)) for c in r]
            actions = self.learners.observe(rewards, s, event == EVENT_FELL)
        if event != EVENT_NORMAL:
            self.p0 = np.zeros_like(self.p0)
        const = self.config.consts
        forward, lateral, turn = nav_command_bittrue(y, theta, const)
        self.strokes = foot_strokes_bittrue(forward, lateral, turn, const)
        self._protract = np.array(actions) == PROTRACTION
        return self.last._replace(actions=action_word(actions), forward=forward,
                                  lateral=lateral, turn=turn, walking=True, decided=True,
                                  refused=False)

    def _sample(self, k: int, base: HexTick) -> HexTick:
        """Sample ``k`` of the running iteration through the leg IK."""
        cfg = self.config.gait
        p, dz = steered_sample_bittrue(cfg, self._protract, self.p0, self.strokes,
                                       self._u[k - 1])
        if k == self.samples:
            self.p0 = p
        t = foot_targets_bittrue(cfg, p, dz)
        res = leg_ik_bittrue(cfg.ik, t[:, 0], t[:, 1], t[:, 2])
        goals = tuple(int(a) for a in res["angles"].reshape(-1))
        return base._replace(goals=goals, unreachable=action_word(res["unreachable"]),
                             sample=k)

