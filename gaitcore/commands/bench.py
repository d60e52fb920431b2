"""``gaitcore bench NAME``: run a benchmark (:mod:`gaitcore.cosim.bench`), print its figures
and optionally write them as JSON."""

from __future__ import annotations

import argparse
import importlib
import json
import sys

from gaitcore.cosim.bench import BENCHES, machine_info
from gaitcore.files import atomic_write_json

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", nargs="?", choices=sorted(BENCHES), metavar="NAME",
                        help="benchmark to run: " + ", ".join(sorted(BENCHES)))
    parser.add_argument("--json", metavar="FILE", help="also write the figures to FILE")
    parser.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    parser.add_argument("--quick", action="store_true",
                        help="fewer samples (for smoke tests); figures are less tight")
    # Benchmark-specific options are parsed by the benchmark from the rest.
    parser.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)


def run(args) -> int:
    if args.list or not args.name:
        for name, (_, help_) in sorted(BENCHES.items()):
            print(f"{name:12s} {help_}")
        return 0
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
