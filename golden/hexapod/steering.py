"""The steered gait's commands: a turn and a translation step per iteration, float model
(paper 003, Sect. 4.3: "a rotation adjustment and a translation step").

The open-loop tripod gait (:mod:`.gait`) moves every foot back along the body's +x.  To
steer, each stance moves the body by a **step command** ``(forward, lateral, turn)``: a
translation ``(forward, lateral)`` in the body frame (m) and a rotation ``turn`` (rad, +z,
counterclockwise) about the body centre, per stance.  A foot standing on the ground at
``r_j`` (its neutral point in the body frame) then moves relative to the body by minus its
**stroke vector**, the displacement of the body point over it:

    ``s_j = (forward - turn * y_j, lateral + turn * x_j)``

the rotation linearised (a chord of the arc: with turns of at most 0.1 rad an iteration the
chord and the arc differ by ``r turn**2 / 8`` = 0.5 mm at the front feet).  The stroke is
linear in the command, so any mix of two commands the legs in stance carry is again a rigid
motion of the body (no foot slides against another): that is what makes a command change
between iterations harmless.

Foot paths (body frame, horizontal offsets ``p`` from the neutral foot, ``u = t / t_T`` of
the iteration, as :mod:`.leg_motion` for the straight gait):

* **retraction** (stance): ``p = p0 + (-s/2 - p0) u``, a straight line to the rear end of
  this command's stroke (from the front end ``+s/2`` exactly the gait's stance);
* **protraction** (swing): ``p = p0 + (s/2 - p0 + b) c(u) - b u`` with the cycloid
  ``c(u) = u - sin(2 pi u) / (2 pi)`` and ``b = s t_T / t_S`` the body's motion during the
  swing, so the foot lifts and lands at rest over the ground (from ``-s/2`` exactly the
  gait's swing), and up ``F_C sin(pi u)`` (eq. 1).

A command is **reachable** when every stroke is no longer than the straight gait's stroke
``lambda = beta L_S`` (:func:`check_reachable`): the feet then stay within ``lambda / 2``
of neutral at the ends of every stance, where ``tests/test_hexapod_steering.py`` checks
the IK reaches them inside the joint ranges.  With Table 11's ``beta = 1/2`` an iteration
lasts a stance, so a command is also the body's motion per iteration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.hexapod.gait import TripodGait
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, HexapodGeometry
from gaitcore.golden.hexapod.stability import neutral_feet_xy

__all__ = ["REACH_TOLERANCE", "StepCommand", "foot_strokes", "max_foot_radius",
           "check_reachable", "steered_offsets", "straight_command"]

#: A stroke may exceed the gait's stroke by this (m): the bit-true navigation level's
#: rounding (a few of its 7.6 um LSBs), far inside the IK's margin.
REACH_TOLERANCE = 5e-5


@dataclass(frozen=True)
class StepCommand:
    """The body's motion per stance, body frame.

    Parameters
    ----------
    forward, lateral : float
        Translation along the body's +x and +y (m), each in [-0.5, 0.5].
    turn : float
        Rotation about +z (rad, counterclockwise), in [-0.5, 0.5].
    """

    forward: float = 0.0
    lateral: float = 0.0
    turn: float = 0.0

    def __post_init__(self):
        check_range("StepCommand.forward", self.forward, -0.5, 0.5, unit="m")
        check_range("StepCommand.lateral", self.lateral, -0.5, 0.5, unit="m")
        check_range("StepCommand.turn", self.turn, -0.5, 0.5, unit="rad")


def straight_command(gait: TripodGait) -> StepCommand:
    """The open-loop gait's command: forward by the stroke, no turn."""
    return StepCommand(forward=gait.stroke)


def max_foot_radius(geom: HexapodGeometry = DEFAULT_HEXAPOD) -> float:
    """Largest distance of a neutral foot from the body centre (m): the lever of a turn."""
    return float(np.max(np.hypot(*neutral_feet_xy(geom).T)))


def foot_strokes(cmd: StepCommand, geom: HexapodGeometry = DEFAULT_HEXAPOD) -> np.ndarray:
    """Each leg's stroke vector (6, 2) (m, body frame) for ``cmd``."""
    if not isinstance(cmd, StepCommand):
        raise ValueError(f"cmd must be a StepCommand, got {cmd!r}")
    r = neutral_feet_xy(geom)
    return np.stack([cmd.forward - cmd.turn * r[:, 1], cmd.lateral + cmd.turn * r[:, 0]],
                    axis=1)


def check_reachable(strokes, gait: TripodGait) -> np.ndarray:
    """``strokes`` as a (6, 2) array if no stroke is longer than the gait's stroke
    ``lambda`` plus :data:`REACH_TOLERANCE` (m), else a ValueError naming the longest."""
    s = np.asarray(strokes, dtype=np.float64)
    if s.shape != (6, 2) or not np.all(np.isfinite(s)):
        raise ValueError(f"strokes must be a finite (6, 2) array (m), got shape {s.shape}")
    longest = float(np.max(np.hypot(s[:, 0], s[:, 1])))
    if longest > gait.stroke + REACH_TOLERANCE:
        raise ValueError(f"strokes must be at most the gait's stroke {gait.stroke:g} m long, "
                         f"the longest is {longest:.4g} m")
    return s


def steered_offsets(gait: TripodGait, protract, p0, strokes, u: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal and vertical foot offsets from neutral at iteration fraction ``u``.

    Parameters
    ----------
    gait : TripodGait
    protract : array_like of bool, shape (6,)
        True where the leg swings this iteration.
    p0 : array_like, shape (6, 2)
        Horizontal offsets at the iteration's start (m, body frame).
    strokes : array_like, shape (6, 2)
        This iteration's stroke vectors (:func:`foot_strokes`), reachable.
    u : float
        Fraction of the iteration, in [0, 1].

    Returns
    -------
    p : ndarray (6, 2), dz : ndarray (6,)
    """
    if not isinstance(gait, TripodGait):
        raise ValueError(f"gait must be a TripodGait, got {gait!r}")
    u = check_range("u", u, 0.0, 1.0)
    s = check_reachable(strokes, gait)
    p0 = np.asarray(p0, dtype=np.float64)
    if p0.shape != (6, 2) or not np.all(np.isfinite(p0)):
        raise ValueError(f"p0 must be a finite (6, 2) array (m), got shape {p0.shape}")
    pro = np.asarray(protract, dtype=bool).reshape(6, 1)
    b = s * (gait.transfer_time / gait.support_time)
    cyc = u - math.sin(2 * math.pi * u) / (2 * math.pi)
    swing = p0 + (s / 2 - p0 + b) * cyc - b * u
    stance = p0 + (-s / 2 - p0) * u
    p = np.where(pro, swing, stance)
    dz = np.where(pro[:, 0], gait.clearance * math.sin(math.pi * u), 0.0)
    return p, dz
