"""The controller's generated Verilog in the closed loop, under cocotb (Icarus, Verilator).

:func:`run_job` converts the top-level controller to Verilog (``build/cosim/controller/
<simulator>/``; an unchanged ``.v`` is not rebuilt), builds it and runs the cocotb test
:mod:`gaitcore.cosim.loop.controller_cocotb`, which starts the clock, resets the core and runs a
*job* (:mod:`gaitcore.cosim.experiments.straight_walk.jobs`) with the MuJoCo plant inside the same process.  The job's
description and its result travel as JSON/NPZ files named in environment variables.

:class:`CocotbBus` is the cocotb twin of :class:`gaitcore.cosim.loop.hardware.AmaranthBus`: it
wakes on the handshake edges (``await RisingEdge(valid)`` while the core computes), not on
every clock.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from pathlib import Path

__all__ = ["CocotbBus", "run_job", "JOB_ENV", "SIMULATORS"]

JOB_ENV = "GAITCORE_HIL_JOB"
SIMULATORS = ("icarus", "verilator")
TOPLEVEL = "dut"


def _lists(v):
    """Nested dicts whose keys are array indices ("0", "1", ...) as lists."""
    if isinstance(v, dict):
        if v and all(isinstance(k, str) and k.isdigit() for k in v):
            return [_lists(v[str(i)]) for i in range(len(v))]
        return {k: _lists(x) for k, x in v.items()}
    return v


def _dicts(v):
    """Lists as dicts keyed by index strings, as the payload codec expects."""
    if isinstance(v, (list, tuple)):
        return {str(i): _dicts(x) for i, x in enumerate(v)}
    if isinstance(v, dict):
        return {k: _dicts(x) for k, x in v.items()}
    return v


class CocotbBus:
    """Bus over the cocotb handle of the controller's Verilog (``<port>__valid`` etc.)."""

    def __init__(self, dut, component):
        from gaitcore.cosim.verify.harness import PayloadCodec

        self.dut = dut
        self._codec = {}
        for name in ("obs", "cmd", "osc_cfg", "learner_cfg", "load", "dump_req", "dump"):
            self._codec[name] = PayloadCodec.from_layout(
                getattr(component, name).payload.shape())

    def _h(self, port: str, part: str):
        return getattr(self.dut, f"{port}__{part}")

    async def put(self, name: str, payload: dict) -> None:
        from cocotb.triggers import ReadOnly, RisingEdge

        self._h(name, "payload").value = self._codec[name].pack(_dicts(payload), name)
        self._h(name, "valid").value = 1
        while True:
            await ReadOnly()
            ready = int(self._h(name, "ready").value)
            await RisingEdge(self.dut.clk)
            if ready:
                break
        self._h(name, "valid").value = 0

    async def get(self, name: str) -> dict:
        from cocotb.triggers import ReadOnly, RisingEdge

        valid = self._h(name, "valid")
        self._h(name, "ready").value = 1
        await ReadOnly()
        while not int(valid.value):
            await RisingEdge(valid)
            await ReadOnly()
        bits = int(self._h(name, "payload").value)
        await RisingEdge(self.dut.clk)
        self._h(name, "ready").value = 0
        return _lists(self._codec[name].unpack(bits))

    def set(self, name: str, value: int) -> None:
        sig = getattr(self.dut, name)
        sig.value = int(value) & ((1 << len(sig)) - 1)

    async def pulse(self, name: str) -> None:
        from cocotb.triggers import RisingEdge

        getattr(self.dut, name).value = 1
        await RisingEdge(self.dut.clk)
        getattr(self.dut, name).value = 0


def _with_progress(fn, progress: Path, job: dict) -> None:
    """Run ``fn`` (the simulator, in this process's thread) with a bar over the ticks the
    cocotb side reports (its own output goes to the simulator log)."""
    import threading
    import time

    from tqdm import tqdm

    total = int(job.get("max_ticks", 6000)) * int(job.get("episodes", 1))
    worker = threading.Thread(target=fn)
    worker.start()
    with tqdm(total=total, unit="tick", desc=f"{job.get('simulator')} in the loop",
              disable=not job.get("show_progress", True), mininterval=1.0) as bar:
        while worker.is_alive():
            worker.join(timeout=1.0)
            try:
                done = int(progress.read_text() or 0)
            except (OSError, ValueError):
                continue
            bar.update(max(0, min(done, total) - bar.n))


def run_job(simulator: str, job: dict, folder: Path | None = None) -> dict:
    """Run a hardware-in-the-loop job on the controller's Verilog; return its result."""
    from gaitcore.cosim.verify.harness import _skip_or_fail, build_root
    from gaitcore.cosim.rtl.verilog import build_for_cocotb
    from gaitcore.hdl.controller import Controller

    if simulator not in SIMULATORS:
        raise ValueError(f"--backend: simulator must be one of {SIMULATORS}, got "
                         f"{simulator!r}")
    exe = "iverilog" if simulator == "icarus" else "verilator"
    if shutil.which(exe) is None:
        _skip_or_fail(f"{exe} is not on PATH (Icarus: apt-get install iverilog; "
                      f"Verilator: . scripts/env.sh after installing gaitcore[verilator])")
    from cocotb_tools.runner import get_runner

    folder = Path(folder or build_root() / "controller" / simulator)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        runner = get_runner(simulator)
        build_for_cocotb(Controller(ik_arch=job.get("ik_arch", "pipelined")), simulator,
                         runner, folder, toplevel=TOPLEVEL, verilator_args=("-O3",))
        result = folder / "result.npz"
        if result.exists():
            result.unlink()
        progress = folder / "progress.txt"
        progress.write_text("0")
        job = dict(job, result=str(result), simulator=simulator, progress=str(progress))
        job_file = folder / "job.json"
        job_file.write_text(json.dumps(job))
        env = {JOB_ENV: str(job_file)}
        for key in ("MUJOCO_GL", "PYOPENGL_PLATFORM"):
            if key in os.environ:
                env[key] = os.environ[key]

        def simulate():
            try:
                runner.test(test_module="gaitcore.cosim.loop.controller_cocotb",
                            hdl_toplevel=TOPLEVEL, test_dir=folder, build_dir=folder,
                            extra_env=env, timescale=("1ns", "1ps"),
                            log_file=folder / "sim.log")
            except SystemExit:
                pass

        _with_progress(simulate, progress, job)
        if not result.exists():
            raise RuntimeError(f"the {simulator} closed-loop run left no result; see "
                               f"{folder / 'sim.log'}")
        from gaitcore.cosim.experiments.straight_walk.jobs import load_result
        return load_result(result)
