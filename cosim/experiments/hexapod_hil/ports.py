"""The hexapod controller behind one port, on a model or in hardware.

A port has two coroutines, the core's two transactions: ``tick(event, s, r, y, theta) ->
HexTick`` (``obs`` in, ``cmd`` out) and ``table(write, leg, s, q) -> TableRow`` (a Q-table
row between ticks).  :class:`HexModelPort` is the bit-true model
(:class:`~gaitcore.golden.hexapod.controller.BitTrueHexapodController`); :class:`HexPort`
is the core (:class:`~gaitcore.hdl.hexapod.controller.HexapodController`) over a bus
(:mod:`gaitcore.cosim.loop.hardware`), which runs the bit-true model beside it on the same
words and compares every word the core answers: the loop goes on with the core's.
"""

from __future__ import annotations

import numpy as np

from gaitcore.golden.hexapod.controller import BitTrueHexapodController, HexTick, TableRow
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.learning import N_STATES

__all__ = ["HexModelPort", "HexPort", "load_tables", "dump_tables"]


class HexModelPort:
    """The bit-true model behind the port interface (``fixed``)."""

    kind = "fixed"

    def __init__(self, model: BitTrueHexapodController):
        self.model = model

    async def tick(self, event, s, r, y, theta) -> HexTick:
        return self.model.tick(event, s, r, y, theta)

    async def table(self, write, leg, s, q=(0, 0)) -> TableRow:
        return self.model.table(write, leg, s, q)


class HexPort:
    """The core over ``bus``, every answer checked against ``shadow`` (the bit-true model
    fed the same words).

    Attributes
    ----------
    ticks, mismatches : int
        Ticks and table commands so far; answers that differed from the model's.
    first_mismatch : dict or None
        Where the first difference was (``tick`` or ``table`` count) and the two words.
    tick_cycles : list of int
        Clocks from ``obs`` taken to ``cmd`` taken, per tick.
    """

    kind = "hardware"

    def __init__(self, bus, shadow: BitTrueHexapodController):
        self.bus, self.shadow = bus, shadow
        self.ticks = self.tables = self.mismatches = 0
        self.first_mismatch: dict | None = None
        self.tick_cycles: list[int] = []

    def _check(self, where: dict, got, want) -> None:
        diff = {k: [_plain(a), _plain(b)] for k, a, b in zip(got._fields, got, want)
                if _plain(a) != _plain(b)}
        if diff:
            self.mismatches += 1
            if self.first_mismatch is None:
                self.first_mismatch = {**where, **diff}

    async def tick(self, event, s, r, y, theta) -> HexTick:
        want = self.shadow.tick(event, s, r, y, theta)
        await self.bus.put("obs", {"event": int(event), "s": int(s),
                                   "r": [int(c) for c in r], "y": int(y),
                                   "theta": int(theta)})
        taken = self.bus.now()
        p = await self.bus.get("cmd")
        self.tick_cycles.append(self.bus.now() - taken)
        got = HexTick(tuple(int(v) for v in p["goals"]),
                      *(int(p[k]) for k in ("unreachable", "actions", "forward", "lateral",
                                            "turn", "sample")),
                      *(bool(p[k]) for k in ("walking", "decided", "refused")))
        self._check({"tick": self.ticks}, got, want)
        self.ticks += 1
        return got

    async def table(self, write, leg, s, q=(0, 0)) -> TableRow:
        want = self.shadow.table(write, leg, s, q)
        await self.bus.put("table_cmd", {"write": int(write), "leg": int(leg), "s": int(s),
                                         "q": [int(c) for c in q]})
        p = await self.bus.get("table_row")
        got = TableRow(tuple(int(v) for v in p["q"]), bool(p["error"]))
        self._check({"table": self.tables}, got, want)
        self.tables += 1
        return got


def _plain(v):
    return list(v) if isinstance(v, (tuple, list, np.ndarray)) else v


async def load_tables(port, tables) -> None:
    """Write six Q-tables (6, 64, 2 codes) into the port's learners, row by row."""
    t = np.asarray(tables, dtype=np.int64)
    if t.shape != (len(LEGS), N_STATES, 2):
        raise ValueError(f"tables must have shape {(len(LEGS), N_STATES, 2)}, got {t.shape}")
    for leg in range(len(LEGS)):
        for s in range(N_STATES):
            await port.table(1, leg, s, [int(v) for v in t[leg, s]])


async def dump_tables(port) -> np.ndarray:
    """The six Q-tables (6, 64, 2 codes), read row by row."""
    return np.array([[list((await port.table(0, leg, s)).q) for s in range(N_STATES)]
                     for leg in range(len(LEGS))], dtype=np.int64)
