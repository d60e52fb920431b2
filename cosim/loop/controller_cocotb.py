"""cocotb test: the controller's Verilog in closed loop with a plant.

Launched by :func:`gaitcore.cosim.loop.cocotb_run.run_job`, never by hand: the job file
named by ``$GAITCORE_HIL_JOB`` says what to run (its ``module``, see
:mod:`gaitcore.cosim.loop.backends`); the result goes to the file the job names.
"""

from __future__ import annotations

import json
import os
import threading
import time
import traceback

import cocotb
from amaranth.lib import wiring
from cocotb.clock import Clock
from cocotb.triggers import RisingEdge
from cocotb.utils import get_sim_time

from gaitcore.cosim.loop.cocotb_bus import CocotbBus
from gaitcore.cosim.loop.cocotb_run import JOB_ENV
from gaitcore.cosim.loop.cores import job_core, job_module, job_port
from gaitcore.cosim.loop.results import save_result
from gaitcore.cosim.rtl.verilog import stream_members
from gaitcore.cosim.verify.simulators import CLOCK_NS, RESET_CYCLES


def exit_when_orphaned(poll_s: float = 0.5) -> None:
    """End this simulator process when the process that launched it is gone (killed): a
    job left running would go on writing the run folder beside the resumed run."""
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(3)

    threading.Thread(target=watch, daemon=True, name="orphan-watch").start()


@cocotb.test()
async def closed_loop(dut):
    exit_when_orphaned()
    job = json.loads(open(os.environ[JOB_ENV]).read())
    module = job_module(job)
    if not job.get("own_clock"):
        # Otherwise the toplevel runs its own clock (simulators.clocked_top).
        Clock(dut.clk, CLOCK_NS, unit="ns", impl="gpi").start()
    component = job_core(module, job)
    streams = stream_members(component)
    for name, member in component.signature.members.items():
        # The strobes and host-held inputs start low (the port sets what it holds).
        if member.is_port and member.flow == wiring.In and name not in streams:
            getattr(dut, name).value = 0
    for name, role in stream_members(component).items():
        getattr(dut, f"{name}__{'valid' if role == 'sink' else 'ready'}").value = 0
    dut.rst.value = 1
    for _ in range(RESET_CYCLES):
        await RisingEdge(dut.clk)
    dut.rst.value = 0
    await RisingEdge(dut.clk)
    bus = CocotbBus(dut, component)
    port = job_port(module, bus, job)
    t0 = get_sim_time("ns")
    try:
        result = await module.run(port, job)
        # What the job cost the simulator: clocks run and the bus's Python wake-ups.
        result = dict(result, sim_clocks=int((get_sim_time("ns") - t0) // CLOCK_NS),
                      wakeups=bus.wakeups)
    except Exception as exc:
        # The launcher reports it (the simulator's own log holds the traceback too).
        save_result(job["result"], {"error": f"{type(exc).__name__}: {exc}",
                                    "traceback": traceback.format_exc()})
        raise
    save_result(job["result"], result)
