"""Fixed-point formats: the one place where a number's integer/fraction split is stated.

Every fixed-point quantity in gaitcore (bit-true models and HDL alike) is described by a
:class:`Fixed` object.  The bit-true models use its numpy helpers; the Amaranth cores take
their shapes and constants from the same object through :mod:`gaitcore.hdl.fixed`.

Conventions
-----------
* ``Fixed(signed=True, int_bits=m, frac_bits=n)`` is the format usually written Q\\ *m*.\\ *n*
  where the integer bits **include** the sign bit: its width is ``m + n`` and it holds
  ``[-2**(m-1), 2**(m-1) - 2**-n]``.  Unsigned formats hold ``[0, 2**m - 2**-n]``.
* Rounding is **round half up** (toward +infinity at exact halves): ``floor(v + 1/2)``.  It
  is what hardware does with one adder (add half an LSB, then drop bits), it has no bias
  except at exact ties, and the float-to-integer conversion uses the same rule so that a
  constant computed in Python equals one computed in hardware.
* Out-of-range values **saturate** to the rails.  Wrapping is only used where it is the point
  (phase accumulators, binary angles) and is then asked for explicitly with :meth:`Fixed.wrap`.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Fixed",
    "register",
    "registered_formats",
    "round_shift",
    "ceil_log2",
]


def ceil_log2(n: int) -> int:
    """Smallest ``k`` with ``2**k >= n`` (``n >= 1``)."""
    n = operator.index(n)
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    return (n - 1).bit_length()


def round_shift(value, shift: int):
    """Arithmetic right shift by ``shift`` bits with round-half-up.

    Works on Python ints and on numpy integer arrays (``int64``: callers keep their values
    within 62 bits).  ``shift <= 0`` shifts left (exact).
    """
    shift = operator.index(shift)
    if shift <= 0:
        return value << (-shift)
    return (value + (1 << (shift - 1))) >> shift


@dataclass(frozen=True)
class Fixed:
    """A binary fixed-point format.

    Parameters
    ----------
    signed : bool
        Two's complement if true.
    int_bits : int
        Integer bits, the sign bit included for signed formats.  May be zero or negative for
        formats that only hold small fractions (then ``frac_bits`` exceeds the width).
    frac_bits : int
        Fraction bits: one LSB is ``2**-frac_bits``.
    name : str
        Name used in docs and port maps.
    unit : str
        Physical unit of the represented value (``"m"``, ``"rad"``, ``"turn"``, ...).
    meaning : str
        One line saying what the quantity is.

    Attributes
    ----------
    width : int
        ``int_bits + frac_bits``.
    """

    signed: bool
    int_bits: int
    frac_bits: int
    name: str = ""
    unit: str = ""
    meaning: str = ""
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        for pname in ("int_bits", "frac_bits"):
            try:
                operator.index(getattr(self, pname))
            except TypeError:
                raise TypeError(
                    f"{pname} must be an integer, got {getattr(self, pname)!r}") from None
        if not isinstance(self.signed, bool):
            raise TypeError(f"signed must be a bool, got {self.signed!r}")
        if self.width < 1:
            raise ValueError(
                f"format {self.name or '(unnamed)'}: width = int_bits + frac_bits must be "
                f">= 1, got int_bits={self.int_bits}, frac_bits={self.frac_bits}")
        if self.width > 62:
            raise ValueError(
                f"format {self.name or '(unnamed)'}: width must be <= 62 (the bit-true models "
                f"compute in int64), got {self.width}")

    # --- figures -------------------------------------------------------------------------
    @property
    def width(self) -> int:
        return self.int_bits + self.frac_bits

    @property
    def min_int(self) -> int:
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def max_int(self) -> int:
        return (1 << (self.width - 1)) - 1 if self.signed else (1 << self.width) - 1

    @property
    def lsb(self) -> float:
        """Resolution: the value of one LSB."""
        return math.ldexp(1.0, -self.frac_bits)

    @property
    def min_value(self) -> float:
        return self.min_int * self.lsb

    @property
    def max_value(self) -> float:
        return self.max_int * self.lsb

    def describe(self) -> str:
        """Q notation, e.g. ``sQ1.23`` or ``uQ8.8``."""
        return f"{'s' if self.signed else 'u'}Q{self.int_bits}.{self.frac_bits}"

    def as_dict(self) -> dict:
        """The format as plain data, for JSON port maps."""
        return {
            "name": self.name, "q": self.describe(), "signed": self.signed,
            "int_bits": self.int_bits, "frac_bits": self.frac_bits, "width": self.width,
            "lsb": self.lsb, "min": self.min_value, "max": self.max_value,
            "unit": self.unit, "meaning": self.meaning,
        }

    # --- conversions ---------------------------------------------------------------------
    def to_int(self, value, *, saturate: bool = True):
        """Float to integer code: round half up, then saturate (or raise if asked not to).

        Accepts a scalar or an array; returns a Python ``int`` or an ``int64`` array.
        Non-finite values are refused.
        """
        arr = np.asarray(value, dtype=np.float64)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"format {self.name or self.describe()}: value must be finite, "
                             f"got {value!r}")
        codes = np.floor(np.ldexp(arr, self.frac_bits) + 0.5)
        if saturate:
            codes = np.clip(codes, self.min_int, self.max_int)
        elif np.any((codes < self.min_int) | (codes > self.max_int)):
            raise ValueError(
                f"format {self.name or self.describe()}: value out of range "
                f"[{self.min_value}, {self.max_value}]: {value!r}")
        codes = codes.astype(np.int64)
        return int(codes) if codes.ndim == 0 else codes

    def to_float(self, code):
        """Integer code to float (exact for widths up to 53 bits)."""
        arr = np.asarray(code)
        out = np.ldexp(arr.astype(np.float64), -self.frac_bits)
        return float(out) if out.ndim == 0 else out

    def saturate(self, code):
        """Clip integer codes to the format's rails."""
        if isinstance(code, (int, np.integer)):
            return int(min(max(int(code), self.min_int), self.max_int))
        return np.clip(np.asarray(code, dtype=np.int64), self.min_int, self.max_int)

    def saturates(self, code):
        """True where ``code`` lies outside the rails (would be clipped)."""
        arr = np.asarray(code, dtype=np.int64)
        out = (arr < self.min_int) | (arr > self.max_int)
        return bool(out) if out.ndim == 0 else out

    def wrap(self, code):
        """Reduce integer codes modulo ``2**width`` into the format's range (two's complement).

        Only for quantities where wrapping is the point: phase accumulators, binary angles.
        """
        mask = (1 << self.width) - 1
        if isinstance(code, (int, np.integer)):
            v = int(code) & mask
            if self.signed and v >> (self.width - 1):
                v -= 1 << self.width
            return v
        arr = np.asarray(code, dtype=np.int64) & mask
        if self.signed:
            arr = np.where(arr >> (self.width - 1) != 0, arr - (1 << self.width), arr)
        return arr

    def requantize(self, code, frac_bits: int):
        """Bring a code with ``frac_bits`` fraction bits to this format: round, saturate."""
        return self.saturate(round_shift(code, frac_bits - self.frac_bits))

    def to_unsigned_bits(self, code) -> int:
        """Two's complement bit pattern of a code (for packing into a port)."""
        return int(code) & ((1 << self.width) - 1)

    def from_bits(self, bits: int) -> int:
        """Integer code from a raw bit pattern of ``width`` bits."""
        return self.wrap(int(bits)) if self.signed else int(bits) & ((1 << self.width) - 1)

    def check_code(self, code, what: str = "value"):
        """Raise ``ValueError`` naming ``what`` if any code lies outside the format."""
        if np.any(self.saturates(code)):
            raise ValueError(f"{what} must be an integer code in [{self.min_int}, "
                             f"{self.max_int}] ({self.describe()}), got {code!r}")


_REGISTRY: dict[str, Fixed] = {}


def register(fmt: Fixed) -> Fixed:
    """Record a project format under its name, for docs/fixed-point.md and port maps.

    A name may be registered again only with an identical format: one format, one place.
    """
    if not fmt.name:
        raise ValueError("a registered format needs a name")
    old = _REGISTRY.get(fmt.name)
    if old is not None and old != fmt:
        raise ValueError(f"format {fmt.name} is already registered as {old.describe()} "
                         f"and cannot be redefined as {fmt.describe()}")
    _REGISTRY[fmt.name] = fmt
    return fmt


def registered_formats() -> dict[str, Fixed]:
    """All formats registered by the modules imported so far, by name."""
    return dict(_REGISTRY)
