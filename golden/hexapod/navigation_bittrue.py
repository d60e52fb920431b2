"""Paper 003's navigation level, bit-true model: what a navigation core would compute.

The same law as :func:`gaitcore.golden.hexapod.navigation.nav_command` (read that module's
docstring), in integers only, written with the operations the project's cores have: a
negation, constant multiplications with round-half-up shifts, clamps and one CORDIC
rotation (:func:`gaitcore.golden.cordic.cordic_bittrue`, the default engine), which is eq.
11's ``T_g(theta)^T`` applied to the translation step.  Per iteration:

1. ``E_y = -y`` (saturated to :data:`NAV_Y`); ``E_theta = -theta`` in the binary angle
   (it wraps, so the heading error is in [-pi, pi) for free);
2. ``turn = clamp(round(K_turn E_theta), +-turn_max)`` (:data:`NAV_TURN`);
3. ``length = lambda - round(|turn| r_max)`` (:data:`NAV_STEP`);
4. ``phi = clamp(round(K_phi E_y), +-approach_max)`` (binary angle);
5. ``(forward, lateral) = CORDIC ROTATE((length, 0), phi - theta)``: the input
   ``length << 8`` in ``cordic24_in`` (full scale 0.25 m), the output rounded back by 8;
6. strokes ``s_j = (forward - turn y_j, lateral + turn x_j)`` with the neutral feet in
   :data:`NAV_Y` codes (:func:`foot_strokes_bittrue`).

Gains and limits come from a :class:`NavigationParams` as constants rounded once
(:class:`NavConstants`).  ``tests/test_hexapod_navigation.py`` holds the result within
:data:`STROKE_BOUND_M` of the float model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.cordic import DEFAULT_CONFIG, Mode, cordic_bittrue
from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.hexapod.gait import TripodGait
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, HexapodGeometry
from gaitcore.golden.hexapod.navigation import DEFAULT_NAVIGATION, NavigationParams
from gaitcore.golden.hexapod.stability import neutral_feet_xy
from gaitcore.golden.hexapod.steering import max_foot_radius

__all__ = ["pose_codes", "NAV_Y", "NAV_STEP", "NAV_TURN", "ANGLE", "K_FRAC", "CORDIC_SHIFT", "NavConstants",
           "nav_command_bittrue", "foot_strokes_bittrue", "STROKE_BOUND_M"]

#: Lateral offset and E_y; also the neutral feet's body coordinates.
NAV_Y = register(Fixed(True, 5, 16, name="hexnav_y", unit="m",
                       meaning="lateral offset y and E_y of the navigation level, +-16 m"))
#: Translation step and foot strokes per iteration.
NAV_STEP = register(Fixed(True, 1, 17, name="hexnav_step", unit="m",
                          meaning="step command and foot stroke per stance, +-1 m"))
#: Turn per iteration.
NAV_TURN = register(Fixed(True, 1, 17, name="hexnav_turn", unit="rad",
                          meaning="turn command per stance, +-1 rad"))
#: Heading, E_theta and the approach angle: the CORDIC's binary angle.
ANGLE = DEFAULT_CONFIG.angle


def pose_codes(y: float, theta: float) -> tuple[int, int]:
    """The pose words the navigation core reads: ``y`` (m) as ``hexnav_y`` (saturated),
    ``theta`` (rad) as ``angle24`` (wrapped to one turn)."""
    th = math.remainder(theta, 2 * math.pi) / math.pi * (1 << (ANGLE.width - 1))
    return int(NAV_Y.to_int(y)), int(ANGLE.wrap(np.int64(round(th))))
#: Fraction bits of the gains ``k_turn`` and ``k_phi``.
K_FRAC = 24
#: ``cordic24_in`` full scale is 0.25 m: a NAV_STEP code shifted left by this.
CORDIC_SHIFT = DEFAULT_CONFIG.data_in.frac_bits - NAV_STEP.frac_bits + 2
#: The float model's strokes and the bit-true ones differ by less than this (m): a few
#: NAV_STEP LSBs of rounding plus the CORDIC's error on a 0.1 m vector.
STROKE_BOUND_M = 2e-5


def _rad_per_angle_code() -> float:
    return math.pi / (1 << (ANGLE.width - 1))


@dataclass(frozen=True)
class NavConstants:
    """The navigation law's constants as codes (from a float parameter set)."""

    k_turn: int          # NAV_TURN codes per angle code, K_FRAC fraction bits
    turn_max: int        # NAV_TURN code
    k_phi: int           # angle codes per NAV_Y code, K_FRAC fraction bits
    approach_max: int    # angle code
    stroke: int          # NAV_STEP code of lambda
    r_max: int           # NAV_Y code of the turn's lever
    feet: tuple          # ((x_j, y_j) NAV_Y codes) legs 1-6

    @classmethod
    def of(cls, gait: TripodGait, params: NavigationParams = DEFAULT_NAVIGATION,
           geom: HexapodGeometry = DEFAULT_HEXAPOD) -> "NavConstants":
        if not isinstance(params, NavigationParams):
            raise ValueError(f"params must be a NavigationParams, got {params!r}")
        a = _rad_per_angle_code()
        feet = neutral_feet_xy(geom)
        return cls(
            k_turn=round(params.k_theta * a * (1 << NAV_TURN.frac_bits) * (1 << K_FRAC)),
            turn_max=int(NAV_TURN.to_int(params.turn_max)),
            k_phi=round(params.k_y / (1 << NAV_Y.frac_bits) / a * (1 << K_FRAC)),
            approach_max=round(params.approach_max / a),
            stroke=int(NAV_STEP.to_int(gait.stroke)),
            r_max=int(NAV_Y.to_int(max_foot_radius(geom))),
            feet=tuple((int(NAV_Y.to_int(x)), int(NAV_Y.to_int(y))) for x, y in feet))


def _wrap_angle(code: int) -> int:
    half = 1 << (ANGLE.width - 1)
    return ((code + half) & ((1 << ANGLE.width) - 1)) - half


def nav_command_bittrue(y_code: int, theta_code: int, const: NavConstants
                        ) -> tuple[int, int, int]:
    """``(forward, lateral, turn)`` codes (NAV_STEP, NAV_STEP, NAV_TURN) for a lateral
    offset ``y_code`` (NAV_Y) and heading ``theta_code`` (binary angle)."""
    NAV_Y.check_code(y_code, "y_code")
    ANGLE.check_code(theta_code, "theta_code")
    e_y = int(NAV_Y.saturate(-int(y_code)))
    e_th = _wrap_angle(-int(theta_code))
    turn = max(-const.turn_max, min(const.turn_max, round_shift(const.k_turn * e_th, K_FRAC)))
    length = const.stroke - round_shift(abs(turn) * const.r_max, NAV_Y.frac_bits)
    phi = max(-const.approach_max, min(const.approach_max,
                                       round_shift(const.k_phi * e_y, K_FRAC)))
    x, y, _ = cordic_bittrue(DEFAULT_CONFIG, Mode.ROTATE, length << CORDIC_SHIFT, 0,
                             _wrap_angle(phi + e_th))
    return (int(round_shift(int(x), CORDIC_SHIFT)), int(round_shift(int(y), CORDIC_SHIFT)),
            int(turn))


def foot_strokes_bittrue(forward: int, lateral: int, turn: int, const: NavConstants
                         ) -> np.ndarray:
    """Each leg's stroke vector (6, 2) in NAV_STEP codes, saturated (it never acts on the
    law's commands with the default feet; it keeps every input word defined)."""
    for name, v, fmt in (("forward", forward, NAV_STEP), ("lateral", lateral, NAV_STEP),
                         ("turn", turn, NAV_TURN)):
        fmt.check_code(v, name)
    f = NAV_Y.frac_bits + NAV_TURN.frac_bits - NAV_STEP.frac_bits
    return NAV_STEP.saturate(np.array(
        [[forward - round_shift(turn * yj, f), lateral + round_shift(turn * xj, f)]
         for xj, yj in const.feet], dtype=np.int64))
