"""Paper 003's navigation with the hexapod controller's core in the loop: a closed-loop job
of :mod:`gaitcore.cosim.loop.backends` on :class:`~gaitcore.hdl.hexapod.controller.
HexapodController`.

A job: the leg agents learn to walk on the host first (``pretrain`` iterations of the
bit-true :class:`~gaitcore.golden.hexapod.learning.LegLearners` on the plant, with the
experiment's alpha, gamma, lambda and ``epsilon``: the navigation experiment's first
phase, :func:`~gaitcore.cosim.experiments.hexapod_nav.navigate.run_one`); their six
Q-tables go into the controller through its ``table_cmd`` port.  Then the controller (the
bit-true model on ``fixed``, the core on ``amaranth``, ``icarus``, ``verilator``) walks
Table 9's ``poses`` one after the other, learning on (its learners' reset values are the
experiment's with ``nav_epsilon``, its LFSRs ``leg_seeds(seed)``), each to the target's x
or ``max_iterations``: every control tick one ``obs`` (the event, and where a step begins
the plant's state, Table 10's rewards and the pose words) and one ``cmd``, whose 18 goal
codes drive the plant (:meth:`~gaitcore.sim.hexapod.steered.SteeredLegPlant.apply_angles`,
the kinematic body or MuJoCo).  At the end the six tables are read back.

On a hardware backend the port (:class:`.ports.HexPort`) runs the bit-true model beside
the core on the same words and compares every ``cmd`` and ``table_row`` word: the result's
``equal_bittrue`` says whether all were equal (and the tables read back), ``first_mismatch``
where they first were not, ``tick_cycles`` the clocks each tick took.  The result keeps
every tick's cmd words (``goals``, ``fields``), the poses' CoG tracks and the final tables,
so that two backends' runs can be compared whole.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments.hexapod_nav.navigate import ALGORITHMS, PLANTS
from gaitcore.cosim.experiments.hexapod_nav.paper import EXPERIMENTS
from gaitcore.cosim.loop.backends import run_backend
from gaitcore.cosim.loop.ports import BACKENDS, HARDWARE_BACKENDS
from gaitcore.cosim.loop.progress import with_progress
from gaitcore.golden.hexapod.controller import (EVENT_FELL, EVENT_NORMAL, EVENT_START,
                                                BitTrueHexapodController,
                                                HexapodControllerConfig)
from gaitcore.golden.hexapod.ik_bittrue import angle_codes_to_rad
from gaitcore.golden.hexapod.learning import LEG_PARAMS, LegLearners
from gaitcore.golden.hexapod.navigation import (DEFAULT_NAVIGATION, START_POSES, check_pose,
                                                in_band, nav_errors)
from gaitcore.golden.hexapod.navigation_bittrue import pose_codes
from gaitcore.golden.learner import REWARD_FMT, LearnerParams
from gaitcore.hdl.hexapod.controller import HexapodController
from gaitcore.sim.hexapod.legs import run_iterations
from gaitcore.sim.hexapod.steered import KinematicLegPlant, SteeredLegPlant

from .ports import HexModelPort, HexPort, dump_tables, load_tables

__all__ = ["CORE_NAME", "JOB_BACKENDS", "job_of", "controller_config", "core", "port",
           "model_port", "run", "run_on_backend"]

#: Build folders: build/cosim/hexapod_controller/<simulator>.
CORE_NAME = "hexapod_controller"
#: The backends a job runs on (no float model of the whole controller: the float models
#: of its parts are ``gaitcore hexapod navigate --float``).
JOB_BACKENDS = tuple(b for b in BACKENDS if b != "float")


def _params(job: dict, epsilon: float) -> LearnerParams:
    alpha, gamma, lam = EXPERIMENTS[job["algorithm"]][int(job["experiment"])]
    return LearnerParams(alpha=alpha, gamma=gamma, lam=lam, epsilon=epsilon,
                         algorithm=ALGORITHMS[job["algorithm"]],
                         trace_mode=LEG_PARAMS.trace_mode)


def _plant(name: str, gait):
    return SteeredLegPlant(gait=gait) if name == "mujoco" else KinematicLegPlant(gait=gait)


def job_of(*, plant: str = "kinematic", poses=(1,), max_iterations: int = 4,
           target: float = DEFAULT_NAVIGATION.target_distance, pretrain: int = 200,
           epsilon: float = LEG_PARAMS.epsilon, nav_epsilon: float = 0.0,
           algorithm: str = "watkins", experiment: int = 1, seed: int = 0, **extra) -> dict:
    """A job (plain data), its pretraining done here: the six tables are in it."""
    if plant not in PLANTS:
        raise ValueError(f"--plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    if algorithm not in ALGORITHMS:
        raise ValueError(f"--algorithm must be one of {', '.join(ALGORITHMS)}, "
                         f"got {algorithm!r}")
    if experiment not in EXPERIMENTS[algorithm]:
        raise ValueError(f"--experiment must be in 1..5 (Tables 12-13), got {experiment!r}")
    for p in poses:
        check_pose(p)
    if not 1 <= int(max_iterations) <= 100_000:
        raise ValueError(f"--max-iterations must be in [1, 100000], got {max_iterations}")
    if not 0 <= int(pretrain) <= 100_000:
        raise ValueError(f"--pretrain must be in [0, 100000], got {pretrain}")
    job = {"module": __name__, "plant": plant, "poses": [int(p) for p in poses],
           "max_iterations": int(max_iterations), "target": float(target),
           "epsilon": float(epsilon), "nav_epsilon": float(nav_epsilon),
           "algorithm": algorithm, "experiment": int(experiment), "seed": int(seed),
           "pretrain": int(pretrain), **extra}
    cfg = controller_config(job)
    agents = LegLearners(_params(job, job["epsilon"]), seed=job["seed"], bit_true=True)
    job["pretrain_reward"] = None
    if pretrain:
        rec = run_iterations(_plant(plant, cfg.gait.gait), int(pretrain), agents)
        job["pretrain_reward"] = float(rec.rewards[-max(1, int(pretrain) // 10):].mean())
    job["tables"] = agents.tables.astype(int).tolist()
    n = cfg.gait.samples
    job.setdefault("progress_total", len(job["poses"]) * (job["max_iterations"] * n + 1))
    return job


def controller_config(job: dict) -> HexapodControllerConfig:
    """The controller the job runs: the default gait and navigation law, the experiment's
    learner parameters with ``nav_epsilon`` as reset values, the run seed."""
    return HexapodControllerConfig(learner=_params(job, job["nav_epsilon"]),
                                   seed=int(job["seed"]))


def core(job: dict) -> HexapodController:
    return HexapodController(controller_config(job))


def port(bus, job: dict) -> HexPort:
    return HexPort(bus, BitTrueHexapodController(controller_config(job)))


def model_port(backend: str, job: dict) -> HexModelPort:
    if backend != "fixed":
        raise ValueError(f"--backend must be one of {', '.join(JOB_BACKENDS)} for the "
                         f"hexapod controller, got {backend!r}")
    return HexModelPort(BitTrueHexapodController(controller_config(job)))


async def run(port, job: dict) -> dict:
    """The job on ``port`` (module docstring)."""
    cfg = controller_config(job)
    plant = _plant(job["plant"], cfg.gait.gait)
    n = cfg.gait.samples
    if plant.ticks_per_iteration != n:
        raise ValueError(f"the plant's iteration ({plant.ticks_per_iteration} ticks) must be "
                         f"the controller's {n} samples")
    await load_tables(port, job["tables"])
    goals, fields, poses = [], [], []
    progress = job.get("progress")

    async def tick(event, s, r=(0,) * 6, pose=(0, 0)):
        out = await port.tick(event, s, r, *pose)
        goals.append(out.goals)
        fields.append([int(v) for v in out[1:]])
        if progress and len(goals) % 25 == 0:
            Path(progress).write_text(str(len(goals)))
        return out

    for pose in job["poses"]:
        theta0, y0 = START_POSES[pose]
        plant.reset(0.0, y0, theta0)
        track, actions, falls = [plant.xy_yaw()], [], 0
        out = await tick(EVENT_START, plant.state, pose=pose_codes(y0, theta0))
        for k in range(1, job["max_iterations"] + 1):
            acts = [(out.actions >> j) & 1 for j in range(6)]
            actions.append(acts)
            plant.begin_iteration(acts)
            for i in range(n):
                if i:
                    out = await tick(EVENT_NORMAL, plant.state)
                if plant.apply_angles(angle_codes_to_rad(cfg.gait.ik, out.goals)):
                    break
            it = plant.end_iteration()
            falls += it.fell
            track.append(plant.xy_yaw())
            r = [int(REWARD_FMT.to_int(v)) for v in it.rewards]
            # The step's tick: the learners learn from the iteration, the navigation core
            # reads the pose, the next iteration's first sample.
            out = await tick(EVENT_FELL if it.fell else EVENT_NORMAL, it.state, r,
                             pose_codes(*track[-1][1:]))
            if track[-1][0] >= job["target"]:
                break
        x, y, th = track[-1]
        ey, eth = nav_errors(y, th)
        reached = bool(x >= job["target"])
        poses.append({"pose": pose, "iterations": k, "reached": reached,
                      "success": bool(reached and in_band(ey, eth, DEFAULT_NAVIGATION)),
                      "ey": ey, "etheta": eth, "falls": int(falls),
                      "track": np.array(track), "actions": np.array(actions, np.int64)})
    out = {"poses": [{k: v for k, v in p.items() if k not in ("track", "actions")}
                     for p in poses],
           "tracks": [p["track"] for p in poses], "actions": [p["actions"] for p in poses],
           "goals": np.array(goals, np.int64), "fields": np.array(fields, np.int64),
           "tables": await dump_tables(port), "ticks": len(goals)}
    if isinstance(port, HexPort):
        out.update(equal_bittrue=port.mismatches == 0 and port.ticks > 0,
                   mismatches=port.mismatches, first_mismatch=port.first_mismatch,
                   tick_cycles=np.array(port.tick_cycles, np.int64))
    return out


def run_on_backend(backend: str, job: dict) -> dict:
    """The job on ``backend``; the result with ``wall_s`` and ``ticks_per_s`` (and a
    progress bar unless ``job["show_progress"]`` is false)."""
    if backend not in JOB_BACKENDS:
        raise ValueError(f"--backend must be one of {', '.join(JOB_BACKENDS)}, got "
                         f"{backend!r}")
    t0 = time.perf_counter()
    if backend in HARDWARE_BACKENDS and backend != "amaranth":
        res = run_backend(backend, job)
    else:
        out, folder = {}, Path(job.get("folder", "build/cosim/hexapod_controller"))
        folder.mkdir(parents=True, exist_ok=True)
        progress = folder / f"progress-{backend}-{id(job):x}.txt"
        progress.write_text("0")
        run_job = dict(job, progress=str(progress), simulator=backend)

        def work():
            out["res"] = run_backend(backend, run_job)
        try:
            if job.get("show_progress", True):
                with_progress(work, progress, run_job)
            else:
                work()
        finally:
            progress.unlink(missing_ok=True)
        res = out["res"]
    wall = time.perf_counter() - t0
    return dict(res, backend=backend, wall_s=round(wall, 3),
                ticks_per_s=round(int(res["ticks"]) / wall, 2))
