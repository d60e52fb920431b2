"""The lateral reflex, bit-true: the formats and every step its core takes.

The float model and its reading are :mod:`gaitcore.golden.lateral`.  Here, per tick, with
integer codes (the core :mod:`gaitcore.hdl.lateral` equals this bit for bit):

1. The roll axis's IMU words (:meth:`gaitcore.sim.imu.Imu.roll_words`): ``gyro_x`` in
   :data:`~gaitcore.golden.pitch_bittrue.GYRO`, ``a_y``, ``a_z`` in
   :data:`~gaitcore.golden.pitch_bittrue.ACCEL`.  The roll estimator is the pitch
   estimator (:class:`~gaitcore.golden.pitch_bittrue.PitchBitTrue`, the same steps and
   constants) on ``(-gyro_x, a_y, a_z)``, the negation saturated (the most negative code
   becomes the most positive): the roll in :data:`~gaitcore.golden.pitch_bittrue.PITCH`.
2. The nominal roll: a ROM of ``2 ticks_gait`` :data:`PITCH` codes (the float profile
   rounded half up).  At a gait step's first tick (phase 3 or 4 starts), the deviation
   ``d = sat_PITCH(roll - nominal[i])`` (``i`` = 0 or ``ticks_gait``) and the target
   ``to = clip(round_half_up(d * gain >> (PITCH.frac + GAIN.frac - POS.frac)), +-limit)``
   with ``gain`` in :data:`LAT_GAIN` (uQ0.16 m/rad) and ``limit`` in ``gait_pos``; at the
   first tick of any other phase the target is 0.  ``from`` is the offset of the tick
   before.
3. The blend, tick ``k`` of a phase of ``n`` ticks: ``offset = from + round_half_up((to -
   from) * H[j] >> BLEND_FRAC)`` with the half-cosine ROM ``H[j] = round_half_up((1 -
   cos(pi (j + 1) / 2 ticks_half)) / 2 * 2**BLEND_FRAC)`` over the ``2 ticks_half`` ticks
   of a gait phase, ``j = k`` in a gait phase and ``j = 2 k + 1`` in a half phase (start,
   end), so both lengths read one ROM; ``H`` of the last tick is exactly ``2**BLEND_FRAC``
   and the offset lands on ``to``.
4. The sample: both ankles' y codes minus the offset, saturated to ``gait_pos`` (the
   other nine codes unchanged).

Every word is defined: the offset stays within ``+-limit`` (a blend between two values
within it), so step 4 saturates only for ankle codes already at the format's ends.
"""

from __future__ import annotations

import numpy as np

from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.gait import PHASES, Coord, GaitParams
from gaitcore.golden.gait_bittrue import POS, CodeSample
from gaitcore.golden.lateral import LateralConfig, half_cosine
from gaitcore.golden.pitch import PitchConfig
from gaitcore.golden.pitch_bittrue import GYRO, PITCH, PitchBitTrue

__all__ = ["LAT_GAIN", "BLEND_FRAC", "PRODUCT_SHIFT", "LateralCodes", "LateralBitTrue"]

LAT_GAIN = register(Fixed(False, 0, 16, name="lateral_gain", unit="m/rad",
                          meaning="the lateral reflex's waist offset per rad of roll deviation"))
#: Fraction bits of the half-cosine blend ROM.
BLEND_FRAC = 16
#: Shift of the deviation x gain product (PITCH x LAT_GAIN) to a gait_pos code.
PRODUCT_SHIFT = PITCH.frac_bits + LAT_GAIN.frac_bits - POS.frac_bits


class LateralCodes:
    """The constants of one configuration and gait, as integer codes."""

    def __init__(self, config: LateralConfig, params: GaitParams):
        config.check_gait(params)
        self.config = config
        self.params = params
        self.gain = int(LAT_GAIN.to_int(config.gain))
        self.limit = int(POS.to_int(config.limit))
        self.nominal = tuple(int(PITCH.to_int(v)) for v in config.nominal)
        n = 2 * params.ticks_half
        self.blend = tuple(round_shift(round(half_cosine(j, n) * 2 ** (BLEND_FRAC + 1)), 1)
                           for j in range(n))


class LateralBitTrue:
    """The reflex of the module docstring on the bit-true gait's samples: :meth:`sense`
    takes this tick's roll-axis IMU words, :meth:`apply` the gait's :class:`CodeSample`."""

    def __init__(self, config: LateralConfig, params: GaitParams):
        self.codes = LateralCodes(config, params)
        self.est = PitchBitTrue(PitchConfig(tick_hz=params.tick_rate))
        #: Latched targets: (gait tick, roll code, target code).
        self.latches: list[tuple[int, int, int]] = []
        self.reset()

    def reset(self) -> None:
        self.est.reset()
        self.roll_code = self.rate_code = 0
        self.offset = 0
        self._from = self._to = 0
        self._phase = None
        self._index = 0
        self._n = 0

    def sense(self, gyro_x: int, a_y: int, a_z: int) -> None:
        """The roll axis's words (GYRO, ACCEL, ACCEL)."""
        self.roll_code, self.rate_code = self.est.step(int(GYRO.saturate(-int(gyro_x))),
                                                       int(a_y), int(a_z))

    def target(self, i: int) -> int:
        """The latched target at tick ``i`` of the gait cycle (step 2)."""
        c = self.codes
        d = int(PITCH.saturate(self.roll_code - c.nominal[i]))
        return int(np.clip(round_shift(d * c.gain, PRODUCT_SHIFT), -c.limit, c.limit))

    def apply(self, sample: CodeSample) -> CodeSample:
        p = self.codes.params
        if sample.phase != self._phase:
            self._phase, self._index = sample.phase, 0
            self._from = self.offset
            if sample.phase in (3, 4):
                self._to = self.target(0 if sample.phase == 3 else p.ticks_gait)
                self.latches.append((self._n, self.roll_code, self._to))
            else:
                self._to = 0
        else:
            self._index += 1
        last = len(self.codes.blend) - 1
        if sample.phase in (3, 4):
            j = min(self._index, last)
        elif sample.phase in PHASES:       # start and end: half phases
            j = min(2 * self._index + 1, last)
        else:                              # idle: one tick
            j = last
        self.offset = self._from + round_shift((self._to - self._from) * self.codes.blend[j],
                                               BLEND_FRAC)
        self._n += 1
        if self.offset == 0:
            return sample
        codes = list(sample.codes)
        for k in (Coord.LY, Coord.RY):
            codes[k] = int(POS.saturate(codes[k] - self.offset))
        return sample._replace(codes=tuple(codes))
