"""The cocotb twin of :class:`gaitcore.cosim.loop.hardware.AmaranthBus`.

:class:`CocotbBus` drives a core's generated Verilog through its cocotb handle
(``<port>__valid`` etc.), payloads packed from the component's signature.  It wakes on the
handshake edges (``await RisingEdge(valid)`` while the core computes), not on every clock.
"""

from __future__ import annotations

from cocotb.triggers import ReadOnly, RisingEdge
from cocotb.utils import get_sim_time

from gaitcore.cosim.rtl.verilog import stream_members
from gaitcore.cosim.verify.payload import PayloadCodec, as_index_dicts, as_lists
from gaitcore.cosim.verify.simulators import CLOCK_NS

__all__ = ["CocotbBus"]


class CocotbBus:
    """Bus over the cocotb handle of the controller's Verilog (``<port>__valid`` etc.)."""

    def __init__(self, dut, component):
        self.dut = dut
        #: Awaits of simulator triggers so far (each one a return into the simulator).
        self.wakeups = 0
        self._codec = {}
        for name in stream_members(component):
            self._codec[name] = PayloadCodec.from_layout(
                getattr(component, name).payload.shape())

    def now(self) -> int:
        """Clock periods of simulated time so far (an edge's count, read at the edge)."""
        return int(get_sim_time("ns") // CLOCK_NS)

    def _h(self, port: str, part: str):
        return getattr(self.dut, f"{port}__{part}")

    async def put(self, name: str, payload: dict) -> None:
        self._h(name, "payload").value = self._codec[name].pack(as_index_dicts(payload), name)
        self._h(name, "valid").value = 1
        while True:
            await ReadOnly()
            ready = int(self._h(name, "ready").value)
            await RisingEdge(self.dut.clk)
            self.wakeups += 2
            if ready:
                break
        self._h(name, "valid").value = 0

    async def get(self, name: str) -> dict:
        valid = self._h(name, "valid")
        self._h(name, "ready").value = 1
        await ReadOnly()
        self.wakeups += 2
        while not int(valid.value):
            await RisingEdge(valid)
            await ReadOnly()
            self.wakeups += 2
        bits = int(self._h(name, "payload").value)
        await RisingEdge(self.dut.clk)
        self._h(name, "ready").value = 0
        return as_lists(self._codec[name].unpack(bits))

    def set(self, name: str, value: int) -> None:
        sig = getattr(self.dut, name)
        sig.value = int(value) & ((1 << len(sig)) - 1)

    async def read(self, name: str) -> int:
        """A level output as it stands (settled), then one clock."""
        await ReadOnly()
        value = int(getattr(self.dut, name).value)
        await RisingEdge(self.dut.clk)
        self.wakeups += 2
        return value

    async def pulse(self, name: str) -> None:
        getattr(self.dut, name).value = 1
        await RisingEdge(self.dut.clk)
        self.wakeups += 1
        getattr(self.dut, name).value = 0
