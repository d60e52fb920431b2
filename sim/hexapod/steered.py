"""The leg level with the navigation level's steering, on MuJoCo and on a kinematic model.

Both plants run one iteration of the six legs' decisions (protraction or retraction, as
:class:`~gaitcore.sim.hexapod.legs.LegPlant`) with a set of foot strokes from the
navigation level (:mod:`gaitcore.golden.hexapod.steering`): the feet follow
:func:`~gaitcore.golden.hexapod.steering.steered_offsets` in the body frame, Table 10's
rewards and the fall rule are the leg level's, and a fall resets the robot in place.

* :class:`SteeredLegPlant`: MuJoCo (the float IK every control tick, the instance's
  servos); the pose is MuJoCo's centre of gravity and the body's heading.
* :class:`KinematicLegPlant`: the kinematic body of the paper's MATLAB simulation, for
  the experiment's sweep: the feet are where they are commanded; a fall is the centre of
  gravity (the body centre) closer than ``min_margin`` to the edge of the support polygon
  of the retracting feet at the start, middle or end of the iteration; otherwise the body
  moves by the rigid motion (least squares over the retracting feet) that keeps those feet
  still on the ground, turned into the world by eq. 11
  (:func:`~gaitcore.golden.hexapod.navigation.kinematic_pose_update`).  When the legs
  step as the tripod does, that motion is the command itself.

Both also run an iteration **tick by tick on joint angles** from outside (a controller's
18 goals, :mod:`gaitcore.cosim.experiments.hexapod_hil`): :meth:`begin_iteration` with
the six actions, :meth:`apply_angles` once a control tick (it says whether the robot fell:
the iteration stops there), :meth:`end_iteration` for Table 10's rewards, the state and
the fall's reset.  :meth:`SteeredLegPlant.step` is this loop with the float IK's angles.
The kinematic body puts the feet where the angles' forward kinematics put them and checks
its support rule on the retracting feet at the iteration's start (the first tick), its
middle tick and its last.
"""

from __future__ import annotations


import mujoco
import numpy as np

from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.geometry import DEFAULT_HEXAPOD, LEGS, HexapodGeometry
from gaitcore.golden.hexapod.ik import body_to_leg, leg_fk, leg_ik, leg_to_body
from gaitcore.golden.hexapod.learning import (ALL_GROUND, PROTRACTION, REST, RETRACTION,
                                              LegMemory, configuration, leg_rewards,
                                              next_memory)
from gaitcore.golden.hexapod.navigation import kinematic_pose_update
from gaitcore.golden.hexapod.stability import neutral_feet_xy, support_margin
from gaitcore.golden.hexapod.steering import check_reachable, steered_offsets
from gaitcore.golden.checks import check_range
from gaitcore.sim.hexapod.legs import Iteration, LegEpisodeConfig, LegPlant

__all__ = ["SteeredLegPlant", "KinematicLegPlant"]


def _check_actions(actions) -> tuple[int, ...]:
    acts = tuple(int(a) for a in actions)
    if len(acts) != len(LEGS) or any(a not in (PROTRACTION, RETRACTION) for a in acts):
        raise ValueError(f"actions must be {len(LEGS)} codes, each PROTRACTION "
                         f"({PROTRACTION}) or RETRACTION ({RETRACTION}), got {actions!r}")
    return acts


class SteeredLegPlant(LegPlant):
    """:class:`LegPlant` whose feet follow the navigation level's strokes (MuJoCo).

    Same parameters as :class:`LegPlant`.
    """

    def __init__(self, instance=None, gait: TripodGait = DEFAULT_GAIT,
                 config: LegEpisodeConfig = LegEpisodeConfig(),
                 geom: HexapodGeometry = DEFAULT_HEXAPOD):
        super().__init__(instance, gait, config, geom)
        # The body's +y in each leg frame (+x is LegPlant's _forward).
        self._left = np.array([
            body_to_leg(leg_to_body(np.array(geom.neutral_foot(leg)), leg, geom)
                        + (0.0, 1.0, 0.0), leg, geom) - np.array(geom.neutral_foot(leg))
            for leg in LEGS])

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        super().reset(x, y, yaw)
        self.p = np.zeros((len(LEGS), 2))

    def _steered_targets(self, p: np.ndarray, dz: np.ndarray) -> np.ndarray:
        up = np.array([0.0, 0.0, 1.0])
        return (self._neutral + self._forward * p[:, :1] + self._left * p[:, 1:]
                + up * dz[:, None])

    def step(self, actions, strokes=None) -> Iteration:
        """One iteration of ``actions`` (legs 1-6) with foot ``strokes`` (6, 2) (m, body
        frame; default the straight gait's)."""
        acts = _check_actions(actions)
        s = _straight(self.gait) if strokes is None else check_reachable(strokes, self.gait)
        protract = np.array(acts) == PROTRACTION
        self.begin_iteration(acts)
        p = self.p
        for k in range(1, self.ticks_per_iteration + 1):
            p, dz = steered_offsets(self.gait, protract, self.p, s, k / self.ticks_per_iteration)
            angles, _ = leg_ik(self._steered_targets(p, dz), self.geom)
            if self.apply_angles(angles.reshape(-1)):
                break
        return self.end_iteration(p)

    def begin_iteration(self, actions) -> None:
        """An iteration of ``actions`` (legs 1-6) begins; :meth:`apply_angles` runs its
        ticks."""
        self._acts = _check_actions(actions)
        self._stance = np.array(self._acts) == RETRACTION
        self._ticks, self._fell = 0, False

    def apply_angles(self, angles) -> bool:
        """One control tick on 18 joint goals (rad, leg 1 coxa, femur, tibia, ...): the
        servos driven, the physics run; whether the robot fell (the iteration stops)."""
        self.view.set_ctrl(self.data, self.servos.ctrl(np.asarray(angles, float).reshape(-1)))
        for _ in range(self.config.n_substeps):
            mujoco.mj_step(self.model, self.data)
        self._ticks += 1
        self._fell = self.fallen(self._stance)
        return self._fell

    def end_iteration(self, p=None) -> Iteration:
        """The iteration's end: Table 10's rewards, the state, a fall's reset in place;
        ``p`` (6, 2) the feet's offsets at its end (the next :meth:`step`'s start)."""
        acts, fell = self._acts, self._fell
        rewards = leg_rewards(acts, self.memories, fell=fell, limits=self.config.limits)
        pose = self.xy_yaw()
        if fell:
            self.reset(*pose)
        else:
            if p is not None:
                self.p = p
            self.memories = [next_memory(a, m) for a, m in zip(acts, self.memories)]
            self.state = configuration([a == RETRACTION for a in acts])
        return Iteration(acts, rewards, self.state, fell, self._ticks, pose)


def _straight(gait: TripodGait) -> np.ndarray:
    return np.tile([gait.stroke, 0.0], (len(LEGS), 1))


class KinematicLegPlant:
    """The kinematic hexapod (module docstring): the same protocol as
    :class:`SteeredLegPlant` (``reset``, ``step``, ``xy_yaw``, ``state``).

    Parameters
    ----------
    gait : TripodGait
    config : LegEpisodeConfig
        Only ``min_margin`` and ``limits`` are used (no physics, no ticks).
    geom : HexapodGeometry
    """

    def __init__(self, gait: TripodGait = DEFAULT_GAIT,
                 config: LegEpisodeConfig = LegEpisodeConfig(),
                 geom: HexapodGeometry = DEFAULT_HEXAPOD):
        if not isinstance(gait, TripodGait):
            raise ValueError(f"gait must be a TripodGait, got {gait!r}")
        if not isinstance(config, LegEpisodeConfig):
            raise ValueError(f"config must be a LegEpisodeConfig, got {config!r}")
        self.gait, self.config, self.geom = gait, config, geom
        self._neutral = neutral_feet_xy(geom)
        self.reset()

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        """Stand at ``(x, y)`` facing ``yaw``, feet at neutral, legs at rest."""
        for name, v in (("x", x), ("y", y), ("yaw", yaw)):
            check_range(name, v, -1e3, 1e3)
        self.pose = (float(x), float(y), float(yaw))
        self.p = np.zeros((len(LEGS), 2))
        self.memories: list[LegMemory] = [REST] * len(LEGS)
        self.state = ALL_GROUND

    def xy_yaw(self) -> tuple[float, float, float]:
        return self.pose

    def _body_motion(self, stance: np.ndarray, p0: np.ndarray, p1: np.ndarray):
        r = self._neutral[stance] + (p0[stance] + p1[stance]) / 2
        d = (p1 - p0)[stance]
        # A foot fixed on the ground moves in the body frame by -(t + psi z x r).
        a = np.zeros((2 * len(r), 3))
        a[0::2, 0], a[0::2, 2] = -1.0, r[:, 1]
        a[1::2, 1], a[1::2, 2] = -1.0, -r[:, 0]
        sol, *_ = np.linalg.lstsq(a, d.reshape(-1), rcond=None)
        return sol

    def step(self, actions, strokes=None) -> Iteration:
        """One iteration of ``actions`` with foot ``strokes`` (6, 2) (m, body frame)."""
        acts = _check_actions(actions)
        s = _straight(self.gait) if strokes is None else check_reachable(strokes, self.gait)
        protract = np.array(acts) == PROTRACTION
        stance = ~protract
        fell = False
        p1 = self.p
        for u in (0.0, 0.5, 1.0):
            p, _ = steered_offsets(self.gait, protract, self.p, s, u)
            if support_margin(self._neutral[stance] + p[stance], np.zeros(2)) \
                    < self.config.min_margin:
                fell = True
                break
            p1 = p
        ticks = round(self.gait.transfer_time / self.config.ctrl_dt)
        return self._finish(acts, fell, p1, ticks)

    def _finish(self, acts, fell: bool, p1: np.ndarray, ticks: int) -> Iteration:
        rewards = leg_rewards(acts, self.memories, fell=fell, limits=self.config.limits)
        if fell:
            self.reset(*self.pose)
        else:
            tx, ty, psi = self._body_motion(np.array(acts) == RETRACTION, self.p, p1)
            self.pose = kinematic_pose_update(*self.pose, tx, ty, psi)
            self.p = p1
            self.memories = [next_memory(a, m) for a, m in zip(acts, self.memories)]
            self.state = configuration([a == RETRACTION for a in acts])
        return Iteration(acts, rewards, self.state, fell, ticks, self.pose)

    @property
    def ticks_per_iteration(self) -> int:
        return round(self.gait.transfer_time / self.config.ctrl_dt)

    def begin_iteration(self, actions) -> None:
        """An iteration of ``actions`` begins (module docstring: tick by tick)."""
        self._acts = _check_actions(actions)
        self._stance = np.array(self._acts) == RETRACTION
        self._ticks, self._fell, self._p1 = 0, False, self.p

    def feet_offsets(self, angles) -> np.ndarray:
        """The feet's offsets (6, 2) from neutral (m, body frame) where 18 joint angles
        (rad) put them."""
        q = np.asarray(angles, float).reshape(len(LEGS), 3)
        feet = np.array([leg_to_body(leg_fk(q[j], self.geom), leg, self.geom)[:2]
                         for j, leg in enumerate(LEGS)])
        return feet - self._neutral

    def _margin_ok(self, p: np.ndarray) -> bool:
        st = self._stance
        return support_margin(self._neutral[st] + p[st], np.zeros(2)) >= self.config.min_margin

    def apply_angles(self, angles) -> bool:
        """One control tick: the feet where ``angles`` put them; the support rule at the
        iteration's first tick (on the feet it starts from), middle and last tick."""
        self._ticks += 1
        k, n = self._ticks, self.ticks_per_iteration
        p = self.feet_offsets(angles)
        if (k == 1 and not self._margin_ok(self.p)) or (k in (n // 2, n)
                                                        and not self._margin_ok(p)):
            self._fell = True
        else:
            self._p1 = p
        return self._fell

    def end_iteration(self) -> Iteration:
        """The iteration's end: rewards, state, body motion or a fall's reset."""
        return self._finish(self._acts, self._fell, self._p1, self._ticks)
