"""``gaitcore bench NAME``: benchmarks, each printing its figures and writing them as JSON.

A benchmark module provides ``configure(parser)`` (optional extra options) and
``run(args) -> dict``; the dict's keys are the stable names that the issues give
(``atan2_max_err_deg``, ``sim_cycles_per_s``, ...).  Speed figures are measured side by side
in one run and reported as rates or ratios, never asserted in timed tests.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import platform
import sys

from gaitcore.files import atomic_write_json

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
    "loop": ("gaitcore.cosim.bench.loop",
             "closed loop: real-time factor of every controller backend, side by side"),
    "sim": ("gaitcore.cosim.bench.sim",
            "MuJoCo robot walking with the training platform: real-time factor"),
    "platform": ("gaitcore.cosim.bench.platform",
                 "training platform following the walking robot: tracking error, rope "
                 "slack, cost per tick (ideal and camera)"),
}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", nargs="?", choices=sorted(BENCHES), metavar="NAME",
                        help="benchmark to run: " + ", ".join(sorted(BENCHES)))
    parser.add_argument("--json", metavar="FILE", help="also write the figures to FILE")
    parser.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    parser.add_argument("--quick", action="store_true",
                        help="fewer samples (for smoke tests); figures are less tight")
    # Benchmark-specific options are parsed by the benchmark from the rest.
    parser.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)


def machine_info() -> dict:
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpus": __import__("os").cpu_count(),
    }


def run(args) -> int:
    if args.list or not args.name:
        for name, (_, help_) in sorted(BENCHES.items()):
            print(f"{name:12s} {help_}")
        return 0 if args.list else 2
    module = importlib.import_module(BENCHES[args.name][0])
    # Common options may also follow the benchmark's name: `gaitcore bench sim --quick`.
    sub = argparse.ArgumentParser(prog=f"gaitcore bench {args.name}")
    sub.add_argument("--json", metavar="FILE", default=args.json,
                     help="also write the figures to FILE")
    sub.add_argument("--quick", action="store_true", default=args.quick,
                     help="fewer samples (for smoke tests)")
    if hasattr(module, "configure"):
        module.configure(sub)
    extra = sub.parse_args(args.rest)
    args.json = extra.json
    figures = module.run(extra)
    result = {"bench": args.name, "machine": machine_info(), **figures}
    if args.json:
        atomic_write_json(args.json, result)
        print(f"wrote {args.json}", file=sys.stderr)
    else:
        json.dump(result, sys.stdout, indent=2)
        print()
    return 0
