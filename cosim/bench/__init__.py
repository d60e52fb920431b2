"""Benchmarks (``gaitcore bench NAME``), one module each, and what they share.

A benchmark module provides ``configure(parser)`` (its own options, if any) and
``run(args) -> dict``; the dict's keys are the stable names that the issues give
(``atan2_max_err_deg``, ``sim_cycles_per_s``, ...).  Speed figures are measured side by side
in one run and reported as rates or ratios, never asserted in timed tests.  A benchmark is
added with a module here and one line in :data:`BENCHES`.
"""

from __future__ import annotations

import datetime
import os
# By name: the submodule gaitcore.cosim.bench.platform takes the name `platform` here.
from platform import machine, processor, python_version

__all__ = ["BENCHES", "machine_info"]

# name -> (module, help)
BENCHES: dict[str, tuple[str, str]] = {
    "cordic": ("gaitcore.cosim.bench.cordic",
               "CORDIC accuracy, latency, throughput and simulator speed"),
    "oscillator": ("gaitcore.cosim.bench.oscillator",
                   "gait oscillator cycles per sample, error against the float model, area"),
    "ik": ("gaitcore.cosim.bench.ik",
           "leg IK accuracy vs the float model, cycles per leg and update, area"),
    "learner": ("gaitcore.cosim.bench.learner",
                "RL core cycles per update and trace cost, error bounds, grid-field run"),
    "lwpr": ("gaitcore.cosim.bench.lwpr",
             "bit-true LWPR beside the float model (balance traces, cross function), "
             "clock plan"),
    "loop": ("gaitcore.cosim.bench.loop",
             "closed loop: real-time factor of every controller backend, side by side"),
    "sim": ("gaitcore.cosim.bench.sim",
            "MuJoCo robot walking with the training platform: real-time factor"),
    "platform": ("gaitcore.cosim.bench.platform",
                 "training platform following the walking robot: tracking error, rope "
                 "slack, cost per tick (ideal and camera)"),
}


def machine_info() -> dict:
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": python_version(),
        "machine": machine(),
        "processor": processor() or machine(),
        "cpus": os.cpu_count(),
    }
