"""A job of raw input words for the controller: observations and configuration writes, in
range or not, on any backend.

The job module (:mod:`gaitcore.cosim.loop.backends`) that holds the models and the core to
the definition of every input word (:mod:`gaitcore.hdl.controller`): a job lists
operations, each plain JSON,

* ``["start"]`` -- the ``start`` strobe (an episode begins);
* ``["clear"]`` -- the ``clear`` strobe (empty table, flags cleared);
* ``["tick", state, event]`` -- one raw ``obs`` word and its ``cmd``;
* ``["learner_cfg", addr, data]`` -- a raw learner register write;
* ``["osc_cfg", image]`` -- a raw oscillator register image (a dict of field codes),

and after every operation the sticky error flags are read.  The result holds every
``cmd`` (``goals`` and ``fields``: walking, decided, state, action, explored,
unreachable), the flags after each operation (``errors``) and the final Q-table (``q``).
"""

from __future__ import annotations

import numpy as np

from gaitcore.cosim.loop.backends import run_backend
from gaitcore.golden.controller import ControllerConfig
from gaitcore.golden.gait import GaitParams
from gaitcore.golden.learner import Algorithm, LearnerConfig, LearnerParams

__all__ = ["words_on", "controller_config", "run"]


def words_on(backend: str, job: dict) -> dict:
    """Run the word ``job`` on ``backend``; return :func:`run`'s result."""
    return run_backend(backend, dict(job, module=__name__))


def controller_config(job: dict) -> ControllerConfig:
    """The default gait and the job's learner settings (``alpha``, ``gamma``, ``lam``,
    ``epsilon``, ``algorithm`` by name, ``seed``; ``n_states``, the table's states,
    default the paper's 60)."""
    s = job["settings"]
    return ControllerConfig(
        gait=GaitParams(),
        learner=LearnerParams(alpha=s["alpha"], gamma=s["gamma"], lam=s["lam"],
                              epsilon=s["epsilon"], algorithm=Algorithm[s["algorithm"]]),
        learner_config=LearnerConfig(n_states=int(s.get("n_states", 60))),
        lfsr_seed=int(s["seed"]))


async def run(port, job: dict) -> dict:
    """Configure, load the job's table, run its operations; return the result."""
    await port.configure()
    if job.get("qtable") is not None:
        await port.load_table(np.array(job["qtable"], dtype=np.int64))
    goals, fields, errors = [], [], []
    for op in job["ops"]:
        kind = op[0]
        if kind == "start":
            await port.begin_episode()
        elif kind == "clear":
            await port.clear()
        elif kind == "tick":
            out = await port.tick(int(op[1]), int(op[2]))
            goals.append(np.asarray(out.goals, dtype=np.int64))
            fields.append([int(v) for v in out[1:]])
        elif kind == "learner_cfg":
            await port.write_learner_cfg(int(op[1]), int(op[2]))
        elif kind == "osc_cfg":
            await port.write_osc_cfg(op[1])
        else:
            raise ValueError(f"unknown operation {op!r}")
        errors.append(await port.read_error())
    return {"goals": np.array(goals, dtype=np.int64).reshape(-1, 12),
            "fields": np.array(fields, dtype=np.int64).reshape(-1, 6),
            "errors": np.array(errors, dtype=np.int64), "q": await port.dump_table()}
