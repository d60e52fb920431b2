"""The learner's pseudo-random source: a 32-bit Galois LFSR leaped 32 steps per draw.

Polynomial ``x^32 + x^22 + x^2 + x + 1`` (maximal length, period ``2**32 - 1``; the tests
prove it by the order of ``x`` modulo the polynomial).  The register shifts right; when the
bit shifted out is one, the tap mask ``0x80200003`` is XORed in.

One *draw* advances the register by 32 single steps, so that consecutive draws share no
shifted-over bits; the hardware does the 32 steps in one clock as an XOR network.  The draw's
upper half decides exploration (``u < epsilon_code``) and its lower half picks the random
action by multiply-shift (``(v * n_actions) >> 16``), which never indexes past the table.
"""

from __future__ import annotations

import operator

__all__ = ["LFSR_WIDTH", "LFSR_TAPS", "LFSR_DEFAULT_SEED", "LEAP", "lfsr_step",
           "lfsr_draw", "split_draw", "random_action", "check_seed"]

LFSR_WIDTH = 32
LFSR_TAPS = 0x80200003
LFSR_DEFAULT_SEED = 0xACE1_2025
#: Single steps per draw.
LEAP = 32

_MASK = (1 << LFSR_WIDTH) - 1


def check_seed(seed: int) -> int:
    """A valid seed: a nonzero 32-bit integer (zero would lock the register)."""
    seed = operator.index(seed)
    if not 0 < seed <= _MASK:
        raise ValueError(f"seed must be in [1, {_MASK}] (a zero LFSR never leaves zero), "
                         f"got {seed}")
    return seed


def lfsr_step(state: int) -> int:
    """One Galois step (right shift, taps XORed in when a one falls out)."""
    out = state & 1
    state >>= 1
    return state ^ LFSR_TAPS if out else state


def lfsr_draw(state: int) -> int:
    """The state after one draw (``LEAP`` single steps); also the draw's value."""
    for _ in range(LEAP):
        state = lfsr_step(state)
    return state


def split_draw(draw: int) -> tuple[int, int]:
    """``(u, v)``: upper half for the exploration test, lower half for the random action."""
    return draw >> 16, draw & 0xFFFF


def random_action(v: int, n_actions: int) -> int:
    """Map a 16-bit draw to an action index in ``[0, n_actions)`` by multiply-shift."""
    return (v * n_actions) >> 16
