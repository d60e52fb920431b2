"""The lateral reflex (:mod:`gaitcore.golden.lateral`) on the knee-error robots: the make's
nominal roll, and the straight walk with the reflex on (docs/push-recovery.md, "The lateral
reflex"; issue 15's third goal).

* :func:`nominal_roll`: the default robot's estimated roll at each tick of a gait cycle,
  averaged over cycles of its open-loop walk: the reference the reflex compares with.  A
  property of the make and the gait (the default robot stands in for the make's design), so
  a real controller would hold it in a small ROM, one word a tick of the cycle.
* :func:`lateral_walk`: the untrained straight walk (phi = 0) from the field's start cell,
  as :func:`gaitcore.sim.humanoid.drift.straight_walk` walks it, with one of the lateral
  laws of :data:`LAWS` on: ``"sway"`` (the reflex: the waist's sway shifted once a step),
  or two laws measured and rejected, ``"place"`` (the swing foot's lateral placement from
  the same deviation) and ``"legs"`` (a constant leg-length change of one side, in metres:
  the calibration a mean-roll learner would converge to).  With the gain 0 it is the walk
  of :func:`gaitcore.sim.humanoid.walker.walk`, tick for tick.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from gaitcore.golden.checks import check_int, check_range
from gaitcore.golden.controller import float_leg_goals
from gaitcore.golden.gait import FloatGait, GaitParams
from gaitcore.golden.lateral import (MAX_LATERAL_LIMIT, LateralConfig, LateralReflex,
                                     RollFloat, half_cosine)
from gaitcore.golden.pitch import PitchConfig
from gaitcore.sim.humanoid.instances import default_instance
from gaitcore.sim.humanoid.robot import RobotView
from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, robot_alone
from gaitcore.sim.imu import Imu
from gaitcore.sim.platform.field import DEFAULT_FIELD

__all__ = ["nominal_roll", "LateralWalk", "lateral_walk", "LAWS"]

#: The lateral laws :func:`lateral_walk` knows (module docstring).
LAWS = ("sway", "place", "legs")


@functools.lru_cache(maxsize=8)
def nominal_roll(gait: GaitParams = WALK_GAIT, *, cycles: int = 12, skip: int = 2,
                 seed: int = 0) -> tuple[float, ...]:
    """The default robot's IMU roll (rad, :class:`~gaitcore.golden.lateral.RollFloat`) at
    each of the ``2 ticks_gait`` ticks of a gait cycle, averaged over cycles ``skip`` to
    ``cycles`` of its open-loop walk with phi = 0 (IMU seed ``seed``; no set-down error)."""
    cycles = check_int("cycles", cycles, 2, 200)
    skip = check_int("skip", skip, 0, cycles - 1)
    inst = default_instance()
    model, data = robot_alone(inst, gait)
    w = Walker(model, data, inst, gait, seed=None)
    w.reset()
    view = RobotView(model)
    imu, est = Imu(seed=seed), RollFloat(PitchConfig(tick_hz=gait.tick_rate))
    g = FloatGait(gait)
    n_cycle = 2 * gait.ticks_gait
    acc, cnt = np.zeros(n_cycle), np.zeros(n_cycle)
    cycle, i = 0, None
    while not g.done:
        roll, _ = est.step(*imu.read_roll(view.sensor(data, "imu_gyro"),
                                          view.sensor(data, "imu_acc")))
        s = g.tick()
        if s.stride_boundary and s.mode == "gait":
            cycle += 1
            i = 0
            if cycle == cycles:
                g.request_stop()
        if s.mode == "gait" and i is not None and cycle > skip:
            acc[i] += roll
            cnt[i] += 1
        w.step_goals(float_leg_goals([s])[0][0])
        if w.fallen():
            raise RuntimeError("the default robot fell walking its nominal cycles")
        if i is not None:
            i += 1
    if cnt.min() == 0:
        raise RuntimeError("nominal_roll: a tick of the cycle was never seen")
    return tuple(float(v) for v in acc / cnt)


@dataclass(frozen=True)
class LateralWalk:
    """One straight walk with a lateral law: fell, walking time (s), progress along x, the
    torso's last y and heading (m, m, degrees; the field's start is at y = 0.75 m facing
    +x), the target line reached, and the law's offsets (m: the latched targets of the
    sway or the placements; for ``legs``, the constant)."""
    law: str
    gain: float
    seed: int
    fell: bool
    t: float
    x_distance: float
    y_end: float
    yaw_end_deg: float
    reached_line: bool
    offsets: tuple[float, ...]

    def row(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["offsets"] = {"n": len(self.offsets),
                        "min": float(min(self.offsets, default=0.0)),
                        "max": float(max(self.offsets, default=0.0))}
        return d


def lateral_walk(instance, gain: float, seed: int | None, *, law: str = "sway",
                 gait: GaitParams = WALK_GAIT, max_strides: int = 40,
                 limit: float = 0.02, side: str = "R") -> LateralWalk:
    """The straight walk of ``instance`` from the field's start cell (phi = 0, until the
    target line, a fall or ``max_strides`` gait cycles) with lateral law ``law`` at
    ``gain``: m of waist offset (``sway``) or of the swing foot's placement (``place``) per
    rad of roll deviation, or for ``legs`` the leg-length change of ``side`` in m (+:
    longer).  ``seed``: the set-down error, the goal dither and the IMU's noise (None: none
    of them)."""
    if law not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    if law == "legs":
        gain = check_range("gain", gain, -0.02, 0.02, unit="m")
    else:
        gain = check_range("gain", gain, 0.0, 0.5, unit="m/rad")
    limit = check_range("limit", limit, 0.0, MAX_LATERAL_LIMIT, lo_open=True, unit="m")
    max_strides = check_int("max_strides", max_strides, 1, 400)
    if side not in ("L", "R"):
        raise ValueError(f"side must be 'L' or 'R', got {side!r}")
    if seed is not None:
        seed = check_int("seed", seed, 0, 2**31 - 1)
    field = DEFAULT_FIELD
    model, data = robot_alone(instance, gait)
    w = Walker(model, data, instance, gait, seed=seed)
    w.reset(field.start[0], field.start[1], field.start_yaw)
    view = RobotView(model)
    rng = None if seed is None else np.random.default_rng([seed, 2])
    imu = Imu(seed=seed)
    g = FloatGait(gait)
    law_on = gain != 0.0
    reflex = (LateralReflex(LateralConfig(gain, nominal_roll(gait), limit), gait)
              if law == "sway" and law_on else None)
    placer = _Placement(gain, limit, nominal_roll(gait), gait) \
        if law == "place" and law_on else None
    offsets: list[float] = []
    seen, fell = 0, False
    x0 = float(view.torso_pos(data)[0])
    while not g.done:
        if reflex is not None or placer is not None:
            reading = imu.read_roll(view.sensor(data, "imu_gyro"), view.sensor(data, "imu_acc"))
            (reflex or placer).sense(*reading)
        s = g.tick()
        if s.stride_boundary and s.mode == "gait":
            seen += 1
            if seen == max_strides or view.torso_pos(data)[0] >= field.target_line_x:
                g.request_stop()
        if reflex is not None:
            s = reflex.apply(s)
        elif placer is not None:
            s = placer.apply(s)
        elif law == "legs" and law_on:
            foot = s.right if side == "R" else s.left
            foot = (foot[0], foot[1], foot[2] - gain, foot[3])
            s = s._replace(right=foot) if side == "R" else s._replace(left=foot)
        w.step_goals(float_leg_goals([s])[0][0], rng)
        if w.fallen():
            fell = True
            break
    if reflex is not None:
        offsets = [o for _, _, o in reflex.latches]
    elif placer is not None:
        offsets = placer.latches
    elif law == "legs":
        offsets = [gain]
    pos = view.torso_pos(data)
    return LateralWalk(law, float(gain), -1 if seed is None else seed, fell,
                       w.time, float(pos[0] - x0), float(pos[1]),
                       math.degrees(w.torso_yaw()),
                       bool(pos[0] >= field.target_line_x), tuple(offsets))


class _Placement:
    """The rejected ``place`` law: at the start of a step of the gait cycle, the swing
    foot's lateral target is moved by ``gain * (roll - nominal)`` (clipped to ``limit``
    outwards and half of it inwards) over the step, with the reflex's half-cosine."""

    def __init__(self, gain, limit, nominal, gait):
        self.gain, self.limit, self.nominal, self.gait = gain, limit, nominal, gait
        self.est = RollFloat(PitchConfig(tick_hz=gait.tick_rate))
        self.roll = 0.0
        self.off = {"L": 0.0, "R": 0.0}
        self._from = dict(self.off)
        self._to = dict(self.off)
        self._phase, self._index = None, 0
        self.latches: list[float] = []

    def sense(self, gyro_x, a_y, a_z):
        self.roll, _ = self.est.step(gyro_x, a_y, a_z)

    def apply(self, s):
        sw = s.swing if s.mode == "gait" else None
        if s.phase != self._phase:
            self._phase, self._index = s.phase, 0
            if sw is not None:
                i = 0 if s.phase == 3 else self.gait.ticks_gait
                o = self.gain * (self.roll - self.nominal[i])
                lo, hi = ((-self.limit / 2, self.limit) if sw == "L"
                          else (-self.limit, self.limit / 2))
                self._from[sw] = self.off[sw]
                self._to[sw] = float(np.clip(o, lo, hi))
                self.latches.append(self._to[sw])
        else:
            self._index += 1
        if sw is not None:
            u = half_cosine(self._index, self.gait.ticks_gait)
            self.off[sw] = self._from[sw] + (self._to[sw] - self._from[sw]) * u
        left = (s.left[0], s.left[1] + self.off["L"], *s.left[2:])
        right = (s.right[0], s.right[1] + self.off["R"], *s.right[2:])
        return s._replace(left=left, right=right)
