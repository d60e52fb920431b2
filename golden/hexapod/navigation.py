"""Paper 003's navigation level, float model (Sect. 4.3, eq. 9-11, Table 9).

The robot starts at one of Table 9's eight poses, ``y_p`` off the straight path (the
world x-axis) and ``theta_p`` off its heading, and must reach the target with
``|E_y| <= 0.1`` m and ``|E_theta| <= 0.1`` rad (eq. 9-10, ``Y_des = theta_des = 0``).
Our reading (docs/hexapod.md, "The navigation level"):

* **the target** is the path's point ``target_distance`` ahead of the start along x (the
  paper gives the start poses' y and heading only); a pose's run ends when the centre of
  gravity reaches the target's x, and succeeds if the errors are in the band there.
* **the navigation level** sets, once an iteration (one decision of the six leg agents),
  the step command of :mod:`.steering` from E_y and E_theta: a rotation adjustment
  ``turn = clip(k_theta E_theta, +-turn_max)`` and a translation step of length
  ``lambda - |turn| r_max`` (what the stroke leaves after the turn) in the world direction
  ``phi = clip(k_y E_y, +-approach_max)`` towards the path, turned into the body frame by
  eq. 11's rotation ``T_g(theta)`` (its transpose).  The leg agents decide the stepping
  sequence (which legs swing); the body moves by the command only when they step.
* an **iteration** is the leg level's: one decision of the six agents, ``t_T`` = 0.25 s.

Eq. 11 is also the kinematic model's pose update (:func:`kinematic_pose_update`): a
body-frame step ``(dx, dy)`` moves the centre of gravity by ``T_g(theta) (dx, dy, 0)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.golden.hexapod.gait import TripodGait
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, HexapodGeometry
from gaitcore.golden.hexapod.steering import StepCommand, max_foot_radius

__all__ = ["START_POSES", "NavigationParams", "DEFAULT_NAVIGATION", "wrap_angle",
           "nav_errors", "rotation", "nav_command", "in_band", "kinematic_pose_update",
           "check_pose"]

#: Table 9: pose number -> (theta_p (rad), y_p (m)).
START_POSES = {1: (0.0, 0.0), 2: (math.pi / 4, 1.5), 3: (math.pi / 2, 0.5),
               4: (3 * math.pi / 4, 0.5), 5: (math.pi, 0.0), 6: (-3 * math.pi / 4, -0.5),
               7: (-math.pi / 2, -0.5), 8: (-math.pi / 4, -1.5)}


def check_pose(pose) -> int:
    """``pose`` if it is one of Table 9's, else a ValueError naming it."""
    if isinstance(pose, bool) or pose not in START_POSES:
        raise ValueError(f"pose must be one of Table 9's {tuple(START_POSES)}, got {pose!r}")
    return int(pose)


@dataclass(frozen=True)
class NavigationParams:
    """The navigation level's settings (ours; the paper gives only the band).

    Parameters
    ----------
    target_distance : float
        The target's x ahead of the start (m), (0, 100].
    tol_y, tol_theta : float
        The success band (m, rad), (0, 1]; the paper's 0.1 and 0.1.
    k_y : float
        Approach angle per metre of E_y (rad/m), [0, 100].
    approach_max : float
        Largest approach angle to the path (rad), [0, pi/2].
    k_theta : float
        Turn per iteration per radian of E_theta, [0, 1].
    turn_max : float
        Largest turn per iteration (rad), [0, 0.25].
    max_iterations : int
        Iterations after which a pose's run has failed, 1..100000.
    """

    target_distance: float = 5.0
    tol_y: float = 0.1
    tol_theta: float = 0.1
    k_y: float = 2.0
    approach_max: float = math.pi / 3
    k_theta: float = 0.5
    turn_max: float = 0.1
    max_iterations: int = 400

    def __post_init__(self):
        check_range("NavigationParams.target_distance", self.target_distance, 0.0, 100.0,
                    lo_open=True, unit="m")
        check_range("NavigationParams.tol_y", self.tol_y, 0.0, 1.0, lo_open=True, unit="m")
        check_range("NavigationParams.tol_theta", self.tol_theta, 0.0, 1.0, lo_open=True,
                    unit="rad")
        check_range("NavigationParams.k_y", self.k_y, 0.0, 100.0, unit="rad/m")
        check_range("NavigationParams.approach_max", self.approach_max, 0.0, math.pi / 2,
                    unit="rad")
        check_range("NavigationParams.k_theta", self.k_theta, 0.0, 1.0)
        check_range("NavigationParams.turn_max", self.turn_max, 0.0, 0.25, unit="rad")
        n = self.max_iterations
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 100_000:
            raise ValueError(f"NavigationParams.max_iterations must be an integer in "
                             f"[1, 100000], got {n!r}")


DEFAULT_NAVIGATION = NavigationParams()


def wrap_angle(a):
    """``a`` wrapped into [-pi, pi) (rad)."""
    return (np.asarray(a, dtype=np.float64) + math.pi) % (2 * math.pi) - math.pi


def nav_errors(y, theta) -> tuple[float, float]:
    """Eq. 9-10 with ``Y_des = theta_des = 0``: ``(E_y, E_theta)``, E_theta wrapped into
    [-pi, pi)."""
    check_range("y", y, -1e3, 1e3, unit="m")
    check_range("theta", theta, -1e3, 1e3, unit="rad")
    return -float(y), float(wrap_angle(-float(theta)))


def rotation(theta) -> np.ndarray:
    """Eq. 11: ``T_g``, the rotation by ``theta`` about z (3 x 3)."""
    t = check_range("theta", theta, -1e3, 1e3, unit="rad")
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def nav_command(y, theta, gait: TripodGait, params: NavigationParams = DEFAULT_NAVIGATION,
                geom: HexapodGeometry = DEFAULT_HEXAPOD) -> StepCommand:
    """The step command for the centre of gravity at lateral offset ``y`` and heading
    ``theta`` (module docstring)."""
    if not isinstance(params, NavigationParams):
        raise ValueError(f"params must be a NavigationParams, got {params!r}")
    ey, eth = nav_errors(y, theta)
    turn = float(np.clip(params.k_theta * eth, -params.turn_max, params.turn_max))
    length = gait.stroke - abs(turn) * max_foot_radius(geom)
    phi = float(np.clip(params.k_y * ey, -params.approach_max, params.approach_max))
    world = length * np.array([math.cos(phi), math.sin(phi), 0.0])
    body = rotation(theta).T @ world
    return StepCommand(forward=float(body[0]), lateral=float(body[1]), turn=turn)


def in_band(e_y: float, e_theta: float, params: NavigationParams = DEFAULT_NAVIGATION
            ) -> bool:
    """The success criterion: ``|E_y| <= tol_y`` and ``|E_theta| <= tol_theta``."""
    return bool(abs(e_y) <= params.tol_y and abs(e_theta) <= params.tol_theta)


def kinematic_pose_update(x: float, y: float, theta: float, dx: float, dy: float,
                          dtheta: float) -> tuple[float, float, float]:
    """The pose after a body-frame step ``(dx, dy)`` and a turn ``dtheta``: eq. 11 at the
    step's mid heading (the chord of a turning step), then the turn."""
    p = rotation(theta + dtheta / 2) @ np.array([dx, dy, 0.0])
    return float(x + p[0]), float(y + p[1]), float(theta + dtheta)
