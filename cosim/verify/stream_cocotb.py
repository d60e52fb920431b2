"""cocotb testbench for one-in, one-out stream cores: the cocotb backend of the harness.

Launched by :func:`gaitcore.cosim.verify.harness.run_cocotb`, never by hand: the case file named by
``$GAITCORE_STREAM_CASE`` holds the packed input payloads, the expected outputs, the payload
layouts and the stall settings.  :class:`TB` wires the shared cycle-level bench
(:class:`~gaitcore.cosim.verify.harness.StreamBench`: driver, monitor, reference outputs, in-order
scoreboard) to the simulator and writes the outputs, statistics and errors to the result
file that the harness reads back.

Cost per clock: two wake-ups (the rising edge, then the read-only phase where the
handshake is sampled settled).  Sampling right at the edge would save one, but a core's
ready may depend combinationally on the ``o.ready`` just written, and whether the edge's
register updates are visible at the edge callback is a matter of simulator scheduling; in
the read-only phase every simulator shows the values the next edge will sample.
"""

from __future__ import annotations

import json
import os
import time

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge

from gaitcore.cosim.verify.harness import CASE_ENV, StreamBench
from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.cosim.verify.simulators import CLOCK_NS, RESET_CYCLES


class TB:
    """Driver, monitor and scoreboard of a stream core, driven cycle by cycle.

    Parameters
    ----------
    dut : cocotb handle
        Toplevel with ``clk``, ``rst`` and the ``i__*`` / ``o__*`` stream ports.
    spec : dict
        The case file's contents.
    """

    def __init__(self, dut, spec: dict):
        self.dut = dut
        self.spec = spec
        in_codec = PayloadCodec.from_json(spec["in_codec"])
        self.bench = StreamBench(
            spec["inputs"], spec["expected"], PayloadCodec.from_json(spec["out_codec"]),
            in_codec.width, seed=spec["seed"], in_stall=spec["in_stall"],
            out_stall=spec["out_stall"], idle_limit=spec["idle_limit"], drain=spec["drain"],
            input_dicts=spec["input_dicts"])
        self.i_valid, self.i_ready = dut.i__valid, dut.i__ready
        self.i_payload = dut.i__payload
        self.o_valid, self.o_ready = dut.o__valid, dut.o__ready
        self.o_payload = dut.o__payload
        self.sim_seconds = 0.0

    def _read(self, handle, name: str, cycle: int):
        """Integer value of a port, or an error for X/Z (Icarus shows them, Verilator not)."""
        try:
            return int(handle.value)
        except ValueError:
            self.bench.errors.append(f"cycle {cycle}: {name} is {handle.value} (X or Z)")
            return 0

    async def reset(self):
        self.i_valid.value = 0
        # Driven from the start: a payload register that loads while valid is low would
        # otherwise carry an undriven input's X to the output.
        self.i_payload.value = 0
        self.o_ready.value = 0
        self.dut.rst.value = 1
        edge = RisingEdge(self.dut.clk)
        for _ in range(RESET_CYCLES):
            await edge
        self.dut.rst.value = 0

    async def run(self):
        edge = RisingEdge(self.dut.clk)
        read_only = ReadOnly()
        bench = self.bench
        t0 = time.perf_counter()
        last = (None, None, None)
        while not bench.done:
            await edge
            valid, payload, ready = now = bench.drive()
            # Writes cost more than the comparison: only ports whose value changes.
            if valid != last[0]:
                self.i_valid.value = valid
            if payload != last[1]:
                self.i_payload.value = payload
            if ready != last[2]:
                self.o_ready.value = ready
            last = now
            await read_only
            c = bench.cycle
            in_ready = self._read(self.i_ready, "i__ready", c)
            out_valid = self._read(self.o_valid, "o__valid", c)
            # Read every clock, valid or not: no output bit may be X or Z after reset.
            out_bits = self._read(self.o_payload, "o__payload", c)
            bench.sample(in_ready, out_valid, out_bits)
        self.sim_seconds = time.perf_counter() - t0

    def write_result(self):
        b = self.bench
        with open(self.spec["result"], "w") as f:
            json.dump({"outputs": b.outputs, "stats": b.stats, "errors": b.errors,
                       "sim_seconds": self.sim_seconds}, f)


@cocotb.test()
async def stream_case(dut):
    """Run the case named by ``$GAITCORE_STREAM_CASE`` and score every output."""
    with open(os.environ[CASE_ENV]) as f:
        spec = json.load(f)
    Clock(dut.clk, CLOCK_NS, unit="ns").start(start_high=False)
    tb = TB(dut, spec)
    await tb.reset()
    try:
        await tb.run()
    finally:
        tb.write_result()
    errors = tb.bench.errors
    assert not errors, f"{len(errors)} error(s), first: {errors[0]}"
