"""``gaitcore plot TARGET``: figures, one target per module.

A target module provides ``configure(parser)`` and ``run(args) -> int``, like a command;
add a target with one line in :data:`TARGETS`.
"""

from __future__ import annotations

import argparse
import importlib

# target -> (module, help)
TARGETS: dict[str, tuple[str, str]] = {
    "gait": ("gaitcore.cosim.experiments.straight_walk.gait_figure",
             "CoM and ankle trajectories and footprints of walks (paper 000, Fig. 14)"),
}


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="target", metavar="TARGET")
    sub.required = True
    for name, (module, help_) in TARGETS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        importlib.import_module(module).configure(p)
        p.set_defaults(_target_module=module)


def run(args) -> int:
    return importlib.import_module(args._target_module).run(args)
