"""The field walk (:mod:`.field`) with the push controller's core in the loop: a closed-loop
job of :mod:`gaitcore.cosim.loop.backends` on :class:`gaitcore.hdl.push.PushController`
(with the lateral reflex when the run's ``lateral_gain`` is set).

The core has no phi input and no turning learner, so the walk is the field controller's with
``turning`` off (phi 0): the straight walk's episodes (:func:`~gaitcore.cosim.experiments.
straight_walk.episode.run_episode`) on paper 000's field, each tick's IMU words, the feet's
lead and the fall put into the core's ``obs`` by :class:`.jobs.PushPort`, every ``cmd``
word checked against the bit-true push controller fed the same words (the port's shadow),
the robot walking on the core's goals.  At an episode's end in a fall the core is given
the fall (its falling step learnt, as the model's); at the target or in danger the core is
not ticked again, and the next episode's ``start`` strobe drops its open step (as the
model's ``reset()`` does).  The map is kept from episode to episode in the core; after the
last episode it is read back and compared word for word with the shadow's.

A job is plain data: :func:`.field.hardware_job`.  The job runs its episodes in one go inside the
simulator's process (no checkpoint: the core's map cannot be written back, so a hardware
run does not resume); the rows are its result.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from gaitcore.cosim.experiments.straight_walk.episode import run_episode
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.experiments.straight_walk.settings import (episode_seed, field_of,
                                                               robot_instance)
from gaitcore.golden.controller import TickOut
from gaitcore.golden.learner import Kind
from gaitcore.golden.push_controller import BitTruePushController
from gaitcore.sim.humanoid.walker import WALK_GAIT
from gaitcore.sim.imu import Imu, ImuNoise

from . import field, jobs
from .loop import PushModelPort

__all__ = ["CORE_NAME", "build_name", "core", "port", "model_port", "run", "CoreFieldPort"]

CORE_NAME = jobs.CORE_NAME
core = jobs.core


def build_name(job: dict) -> str:
    """Build folders of their own: the field walk's core has its own eta (a build-time
    constant), and a core of another eta in the same folder would rebuild each time."""
    return jobs.build_name(job) + "_field"


def _shadow_settings(job: dict):
    s = job["settings"]
    return dataclasses.replace(jobs._settings(job), s_cmd=float(s["s_cmd"]))


def port(bus, job: dict) -> jobs.PushPort:
    return jobs.PushPort(bus, BitTruePushController(_shadow_settings(job)))


def model_port(backend: str, job: dict):
    """The job on a model: the bit-true push controller behind the same loop (``fixed``)."""
    if backend != "fixed":
        raise ValueError("the core's field job runs on the bit-true model only as 'fixed'")
    return PushModelPort(BitTruePushController(_shadow_settings(job)))


class CoreFieldPort:
    """A push controller port (the core's :class:`.jobs.PushPort`, or the model's) behind the
    straight walk's port interface (``begin_episode``, ``tick(state, event)``), reading the
    plant's sensors at every tick; phi stays 0."""

    def __init__(self, push_port, plant):
        self.push, self.plant = push_port, plant
        self.kind = push_port.kind
        self.seed = 0
        self.imu = None
        self.walking = False
        self.strides: list[float] = []
        self.sizes: list[float] = []
        self._goals = np.zeros(12, dtype=np.int64)

    async def begin_episode(self) -> None:
        self.imu = Imu(ImuNoise(), seed=self.seed)
        self.walking = True
        self.strides, self.sizes = [], []
        await self.push.reset()

    async def tick(self, state, event) -> TickOut:
        if not self.walking:
            return TickOut(self._goals, False, False, -1, -1, False, False)
        words, lead, fell = field.plant_readings(self.push, self.imu, self.plant)
        if event != Kind.NORMAL:
            if fell:
                self._note(await self.push.tick(words, lead, True))
            self.walking = False
            return TickOut(self._goals, False, False, -1, -1, False, False)
        cmd = self._note(await self.push.tick(words, lead, False))
        self._goals = np.asarray(cmd.goals, dtype=np.int64)
        return TickOut(self._goals, True, False, -1, -1, False, False)

    def _note(self, cmd):
        if cmd.started:
            self.strides.append(float(cmd.stride))
        if cmd.closed is not None:
            self.sizes.append(float(cmd.closed.size))
        return cmd


async def run(push_port, job: dict) -> dict:
    """The job's episodes on ``push_port``; their rows, paths and (on the core) whether
    every cmd word and the map read back equalled the bit-true model's."""
    s = job["settings"]
    walk = field.walk_settings(s)
    await push_port.configure()
    plant = Plant(robot_instance(s["robot"]), WALK_GAIT, tracking=walk["tracking"],
                  field=field_of(walk))
    fp = CoreFieldPort(push_port, plant)
    rows, paths = [], []
    progress = job.get("progress")
    try:
        for ep in range(int(job["episodes"])):
            fp.seed = episode_seed(walk, ep)
            t0 = time.perf_counter()
            res = await run_episode(plant, fp, ep, fp.seed,
                                    max_ticks=int(s["max_seconds"] * WALK_GAIT.tick_rate),
                                    carry_back=walk["carry_back"])
            rows.append(field.episode_row(res, 0.0, fp.strides, fp.sizes,
                                      len(push_port.map.fields),
                                      time.perf_counter() - t0))
            paths.append(res.path[::5].astype(np.float32).tolist())
            if progress:
                with open(progress, "w") as fh:
                    fh.write(str(ep + 1))
    finally:
        plant.close()
    out = {"rows": rows, "paths": paths}
    if isinstance(push_port, jobs.PushPort):
        await push_port.check_map()
        out.update(equal_bittrue=bool(push_port.mismatches == 0 and push_port.ticks > 0
                                      and push_port.map_equal),
                   mismatches=push_port.mismatches, first_mismatch=push_port.first_mismatch,
                   map_equal=push_port.map_equal, map_mismatch=push_port.map_mismatch,
                   ticks=push_port.ticks,
                   mean_tick_cycles=float(np.mean(push_port.tick_cycles))
                   if push_port.tick_cycles else 0.0)
    return out
