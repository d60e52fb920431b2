"""The push-recovery loop with its controller in hardware: a closed-loop job of
:mod:`gaitcore.cosim.loop.backends` on the push controller's core
(:class:`gaitcore.hdl.push.PushController`).

The loop is :func:`.loop.run_balance_async`, the same coroutine the models run; here its
controller is :class:`PushPort`, which puts each tick's words (the IMU's, with the lateral
reflex on the roll axis's too, the feet's lead, fell) into the core's ``obs`` stream, takes its ``cmd``, and runs the bit-true model
(:class:`~gaitcore.golden.push_controller.BitTruePushController`) on the same words beside
it: every cmd word (the twelve goals, pitch, rate, ``b``, the stride, started, closed) is
compared with the model's, and the robot walks on the core's goals.  The run's result says
whether every one was equal (``equal_bittrue``), where the first difference was, and the
clocks each tick took.  The balance core does not expose eq. 4's gradient: the steps'
gradients come from the model (equal while every ``b`` is).

A job is plain data: ``{"module": this module, "config": <LoopConfig as a dict>, "seed": s,
"ik_arch": ..., "instance": <a RobotInstance as a dict, or None: the default robot>}``; :func:`run_on_hardware` runs one on a backend and gives back a
:class:`~.loop.BalanceRun`.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping

import numpy as np

from gaitcore.cosim.loop.backends import run_backend
from gaitcore.golden.controller import osc_image
from gaitcore.golden.lwpr_bittrue import FieldCodes
from gaitcore.golden.push_controller import BitTruePushController, PushCmd
from gaitcore.hdl.lwpr.program import Program
from gaitcore.hdl.push import PushController, settings_words
from gaitcore.sim.imu import ImuNoise
from gaitcore.sim.mechanism import RobotInstance

from .loop import (BalanceRun, LoopConfig, PushModelPort, StepRecord, make_controller,
                   push_settings)
from .loop import run_balance_async

__all__ = ["CORE_NAME", "build_name", "job_of", "config_of", "core", "lateral_core", "port",
           "model_port", "run", "run_on_hardware", "PushPort", "dump_map", "map_mismatch"]

#: Build folders: build/cosim/push_controller/<simulator>.
CORE_NAME = "push_controller"
#: The cmd words compared with the model's, besides the goals.
WORDS = ("pitch", "rate", "b", "stride")


def build_name(job: dict) -> str:
    """The build folders' name: the core with the lateral reflex has other ports."""
    return CORE_NAME + ("_lateral" if job["config"].get("lateral_gain") else "")


def job_of(config: LoopConfig, seed: int, *, instance: RobotInstance | None = None,
           **extra) -> dict:
    """The job running ``config`` (its backend aside) with ``seed`` on ``instance`` (None:
    the default robot)."""
    cfg = dataclasses.asdict(config)
    cfg["push_times"] = list(cfg["push_times"])
    cfg["norm_in"] = list(cfg["norm_in"])
    ticks = round(config.duration / config.gait().dt)
    # the instance as JSON (its mappings are read-only views)
    robot = None if instance is None else json.loads(json.dumps(
        {f.name: (dict(v) if isinstance(v := getattr(instance, f.name), Mapping) else v)
         for f in dataclasses.fields(instance)}))
    return {"module": __name__, "config": cfg, "seed": int(seed), "progress_total": ticks,
            "instance": robot, **extra}


def config_of(job: dict) -> LoopConfig:
    cfg = dict(job["config"])
    cfg["push_times"] = tuple(cfg["push_times"])
    cfg["norm_in"] = tuple(cfg["norm_in"])
    cfg["imu_noise"] = ImuNoise(**cfg["imu_noise"])
    return LoopConfig(**cfg)


def _settings(job: dict):
    return push_settings(config_of(job))


def _instance(job: dict) -> RobotInstance | None:
    robot = job.get("instance")
    return None if robot is None else RobotInstance(**robot)


def core(job: dict):
    """The push controller's core for the job's settings (with the lateral reflex when
    ``lateral_gain`` is set)."""
    s = _settings(job)
    return PushController.from_settings(s, capacity=s.capacity,
                                        ik_arch=job.get("ik_arch", "iterative"))


def lateral_core() -> PushController:
    """The closed loop's core with the lateral reflex at the probe's gain, 0.05 m/rad
    (``LoopConfig(lateral_gain=0.05)``; ``gaitcore verilog push_controller_lateral``)."""
    return core(job_of(LoopConfig(lateral_gain=0.05), 0))


def port(bus, job: dict) -> PushPort:
    return PushPort(bus, BitTruePushController(_settings(job)))


def model_port(backend: str, job: dict) -> PushModelPort:
    return PushModelPort(make_controller(dataclasses.replace(config_of(job), backend=backend)))


class PushPort:
    """The core behind the loop's controller interface (:class:`.loop.PushModelPort`'s), each
    cmd checked against ``shadow``, the bit-true model fed the same words."""

    def __init__(self, bus, shadow: BitTruePushController):
        self.bus, self.shadow = bus, shadow
        self.kind = "hardware"
        self.ticks = 0
        self.mismatches = 0
        self.first_mismatch: dict | None = None
        #: After :meth:`check_map`: the dumped map equals the model's; its first difference.
        self.map_equal: bool | None = None
        self.map_mismatch: dict | None = None
        #: Clocks from obs taken to cmd taken, per tick.
        self.tick_cycles: list[int] = []

    @property
    def map(self):
        return self.shadow.map

    def imu_reading(self, imu, gyro_xyz, acc_xyz):
        return self.shadow.imu_reading(imu, gyro_xyz, acc_xyz)

    def lead_reading(self, lead: float):
        return self.shadow.lead_reading(lead)

    async def configure(self) -> None:
        for name, value in settings_words(self.shadow.settings).items():
            self.bus.set(name, value)
        await self.bus.put("osc_cfg", osc_image(self.shadow.settings.gait))

    async def dump_map(self) -> list[dict[int, int]]:
        """The core's map through its read-out port (:func:`dump_map`)."""
        return await dump_map(self.bus, self.shadow)

    async def check_map(self) -> bool:
        """The core's map (:meth:`dump_map`) against the model's, word for word; the first
        difference is kept in ``map_mismatch``."""
        self.map_mismatch = map_mismatch(await self.dump_map(), self.shadow)
        self.map_equal = self.map_mismatch is None
        return self.map_equal

    async def reset(self) -> None:
        """A walk starts (the ``start`` strobe; the model's ``reset()``)."""
        self.shadow.reset()
        await self.bus.pulse("start")

    async def tick(self, imu_words, lead, fell: bool) -> PushCmd:
        want = self.shadow.tick(imu_words, lead, fell)
        names = ("gyro", "ax", "az") + (("gyro_x", "ay", "az_roll")
                                        if self.shadow.lateral is not None else ())
        obs = dict(zip(names, (int(v) for v in imu_words)))
        await self.bus.put("obs", {**obs, "lead": int(lead), "fell": int(bool(fell))})
        taken = self.bus.now()
        got = await self.bus.get("cmd")
        self.tick_cycles.append(self.bus.now() - taken)
        goals = np.array(list(got["goals"]), dtype=np.int64)
        self._check(want, got, goals)
        self.ticks += 1
        # The robot walks on the core's goals; the floats the loop logs are the core's
        # words (the model's where they are equal).
        return want._replace(goals=None if fell else goals)

    def _check(self, want: PushCmd, got: dict, goals) -> None:
        diff = {}
        if want.goals is not None and not np.array_equal(goals, want.goals):
            diff["goals"] = (goals.tolist(), [int(v) for v in want.goals])
        for key in WORDS:
            if int(got[key]) != int(want.words[key]):
                diff[key] = (int(got[key]), int(want.words[key]))
        for key, ref in (("started", want.started), ("closed", want.closed is not None)):
            if bool(got[key]) != bool(ref):
                diff[key] = (bool(got[key]), bool(ref))
        if diff:
            self.mismatches += 1
            if self.first_mismatch is None:
                self.first_mismatch = {"tick": self.ticks, **{k: list(v) for k, v in
                                                              diff.items()}}


async def dump_map(bus, shadow: BitTruePushController, req: str = "dump_req",
                   dump: str = "dump") -> list[dict[int, int]]:
    """A core's balance map through its read-out port (``req``/``dump``: one stored word
    of a field per request): per field in use (the core's ``n_fields``), slot -> stored
    word for every slot of the model's state (:meth:`Program.field_image`'s slots)."""
    prog = Program(shadow.settings.lwpr)
    n = int(await bus.read("n_fields"))
    slots = sorted(prog.field_image(FieldCodes.new([0] * prog.n, 0)))
    out = []
    for k in range(n):
        words = {}
        for slot in slots:
            await bus.put(req, {"field": k, "slot": slot})
            words[slot] = int((await bus.get(dump))["word"])
        out.append(words)
    return out


def map_mismatch(got: list[dict[int, int]], shadow: BitTruePushController) -> dict | None:
    """The first difference between a dumped map (:func:`dump_map`) and the model's, or
    None when they are equal word for word."""
    prog = Program(shadow.settings.lwpr)
    want = [prog.field_image(fc) for fc in shadow.balance.map.fields]
    if len(got) != len(want):
        return {"n_fields": [len(got), len(want)]}
    names = prog.slot_names
    for k, (g, w) in enumerate(zip(got, want)):
        bad = [slot for slot in w if g[slot] != w[slot]]
        if bad:
            return {"field": k, "slot": names[bad[0]], "words": [g[bad[0]], w[bad[0]]]}
    return None


def _steps(run: BalanceRun) -> list[dict]:
    return [{"index": s.index, "t_start": s.t_start, "t_end": s.t_end, "stride": s.stride,
             "theta_end": s.theta_end, "step_size": s.step_size, "gradient": s.gradient,
             "fallen": bool(s.fallen), "learnt": int(s.learnt)} for s in run.steps]


async def run(port, job: dict) -> dict:
    """The job on ``port`` (a model's or :class:`PushPort`): one run of the loop."""
    await port.configure()
    config = config_of(job)
    progress, dt = job.get("progress"), config.gait().dt

    def report(_model, _data, t):
        # How far the run is, for the launching process's bar (cosim/loop/progress.py).
        k = round(t / dt) + 1
        if progress and k % 50 == 0:
            with open(progress, "w") as f:
                f.write(str(k))

    result = await run_balance_async(config, int(job["seed"]), port, keep_maps=False,
                                     on_tick=report, instance=_instance(job))
    out = {"t": result.t, "theta": result.theta, "theta_true": result.theta_true,
           "rate": result.rate, "activation": result.activation, "query": result.query,
           "steps": _steps(result), "falls": list(result.falls),
           "impulses": [list(i) for i in result.impulses], "aims": list(result.aims),
           "robot_mass": result.robot_mass, "n_fields": result.n_fields}
    if isinstance(port, PushPort):
        # the learnt map, read back through the core's read-out port, word for word
        await port.check_map()
        out.update(equal_bittrue=port.mismatches == 0 and port.ticks > 0 and port.map_equal,
                   mismatches=port.mismatches, first_mismatch=port.first_mismatch,
                   map_equal=port.map_equal, map_mismatch=port.map_mismatch,
                   ticks=port.ticks, tick_cycles=np.array(port.tick_cycles, np.int64))
    return out


def run_on_hardware(config: LoopConfig, seed: int, *, instance=None,
                    ik_arch: str = "iterative") -> BalanceRun:
    """One run of the loop with the core on ``config.backend`` (amaranth, icarus,
    verilator) and ``instance`` (None: the default robot); the result as a
    :class:`~.loop.BalanceRun` (no maps), with ``equal_bittrue`` and the core's
    ``tick_cycles``."""
    res = run_backend(config.backend, job_of(config, seed, instance=instance,
                                             ik_arch=ik_arch))
    run = BalanceRun(config, seed, robot_mass=float(res["robot_mass"]))
    for key in ("t", "theta", "theta_true", "rate", "activation", "query"):
        setattr(run, key, np.asarray(res[key], float))
    run.steps = [StepRecord(d["index"], d["t_start"], d["t_end"], d["stride"],
                            d["theta_end"], d["step_size"], d["gradient"], d["fallen"],
                            d["learnt"], np.zeros((0, 3))) for d in res["steps"]]
    run.falls = [float(f) for f in res["falls"]]
    run.impulses = [tuple(float(v) for v in i) for i in res["impulses"]]
    run.aims = [tuple(a) for a in res["aims"]]
    run.n_fields = int(res["n_fields"])
    run.equal_bittrue = bool(res["equal_bittrue"])
    run.map_equal, run.map_mismatch = res.get("map_equal"), res.get("map_mismatch")
    run.mismatches, run.first_mismatch = int(res["mismatches"]), res["first_mismatch"]
    run.tick_cycles = np.asarray(res["tick_cycles"])
    return run
