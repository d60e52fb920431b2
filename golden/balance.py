"""Paper 002's balance learner, float model: the gradient of eq. 4 and the update of eq. 5.

The balance function ``B_p`` maps the trunk's sagittal state to the sagittal leg-swing
activation (the step size the oscillator takes at the next step), and starts at zero
output.  At the end of each step the learner forms the gradient (eq. 4)::

    G = theta_E - p_theta * tanh(p_S * (S_E - S_cmd))

from the trunk pitch at the step's end ``theta_E`` and the step-size error (the printed
``S~_x = S_Ex - S~_x`` is a misprint for ``S_Ex - S_x commanded``, ../shared/SPEC.md), and
trains every state ``x_i`` seen during the step towards ``B_p(x_i) + eta * G`` (eq. 5).
Learning pauses while the robot is fallen: a step that ends fallen trains nothing.

Our reading (docs/balance.md): the targets are taken from the map as it is at the step's
end, all of them before the first update, so that the order of a step's states changes
only LWPR's own incremental result, not the targets; the step's states are those the
controller queried ``B_p`` at (83.3 Hz in the paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gaitcore.golden.checks import check_range
from gaitcore.golden.lwpr import Lwpr, LwprConfig

__all__ = ["BalanceParams", "gradient", "BalanceLearner"]


@dataclass(frozen=True)
class BalanceParams:
    """Eq. 4 and 5's constants (paper 002: p_theta 0.1, p_S 30, eta 2.0).

    Parameters
    ----------
    p_theta : float
        Weight of the step-size term, >= 0 (rad).
    p_s : float
        Gain inside the tanh, >= 0 (1/m).
    eta : float
        Learning rate, > 0.
    g_floor : float
        A step whose ``|G|`` is below this (rad) trains nothing, >= 0 (0: every step, the
        paper's rule).  A noise floor for walking in place (docs/push-recovery.md).
    recent : int or None
        Train only the last ``recent`` states of a step (>= 1), the ones nearest the step's
        end where the gradient is measured; None: every state of the step (the paper's).
    """
    p_theta: float = 0.1
    p_s: float = 30.0
    eta: float = 2.0
    g_floor: float = 0.0
    recent: int | None = None

    def __post_init__(self):
        for name in ("p_theta", "p_s", "eta", "g_floor"):
            check_range(name, getattr(self, name), 0.0, math.inf, lo_open=name == "eta")
        if self.recent is not None and (isinstance(self.recent, bool)
                                        or not isinstance(self.recent, int)
                                        or self.recent < 1):
            raise ValueError(f"recent must be None or an integer >= 1, got {self.recent!r}")


def gradient(theta_end: float, step_size: float, step_cmd: float,
             params: BalanceParams = BalanceParams()) -> float:
    """Eq. 4: ``theta_E - p_theta tanh(p_S (S_E - S_cmd))``."""
    return float(theta_end) - params.p_theta * math.tanh(params.p_s * (float(step_size)
                                                                       - float(step_cmd)))


class BalanceLearner:
    """``B_p`` as an LWPR map with paper 002's step-end learning.

    Parameters
    ----------
    lwpr : LwprConfig, optional
        The map's settings (default: two inputs, the library's defaults); its inputs are
        the controller's state (trunk pitch, pitch rate, and the commanded step size where
        it varies).
    params : BalanceParams, optional
        Default: the paper's constants.
    """

    def __init__(self, lwpr: LwprConfig | None = None, params: BalanceParams | None = None):
        self.map = Lwpr(LwprConfig(n_in=2) if lwpr is None else lwpr)
        self.params = BalanceParams() if params is None else params
        self.step_states: list[tuple[float, ...]] = []

    def activation(self, x) -> float:
        """``B_p(x)``; ``x`` is remembered as a state of the current step."""
        a = self.map.predict(x)
        self.step_states.append(tuple(float(v) for v in x))
        return a

    def end_step(self, theta_end: float, step_size: float, step_cmd: float,
                 fallen: bool) -> tuple[float, list[float]]:
        """Close a step: returns ``(G, targets)``; ``targets`` is empty when fallen (the
        step's states are dropped and nothing is learnt) or when ``|G|`` is below
        ``params.g_floor``; with ``params.recent`` only the step's last states are
        trained."""
        g = gradient(theta_end, step_size, step_cmd, self.params)
        states, self.step_states = self.step_states, []
        if fallen or abs(g) < self.params.g_floor:
            return g, []
        if self.params.recent is not None:
            states = states[-self.params.recent:]
        targets = [self.map.predict(x) + self.params.eta * g for x in states]
        for x, t in zip(states, targets):
            self.map.update(x, t)
        return g, targets
