"""The cores ``gaitcore verilog`` knows: name -> factory of the default configuration.

Entries are ``"module:factory"`` strings, imported only when the core is asked for, so a
core that fails to import or elaborate breaks only itself.  Each core is emitted as Verilog
module ``gaitcore_<name>``.  Add a core with one line here.
"""

from __future__ import annotations

import importlib

from amaranth.lib import wiring

__all__ = ["CORES", "module_name", "load_core", "check_names"]

CORES: dict[str, str] = {
    "controller": "gaitcore.hdl.controller:default_core",
    "controller_heading": "gaitcore.hdl.controller:heading_core",
    "cordic": "gaitcore.hdl.cordic:default_core",
    "cordic_iterative": "gaitcore.hdl.cordic:iterative_core",
    "isqrt": "gaitcore.hdl.isqrt:default_core",
    "oscillator": "gaitcore.hdl.oscillator:default_core",
    "ik": "gaitcore.hdl.ik:default_core",
    "ik_iterative": "gaitcore.hdl.ik:iterative_core",
    "hexapod_leg_ik": "gaitcore.hdl.hexapod.leg_ik:default_core",
    "hexapod_learners": "gaitcore.hdl.hexapod.learners:default_core",
    "hexapod_nav": "gaitcore.hdl.hexapod.navigation:default_core",
    "hexapod_gait": "gaitcore.hdl.hexapod.gait:default_core",
    "hexapod_controller": "gaitcore.hdl.hexapod.controller:default_core",
    "learner": "gaitcore.hdl.learner:default_core",
    "learner_sequential": "gaitcore.hdl.learner:sequential_core",
    "pitch": "gaitcore.hdl.pitch:default_core",
    "lwpr": "gaitcore.hdl.lwpr:default_core",
    "balance": "gaitcore.hdl.balance:default_core",
    "push_controller": "gaitcore.hdl.push:default_core",
    "push_controller_lateral": "gaitcore.cosim.experiments.push_recovery.jobs:lateral_core",
    "field_controller": "gaitcore.cosim.experiments.push_recovery.field_hw:default_core",
}


def module_name(core: str) -> str:
    """The Verilog module name of a registered core."""
    check_names([core])
    return f"gaitcore_{core}"


def check_names(names) -> list[str]:
    """Return ``names`` as a list, or raise ``ValueError`` listing the valid core names."""
    names = list(names)
    unknown = [n for n in names if n not in CORES]
    if unknown:
        raise ValueError(f"CORE: unknown core {', '.join(map(repr, unknown))}; valid cores: "
                         f"{', '.join(sorted(CORES))}")
    return names


def load_core(core: str) -> wiring.Component:
    """Build the default configuration of a registered core."""
    check_names([core])
    module_path, _, factory = CORES[core].partition(":")
    module = importlib.import_module(module_path)
    component = getattr(module, factory)()
    if not isinstance(component, wiring.Component):
        raise TypeError(f"core {core}: {CORES[core]} returned {component!r}, "
                        f"not a wiring.Component")
    return component
