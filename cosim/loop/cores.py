"""Which core a closed-loop job runs, and the port that speaks to it.

A job module (:mod:`gaitcore.cosim.loop.backends`) may name its own top-level core and
port; without them a job runs the straight walk's controller
(:class:`gaitcore.hdl.controller.Controller`, built with the learner configuration of the
job module's ``controller_config(job)``: its table size, so that a job with the heading in
its state gets a core of that many states) behind
:class:`~gaitcore.cosim.loop.hardware.HardwarePort`.  A job module that brings its own
provides

* ``CORE_NAME``: the build folders' name (``build/cosim/<CORE_NAME>/<simulator>``),
* ``core(job) -> wiring.Component``: the core, and
* ``port(bus, job)``: the port over a bus (:class:`~gaitcore.cosim.loop.hardware.
  AmaranthBus`, :class:`~gaitcore.cosim.loop.cocotb_bus.CocotbBus`,
  :class:`~gaitcore.cosim.loop.verilated_run.VerilatedBus`) that its ``run`` coroutine
  drives;

and may provide ``build_name(job) -> str``: the build folders' name when the core's ports
depend on the job (``CORE_NAME`` otherwise).
"""

from __future__ import annotations

import hashlib
import importlib

from gaitcore.cosim.loop.hardware import HardwarePort
from gaitcore.golden.learner import LearnerConfig
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.hdl.controller import Controller

__all__ = ["job_module", "core_name", "build_name", "job_core", "job_port"]


def job_module(job: dict):
    """The job module that ``job["module"]`` names."""
    return importlib.import_module(job["module"])


def core_name(module) -> str:
    return getattr(module, "CORE_NAME", "controller")


def _learner_config(module, job: dict) -> LearnerConfig:
    if module is not None and hasattr(module, "controller_config"):
        return module.controller_config(job).learner_config
    return LearnerConfig()


def _actions(module, job: dict) -> tuple:
    if module is not None and hasattr(module, "controller_config"):
        return module.controller_config(job).actions
    return ACTION_PHI


def build_name(module, job: dict) -> str:
    """The build folders' name of the core ``job`` runs: :func:`core_name`, and for the
    straight walk's controller with a table other than the paper's 60 states a suffix
    (``controller_s180``), and with actions other than paper 000's their count and a digest
    of their phi (``controller_a11_3f2c9e01``), so that the builds do not replace each
    other."""
    name = core_name(module)
    if module is not None and hasattr(module, "core"):
        return module.build_name(job) if hasattr(module, "build_name") else name
    n = _learner_config(module, job).n_states
    if n != LearnerConfig().n_states:
        name += f"_s{n}"
    actions = _actions(module, job)
    if actions != ACTION_PHI:
        digest = hashlib.sha256(repr(tuple(actions)).encode()).hexdigest()[:8]
        name += f"_a{len(actions)}_{digest}"
    return name


def job_core(module, job: dict):
    """The top-level core ``job`` runs (a new instance; ``module`` None: the default)."""
    if module is not None and hasattr(module, "core"):
        return module.core(job)
    return Controller(ik_arch=job.get("ik_arch", "pipelined"),
                      learner_config=_learner_config(module, job),
                      actions=_actions(module, job))


def job_port(module, bus, job: dict):
    """The port over ``bus`` that ``module.run`` drives."""
    if hasattr(module, "port"):
        return module.port(bus, job)
    return HardwarePort(bus, module.controller_config(job))
