"""cocotb test of the oscillator walk bench (:class:`~gaitcore.cosim.verify.oscillator.WalkBench`).

Launched by :func:`gaitcore.cosim.verify.oscillator.run_cocotb`, never by hand: the scenario
reaches :func:`walk` through a JSON file named by ``$GAITCORE_WALK_CASE``.  The test acts on
falling clock edges (inputs set mid-cycle, outputs read settled), which behaves the same on
both simulators, and wakes once per transaction while the core computes (on the rising edge
of ``o__valid``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, RisingEdge
from cocotb.utils import get_sim_time

from gaitcore.cosim.verify.oscillator import WALK_ENV, WalkBench, WalkScenario, cfg_codec
from gaitcore.cosim.verify.simulators import CLOCK_NS, RESET_CYCLES


def _int(handle) -> int:
    try:
        return int(handle.value.to_unsigned()) if len(handle) > 1 else int(handle.value)
    except ValueError:
        raise ValueError(f"{handle._name} = {handle.value} (X or Z bits)") from None


@cocotb.test()
async def walk(dut):
    spec = json.loads(Path(os.environ[WALK_ENV]).read_text())
    sc = WalkScenario.from_json(spec["scenario"])
    bench = WalkBench(sc)
    cocotb.start_soon(Clock(dut.clk, CLOCK_NS, unit="ns").start())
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
        # Clocks from the tick (or the last transfer, with the divider) to valid, counted
        # as the Amaranth backend's ``measure`` counts them.
        t0 = get_sim_time(unit="ns")
        if not _int(dut.o__valid):
            await RisingEdge(dut.o__valid)
            await FallingEdge(dut.clk)
        bench.cycles_to_valid.append(round((get_sim_time(unit="ns") - t0) / CLOCK_NS))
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
        "samples": bench.got, "errors": bench.errors,
        "cycles_to_valid": bench.cycles_to_valid, "overrun": _int(dut.overrun),
        "busy": _int(dut.busy)}))
    assert not bench.errors, bench.errors[:3]
