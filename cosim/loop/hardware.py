"""The top-level controller core behind the closed loop's port interface.

:class:`HardwarePort` speaks to the core's ports through a small *bus* with three
coroutines (``put`` a stream transaction, ``get`` one, ``pulse`` a strobe, ``read`` a level
output), so the same port drives the Amaranth simulator (:class:`AmaranthBus`) and the
generated Verilog under cocotb (:class:`gaitcore.cosim.loop.cocotb_bus.CocotbBus`); ``set``
holds a level input.  Either way Python wakes once per transaction, never once per clock.
"""

from __future__ import annotations

import numpy as np
from amaranth.hdl import Const, Module, Signal
from amaranth.lib import data

from gaitcore.cosim.verify.learner import register_writes
from gaitcore.cosim.verify.simulators import simulate
from gaitcore.golden.controller import ControllerConfig, TickOut, osc_image
from gaitcore.golden.gait_bittrue import POS
from gaitcore.golden.learner import PARAM_FMT, Q_FMT, Kind
from gaitcore.hdl.controller import Controller
from gaitcore.hdl.learner import Reg

__all__ = ["HardwarePort", "AmaranthBus", "run_in_amaranth", "run_core_in_amaranth"]

# Clocks the learner's clear may take: one table word each (the sequential learner has one
# value per word), with room to spare.
_CLEAR_CLOCKS = 4096


class HardwarePort:
    """Closed-loop port of a :class:`gaitcore.hdl.controller.Controller`.

    Parameters
    ----------
    bus : AmaranthBus or CocotbBus
    config : ControllerConfig
        Written into the core by :meth:`configure`.
    """

    def __init__(self, bus, config: ControllerConfig):
        self.bus = bus
        self.config = config
        self._osc_cfg = osc_image(config.gait)
        self._last = None
        #: Clocks from ``obs`` taken to ``cmd`` taken, one entry per :meth:`tick` while
        #: ``keep_tick_cycles`` (a training run of 10^6 ticks turns it off).
        self.tick_cycles: list[int] = []
        self.keep_tick_cycles = True

    async def configure(self, seed: bool = True) -> None:
        self.bus.set("stride", POS.to_int(self.config.gait.stride))
        self.bus.set("lift", POS.to_int(self.config.gait.lift_gait))
        await self.bus.put("osc_cfg", self._osc_cfg)
        for addr, value in register_writes(self.config.learner):
            await self.bus.put("learner_cfg", {"addr": addr, "data": value})
        if seed:
            await self.bus.put("learner_cfg", {"addr": Reg.SEED,
                                               "data": self.config.lfsr_seed})

    async def set_epsilon(self, epsilon: float) -> None:
        await self.bus.put("learner_cfg", {"addr": Reg.EPSILON,
                                           "data": PARAM_FMT.to_int(epsilon)})

    async def load_table(self, q_codes) -> None:
        q = np.asarray(q_codes, dtype=np.int64)
        Q_FMT.check_code(q, "Q-table")
        for s, row in enumerate(q):
            await self.bus.put("load", {"s": s, "q": [int(v) for v in row]})

    async def dump_table(self) -> np.ndarray:
        rows = []
        for s in range(self.config.learner_config.n_states):
            await self.bus.put("dump_req", {"s": s})
            p = await self.bus.get("dump")
            rows.append(list(p["q"]))
        return np.array(rows, dtype=np.int64)

    async def begin_episode(self) -> None:
        await self.bus.pulse("start")

    async def clear(self) -> None:
        """The ``clear`` strobe: empty table and traces, the timer restarts, flags clear.
        Returns once the learner has run it (its flags clear last, after the table)."""
        await self.bus.pulse("clear")
        for _ in range(_CLEAR_CLOCKS):
            if not await self.read_error():
                return
        raise RuntimeError(f"the error flags did not clear within {_CLEAR_CLOCKS} clocks "
                           "of the clear strobe")

    async def write_learner_cfg(self, addr: int, data: int) -> None:
        """A raw learner register write."""
        await self.bus.put("learner_cfg", {"addr": int(addr), "data": int(data)})

    async def write_osc_cfg(self, image: dict) -> None:
        """A raw oscillator register image (the core waits for an idle oscillator to take
        a good one; it takes a bad one at once)."""
        await self.bus.put("osc_cfg", {k: int(v) for k, v in image.items()})

    async def read_error(self) -> int:
        """The sticky error flags (one clock)."""
        return await self.bus.read("error")

    async def tick(self, state: int, event: Kind) -> TickOut:
        await self.bus.put("obs", {"state": int(state), "event": int(event)})
        taken = self.bus.now()
        p = await self.bus.get("cmd")
        # Clocks from the edge that took obs to the edge that took cmd, per tick.
        if self.keep_tick_cycles:
            self.tick_cycles.append(self.bus.now() - taken)
        goals = np.array(list(p["goals"]), dtype=np.int64)
        decided = bool(p["decided"])
        return TickOut(goals, bool(p["walking"]), decided,
                       int(p["state"]) if decided else -1,
                       int(p["action"]) if decided else -1, bool(p["explored"]),
                       bool(p["unreachable"]))


class AmaranthBus:
    """Bus over an Amaranth simulator testbench context."""

    def __init__(self, ctx, dut, cycle=None):
        self.ctx, self.dut, self.cycle = ctx, dut, cycle

    def now(self) -> int:
        """Clock edges so far (the counter :func:`run_in_amaranth` runs beside the core)."""
        return int(self.ctx.get(self.cycle)) if self.cycle is not None else 0

    async def put(self, name: str, payload: dict) -> None:
        ctx, s = self.ctx, getattr(self.dut, name)
        ctx.set(s.payload, payload)
        ctx.set(s.valid, 1)
        await ctx.tick().until(s.ready)
        ctx.set(s.valid, 0)

    async def get(self, name: str) -> dict:
        ctx, s = self.ctx, getattr(self.dut, name)
        ctx.set(s.ready, 1)
        payload, = await ctx.tick().sample(s.payload).until(s.valid)
        ctx.set(s.ready, 0)
        return _plain(payload)

    def set(self, name: str, value: int) -> None:
        self.ctx.set(getattr(self.dut, name), value)

    async def read(self, name: str) -> int:
        """A level output as it stands, then one clock (as :class:`CocotbBus` does)."""
        value = self.ctx.get(getattr(self.dut, name))
        await self.ctx.tick()
        return int(value)

    async def pulse(self, name: str) -> None:
        ctx, sig = self.ctx, getattr(self.dut, name)
        ctx.set(sig, 1)
        await ctx.tick()
        ctx.set(sig, 0)


def _plain(value):
    """A sampled payload (struct and array constants) as plain dicts, lists and ints."""
    if isinstance(value, (data.View, data.Const)):
        layout = data.Layout.cast(value.shape())
        if isinstance(layout, data.ArrayLayout):
            return [_plain(value[k]) for k in range(layout.length)]
        return {name: _plain(value[name]) for name, _ in layout}
    if isinstance(value, Const):
        return value.value
    return int(value)


def run_core_in_amaranth(dut, make_port, body, *, vcd: str | None = None,
                         configure: bool = False):
    """Run ``await body(port)`` in the Amaranth simulator on the core ``dut``, the port
    ``make_port(bus)`` over an :class:`AmaranthBus` (configured first if ``configure``);
    return its result."""
    top = Module()
    top.submodules.dut = dut
    cycle = Signal(48, name="cycle")
    top.d.sync += cycle.eq(cycle + 1)
    out = {}

    async def testbench(ctx):
        port = make_port(AmaranthBus(ctx, dut, cycle))
        if configure:
            await port.configure()
        out["result"] = await body(port)

    simulate(top, testbench, vcd=vcd or None)
    return out["result"]


def run_in_amaranth(config: ControllerConfig, body, *, ik_arch: str = "pipelined",
                    vcd: str | None = None, configure: bool = True):
    """Elaborate the controller, configure it (unless ``body`` does), and run
    ``await body(port)`` in the Amaranth simulator; return its result."""
    dut = Controller(ik_arch=ik_arch, learner_config=config.learner_config,
                     ik_config=config.ik)
    return run_core_in_amaranth(dut, lambda bus: HardwarePort(bus, config), body, vcd=vcd,
                                configure=configure)
