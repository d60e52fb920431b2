"""A lateral reflex for the gait, float model: the waist's sway shifted against the torso's
roll (issue 15's third goal; docs/push-recovery.md, "The lateral reflex").

Paper 002's balance function is sagittal: its inputs are the trunk pitch and its rate, its
output the step size.  A robot of our make with a knee calibration error of 2-3 degrees
falls *sideways* within a few steps (docs/push-recovery.md, "The knee-error robot"), which
that function neither sees nor acts on.  This is the smallest lateral counterpart we found
that keeps those robots up (the same section's measurements; other laws tried are there):

* the torso's roll (to the left +) from the IMU through the pitch estimator's
  complementary filter on the roll axis (:class:`RollFloat`);
* the *deviation* of the roll from the make's nominal roll at the same tick of the gait
  cycle (``nominal``: the default robot's own roll, averaged over cycles of its walk; the
  raw roll swings about +-7 degrees in every cycle of this gait and a law on it does harm);
* at the start of each step of the gait cycle (phases 3 and 4), a new waist offset is
  latched, ``o = clip(gain * (roll - nominal[i]), +-limit)``, and the running offset moves
  to it over the step with a half-cosine (continuous, zero rate at both ends); the
  offset shifts both ankles' targets by ``-o`` in y, the waist by ``+o`` relative to the
  feet (towards the side the torso rolls to when ``gain > 0``);
* outside the gait cycle (start and end modes) the latched target is 0: the offset
  returns to 0 over the phase, so a walk starts and ends in the gait's own pose.

The latch, like the stride's, happens once a step, so the reflex is a per-step choice as
the oscillator's other inputs are; it is a float-gait experiment now (the bit-true gait
and the oscillator core do not have it: docs/push-recovery.md lists what they would need).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.gait import PHASES, GaitParams, GaitSample
from gaitcore.golden.pitch import PitchConfig, PitchFloat

__all__ = ["LateralConfig", "RollFloat", "LateralReflex", "MAX_LATERAL_LIMIT", "half_cosine"]

#: The largest waist offset the reflex may command, m (the gait's own sway is 0.02 m and
#: its feet stand 0.035 m either side of the waist).
MAX_LATERAL_LIMIT = 0.03


def half_cosine(k: int, n: int) -> float:
    """The blend's weight at tick ``k`` (0-based) of a phase of ``n`` ticks: ``(1 -
    cos(pi (k + 1) / n)) / 2``, 1 from the phase's last tick on."""
    return 0.5 - 0.5 * math.cos(math.pi * min(1.0, (k + 1) / n))


@dataclass(frozen=True)
class LateralConfig:
    """Settings of the lateral reflex.

    Parameters
    ----------
    gain : float
        Waist offset per radian of roll deviation, m/rad, [0, 0.5] (0: the reflex is off).
    nominal : tuple of float
        The make's roll at each tick of a gait cycle (phases 3 then 4), rad, one per tick:
        ``2 ticks_gait`` entries for the gait it is used with, each in [-0.5, 0.5].
    limit : float
        The largest offset, m, (0, MAX_LATERAL_LIMIT].
    """
    gain: float
    nominal: tuple[float, ...]
    limit: float = 0.02

    def __post_init__(self):
        check_range("gain", self.gain, 0.0, 0.5, unit="m/rad")
        check_range("limit", self.limit, 0.0, MAX_LATERAL_LIMIT, lo_open=True, unit="m")
        nominal = tuple(float(v) for v in self.nominal)
        if len(nominal) < 2:
            raise ValueError(f"nominal must have one roll per tick of a gait cycle, got "
                             f"{len(nominal)} values")
        for v in nominal:
            check_range("nominal", v, -0.5, 0.5, unit="rad")
        object.__setattr__(self, "nominal", nominal)

    def check_gait(self, params: GaitParams) -> None:
        """``nominal`` must cover one gait cycle of ``params``."""
        if len(self.nominal) != 2 * params.ticks_gait:
            raise ValueError(f"nominal has {len(self.nominal)} values; the gait's cycle has "
                             f"{2 * params.ticks_gait} ticks")


class RollFloat:
    """The torso's roll (to the left +, rad) and roll rate from the IMU: the pitch
    estimator (:class:`~gaitcore.golden.pitch.PitchFloat`, the same filter and settings) on
    the body's x axis.  Leaning left tilts the body's +y axis down, so the accelerometer's
    ``a_y`` reads ``-g sin(roll)`` as ``a_x`` reads ``-g sin(pitch)``; the gyro's x rate is
    positive when the torso rolls to the right, so the roll rate is ``-gyro_x``."""

    def __init__(self, config: PitchConfig = PitchConfig()):
        self.filter = PitchFloat(config)

    def reset(self) -> None:
        self.filter.reset()

    def step(self, gyro_x: float, a_y: float, a_z: float) -> tuple[float, float]:
        """IMU reading (rad/s, g, g, body frame) to ``(roll, roll rate)``."""
        return self.filter.step(-gyro_x, a_y, a_z)


class LateralReflex:
    """The reflex of the module docstring on a float gait's samples.

    :meth:`sense` takes this tick's IMU roll reading (before the gait ticks), :meth:`apply`
    the gait's sample of the tick: the sample with both ankles shifted by the offset.
    """

    def __init__(self, config: LateralConfig, params: GaitParams):
        config.check_gait(params)
        self.config = config
        self.params = params
        self.roll_est = RollFloat(PitchConfig(tick_hz=params.tick_rate))
        #: Latched targets, one per step of the gait cycle started: (gait tick, roll, target).
        self.latches: list[tuple[int, float, float]] = []
        self.reset()

    def reset(self) -> None:
        """A walk starts (after a set-down): estimator, offset and step counters restart."""
        self.roll_est.reset()
        self.roll = self.rate = 0.0
        self.offset = 0.0
        self._from = self._to = 0.0
        self._phase = None
        self._index = 0
        self._n = 0

    def sense(self, gyro_x: float, a_y: float, a_z: float) -> None:
        self.roll, self.rate = self.roll_est.step(gyro_x, a_y, a_z)

    def deviation(self, i: int) -> float:
        """Roll minus the nominal roll at tick ``i`` of the gait cycle, rad."""
        return self.roll - self.config.nominal[i]

    def apply(self, sample: GaitSample) -> GaitSample:
        """The sample with the reflex's offset (module docstring)."""
        if sample.phase != self._phase:
            self._phase, self._index = sample.phase, 0
            self._from = self.offset
            if sample.mode == "gait" and sample.phase in (3, 4):
                i = 0 if sample.phase == 3 else self.params.ticks_gait
                lim = self.config.limit
                self._to = float(np.clip(self.config.gain * self.deviation(i), -lim, lim))
                self.latches.append((self._n, self.roll, self._to))
            else:
                self._to = 0.0
        else:
            self._index += 1
        n = self._ticks(sample.phase)
        u = half_cosine(self._index, n)
        self.offset = self._from + (self._to - self._from) * u
        self._n += 1
        if self.offset == 0.0:
            return sample
        o = self.offset
        left, right = sample.left, sample.right
        return sample._replace(left=(left[0], left[1] - o, *left[2:]),
                               right=(right[0], right[1] - o, *right[2:]))

    def _ticks(self, phase: int) -> int:
        """Ticks of a phase (the gait's sequencer's rule; idle: one)."""
        if phase not in PHASES:
            return 1
        return self.params.ticks_half if PHASES[phase].half else 2 * self.params.ticks_half
