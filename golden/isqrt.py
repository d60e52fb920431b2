"""Rounded integer square root: configuration, bit-true model and float reference.

``r = round(sqrt(x))`` for an unsigned integer ``x`` of ``width`` bits, rounded to nearest.
Ties cannot occur: ``(k + 1/2)**2 = k**2 + k + 1/4`` is never an integer, so "round half up"
and "round half even" agree and the result is exact integer math:
``q = isqrt(x)``; ``r = q + 1`` when ``x - q**2 > q``, else ``r = q``.

The inverse kinematics uses it for terms such as ``sqrt((D - N) (D + N))``: a radicand with
``2 f`` fraction bits gives a root with ``f`` fraction bits, so the block itself only deals
in integer codes.

Widths
------
The root of a ``width``-bit radicand needs ``width // 2 + 1`` bits: for even widths the
largest radicand ``2**width - 1`` rounds up to ``2**(width/2)``, one bit more than the floor
root; for odd widths ``round(sqrt(2**width - 1)) < 2**((width+1)/2)``.  Nothing saturates.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .cordic import ARCHS
from .fixedpoint import Fixed, register

__all__ = ["IsqrtConfig", "DEFAULT_CONFIG", "ARCHS", "isqrt_round", "isqrt_bittrue", "isqrt_float",
           "MIN_WIDTH", "MAX_WIDTH"]

MIN_WIDTH = 2
#: The vectorised model squares roots in int64: ``(2**31)**2`` must stay below ``2**63``.
MAX_WIDTH = 62


@dataclass(frozen=True)
class IsqrtConfig:
    """Parameters of a square-root block and the formats derived from them.

    Parameters
    ----------
    width : int
        Radicand width in bits, ``MIN_WIDTH`` (2) to ``MAX_WIDTH`` (62), even or odd.

    Attributes
    ----------
    radicand : Fixed
        Unsigned integer format of ``x`` (``uQwidth.0``).
    root : Fixed
        Unsigned integer format of ``r`` (``uQ(width//2 + 1).0``).
    digits : int
        Root digits the digit-by-digit algorithm produces, ``ceil(width / 2)``: one per
        pipeline stage (pipelined) or per clock (iterative).
    """

    width: int = 32

    def __post_init__(self):
        try:
            operator.index(self.width)
        except TypeError:
            raise TypeError(f"IsqrtConfig.width must be an integer, got {self.width!r}") from None
        if not MIN_WIDTH <= self.width <= MAX_WIDTH:
            raise ValueError(f"IsqrtConfig.width must be in [{MIN_WIDTH}, {MAX_WIDTH}], "
                             f"got {self.width}")

    @cached_property
    def radicand(self) -> Fixed:
        return Fixed(False, self.width, 0, name=f"isqrt{self.width}_x", unit="code",
                     meaning="square-root radicand (integer code; 2f fraction bits give a "
                             "root with f)")

    @cached_property
    def root(self) -> Fixed:
        return Fixed(False, self.width // 2 + 1, 0, name=f"isqrt{self.width}_r", unit="code",
                     meaning="rounded square root of the radicand, round(sqrt(x))")

    @property
    def digits(self) -> int:
        return (self.width + 1) // 2

    def latency(self, arch: str) -> int:
        """Clock edges from an accepted input to the first edge its result can be taken at.

        ``pipelined``: one register per root digit, the last one holding the rounded root.
        ``iterative``: a load register, then one digit per clock, then the rounding in two
        clocks (comparison, increment into the output register).
        """
        _check_arch(arch)
        return self.digits if arch == "pipelined" else self.digits + 3

    def interval(self, arch: str) -> int:
        """Cycles between accepted inputs when the output is always ready."""
        _check_arch(arch)
        return 1 if arch == "pipelined" else self.digits + 3




def _check_arch(arch):
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {ARCHS}, got {arch!r}")


DEFAULT_CONFIG = IsqrtConfig()
register(DEFAULT_CONFIG.radicand)
register(DEFAULT_CONFIG.root)


def isqrt_round(x: int) -> int:
    """Rounded square root of one non-negative integer, by exact integer math."""
    x = operator.index(x)
    if x < 0:
        raise ValueError(f"x must be >= 0, got {x}")
    q = math.isqrt(x)
    return q + 1 if x - q * q > q else q


def isqrt_bittrue(cfg: IsqrtConfig, x) -> np.ndarray:
    """Rounded square root of every element of ``x`` (vectorised, int64), as the HDL does.

    Raises ``ValueError`` if a radicand lies outside ``cfg.radicand``.
    """
    x = np.asarray(x, dtype=np.int64)
    cfg.radicand.check_code(x, "x")
    # Float sqrt is within one unit of the floor root up to 2**62; fix it up exactly.
    q = np.floor(np.sqrt(x.astype(np.float64))).astype(np.int64)
    for _ in range(2):
        q = np.where(q * q > x, q - 1, q)
        q = np.where((q + 1) * (q + 1) <= x, q + 1, q)
    return np.where(x - q * q > q, q + 1, q)


def isqrt_float(x) -> np.ndarray:
    """Float reference: ``sqrt(x)``; the rounded root is within 1/2 of it."""
    return np.sqrt(np.asarray(x, dtype=np.float64))
