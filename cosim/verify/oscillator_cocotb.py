"""cocotb backend of the oscillator walk bench (:class:`~gaitcore.cosim.verify.oscillator.WalkBench`).

:func:`run_cocotb` converts the core to Verilog, builds it for Icarus Verilog or Verilator
and runs :func:`walk` (the cocotb test in this module) with the scenario passed through a
JSON file named by ``$GAITCORE_WALK_CASE``.  The test acts on falling clock edges (inputs
set mid-cycle, outputs read settled), which behaves the same on both simulators, and wakes
once per transaction while the core computes (on the rising edge of ``o__valid``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["run_cocotb", "WALK_ENV"]

WALK_ENV = "GAITCORE_WALK_CASE"
TOPLEVEL = "dut"
RESET_CYCLES = 3


def run_cocotb(scenario, simulator: str = "icarus"):
    """Run a :class:`~gaitcore.cosim.verify.oscillator.WalkScenario` on the generated Verilog.

    Returns a :class:`~gaitcore.cosim.verify.oscillator.WalkResult`.  Under pytest a missing
    simulator skips the test.
    """
    from gaitcore.cosim.verify.harness import SIMULATORS, _runner, _skip_or_fail, case_dir
    from gaitcore.cosim.verify.oscillator import WalkResult
    from gaitcore.cosim.rtl.verilog import VERILATOR_WAIVERS, verilator_make_env, write_core
    from gaitcore.hdl.oscillator import Oscillator

    if simulator not in SIMULATORS:
        raise ValueError(f"simulator must be one of {SIMULATORS}, got {simulator!r}")
    exe = "iverilog" if simulator == "icarus" else "verilator"
    if shutil.which(exe) is None:
        _skip_or_fail(f"{exe} is not on PATH (for the PyPI Verilator: . scripts/env.sh)")
    folder = case_dir(f"oscillator_{scenario.name}_tb{scenario.config.table_bits}", simulator)
    v_path, _ = write_core(Oscillator(scenario.config), TOPLEVEL, folder, TOPLEVEL)
    runner = _runner(simulator)
    try:
        with verilator_make_env():
            runner.build(sources=[v_path], hdl_toplevel=TOPLEVEL, build_dir=folder,
                         timescale=("1ns", "1ps"), log_file=folder / "build.log",
                         build_args=VERILATOR_WAIVERS if simulator == "verilator" else [])
    except (subprocess.CalledProcessError, SystemExit) as exc:
        raise RuntimeError(f"oscillator {simulator} build of {v_path} failed ({exc}); see "
                           f"{folder / 'build.log'}") from None
    result = folder / "result.json"
    if result.exists():
        result.unlink()
    case = folder / "walk.json"
    case.write_text(json.dumps({"scenario": scenario.to_json(), "result": str(result)}))
    try:
        runner.test(test_module="gaitcore.cosim.verify.oscillator_cocotb", hdl_toplevel=TOPLEVEL,
                    test_dir=folder, build_dir=folder, extra_env={WALK_ENV: str(case)},
                    timescale=("1ns", "1ps"), log_file=folder / "sim.log")
    except SystemExit:
        pass  # the reasons are in result.json
    if not result.exists():
        raise RuntimeError(f"oscillator walk on {simulator} left no result; see "
                           f"{folder / 'sim.log'}")
    res = json.loads(result.read_text())
    return WalkResult(res["samples"], res["errors"], overrun=res["overrun"],
                      busy_after=res["busy"])


try:
    import cocotb
except ImportError:  # only the launcher above is usable without cocotb
    cocotb = None

if cocotb is not None:
    from cocotb.clock import Clock
    from cocotb.triggers import FallingEdge, RisingEdge

    def _int(handle) -> int:
        try:
            return int(handle.value.to_unsigned()) if len(handle) > 1 else int(handle.value)
        except ValueError:
            raise ValueError(f"{handle._name} = {handle.value} (X or Z bits)") from None

    @cocotb.test()
    async def walk(dut):
        from gaitcore.cosim.verify.oscillator import WalkBench, WalkScenario, cfg_codec

        spec = json.loads(Path(os.environ[WALK_ENV]).read_text())
        sc = WalkScenario.from_json(spec["scenario"])
        bench = WalkBench(sc)
        cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
        for name in ("cfg__valid", "start", "stop", "tick", "o__ready", "phi", "stride",
                     "lift", "cfg__payload"):
            getattr(dut, name).value = 0
        dut.rst.value = 1
        for _ in range(RESET_CYCLES):
            await RisingEdge(dut.clk)
        await FallingEdge(dut.clk)
        dut.rst.value = 0
        await FallingEdge(dut.clk)
        dut.cfg__payload.value = cfg_codec().pack(sc.cfg(), "cfg")
        dut.cfg__valid.value = 1
        while True:
            taken = _int(dut.cfg__ready)
            await FallingEdge(dut.clk)
            if taken:
                break
        dut.cfg__valid.value = 0

        def mask(v: int, width: int) -> int:
            return v & ((1 << width) - 1)

        def set_commands(cmds):
            dut.phi.value = mask(cmds[0], len(dut.phi))
            dut.stride.value = mask(cmds[1], len(dut.stride))
            dut.lift.value = mask(cmds[2], len(dut.lift))

        async def pulse(handle):
            handle.value = 1
            await FallingEdge(dut.clk)
            handle.value = 0

        cmds, stop_now = bench.initial()
        set_commands(cmds)
        await pulse(dut.start)
        if stop_now:
            await pulse(dut.stop)
        while not bench.done and len(bench.got) <= len(bench.expected):
            if sc.tick_div == 0:
                for _ in range(bench.gap() + 1):
                    await FallingEdge(dut.clk)
                await pulse(dut.tick)
            if not _int(dut.o__valid):
                await RisingEdge(dut.o__valid)
                await FallingEdge(dut.clk)
            held = _int(dut.o__payload)
            for c in range(bench.stall()):
                await FallingEdge(dut.clk)
                bench.stalled(c, _int(dut.o__valid), _int(dut.o__payload), held)
            payload = bench.codec.unpack(_int(dut.o__payload))
            dut.o__ready.value = 1
            await FallingEdge(dut.clk)
            dut.o__ready.value = 0
            cmds, stop = bench.taken(payload)
            if cmds is not None:
                set_commands(cmds)
            if stop:
                await pulse(dut.stop)
            if bench.errors:
                break
        await FallingEdge(dut.clk)
        bench.check_complete()
        Path(spec["result"]).write_text(json.dumps({
            "samples": bench.got, "errors": bench.errors, "overrun": _int(dut.overrun),
            "busy": _int(dut.busy)}))
        assert not bench.errors, bench.errors[:3]
