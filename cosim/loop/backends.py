"""One closed-loop job on any backend, by name.

A *job* is plain data (JSON-able): what to run, for how long, with which table.  The code
that runs it lives in a *job module* (an experiment's, e.g.
:mod:`gaitcore.cosim.experiments.straight_walk.jobs`), named by its import path so that the
cocotb test, which runs inside the simulator's process, can find it.  A job module provides

* ``controller_config(job) -> ControllerConfig``: the controller it runs, and
* ``async run(port, job) -> dict``: the job itself, on any port
  (:mod:`gaitcore.cosim.loop.ports`), returning its result
  (:mod:`gaitcore.cosim.loop.results`).

:func:`run_backend` runs it on a model (synchronously), in the Amaranth simulator, on the
Verilog compiled by Verilator and called from this process
(:mod:`gaitcore.cosim.loop.verilated_run`, ``verilator``), or on the Verilog under cocotb
(``icarus``; ``verilator`` with the job key ``"harness": "cocotb"``), where the same
coroutine runs inside the cocotb test.
"""

from __future__ import annotations

import importlib

from gaitcore.cosim.loop.cocotb_run import run_job
from gaitcore.cosim.loop.hardware import run_in_amaranth
from gaitcore.cosim.loop.ports import BACKENDS, MODEL_BACKENDS, ModelPort, run_sync
from gaitcore.cosim.loop.verilated_run import HARNESSES, run_verilated

__all__ = ["run_backend", "job_module"]


def job_module(job: dict):
    """The job module that ``job["module"]`` names."""
    return importlib.import_module(job["module"])


def run_backend(backend: str, job: dict) -> dict:
    """Run ``job`` (its ``module`` naming the job module) on ``backend``; return the result."""
    if backend not in BACKENDS:
        raise ValueError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    module = job_module(job)
    config = module.controller_config(job)
    if backend in MODEL_BACKENDS:
        return run_sync(module.run(ModelPort(backend, config), job))
    if backend == "amaranth":
        return run_in_amaranth(config, lambda port: module.run(port, job),
                               ik_arch=job.get("ik_arch", "pipelined"), configure=False)
    harness = job.get("harness", "verilated" if backend == "verilator" else "cocotb")
    if backend == "verilator" and harness not in HARNESSES:
        raise ValueError(f"harness must be one of {', '.join(HARNESSES)}, got {harness!r}")
    if backend == "verilator" and harness == "verilated":
        return run_verilated(job, module)
    return run_job(backend, job)
