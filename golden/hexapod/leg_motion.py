"""One leg's foot path for a learned decision, float model (paper 003, eq. 1, Table 11).

The distributed learner (:mod:`.learning`) decides, once an iteration, for each leg:
protraction or retraction.  An iteration lasts the transfer time ``t_T = (1 - beta) T`` of
:class:`~gaitcore.golden.hexapod.gait.TripodGait`; with ``u = t / t_T`` in ``[0, 1]`` and
``dx0`` the foot's forward offset from neutral (walking frame) at the iteration's start:

* **protraction** (swing): up ``dz = F_C sin(pi u)`` (eq. 1) and forward to the front of
  the stroke, ``+lambda/2``, on the tripod gait's horizontal cycloid generalised to any
  start: ``dx = dx0 + (lambda/2 - dx0 + V_R t_T) (u - sin(2 pi u) / (2 pi)) - V_R t_T u``
  (at ``dx0 = -lambda/2`` exactly :mod:`.gait`'s swing; the foot lifts and lands at rest
  over the ground when the body walks at ``V_R``);
* **retraction** (stance): on the ground, back at ``V_R`` relative to the body,
  ``dx = max(dx0 - V_R t_T u, -lambda/2)``: after a full stance from the front the foot is
  at the rear end of its stroke and stays there (a longer retraction holds it).

``lambda = beta L_S`` is the stroke.  With Table 11's ``beta = 1/2`` a stance from the
front reaches the rear in one iteration, and a leg that protracts and retracts in turn
follows :mod:`.gait`'s periodic path (``tests/test_hexapod_learning.py`` checks it).
"""

from __future__ import annotations

import numpy as np

from gaitcore.golden.hexapod.gait import TripodGait

__all__ = ["foot_offset"]


def foot_offset(gait: TripodGait, protract, dx0, u) -> tuple[np.ndarray, np.ndarray]:
    """Forward and up offsets ``(dx, dz)`` (m) of feet at iteration fraction ``u``.

    Parameters
    ----------
    gait : TripodGait
    protract : array_like of bool
        True where the leg protracts this iteration.
    dx0 : array_like
        Forward offset at the iteration's start (m), within ``[-lambda/2, lambda/2]``.
    u : float
        Fraction of the iteration, in [0, 1].
    """
    if not isinstance(gait, TripodGait):
        raise ValueError(f"gait must be a TripodGait, got {gait!r}")
    u = float(u)
    if not 0.0 <= u <= 1.0:
        raise ValueError(f"u must be in [0, 1], got {u!r}")
    half = gait.stroke / 2
    x0 = np.asarray(dx0, dtype=np.float64)
    if np.any(np.abs(x0) > half + 1e-12):
        raise ValueError(f"dx0 must lie in [-{half:g}, {half:g}] m (half the stroke), "
                         f"got {dx0!r}")
    pro = np.asarray(protract, dtype=bool)
    back = gait.speed * gait.transfer_time
    cyc = u - np.sin(2 * np.pi * u) / (2 * np.pi)
    dx_swing = x0 + (half - x0 + back) * cyc - back * u
    dx_stance = np.maximum(x0 - back * u, -half)
    dx = np.where(pro, dx_swing, dx_stance)
    dz = np.where(pro, gait.clearance * np.sin(np.pi * u), 0.0)
    return dx, dz
