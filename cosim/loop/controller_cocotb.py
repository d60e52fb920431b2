"""cocotb test: the controller's Verilog in closed loop with the MuJoCo plant.

Launched by :func:`gaitcore.cosim.loop.cocotb_run.run_job`, never by hand: the job file named by
``$GAITCORE_HIL_JOB`` says what to run (:func:`gaitcore.cosim.experiments.straight_walk.jobs.walk_job`); the result
goes to the file the job names.
"""

from __future__ import annotations

import json
import os

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import RisingEdge

from gaitcore.cosim.experiments.straight_walk.jobs import job_config, save_result, walk_job
from gaitcore.cosim.loop.cocotb_run import JOB_ENV, CocotbBus
from gaitcore.cosim.loop.hardware import HardwarePort


@cocotb.test()
async def closed_loop(dut):
    from gaitcore.hdl.controller import Controller

    job = json.loads(open(os.environ[JOB_ENV]).read())
    cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
    for name in ("obs__valid", "cmd__ready", "osc_cfg__valid", "learner_cfg__valid",
                 "load__valid", "dump_req__valid", "dump__ready", "start", "clear"):
        getattr(dut, name).value = 0
    dut.rst.value = 1
    for _ in range(3):
        await RisingEdge(dut.clk)
    dut.rst.value = 0
    await RisingEdge(dut.clk)
    component = Controller(ik_arch=job.get("ik_arch", "pipelined"))
    port = HardwarePort(CocotbBus(dut, component), job_config(job))
    result = await walk_job(port, job)
    save_result(job["result"], result)
