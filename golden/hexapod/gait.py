"""The open-loop tripod gait, float model (paper 003, Sect. 2.2, Tables 2, 5 and 11, eq. 1).

A cycle of ``T`` seconds; each leg is on the ground (stance) for ``t_S = beta T`` and in the
air (transfer, swing) for ``t_T = (1 - beta) T``.  Table 5 codes a leg on the ground as 1
(Sect. 4.2): in the first half-cycle T1 legs 1, 3, 5 stand and 2, 4, 6 swing; in T2 the
other way round.  A leg's local phase ``phi`` in ``[0, 1)`` begins at touch-down: legs 1, 3,
5 have ``phi = frac(t / T)``, legs 2, 4, 6 ``phi = frac(t / T + 1/2)``.

Foot path of every leg, as an offset from its neutral foot point, in the *walking frame*
(``dx`` forward along the body's +x, ``dz`` up; no sideways component):

* stance, ``u = phi / beta``: ``dx = lambda/2 - lambda u``, ``dz = 0``; ``lambda = beta L_S``
  is the stroke, so the body moves at ``V_R = lambda / t_S = L_S / T`` (Table 2);
* swing, ``u = (phi - beta) / (1 - beta)``: ``dz = F_C sin(pi u)`` (eq. 1; the paper's
  "t_S" beside it must be ``t_T``) and, horizontally, a cycloid of length ``L_S`` over the
  ground (the foot lifts and lands with zero speed over the ground), seen from the moving
  body: ``dx = -lambda/2 + L_S (u - sin(2 pi u) / (2 pi)) - V_R t_T u``.

The foot's position and its horizontal velocity are continuous (the vertical velocity jumps
at lift-off and touch-down, as eq. 1 has it).

Walk from rest (``from_rest=True``): at ``t = 0`` every foot is at its neutral point; during
the first half-cycle ``[0, T/2)`` each foot's ``dx`` is the periodic one minus
``f(t) dx(0)`` with the raised-cosine fade ``f = (1 + cos(2 pi t / T)) / 2`` (1 at the
start, 0 with zero slope at ``T/2``), so the walk starts with every foot at neutral and joins
the periodic gait at ``T/2`` with no jump in position or horizontal speed.  With
``beta = 1/2`` the first half-cycle is a half step: legs 1, 3, 5 push from neutral to the
back of their stroke while 2, 4, 6 swing from neutral to its front.

In the leg frame of :mod:`gaitcore.golden.hexapod.geometry` the walking frame's forward is
``+y`` for the right legs and ``-y`` for the left (legs mounted square to the body), so the
target of leg ``j`` is ``neutral_foot(j) + (0, +-dx, dz)``: :func:`leg_targets`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.hexapod.geometry import (DEFAULT_HEXAPOD, LEGS, HexapodGeometry)
from gaitcore.golden.hexapod.ik import body_to_leg, leg_to_body

__all__ = ["TRIPOD_TABLE", "TripodGait", "DEFAULT_GAIT", "leg_phase", "in_stance",
           "foot_offsets", "leg_targets"]

#: Table 5, rows T1 and T2, columns legs 1-6: 1 on the ground (stance), 0 in the air.
TRIPOD_TABLE = ((1, 0, 1, 0, 1, 0), (0, 1, 0, 1, 0, 1))


def _number(name: str, v, lo: float, hi: float, lo_open: bool = False,
            hi_open: bool = False) -> float:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    if ok:
        ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb, rb = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"TripodGait.{name} must be in {lb}{lo}, {hi}{rb}, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class TripodGait:
    """Parameters of the tripod gait (Table 11 except the foot clearance).

    Parameters
    ----------
    period : float
        Cycle time T (s); Table 11: 0.5.
    duty : float
        Duty factor beta, in [0.5, 1): below 1/2 a tripod would be in the air while the
        other is not yet down.  Table 11: 0.5.
    stride : float
        Step length L_S (m): how far the body (and each foot over the ground) moves in a
        cycle.  Table 11: 0.2.
    clearance : float
        Peak foot clearance F_C (m).  Table 11's 0.2 m is out of reach of our standing
        robot (docs/hexapod.md); our default is 0.05 m.
    """

    period: float = 0.5
    duty: float = 0.5
    stride: float = 0.2
    clearance: float = 0.05

    def __post_init__(self):
        _number("period", self.period, 0.05, 10.0)
        _number("duty", self.duty, 0.5, 1.0, hi_open=True)
        _number("stride", self.stride, 0.0, 1.0)
        _number("clearance", self.clearance, 0.0, 0.5)

    @property
    def speed(self) -> float:
        """The body's speed V_R = L_S / T (m/s)."""
        return self.stride / self.period

    @property
    def stroke(self) -> float:
        """Foot travel relative to the body during stance, ``lambda = beta L_S`` (m)."""
        return self.duty * self.stride

    @property
    def support_time(self) -> float:
        """t_S = beta T (s)."""
        return self.duty * self.period

    @property
    def transfer_time(self) -> float:
        """t_T = (1 - beta) T (s)."""
        return (1.0 - self.duty) * self.period


#: Table 11's gait with our foot clearance.
DEFAULT_GAIT = TripodGait()

# Phase offset of each leg (index 0 = leg 1): legs standing in T1 begin their stance at 0.
_OFFSET = np.array([0.0 if TRIPOD_TABLE[0][j] else 0.5 for j in range(len(LEGS))])


def _times(t) -> np.ndarray:
    a = np.asarray(t, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError("t must be finite (s)")
    return a


def _check_gait(gait) -> TripodGait:
    if not isinstance(gait, TripodGait):
        raise ValueError(f"gait must be a TripodGait, got {gait!r}")
    return gait


def leg_phase(gait: TripodGait, t) -> np.ndarray:
    """Local phase in ``[0, 1)`` of each leg at time ``t``, shape ``t.shape + (6,)``."""
    gait = _check_gait(gait)
    tt = _times(t)[..., None] / gait.period + _OFFSET
    return tt - np.floor(tt)


def in_stance(gait: TripodGait, t) -> np.ndarray:
    """True where a leg is on the ground, shape ``t.shape + (6,)``."""
    return leg_phase(gait, t) < gait.duty


def _periodic(gait: TripodGait, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    b, lam, ls = gait.duty, gait.stroke, gait.stride
    stance = phi < b
    u_st = phi / b
    u_sw = np.where(stance, 0.0, (phi - b) / (1.0 - b))
    dx_sw = (-lam / 2 + ls * (u_sw - np.sin(2 * np.pi * u_sw) / (2 * np.pi))
             - gait.speed * gait.transfer_time * u_sw)
    dx = np.where(stance, lam / 2 - lam * u_st, dx_sw)
    dz = np.where(stance, 0.0, gait.clearance * np.sin(np.pi * u_sw))
    return dx, dz


def foot_offsets(gait: TripodGait, t, *, from_rest: bool = True) -> np.ndarray:
    """Every leg's foot offset from neutral at time ``t`` (s), in the walking frame.

    Parameters
    ----------
    gait : TripodGait
    t : array_like
        Time since the walk began (s); ``>= 0`` with ``from_rest``.
    from_rest : bool
        Begin with every foot at neutral (module docstring); False: the periodic gait.

    Returns
    -------
    ndarray, shape ``t.shape + (6, 3)``
        ``(dx, 0, dz)`` per leg (legs 1-6): forward and up (m).
    """
    gait = _check_gait(gait)
    tt = _times(t)
    if from_rest and np.any(tt < 0):
        raise ValueError(f"t must be >= 0 s for a walk from rest, got {float(tt.min())}")
    dx, dz = _periodic(gait, leg_phase(gait, tt))
    if from_rest:
        dx0, _ = _periodic(gait, _OFFSET.copy())
        fade = np.where(tt < gait.period / 2,
                        0.5 * (1.0 + np.cos(2.0 * np.pi * tt / gait.period)), 0.0)[..., None]
        dx = dx - fade * dx0
    return np.stack([dx, np.zeros_like(dx), dz], axis=-1)


def leg_targets(gait: TripodGait, t, geom: HexapodGeometry = DEFAULT_HEXAPOD, *,
                from_rest: bool = True) -> np.ndarray:
    """Every leg's foot target in its own leg frame, shape ``t.shape + (6, 3)`` (m).

    The neutral foot plus the walking-frame offset turned into the leg frame (the
    rotation is exact for any mount; for legs square to the body it is a sign).
    """
    off = foot_offsets(gait, t, from_rest=from_rest)
    out = np.empty_like(off)
    for j, leg in enumerate(LEGS):
        neutral_body = leg_to_body(np.array(geom.neutral_foot(leg)), leg, geom)
        out[..., j, :] = body_to_leg(neutral_body + off[..., j, :], leg, geom)
    return out
