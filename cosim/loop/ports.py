"""Controller ports: every backend of the paper 000 controller behind one interface.

A port has the coroutines ``configure()``, ``set_epsilon(e)``, ``load_table(q)``,
``dump_table()``, ``begin_episode()`` and ``tick(state, event) -> TickOut``, and for raw
configuration words ``write_learner_cfg(addr, data)``, ``write_osc_cfg(image)`` and
``clear()`` and ``read_error()`` (the sticky :class:`~gaitcore.golden.controller.ControllerError` flags).  The models
(:class:`ModelPort`) answer at once, so a job that uses only them runs through
:func:`run_sync`; the hardware ports (:mod:`.hardware`) await the core's transactions in
the Amaranth simulator or under cocotb.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gaitcore.golden.controller import BitTrueController, ControllerConfig, FloatController
from gaitcore.golden.learner import Q_FMT, Kind

__all__ = ["BACKENDS", "MODEL_BACKENDS", "HARDWARE_BACKENDS", "ModelPort", "load_table", "run_sync"]

#: The model behind each model backend.
MODEL_BACKENDS = {"fixed": BitTrueController, "float": FloatController}
#: The controller core in the Amaranth simulator, or its Verilog under cocotb.
HARDWARE_BACKENDS = ("amaranth", "icarus", "verilator")
#: Every backend a closed-loop job runs on.
BACKENDS = ("float", "fixed", *HARDWARE_BACKENDS)


class ModelPort:
    """A model controller (``float`` or ``fixed``) behind the port interface."""

    def __init__(self, kind: str, config: ControllerConfig):
        if kind not in MODEL_BACKENDS:
            raise ValueError(f"backend must be one of {sorted(MODEL_BACKENDS)} here, "
                             f"got {kind!r}")
        self.kind = kind
        self.controller = MODEL_BACKENDS[kind](config)

    @property
    def learner(self):
        return self.controller.learner

    async def configure(self) -> None:
        """The model was configured on creation (the hardware ports write registers)."""

    async def set_epsilon(self, epsilon: float) -> None:
        self.learner.set_params(replace(self.learner.params, epsilon=epsilon))

    async def load_table(self, q_codes) -> None:
        load_table(self.learner, self.kind, q_codes)

    async def dump_table(self) -> np.ndarray:
        return self.q_codes()

    async def begin_episode(self) -> None:
        self.controller.begin_episode()

    async def tick(self, state: int, event: Kind):
        return self.controller.tick(state, event)

    async def clear(self) -> None:
        self.controller.clear()

    async def write_learner_cfg(self, addr: int, data: int) -> None:
        self.controller.write_learner_cfg(addr, data)

    async def write_osc_cfg(self, image: dict) -> None:
        self.controller.write_osc_cfg(image)

    async def read_error(self) -> int:
        return int(self.controller.error)

    def q_codes(self) -> np.ndarray:
        """The Q-table as integer codes (the float model's values are quantised)."""
        q = np.asarray(self.controller.learner.q)
        return q.astype(np.int64) if np.issubdtype(q.dtype, np.integer) else Q_FMT.to_int(q)


def load_table(learner, kind: str, q_codes) -> None:
    """Load a Q-table of codes into a model's learner (``kind`` "fixed": the codes; "float":
    their values)."""
    q = np.asarray(q_codes, dtype=np.int64)
    Q_FMT.check_code(q, "Q-table")
    if kind == "fixed":
        learner.load_table(q)
    else:
        learner.q = Q_FMT.to_float(q)


def run_sync(coro):
    """Run a coroutine that never really suspends (the model ports) to completion."""
    try:
        coro.send(None)
    except StopIteration as stop:
        return stop.value
    coro.close()
    raise RuntimeError("a model port suspended: use an event loop or a simulator")
