"""One closed-loop job on any backend, by name.

A *job* is plain data (JSON-able): what to run, for how long, with which table.  The code
that runs it lives in a *job module* (an experiment's, e.g.
:mod:`gaitcore.cosim.experiments.straight_walk.jobs`), named by its import path so that the
cocotb test, which runs inside the simulator's process, can find it.  A job module provides

* ``controller_config(job) -> ControllerConfig``: the controller it runs, and
* ``async run(port, job) -> dict``: the job itself, on any port
  (:mod:`gaitcore.cosim.loop.ports`), returning its result
  (:mod:`gaitcore.cosim.loop.results`);
* or, for a job on a core of its own (:mod:`gaitcore.cosim.loop.cores`): ``CORE_NAME``,
  ``core(job)``, ``port(bus, job)`` and ``model_port(backend, job)`` (its ``float`` and
  ``fixed`` models) in place of ``controller_config``.

:func:`run_backend` runs it on a model (synchronously), in the Amaranth simulator, on the
Verilog compiled by Verilator and called from this process
(:mod:`gaitcore.cosim.loop.verilated_run`, ``verilator``), or on the Verilog under cocotb
(``icarus``; ``verilator`` with the job key ``"harness": "cocotb"``), where the same
coroutine runs inside the cocotb test.
"""

from __future__ import annotations

from gaitcore.cosim.loop.cocotb_run import run_job
from gaitcore.cosim.loop.cores import job_core, job_module, job_port
from gaitcore.cosim.loop.hardware import run_core_in_amaranth
from gaitcore.cosim.loop.ports import BACKENDS, MODEL_BACKENDS, ModelPort, run_sync
from gaitcore.cosim.loop.verilated_run import HARNESSES, run_verilated

__all__ = ["run_backend", "job_module"]


def run_backend(backend: str, job: dict) -> dict:
    """Run ``job`` (its ``module`` naming the job module) on ``backend``; return the result."""
    if backend not in BACKENDS:
        raise ValueError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    module = job_module(job)
    if backend in MODEL_BACKENDS:
        if hasattr(module, "model_port"):
            return run_sync(module.run(module.model_port(backend, job), job))
        return run_sync(module.run(ModelPort(backend, module.controller_config(job)), job))
    if backend == "amaranth":
        return run_core_in_amaranth(job_core(module, job),
                                    lambda bus: job_port(module, bus, job),
                                    lambda port: module.run(port, job))
    harness = job.get("harness", "verilated" if backend == "verilator" else "cocotb")
    if backend == "verilator" and harness not in HARNESSES:
        raise ValueError(f"harness must be one of {', '.join(HARNESSES)}, got {harness!r}")
    if backend == "verilator" and harness == "verilated":
        return run_verilated(job, module)
    return run_job(backend, job)
