"""A closed-loop job on the controller's Verilog compiled by Verilator, without cocotb.

:func:`run_verilated` builds the controller as a shared library
(:func:`gaitcore.cosim.verify.verilated.build_library`, cached by the hash of its Verilog)
and runs the job's coroutine in this process, with the plant, through
:class:`VerilatedBus`: every stream transaction is one call into the library, which clocks
the core in C++ until the word is taken or offered.  A closed-loop tick is two calls (``obs``
in, ``cmd`` out).  ``--backend verilator`` runs here; the job key ``"harness": "cocotb"``
runs the same Verilog under cocotb instead (:mod:`gaitcore.cosim.loop.cocotb_run`), for
comparison.
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.cosim.loop.cores import build_name, job_core, job_module, job_port
from gaitcore.cosim.loop.ports import run_sync
from gaitcore.cosim.loop.progress import with_progress
from gaitcore.cosim.rtl.verilog import stream_members
from gaitcore.cosim.verify import simulators
from gaitcore.cosim.verify.payload import PayloadCodec, as_index_dicts, as_lists
from gaitcore.cosim.verify.verilated import Library, VerilatedCore, build_library

__all__ = ["VerilatedBus", "run_verilated", "build_verilated", "HARNESSES"]

#: How ``--backend verilator`` runs the Verilog: ``verilated`` (this module, the default) or
#: ``cocotb`` (the job key ``harness``).
HARNESSES = ("verilated", "cocotb")


class VerilatedBus:
    """The bus of :class:`gaitcore.cosim.loop.hardware.HardwarePort` over a
    :class:`gaitcore.cosim.verify.verilated.VerilatedCore`.  Its coroutines never suspend:
    each returns once the library has clocked the transaction through."""

    def __init__(self, core: VerilatedCore, component):
        self.core = core
        #: Calls into the library so far (the twin of the cocotb bus's wake-ups).
        self.wakeups = 0
        self._codec = {name: PayloadCodec.from_layout(getattr(component, name).payload.shape())
                       for name in stream_members(component)}

    def now(self) -> int:
        """Clocks so far (read after the edge of the last transaction)."""
        return self.core.now()

    async def put(self, name: str, payload: dict) -> None:
        self.core.put(name, self._codec[name].pack(as_index_dicts(payload), name))
        self.wakeups += 1

    async def get(self, name: str) -> dict:
        bits = self.core.take(name)
        self.wakeups += 1
        return as_lists(self._codec[name].unpack(bits))

    def set(self, name: str, value: int) -> None:
        self.core.set(name, value)

    async def read(self, name: str) -> int:
        """A level output as it stands (settled), then one clock."""
        self.core.eval()
        value = self.core.get(name)
        self.core.clock(1)
        self.wakeups += 1
        return value

    async def pulse(self, name: str) -> None:
        self.core.set(name, 1)
        self.core.clock(1)
        self.core.set(name, 0)
        self.wakeups += 1


def _module(job: dict):
    return job_module(job) if "module" in job else None


def _folder(folder: Path | None, module=None, job: dict | None = None) -> Path:
    name = build_name(module, job or {}) if module is not None else "controller"
    return Path(folder or simulators.build_root() / name / "verilated")


def build_verilated(job: dict, folder: Path | None = None, component=None) -> Library:
    """Convert and build the core a job runs (``component``, else a new one: the straight
    walk's controller unless the job's module names its own; cached); return the
    library."""
    module = _module(job)
    folder = _folder(folder, module, job)
    folder.mkdir(parents=True, exist_ok=True)
    if component is None:
        component = job_core(module, job)
    with simulators.folder_lock(folder):
        return build_library(component, folder, what="closed loop: ")


def run_verilated(job: dict, module, folder: Path | None = None) -> dict:
    """Run ``job`` (its job ``module`` already imported) on the Verilated controller in this
    process; return its result, with ``sim_clocks`` and ``wakeups`` as the cocotb run
    gives them."""
    try:
        simulators.require("verilator")
    except ValueError as exc:
        raise ValueError(f"--backend: {exc}") from None
    folder = _folder(folder, module, job)
    component = job_core(module, job)
    library = build_verilated(job, folder, component)
    progress = None
    if job.get("show_progress", True):
        progress = folder / f"progress-{id(job):x}.txt"
        progress.write_text(str(job.get("progress_initial", 0)))
        job = dict(job, progress=str(progress), simulator="verilator")
    out = {}

    def work():
        with VerilatedCore(library) as core:
            core.reset(simulators.RESET_CYCLES)
            bus = VerilatedBus(core, component)
            port = job_port(module, bus, job)
            t0 = core.now()
            result = run_sync(module.run(port, job))
            out["result"] = dict(result, sim_clocks=core.now() - t0, wakeups=bus.wakeups)

    try:
        if progress is None:
            work()
        else:
            with_progress(work, progress, job)
    finally:
        if progress is not None:
            progress.unlink(missing_ok=True)
    return out["result"]
