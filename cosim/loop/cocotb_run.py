"""A closed-loop job on the controller's generated Verilog, under cocotb (Icarus, Verilator).

:func:`run_job` converts the top-level controller to Verilog (``build/cosim/controller/
<simulator>/``; an unchanged ``.v`` is not rebuilt), builds it through
:mod:`gaitcore.cosim.verify.simulators` (by default with the clock inside the simulator,
:func:`gaitcore.cosim.verify.simulators.clocked_top`, and on Verilator only the toplevel's
signals public) and runs the cocotb test
:mod:`gaitcore.cosim.loop.controller_cocotb`, which resets the core and
runs the job's own coroutine (named by the job's ``module``, see
:mod:`gaitcore.cosim.loop.backends`) with the plant inside the same process.  The job's
description and its result travel as JSON/NPZ files named in an environment variable.
"""

from __future__ import annotations

import json
from pathlib import Path

from gaitcore.cosim.loop.cores import build_name, job_core, job_module
from gaitcore.cosim.loop.progress import with_progress
from gaitcore.cosim.loop.results import load_result
from gaitcore.cosim.verify import simulators

__all__ = ["run_job", "build_controller", "JOB_ENV", "VERILATOR_ARGS"]

#: Environment variable through which the cocotb test finds its job file.
JOB_ENV = "GAITCORE_HIL_JOB"
#: Verilator options of the closed loop's build (beside the waivers).
VERILATOR_ARGS = ("-O3",)


def _folder(simulator: str, job: dict, folder: Path | None) -> Path:
    name = build_name(job_module(job), job) if "module" in job else "controller"
    return Path(folder or simulators.build_root() / name / simulator)


def build_controller(simulator: str, job: dict, folder: Path | None = None):
    """Convert and build the core a job runs (the straight walk's controller unless the
    job's module names its own, :mod:`gaitcore.cosim.loop.cores`; cached: an unchanged
    Verilog is not built again); return the :class:`gaitcore.cosim.verify.simulators.
    Build`."""
    folder = _folder(simulator, job, folder)
    folder.mkdir(parents=True, exist_ok=True)
    core = (job_core(job_module(job), job) if "module" in job
            else job_core(None, job))
    return simulators.build(core, simulator, folder, verilator_args=VERILATOR_ARGS,
                            ports_only=True, own_clock=bool(job.get("own_clock", True)))


def run_job(simulator: str, job: dict, folder: Path | None = None) -> dict:
    """Run a closed-loop job on the controller's Verilog; return its result."""
    try:
        simulators.require(simulator)
    except ValueError as exc:
        raise ValueError(f"--backend: {exc}") from None
    folder = _folder(simulator, job, folder)
    folder.mkdir(parents=True, exist_ok=True)
    with simulators.folder_lock(folder):
        own_clock = bool(job.get("own_clock", True))
        built = build_controller(simulator, job, folder)
        result = folder / "result.npz"
        if result.exists():
            result.unlink()
        progress = folder / "progress.txt"
        progress.write_text(str(job.get("progress_initial", 0)))
        job = dict(job, result=str(result), simulator=simulator, progress=str(progress),
                   own_clock=own_clock)
        job_file = folder / "job.json"
        job_file.write_text(json.dumps(job))
        log = []

        def simulate():
            log.append(simulators.run_test(built, "gaitcore.cosim.loop.controller_cocotb",
                                           {JOB_ENV: str(job_file)}))

        with_progress(simulate, progress, job)
        if not result.exists():
            raise RuntimeError(f"the {simulator} closed-loop run left no result; see "
                               f"{folder / 'sim.log'}")
        out = load_result(result)
        if "error" in out:
            raise RuntimeError(f"{simulator} closed-loop job failed: {out['error']} (log: "
                               f"{folder / 'sim.log'})")
        return out
