"""cocotb testbench of the learner core: the cocotb backend of :mod:`gaitcore.cosim.verify.learner`.

Launched by :func:`gaitcore.cosim.verify.learner.run_cocotb`, never by hand.  The scenario file
named by ``$GAITCORE_LEARNER_CASE`` holds the operations, the payload layouts of every
stream and the answers the bit-true model gave; :class:`TB` plays the operations
(:class:`Driver`), collects what the core answers (:class:`Monitor`), compares each answer
in order with the model's (:class:`Scoreboard`) and writes a result file.

Timing follows the harness's stream bench: inputs change right after a rising edge, the
handshake is sampled in the read-only phase (settled, the same on Icarus and Verilator), and
the bench only wakes for the clocks a transaction needs.
"""

from __future__ import annotations

import json
import os

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge

from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.cosim.verify.simulators import CLOCK_NS, RESET_CYCLES

CASE_ENV = "GAITCORE_LEARNER_CASE"


def _int(handle) -> int:
    return int(handle.value.to_unsigned()) if len(handle) > 1 else int(handle.value)


class Driver:
    """Puts transactions on the input streams and strobes; counts clock cycles."""

    def __init__(self, dut, codecs: dict):
        self.dut = dut
        self.codecs = codecs
        self.cycle = 0
        self.edge = RisingEdge(dut.clk)
        self.read_only = ReadOnly()

    async def clock(self, n: int = 1):
        for _ in range(n):
            await self.edge
        self.cycle += n

    async def put(self, port: str, fields: dict) -> int:
        """Offer one payload; return the cycle of the transfer.  ``valid`` stays high."""
        getattr(self.dut, f"{port}__payload").value = self.codecs[port].pack(fields, port)
        getattr(self.dut, f"{port}__valid").value = 1
        ready = getattr(self.dut, f"{port}__ready")
        while True:
            await self.read_only
            taken = _int(ready)
            now = self.cycle
            await self.clock()
            if taken:
                return now

    def idle(self, port: str):
        getattr(self.dut, f"{port}__valid").value = 0

    async def strobe(self, name: str, cycles: int):
        getattr(self.dut, name).value = 1
        await self.clock(cycles)
        getattr(self.dut, name).value = 0

    async def wait_idle(self):
        while True:
            await self.read_only
            busy = _int(self.dut.busy)
            await self.clock()
            if not busy:
                return


class Monitor:
    """Takes one transfer from an output stream (``ready`` high until it comes)."""

    def __init__(self, driver: Driver, codecs: dict):
        self.driver = driver
        self.codecs = codecs

    async def take(self, port: str) -> dict:
        dut = self.driver.dut
        getattr(dut, f"{port}__ready").value = 1
        valid = getattr(dut, f"{port}__valid")
        payload = getattr(dut, f"{port}__payload")
        while True:
            await self.driver.read_only
            got = self.codecs[port].unpack(_int(payload)) if _int(valid) else None
            await self.driver.clock()
            if got is not None:
                getattr(dut, f"{port}__ready").value = 0
                return got


class Scoreboard:
    """In-order comparison of the core's answers with the bit-true model's."""

    def __init__(self, expected: list):
        self.expected = [tuple(e) if not isinstance(e[0], list) else (tuple(e[0]), e[1])
                         for e in expected]
        self.got: list = []
        self.errors: list[str] = []

    def add(self, answer: tuple, op_index: int):
        k = len(self.got)
        self.got.append(answer)
        if k >= len(self.expected):
            self.errors.append(f"op {op_index}: extra answer {answer}")
        elif answer != self.expected[k]:
            self.errors.append(f"op {op_index}: answer {answer}, model {self.expected[k]}")


class TB:
    def __init__(self, dut, spec: dict):
        self.dut = dut
        self.spec = spec
        codecs = {k: PayloadCodec.from_json(v) for k, v in spec["codecs"].items()}
        self.driver = Driver(dut, codecs)
        self.monitor = Monitor(self.driver, codecs)
        self.scoreboard = Scoreboard(spec["expected"])
        self.n_actions = spec["n_actions"]
        self.exp_cycles: list[int] = []

    async def reset(self):
        d = self.dut
        for port in ("action_req", "exp", "load", "dump_req", "cfg"):
            getattr(d, f"{port}__valid").value = 0
        for port in ("action", "dump"):
            getattr(d, f"{port}__ready").value = 0
        d.clear.value = 0
        d.restart.value = 0
        d.tick.value = 0
        d.rst.value = 1
        await self.driver.clock(RESET_CYCLES)
        d.rst.value = 0

    def _row(self, got: dict) -> tuple:
        return tuple(int(got["q"][str(a)]) for a in range(self.n_actions))

    async def run(self):
        drv, mon, sb = self.driver, self.monitor, self.scoreboard
        ops = self.spec["ops"]
        for k, op in enumerate(ops):
            kind = op[0]
            following = ops[k + 1][0] if k + 1 < len(ops) else None
            if kind == "cfg":
                await drv.put("cfg", {"addr": op[1], "data": op[2]})
                drv.idle("cfg")
            elif kind == "clear":
                await drv.strobe("clear", 1)
                await drv.wait_idle()
            elif kind == "restart":
                await drv.strobe("restart", 1)
            elif kind == "tick":
                await drv.strobe("tick", op[1])
            elif kind == "exp":
                s, a, kd, sn, an, r, term = op[1:]
                self.exp_cycles.append(await drv.put("exp", {
                    "s": s, "a": a, "kind": kd, "s_next": sn, "a_next": an, "r": r,
                    "terminal": term}))
                if following != "exp":
                    drv.idle("exp")
            elif kind == "act":
                await drv.put("action_req", {"s": op[1]})
                drv.idle("action_req")
                got = await mon.take("action")
                sb.add((got["a"], bool(got["explored"]), bool(got["error"])), k)
            elif kind == "load":
                await drv.put("load", {"s": op[1], "q": {str(a): v for a, v in
                                                         enumerate(op[2])}})
                drv.idle("load")
            elif kind == "dump":
                await drv.put("dump_req", {"s": op[1]})
                drv.idle("dump_req")
                got = await mon.take("dump")
                sb.add((self._row(got), bool(got["error"])), k)
        await drv.wait_idle()
        self.error = _int(self.dut.error)
        self.cycles = drv.cycle
        self.table = []
        for s in range(self.spec["n_states"]):
            await drv.put("dump_req", {"s": s})
            drv.idle("dump_req")
            self.table.append(list(self._row(await mon.take("dump"))))

    def write_result(self):
        sb = self.scoreboard
        if len(sb.got) < len(sb.expected):
            sb.errors.append(f"{len(sb.expected) - len(sb.got)} answers missing")
        with open(self.spec["result"], "w") as f:
            json.dump({"answers": [list(a) for a in sb.got], "errors": sb.errors,
                       "exp_cycles": self.exp_cycles, "error": self.error,
                       "cycles": self.cycles, "table": self.table}, f)


@cocotb.test()
async def learner_case(dut):
    """Play the scenario named by ``$GAITCORE_LEARNER_CASE`` and score every answer."""
    with open(os.environ[CASE_ENV]) as f:
        spec = json.load(f)
    Clock(dut.clk, CLOCK_NS, unit="ns").start(start_high=False)
    tb = TB(dut, spec)
    await tb.reset()
    await tb.run()
    tb.write_result()
    assert not tb.scoreboard.errors, "; ".join(tb.scoreboard.errors[:8])
