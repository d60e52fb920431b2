"""Which core a closed-loop job runs, and the port that speaks to it.

A job module (:mod:`gaitcore.cosim.loop.backends`) may name its own top-level core and
port; without them a job runs the straight walk's controller
(:class:`gaitcore.hdl.controller.Controller`) behind
:class:`~gaitcore.cosim.loop.hardware.HardwarePort`.  A job module that brings its own
provides

* ``CORE_NAME``: the build folders' name (``build/cosim/<CORE_NAME>/<simulator>``),
* ``core(job) -> wiring.Component``: the core, and
* ``port(bus, job)``: the port over a bus (:class:`~gaitcore.cosim.loop.hardware.
  AmaranthBus`, :class:`~gaitcore.cosim.loop.cocotb_bus.CocotbBus`,
  :class:`~gaitcore.cosim.loop.verilated_run.VerilatedBus`) that its ``run`` coroutine
  drives.
"""

from __future__ import annotations

import importlib

from gaitcore.cosim.loop.hardware import HardwarePort
from gaitcore.hdl.controller import Controller

__all__ = ["job_module", "core_name", "job_core", "job_port"]


def job_module(job: dict):
    """The job module that ``job["module"]`` names."""
    return importlib.import_module(job["module"])


def core_name(module) -> str:
    return getattr(module, "CORE_NAME", "controller")


def job_core(module, job: dict):
    """The top-level core ``job`` runs (a new instance; ``module`` None: the default)."""
    if module is not None and hasattr(module, "core"):
        return module.core(job)
    return Controller(ik_arch=job.get("ik_arch", "pipelined"))


def job_port(module, bus, job: dict):
    """The port over ``bus`` that ``module.run`` drives."""
    if hasattr(module, "port"):
        return module.port(bus, job)
    return HardwarePort(bus, module.controller_config(job))
