"""A hardware port held to the bit-true model at every tick (the shadow).

:class:`ShadowedPort` drives a hardware port (:mod:`.hardware`) and a ``fixed``
:class:`gaitcore.cosim.loop.ports.ModelPort` with the same transactions and stops at the
first difference: every tick's output (the twelve servo goals, walking, the decision, its
state, action and whether it explored, the reach flag) and the Q-table whenever it is read.
A long run on the hardware is thus checked as it goes, not afterwards, and the shadow's
learner holds the state a checkpoint needs (its LFSR, timer and traces), which the hardware
exposes only through its ports.
"""

from __future__ import annotations

import numpy as np

from gaitcore.cosim.loop.ports import ModelPort

__all__ = ["ShadowedPort", "ShadowMismatch"]


class ShadowMismatch(AssertionError):
    """The hardware and the bit-true model parted: where, and the two values."""


class ShadowedPort:
    """A hardware port and its bit-true shadow, behind the port interface.

    Parameters
    ----------
    port : HardwarePort
        The core (Amaranth simulator, or its Verilog under cocotb).
    shadow : ModelPort
        A ``fixed`` model with the same controller configuration.

    Attributes
    ----------
    ticks : int
        Ticks checked so far (the position a mismatch is reported at).
    """

    def __init__(self, port, shadow: ModelPort):
        if shadow.kind != "fixed":
            raise ValueError(f"the shadow must be the bit-true model ('fixed'), got "
                             f"{shadow.kind!r}")
        self.port, self.shadow = port, shadow
        self.ticks = 0
        self.episode_ticks = 0

    @property
    def learner(self):
        """The shadow's learner (the hardware's equal, readable)."""
        return self.shadow.learner

    async def configure(self) -> None:
        await self.port.configure()
        await self.shadow.configure()

    async def set_epsilon(self, epsilon: float) -> None:
        await self.port.set_epsilon(epsilon)
        await self.shadow.set_epsilon(epsilon)

    async def load_table(self, q_codes) -> None:
        await self.port.load_table(q_codes)
        await self.shadow.load_table(q_codes)

    async def dump_table(self) -> np.ndarray:
        q = np.asarray(await self.port.dump_table(), dtype=np.int64)
        want = self.shadow.q_codes()
        bad = np.argwhere(q != want)
        if bad.size:
            s, a = (int(v) for v in bad[0])
            raise ShadowMismatch(f"Q-table after {self.ticks} ticks: {len(bad)} entries "
                                 f"differ, first Q[{s}, {a}]: hardware {q[s, a]}, bit-true "
                                 f"model {want[s, a]}")
        return q

    async def begin_episode(self) -> None:
        await self.port.begin_episode()
        await self.shadow.begin_episode()
        self.episode_ticks = 0

    async def tick(self, state: int, event):
        got = await self.port.tick(state, event)
        want = await self.shadow.tick(state, event)
        for name in got._fields:
            a, b = getattr(got, name), getattr(want, name)
            same = np.array_equal(a, b) if name == "goals" else a == b
            if not same:
                raise ShadowMismatch(
                    f"tick {self.episode_ticks} of the episode ({self.ticks} in all), obs "
                    f"(state {state}, event {int(event)}): {name} hardware {_show(a)}, "
                    f"bit-true model {_show(b)}")
        self.ticks += 1
        self.episode_ticks += 1
        return got

    def q_codes(self) -> np.ndarray:
        return self.shadow.q_codes()


def _show(value):
    return np.asarray(value).tolist() if isinstance(value, np.ndarray) else value
