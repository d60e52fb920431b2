"""Paper 002's balance rule, bit-true: eq. 4's gradient and eq. 5's update on integer codes.

The float reference is :mod:`gaitcore.golden.balance`; this module is the specification of
the balance core (``hdl/balance/``), which must equal it bit for bit.  The map is
:class:`~gaitcore.golden.lwpr_bittrue.LwprBitTrue` (the LWPR core's specification).

Words
-----
* A **state** (recorded once a control tick): ``n_in`` words of :data:`~gaitcore.golden.
  lwpr_bittrue.X` (lwpr_x), the controller's (theta, dtheta, S_x) already divided by
  ``norm_in`` (the LWPR core's convention; :meth:`BalanceBitTrue.encode` does it in float).
* A **step end**: the trunk pitch ``theta_E`` (:data:`~gaitcore.golden.pitch_bittrue.PITCH`,
  the pitch estimator's word), the step-size error ``S~ = S_E - S_cmd`` (:data:`STEP_ERR`)
  and ``fallen``.
* A **query**: a state's words; the answer is ``A = B(x)`` in lwpr_y.

Eq. 4 (every product exact, rounded half up once, saturated)::

    u = sat(round(p_S S~))                       TANH_ARG  sQ4.17 (|u| < 8)
    t = tanh_bittrue(u)                           TANH      sQ2.16
    G = sat(theta_E - round(p_theta t))           GRAD      sQ4.20 rad
    eG = sat(round(eta G))                        ETA_G     sQ8.16 (lwpr_y's LSB)

``tanh`` is odd; on ``|u|`` (saturated to ``2**20 - 1``, the code of 8 - 2**-17) it is a
table of :data:`TANH_SEGMENTS` + 1 entries ``round(tanh(i h) 2**16)``, ``h = 8 /
TANH_SEGMENTS``, with linear interpolation ``e0 + round((e1 - e0) f / 2**10)``: within
1.5 LSB of numpy's tanh on every code (tests/test_balance_bittrue.py; the bound is the
entries' 0.5, the interpolation's rounding 0.5 and its curvature ``h**2 / 8 max|tanh''|
= 0.38`` LSB), never falling, exactly odd.  (The CORDIC of golden/cordic.py has no
hyperbolic mode.)  Past 8, ``tanh(8) = 1 - 2.3e-7``: the table's last entry is 1.0.

Eq. 5: at a step's end every stored state ``x_i`` gets the target ``y_i = sat(B(x_i) + eG)``
(lwpr_y, the exact sum saturated), all read from the map before the step's first update
(as the float model does); then ``update(x_i, y_i)`` in the order recorded.  A step that
ends fallen learns nothing (its states are dropped).

The state store
---------------
Holds :data:`STORE_CAPACITY` (64) states a step: the gait's step period is 0.44 s
(golden/gait_default.toml), 37 states at paper 002's 83.3 Hz and 44 at our 100 Hz tick;
64, the next power of two, leaves 45 % for slower steps.  A state past the capacity is
dropped (not stored, counted in :attr:`BalanceBitTrue.dropped`); the step then learns the
first ``capacity`` states.  The core has two banks, one recording while the other is
learnt; a step end waits until the previous step's learning is done (the core's step-end
stream stalls), so the model finishes the previous learning first (:meth:`end_step`).

While a step is learnt, a query is answered from the map as it stands, after the updates
done so far: the core serves a query before the next state's update
(:meth:`BalanceBitTrue.learn` applies updates one by one, so a test can put a query
where the core answered it; the core reports how many updates were still pending).
"""

from __future__ import annotations

import math
import operator
from collections import deque
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.checks import check_range
from gaitcore.golden.fixedpoint import Fixed, register, round_shift
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import Y, LwprBitTrue
from gaitcore.golden.pitch_bittrue import PITCH

__all__ = ["STEP_ERR", "TANH_ARG", "TANH", "P_S", "P_THETA", "ETA", "GRAD", "ETA_G",
           "TANH_SEGMENTS", "TANH_FRAC_BITS", "STORE_CAPACITY", "MAX_CAPACITY", "tanh_table",
           "tanh_bittrue", "BalanceCodes", "gradient_bittrue", "BalanceBitTrue"]

STEP_ERR = register(Fixed(True, 1, 20, name="balance_step_err", unit="m",
                          meaning="balance step-size error S_E - S_cmd at a step's end"))
TANH_ARG = register(Fixed(True, 4, 17, name="balance_tanh_arg", unit="1",
                          meaning="balance eq. 4's tanh argument p_S S~ (saturating at 8)"))
TANH = register(Fixed(True, 2, 16, name="balance_tanh", unit="1",
                      meaning="balance eq. 4's tanh(p_S S~)"))
P_S = register(Fixed(False, 8, 16, name="balance_p_s", unit="1/m",
                     meaning="balance eq. 4's gain p_S inside the tanh"))
P_THETA = register(Fixed(False, 2, 22, name="balance_p_theta", unit="rad",
                         meaning="balance eq. 4's weight p_theta of the step-size term"))
ETA = register(Fixed(False, 4, 20, name="balance_eta", unit="1",
                     meaning="balance eq. 5's learning rate eta"))
GRAD = register(Fixed(True, 4, 20, name="balance_grad", unit="rad",
                      meaning="balance eq. 4's gradient G = theta_E - p_theta tanh(p_S S~)"))
ETA_G = register(Fixed(True, 8, 16, name="balance_eta_g", unit="1",
                       meaning="balance eq. 5's step eta G, at lwpr_y's LSB"))

TANH_SEGMENTS = 1024
#: Bits of |u| below the table index.
TANH_FRAC_BITS = TANH_ARG.width - 1 - (TANH_SEGMENTS.bit_length() - 1)
#: States stored per step (module docstring: the step period at the control tick).
STORE_CAPACITY = 64
MAX_CAPACITY = 1024

_U_MAG_MAX = (1 << (TANH_ARG.width - 1)) - 1
_U_SHIFT = STEP_ERR.frac_bits + P_S.frac_bits - TANH_ARG.frac_bits
_PT_SHIFT = P_THETA.frac_bits + TANH.frac_bits - GRAD.frac_bits
_ETA_SHIFT = ETA.frac_bits + GRAD.frac_bits - ETA_G.frac_bits
_THETA_UP = GRAD.frac_bits - PITCH.frac_bits
if _THETA_UP < 0 or ETA_G.frac_bits != Y.frac_bits:
    raise ImportError("balance formats: balance_grad must hold pitch exactly and "
                      "balance_eta_g must have lwpr_y's fraction bits")


def tanh_table() -> np.ndarray:
    """``round(tanh(i h) 2**16)``, i = 0 .. TANH_SEGMENTS, as :data:`TANH` codes."""
    h = 2.0 ** (TANH_ARG.int_bits - 1) / TANH_SEGMENTS
    return np.array([math.floor(math.tanh(i * h) * 2 ** TANH.frac_bits + 0.5)
                     for i in range(TANH_SEGMENTS + 1)], dtype=np.int64)


_TABLE = tanh_table()


def tanh_bittrue(u):
    """``tanh`` of :data:`TANH_ARG` codes (int or array, checked) as :data:`TANH` codes."""
    u = np.asarray(u, dtype=np.int64)
    TANH_ARG.check_code(u, "u")
    mag = np.minimum(np.abs(u), _U_MAG_MAX)
    i = mag >> TANH_FRAC_BITS
    f = mag & ((1 << TANH_FRAC_BITS) - 1)
    e0, e1 = _TABLE[i], _TABLE[i + 1]
    t = e0 + round_shift((e1 - e0) * f, TANH_FRAC_BITS)
    t = np.where(u < 0, -t, t)
    return t if np.ndim(t) else int(t)


@dataclass(frozen=True)
class BalanceCodes:
    """Eq. 4 and 5's constants as codes (:data:`P_S`, :data:`P_THETA`, :data:`ETA`)."""
    p_s: int
    p_theta: int
    eta: int

    @classmethod
    def of(cls, params: BalanceParams) -> BalanceCodes:
        if not isinstance(params, BalanceParams):
            raise TypeError(f"params must be a BalanceParams, got {params!r}")
        for name, fmt in (("p_s", P_S), ("p_theta", P_THETA), ("eta", ETA)):
            check_range(f"params.{name}", getattr(params, name), 0.0, fmt.max_value)
        return cls(p_s=P_S.to_int(params.p_s), p_theta=P_THETA.to_int(params.p_theta),
                   eta=ETA.to_int(params.eta))


def gradient_bittrue(theta_e: int, s_err: int, codes: BalanceCodes) -> tuple[int, int]:
    """Eq. 4 on codes: ``(G, eta G)`` as :data:`GRAD` and :data:`ETA_G` codes from
    ``theta_E`` (:data:`PITCH`) and ``S~`` (:data:`STEP_ERR`)."""
    theta_e, s_err = operator.index(theta_e), operator.index(s_err)
    PITCH.check_code(theta_e, "theta_e")
    STEP_ERR.check_code(s_err, "s_err")
    u = TANH_ARG.saturate(round_shift(codes.p_s * s_err, _U_SHIFT))
    t = tanh_bittrue(u)
    g = GRAD.saturate((theta_e << _THETA_UP) - round_shift(codes.p_theta * t, _PT_SHIFT))
    return g, ETA_G.saturate(round_shift(codes.eta * g, _ETA_SHIFT))


class BalanceBitTrue:
    """``B_p`` on codes with paper 002's step-end learning (module docstring).

    Parameters
    ----------
    lwpr : LwprConfig
        The map's settings (as :class:`LwprBitTrue` accepts them).
    params : BalanceParams, optional
        Eq. 4 and 5's constants (default: the paper's); each within its format.
    capacity : int, optional
        States stored per step, 1..:data:`MAX_CAPACITY` (default :data:`STORE_CAPACITY`).

    Attributes
    ----------
    map : LwprBitTrue
    dropped : int
        States not stored because the step already held ``capacity``.
    """

    def __init__(self, lwpr: LwprConfig, params: BalanceParams | None = None,
                 capacity: int = STORE_CAPACITY):
        capacity = operator.index(capacity)
        if not 1 <= capacity <= MAX_CAPACITY:
            raise ValueError(f"capacity must be in [1, {MAX_CAPACITY}], got {capacity}")
        self.params = BalanceParams() if params is None else params
        self.codes = BalanceCodes.of(self.params)
        self.map = LwprBitTrue(lwpr)
        self.capacity = capacity
        self.dropped = 0
        self._states: list[list[int]] = []
        self._pending: deque = deque()

    def encode(self, x) -> list[int]:
        """A float state (the float model's units) as lwpr_x codes."""
        return self.map.encode(x)

    def record(self, x) -> bool:
        """Store a state of the current step; False (and counted) past the capacity."""
        x = self.map._check_x(x)
        if len(self._states) >= self.capacity:
            self.dropped += 1
            return False
        self._states.append(x)
        return True

    @property
    def pending(self) -> int:
        """Updates of the last step not yet applied."""
        return len(self._pending)

    def learn(self, n: int | None = None) -> int:
        """Apply the next ``n`` pending updates (all by default); returns those left."""
        n = len(self._pending) if n is None else min(operator.index(n), len(self._pending))
        for _ in range(n):
            x, y = self._pending.popleft()
            self.map.update(x, y)
        return len(self._pending)

    def end_step(self, theta_e: int, s_err: int, fallen: bool) -> tuple[int, int, list[int]]:
        """Close the step: finish the previous step's learning, then ``(G, eta G,
        targets)``; the step's updates are queued (:meth:`learn`).  Fallen: no targets."""
        self.learn()
        g, eg = gradient_bittrue(theta_e, s_err, self.codes)
        states, self._states = self._states, []
        if fallen:
            return g, eg, []
        targets = [Y.saturate(self.map.predict(x) + eg) for x in states]
        self._pending.extend(zip(states, targets))
        return g, eg, targets

    def activation(self, x) -> int:
        """``A = B(x)`` (lwpr_y) from the map as it stands."""
        return self.map.predict(x)
