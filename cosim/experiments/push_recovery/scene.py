"""The push of paper 002 on the walking humanoid: the pendulum's sphere reaches the bottom
of its swing where the robot's back is at the moment of the hit.

The pendulum hangs from the world, so where the back will be is found first: the same walk
is run without it (the pendulum, held at its release angle until then, touches nothing
before the hit, so the walk up to the hit is that walk), the back's point at ``hit_at`` is
read, and the pendulum is aimed there.  :func:`walk_and_push` then walks with the push and
reports whether, and when, the robot fell, and the centre of mass's forward velocity
before and after the hit.  The open-loop gait is paper 000's; the balance learner that
changes each step's stride comes next (docs/balance.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from gaitcore.golden.checks import check_range
from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import add_floor, build_robot_mjcf
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker
from gaitcore.sim.push import PAPER_PENDULUM, Pendulum, PendulumPush, add_pendulum

__all__ = ["PushResult", "back_point", "walk_and_push"]


@dataclass(frozen=True)
class PushResult:
    """One pushed walk (times in s from the walk's start, velocities m/s)."""

    hit_at: float
    target: tuple[float, float, float]   # where the sphere was aimed (world, m)
    fell: bool
    fall_time: float | None
    vx_before: float                      # CoM forward velocity just before the hit
    vx_peak: float                        # its peak within 0.2 s after the hit
    pendulum: Pendulum


def _scene(instance) -> str:
    return add_floor(build_robot_mjcf(instance, stand_height=WALK_GAIT.height))


def back_point(data, model) -> np.ndarray:
    """The middle of the chest's back face (world, m): where the sphere hits."""
    chest = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "chest")
    if chest < 0:
        raise ValueError("the model has no geom 'chest'")
    # The chest box's back face, along the torso's own -x.
    rot = data.geom_xmat[chest].reshape(3, 3)
    return data.geom_xpos[chest] - rot[:, 0] * model.geom_size[chest][0]


def _walk_until(walker: Walker, t_end: float, on_step=None) -> bool:
    """Walk (paper 000's gait, straight) until ``t_end`` s of walking; True if it fell."""
    while walker.time < t_end - 1e-9:
        if on_step is not None:
            on_step()
        walker.tick()
        if walker.fallen():
            return True
    return False


def walk_and_push(hit_at: float = 3.0, horizon: float = 3.0, *, push: bool = True,
                  instance=None, pendulum: Pendulum | None = None) -> PushResult:
    """Walk straight, pushed from behind at ``hit_at`` s (``push=False``: the same walk
    unpushed, aimed as the pushed one would be), for ``horizon`` s more.

    ``pendulum`` defaults to paper 002's, its mass scaled by the robot's mass (the same
    velocity change, :meth:`Pendulum.scaled_to`).
    """
    hit_at = check_range("hit_at", hit_at, 1.0, 20.0, unit="s")
    horizon = check_range("horizon", horizon, 0.1, 20.0, unit="s")
    instance = instance or default_instance()
    xml = _scene(instance)
    m0 = mujoco.MjModel.from_xml_string(xml)
    d0 = mujoco.MjData(m0)
    if pendulum is None:
        pendulum = PAPER_PENDULUM.scaled_to(float(np.sum(m0.body_mass)))
    w0 = Walker(m0, d0, instance, WALK_GAIT)
    if _walk_until(w0, hit_at):
        raise RuntimeError(f"the robot fell before the push at {hit_at} s")
    mujoco.mj_forward(m0, d0)
    target = back_point(d0, m0)

    m = mujoco.MjModel.from_xml_string(add_pendulum(xml, pendulum, target))
    d = mujoco.MjData(m)
    w = Walker(m, d, instance, WALK_GAIT)
    # The walk's clock starts at the walker's reset (after it settles); the pendulum's
    # release is in simulated time.  Unpushed, it is held for good.
    kick = PendulumPush.hitting_at(m, pendulum, d.time + hit_at if push else np.inf)
    vx = []

    def before_tick():
        kick.hold(d)
        mujoco.mj_subtreeVel(m, d)
        vx.append((w.time, float(d.subtree_linvel[w.view.torso_id][0])))

    fell = _walk_until(w, hit_at + horizon, before_tick)
    fall_time = w.time if fell else None
    v = np.array(vx)
    before = v[v[:, 0] < hit_at - 0.02, 1]
    after = v[(v[:, 0] >= hit_at - 0.02) & (v[:, 0] < hit_at + 0.2), 1]
    return PushResult(hit_at, tuple(float(c) for c in target), fell, fall_time,
                      float(before[-5:].mean()) if len(before) else 0.0,
                      float(after.max()) if len(after) else 0.0, pendulum)
