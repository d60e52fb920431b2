"""The field walk (:mod:`.field`) with its controller in hardware: a closed-loop job of
:mod:`gaitcore.cosim.loop.backends` on :class:`gaitcore.hdl.push.field.FieldController`,
paper 000's turning learner over the push controller's core (with the lateral reflex when
the run's ``lateral_gain`` is set).

The straight walk's episodes (:func:`~gaitcore.cosim.experiments.straight_walk.episode.
run_episode`) on paper 000's field: each tick's cell state and event, the torso IMU's
words, the feet's lead and the fall go into the core's ``obs`` (:class:`FieldCorePort`),
and every ``cmd`` word (the goals, the decision, the push controller's words) is checked
against the bit-true field controller fed the same words (the port's shadow), the robot
walking on the core's goals.  The Q-table starts as the run's (the shipped table, loaded
through the core's ``load`` port), the exploration rate is written before each episode,
``turning`` is held as the run's (``--no-turning``: phi 0 at the gait, the learner
deciding unheard).  The Q-table and the balance map are kept from episode to episode in
the core; after the last episode both are read back and compared word for word with the
shadow's.

A job is plain data: :func:`.field.hardware_job`.  The job runs its episodes in one go
inside the simulator's process (no checkpoint: the core's map cannot be written back, so a
hardware run does not resume); the rows are its result.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from gaitcore.cosim.experiments.straight_walk.episode import run_episode
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.experiments.straight_walk.settings import (episode_seed, epsilon_at,
                                                               field_of, robot_instance)
from gaitcore.cosim.verify.learner import register_writes
from gaitcore.golden.controller import TickOut, osc_image
from gaitcore.golden.learner import PARAM_FMT
from gaitcore.hdl.learner import Reg
from gaitcore.hdl.push import PushController, settings_words
from gaitcore.hdl.push.field import PUSH_WORDS, FieldController
from gaitcore.sim.humanoid.walker import WALK_GAIT
from gaitcore.sim.imu import Imu, ImuNoise

from . import field, jobs

__all__ = ["CORE_NAME", "build_name", "core", "default_core", "port", "model_port", "run",
           "FieldCorePort"]

#: Build folders: build/cosim/field_controller[_lateral]/<simulator>.
CORE_NAME = "field_controller"


def build_name(job: dict) -> str:
    """The core with the lateral reflex has other ports (and its eta is a build-time
    constant: another eta rebuilds in the same folder)."""
    return CORE_NAME + ("_lateral" if job["settings"].get("lateral_gain") else "")


def _shadow(job: dict):
    """The bit-true field controller of the job's settings, its Q-table the run's start."""
    return field.make_controller({**job["settings"], "backend": "fixed"})


def core(job: dict) -> FieldController:
    """The field core for the job's settings: the push controller of the shadow's settings
    (with a ``phi`` input) under the turning learner of its table and actions."""
    ctl = _shadow(job)
    push = ctl.push.settings
    return FieldController(
        PushController.from_settings(push, capacity=push.capacity,
                                     ik_arch=job.get("ik_arch", "iterative"), phi_input=True),
        learner_config=ctl.config.learner_config, actions=ctl.config.actions)


def default_core() -> FieldController:
    """The field walk's core at ``gaitcore push-field``'s defaults (the lateral reflex at
    0.05 m/rad, eta 0.05, paper 000's 60 x 9 table; ``gaitcore verilog field_controller``)."""
    return core(field.hardware_job(field.field_settings(), 1))


def port(bus, job: dict) -> FieldCorePort:
    return FieldCorePort(bus, _shadow(job))


def model_port(backend: str, job: dict) -> FieldCorePort:
    """The job on a model: the bit-true field controller alone (``fixed``)."""
    if backend != "fixed":
        raise ValueError("the field core's job runs on the bit-true model only as 'fixed'")
    return FieldCorePort(None, _shadow(job))


class FieldCorePort:
    """The field core behind the straight walk's port interface (``begin_episode``,
    ``tick(state, event)``), reading the plant's sensors at every tick; ``shadow`` (a
    :class:`~gaitcore.golden.push_field.BitTrueFieldController`) is fed the same words and
    every cmd word is compared with its.  ``bus`` None: the shadow alone (the model's run
    of the same job)."""

    def __init__(self, bus, shadow):
        self.bus, self.shadow = bus, shadow
        self.kind = "hardware" if bus is not None else shadow.kind
        self.plant = None
        self.seed = 0
        self.imu = None
        self.ticks = 0
        self.mismatches = 0
        self.first_mismatch: dict | None = None
        self.q_equal: bool | None = None
        self.map_equal: bool | None = None
        self.map_mismatch: dict | None = None
        #: Clocks from obs taken to cmd taken, per tick.
        self.tick_cycles: list[int] = []

    @property
    def learner(self):
        return self.shadow.learner

    @property
    def map(self):
        return self.shadow.map

    async def configure(self, turning: bool) -> None:
        """The push controller's words, ``turning``, the gait's image, the learner's
        registers and seed, and the shadow's Q-table into the core."""
        self.shadow.turning = bool(turning)
        if self.bus is None:
            return
        push = self.shadow.push.settings
        for name, value in settings_words(push).items():
            self.bus.set(name, value)
        self.bus.set("turning", int(bool(turning)))
        await self.bus.put("osc_cfg", osc_image(push.gait))
        config = self.shadow.config
        for addr, value in register_writes(config.learner, config.lfsr_seed):
            await self.bus.put("learner_cfg", {"addr": addr, "data": value})
        for s, row in enumerate(np.asarray(self.shadow.learner.q, dtype=np.int64)):
            await self.bus.put("load", {"s": s, "q": [int(v) for v in row]})

    async def set_epsilon(self, epsilon: float) -> None:
        learner = self.shadow.learner
        learner.set_params(dataclasses.replace(learner.params, epsilon=epsilon))
        if self.bus is not None:
            await self.bus.put("learner_cfg", {"addr": Reg.EPSILON,
                                               "data": PARAM_FMT.to_int(epsilon)})

    async def begin_episode(self) -> None:
        self.imu = Imu(ImuNoise(), seed=self.seed)
        self.shadow.begin_episode()
        if self.bus is not None:
            await self.bus.pulse("start")

    async def tick(self, state, event) -> TickOut:
        """One tick of the walk: the plant's readings, then :meth:`tick_words`."""
        return await self.tick_words(state, event,
                                     *field.plant_readings(self.shadow, self.imu, self.plant))

    async def tick_words(self, state, event, words, lead, fell: bool) -> TickOut:
        """One tick with the obs words given: the shadow's, the core's, compared."""
        self.shadow.sense(words, lead, fell)
        pushed = self.shadow.last_cmd
        want = self.shadow.tick(state, event)
        if self.bus is None:
            return want
        names = ("gyro", "ax", "az") + (("gyro_x", "ay", "az_roll")
                                        if self.shadow.push.lateral is not None else ())
        obs = dict(zip(names, (int(v) for v in words)))
        await self.bus.put("obs", {"state": int(state), "event": int(event), **obs,
                                   "lead": int(lead), "fell": int(bool(fell))})
        taken = self.bus.now()
        got = await self.bus.get("cmd")
        self.tick_cycles.append(self.bus.now() - taken)
        goals = np.array(list(got["goals"]), dtype=np.int64)
        push = self.shadow.last_cmd if self.shadow.last_cmd is not pushed else None
        self._check(want, push, got, goals)
        self.ticks += 1
        decided = bool(got["decided"])
        return TickOut(goals, bool(got["walking"]), decided,
                       int(got["state"]) if decided else -1,
                       int(got["action"]) if decided else -1, bool(got["explored"]), False)

    def _check(self, want: TickOut, push, got: dict, goals) -> None:
        """The core's cmd against the shadow's tick (and its push controller's cmd when it
        ticked: ``push``, else the core's push words must say nothing started or closed)."""
        diff = {}
        if not np.array_equal(goals, np.asarray(want.goals, dtype=np.int64)):
            diff["goals"] = (goals.tolist(), [int(v) for v in want.goals])
        ref = {"walking": want.walking, "decided": want.decided, "explored": want.explored}
        if want.decided:
            ref.update(state=want.state, action=want.action)
        if push is not None:
            ref.update({k: push.words[k] for k in jobs.WORDS},
                       started=push.started, closed=push.closed is not None)
        else:
            ref.update(started=False, closed=False)
        for key, value in ref.items():
            if int(got[key]) != int(value):
                diff[key] = (int(got[key]), int(value))
        if diff:
            self.mismatches += 1
            if self.first_mismatch is None:
                self.first_mismatch = {"tick": self.ticks, **{k: list(v) for k, v in
                                                              diff.items()}}

    async def check_tables(self) -> None:
        """The core's Q-table and balance map read back against the shadow's."""
        rows = []
        for s in range(self.shadow.config.learner_config.n_states):
            await self.bus.put("dump_req", {"s": s})
            rows.append(list((await self.bus.get("dump"))["q"]))
        self.q_equal = bool(np.array_equal(np.array(rows, dtype=np.int64),
                                           np.asarray(self.shadow.learner.q, np.int64)))
        got = await jobs.dump_map(self.bus, self.shadow.push, "map_dump_req", "map_dump")
        self.map_mismatch = jobs.map_mismatch(got, self.shadow.push)
        self.map_equal = self.map_mismatch is None


assert set(jobs.WORDS) <= set(PUSH_WORDS)


def _equality(fp: FieldCorePort) -> dict:
    return {"equal_bittrue": bool(fp.mismatches == 0 and fp.ticks > 0 and fp.q_equal
                                  and fp.map_equal),
            "mismatches": fp.mismatches, "first_mismatch": fp.first_mismatch,
            "q_equal": fp.q_equal, "map_equal": fp.map_equal, "map_mismatch": fp.map_mismatch,
            "ticks": fp.ticks,
            "mean_tick_cycles": float(np.mean(fp.tick_cycles)) if fp.tick_cycles else 0.0}


async def replay(fp: FieldCorePort, job: dict) -> dict:
    """``job["replay"]``, a recorded or scripted obs stream, into the core and the shadow
    instead of the plant's walk: each entry ``"start"`` (an episode starts),
    ``["epsilon", e]``, or a tick ``[state, event, words, lead, fell]`` (raw fields, out of
    range allowed).  Per tick the core's ``error`` flags beside the shadow's, then the
    tables' equality."""
    await fp.configure(job["settings"]["turning"])
    errors = []
    for entry in job["replay"]:
        if entry == "start":
            fp.shadow.begin_episode()
            if fp.bus is not None:
                await fp.bus.pulse("start")
        elif entry[0] == "epsilon":
            await fp.set_epsilon(float(entry[1]))
        else:
            state, event, words, lead, fell = entry
            await fp.tick_words(int(state), int(event), tuple(int(w) for w in words),
                                int(lead), bool(fell))
            errors.append([int(fp.shadow.error),
                           int(await fp.bus.read("error")) if fp.bus is not None else None])
    out = {"errors": errors, "q": np.asarray(fp.shadow.learner.q).tolist()}
    if fp.bus is not None:
        await fp.check_tables()
        out.update(_equality(fp))
    return out


async def run(fp: FieldCorePort, job: dict) -> dict:
    """The job's episodes on ``fp``; their rows, paths and (on the core) whether every cmd
    word, the Q-table and the map read back equalled the bit-true model's.  A job with a
    ``replay`` stream runs :func:`replay` instead."""
    if "replay" in job:
        return await replay(fp, job)
    s = job["settings"]
    walk = field.walk_settings(s)
    await fp.configure(s["turning"])
    plant = Plant(robot_instance(s["robot"]), WALK_GAIT, tracking=walk["tracking"],
                  field=field_of(walk))
    fp.plant = plant
    ctl = fp.shadow
    rows, paths = [], []
    progress = job.get("progress")
    try:
        for ep in range(int(job["episodes"])):
            eps = epsilon_at(walk, ep)
            await fp.set_epsilon(eps)
            fp.seed = episode_seed(walk, ep)
            t0 = time.perf_counter()
            res = await run_episode(plant, fp, ep, fp.seed,
                                    max_ticks=int(s["max_seconds"] * WALK_GAIT.tick_rate),
                                    carry_back=walk["carry_back"])
            rows.append(field.episode_row(res, eps, ctl.strides, [st.size for st in ctl.steps],
                                          len(ctl.map.fields), time.perf_counter() - t0))
            paths.append(res.path[::5].astype(np.float32).tolist())
            if progress:
                with open(progress, "w") as fh:
                    fh.write(str(ep + 1))
    finally:
        plant.close()
    out = {"rows": rows, "paths": paths}
    if fp.bus is not None:
        await fp.check_tables()
        out.update(_equality(fp))
    return out
