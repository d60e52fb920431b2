"""CORDIC: configuration, bit-true model and float reference.

The configuration object is the single source of truth for the engine's formats, internal
widths, arctangent table and gain constant; :mod:`gaitcore.hdl.cordic` builds its datapath
from it, and :func:`cordic_bittrue` reproduces every bit the hardware produces.

Modes
-----
``ROTATE`` (circular rotation)
    ``(x, y)`` rotated by the binary angle ``z``; gain compensated.  With ``x`` at full scale
    and ``y = 0`` the outputs are ``(cos z, sin z)``.
``VECTOR`` (circular vectoring)
    ``x_out = |(x, y)|`` (gain compensated), ``z_out = atan2(y, x)`` over the full circle.
``DIVIDE`` (linear vectoring)
    ``z_out = y / x`` in the quotient format.  The absolute error is below
    ``2**-(iterations-1)`` plus half an LSB plus the truncation of ``x >> i`` seen from
    ``x`` (``iterations * 2**-(width-1+guard) / |x|``), so the documented range for the
    relative-error figure is ``2**-5 <= |y / x| < 2 - 2**-(iterations-1)`` with
    ``|x| >= 2**-8`` of full scale; beyond ``|y / x| < 2`` (and for ``x = 0``) the quotient
    saturates near +-2.

Arithmetic (what the hardware does, step by step)
-------------------------------------------------
1. Inputs are sign-extended to the internal width ``xw = width + 2 + guard`` and shifted left
   by ``guard`` bits (``guard = ceil(log2(iterations)) + 2``): two integer bits hold the
   CORDIC gain growth (up to 1.647 * sqrt(2) < 4), the guard bits keep the truncation of the
   ``>> i`` shifts far below an output LSB.  ``z`` likewise gets ``guard`` bits (``zw``).
2. Quadrant pre-rotation.  ROTATE: if ``|z| > pi/2`` (the top two bits of ``z`` differ) the
   vector is negated and ``z`` moves by pi (its sign bit flips).  VECTOR: if ``x < 0`` the
   vector is negated and ``z`` starts at pi (code ``-2**(zw-1)``, which is the same angle).
3. ``iterations`` micro-rotations ``i = 0 .. n-1`` with arithmetic (flooring) shifts:
   ``x -= d*(y >> i)``, ``y += d*(x >> i)``, ``z -= d*atan_i`` (circular), or
   ``y += d*(x >> i)``, ``z -= d*2**-i`` (linear).  ``d`` is ``+1`` when ``z >= 0`` (ROTATE),
   when ``y < 0`` (VECTOR), when ``sign(y) != sign(x)`` (DIVIDE); else ``-1``.  The internal
   ``z`` register wraps modulo ``2**zw`` (it is a binary angle).
4. Gain compensation and output rounding: ``K = prod(1/sqrt(1 + 2**-2i))``, rounded to a
   ``k_frac``-bit fraction, is written in canonical signed digits ``K = sum(s_j * 2**-e_j)``
   (:attr:`CordicConfig.gain_terms`, about ``k_frac / 3`` digits), and circular results are
   scaled as ``sum(s_j * (v >> e_j))`` (flooring shifts) plus the half LSB of round-half-up;
   DIVIDE results are scaled by 1.  Then the ``guard`` bits are dropped and the result is
   saturated to ``data_out``.  The pipelined engine adds the terms in a tree, the iterative
   one adds one term a clock; either way no multiplier is needed, and the truncation of the
   terms costs less than ``len(gain_terms) * 2**-guard`` output LSB.
   ``z`` is rounded half up to ``angle`` (wrapping: +pi and -pi are one angle) or to
   ``quotient`` (saturating).
"""

from __future__ import annotations

import enum
import math
import operator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .fixedpoint import Fixed, ceil_log2, register, round_shift

__all__ = ["ARCHS", "Mode", "CordicConfig", "DEFAULT_CONFIG", "cordic_bittrue", "cordic_float",
           "angle_error"]

#: Architectures of the CORDIC-family datapaths (the CORDIC, the square root and the leg IK
#: built from them): one register stage per step, or one stage used step after step.
ARCHS = ("pipelined", "iterative")


class Mode(enum.IntEnum):
    ROTATE = 0
    VECTOR = 1
    DIVIDE = 2


@dataclass(frozen=True)
class CordicConfig:
    """Parameters of a CORDIC engine and everything derived from them.

    Parameters
    ----------
    width : int
        Input data width in bits (signed, ``sQ1.(width-1)``: full scale is +-1).  8 to 26
        (the bit-true model keeps the gain product within int64).
    iterations : int
        Micro-rotations, 4 to ``width``.  More iterations than data bits add nothing but
        area, so they are refused.
    angle_width : int
        Bits of the binary angle (full circle ``2**angle_width`` codes) and of the quotient.
        8 to 28, and at least ``iterations + 2`` so that every ``2**-i`` step of the linear
        mode is representable.

    Attributes
    ----------
    data_in, data_out, angle, quotient : Fixed
        Formats of the ports.  ``data_out`` is one bit wider than ``data_in`` so that a
        magnitude up to ``sqrt(2)`` full scale needs no saturation.
    guard : int
        Guard bits of the internal datapath.
    xw, zw : int
        Internal widths of the ``x``/``y`` and ``z`` registers.
    atan_table : tuple of int
        ``atan(2**-i)`` in internal ``z`` codes, rounded half up.
    k_frac : int
        Fraction bits of the gain constant.
    k_code : int
        ``K`` as an unsigned ``k_frac``-bit fraction, rounded half up.
    gain_terms : tuple of (bool, int)
        ``(negative, e)`` for each canonical signed digit of ``k_code``: ``K`` is the sum of
        ``-+2**-e``; largest term first.
    """

    width: int = 24
    iterations: int = 20
    angle_width: int = 24

    def __post_init__(self):
        for name, lo, hi in (("width", 8, 26), ("angle_width", 8, 28)):
            v = getattr(self, name)
            try:
                operator.index(v)
            except TypeError:
                raise TypeError(f"CordicConfig.{name} must be an integer, got {v!r}") from None
            if not lo <= v <= hi:
                raise ValueError(f"CordicConfig.{name} must be in [{lo}, {hi}], got {v}")
        try:
            operator.index(self.iterations)
        except TypeError:
            raise TypeError(f"CordicConfig.iterations must be an integer, "
                            f"got {self.iterations!r}") from None
        if not 4 <= self.iterations <= self.width:
            raise ValueError(f"CordicConfig.iterations must be in [4, width={self.width}] "
                             f"(more iterations than data bits add nothing), "
                             f"got {self.iterations}")
        if self.angle_width < self.iterations + 2:
            raise ValueError(f"CordicConfig.angle_width must be >= iterations + 2 = "
                             f"{self.iterations + 2}, got {self.angle_width}")

    # --- formats -------------------------------------------------------------------------
    @cached_property
    def data_in(self) -> Fixed:
        return Fixed(True, 1, self.width - 1, name=f"cordic{self.width}_in", unit="FS",
                     meaning="CORDIC x/y input, full scale +-1")

    @cached_property
    def data_out(self) -> Fixed:
        return Fixed(True, 2, self.width - 1, name=f"cordic{self.width}_out", unit="FS",
                     meaning="CORDIC x/y output (rotated vector, magnitude), up to +-2 FS")

    @cached_property
    def angle(self) -> Fixed:
        return Fixed(True, 1, self.angle_width - 1, name=f"angle{self.angle_width}",
                     unit="pi rad",
                     meaning="binary angle: code / 2**(w-1) half-turns, full circle, wraps")

    @cached_property
    def quotient(self) -> Fixed:
        return Fixed(True, 2, self.angle_width - 2, name=f"quotient{self.angle_width}",
                     unit="1", meaning="CORDIC DIVIDE result y/x, |y/x| < 2, saturating")

    # --- internal figures ----------------------------------------------------------------
    @property
    def guard(self) -> int:
        return ceil_log2(self.iterations) + 2

    @property
    def xw(self) -> int:
        return self.width + 2 + self.guard

    @property
    def zw(self) -> int:
        return self.angle_width + self.guard

    @property
    def k_frac(self) -> int:
        return self.width + 2

    @cached_property
    def atan_table(self) -> tuple[int, ...]:
        scale = 2.0 ** (self.zw - 1) / math.pi
        return tuple(int(math.floor(math.atan(2.0 ** -i) * scale + 0.5))
                     for i in range(self.iterations))

    @cached_property
    def gain(self) -> float:
        """The CORDIC gain ``prod(sqrt(1 + 2**-2i))`` of the circular iterations."""
        return math.prod(math.sqrt(1.0 + 2.0 ** (-2 * i)) for i in range(self.iterations))

    @cached_property
    def k_code(self) -> int:
        return int(math.floor(2.0 ** self.k_frac / self.gain + 0.5))

    @cached_property
    def gain_terms(self) -> tuple[tuple[bool, int], ...]:
        code, shift, terms = self.k_code, 0, []
        while code:
            if code & 1:
                digit = 2 - (code & 3)          # +1 for ...01, -1 for ...11
                terms.append((digit < 0, self.k_frac - shift))
                code -= digit
            code >>= 1
            shift += 1
        return tuple(sorted(terms, key=lambda t: t[1]))

    def latency(self, arch: str) -> int:
        """Clock cycles from an accepted input to its result becoming valid.

        ``pipelined``: one input register (pre-rotation), one register per iteration, two
        registers in the gain tree, one output register (saturation, angle rounding).
        ``iterative``: the input register, two clocks per iteration and per gain term (shift,
        then add), the output register.
        """
        if arch == "pipelined":
            return self.iterations + 4
        if arch == "iterative":
            return 2 * (self.iterations + len(self.gain_terms) + 1)
        raise ValueError(f"arch must be 'pipelined' or 'iterative', got {arch!r}")

    def interval(self, arch: str) -> int:
        """Clock cycles between accepted inputs when the output is always ready."""
        if arch == "pipelined":
            return 1
        if arch == "iterative":
            return 2 * (self.iterations + len(self.gain_terms) + 1)
        raise ValueError(f"arch must be 'pipelined' or 'iterative', got {arch!r}")


DEFAULT_CONFIG = CordicConfig()
for _f in (DEFAULT_CONFIG.data_in, DEFAULT_CONFIG.data_out, DEFAULT_CONFIG.angle,
           DEFAULT_CONFIG.quotient):
    register(_f)


def _wrap(v, bits):
    """Two's complement wrap into ``bits`` bits (arrays or ints)."""
    half = 1 << (bits - 1)
    return ((v + half) & ((1 << bits) - 1)) - half


def _as_codes(name: str, v, fmt: Fixed, n: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(v, dtype=np.int64), (n,)).copy()
    if np.any(fmt.saturates(arr)):
        bad = arr[fmt.saturates(arr)][0]
        raise ValueError(f"{name} must be codes in [{fmt.min_int}, {fmt.max_int}] "
                         f"({fmt.describe()}), got {bad}")
    return arr


def _scale(cfg: CordicConfig, v, div):
    """Gain compensation plus the rounding half, before the guard bits are dropped."""
    kv = np.full_like(v, 1 << (cfg.guard - 1))
    for negative, e in cfg.gain_terms:
        kv = kv - (v >> e) if negative else kv + (v >> e)
    return np.where(div, v + (1 << (cfg.guard - 1)), kv)


def cordic_bittrue(cfg: CordicConfig, mode, x, y, z=0, modes=tuple(Mode)):
    """Bit-true model of the engine: integer codes in, integer codes out.

    Parameters
    ----------
    cfg : CordicConfig
    mode : Mode or array of Mode values
        Per-sample mode (broadcast).
    x, y : int or array
        ``data_in`` codes.
    z : int or array
        ``angle`` codes (ROTATE); ignored by VECTOR and DIVIDE.
    modes : tuple of Mode
        The modes the engine was built with; a mode code it lacks is computed as
        ``modes[0]``, as the hardware does.

    Returns
    -------
    (x_out, y_out, z_out) : int64 arrays
        ``data_out``, ``data_out`` and ``angle`` (ROTATE, VECTOR) or ``quotient`` (DIVIDE)
        codes.
    """
    shapes = [np.shape(a) for a in (mode, x, y, z)]
    shape = np.broadcast_shapes(*shapes)
    n = int(np.prod(shape)) if shape else 1
    mode = np.broadcast_to(np.asarray(mode, dtype=np.int64), (n,)).copy()
    if np.any((mode < 0) | (mode > 2)):
        raise ValueError(f"mode must be 0 (ROTATE), 1 (VECTOR) or 2 (DIVIDE), got "
                         f"{mode[(mode < 0) | (mode > 2)][0]}")
    supported = np.isin(mode, [int(m) for m in modes])
    mode = np.where(supported, mode, int(modes[0]))
    x = _as_codes("x", x, cfg.data_in, n)
    y = _as_codes("y", y, cfg.data_in, n)
    z = _as_codes("z", z, cfg.angle, n)

    g = cfg.guard
    rot = mode == Mode.ROTATE
    vec = mode == Mode.VECTOR
    div = mode == Mode.DIVIDE
    x = x << g
    y = y << g
    z = np.where(rot, z << g, 0)

    # Quadrant pre-rotation.
    zb = cfg.zw
    top = (z >> (zb - 1)) & 1
    nxt = (z >> (zb - 2)) & 1
    flip_rot = rot & (top != nxt)
    flip_vec = vec & (x < 0)
    flip = flip_rot | flip_vec
    x = np.where(flip, -x, x)
    y = np.where(flip, -y, y)
    z = np.where(flip_rot, _wrap(z + (1 << (zb - 1)), zb), z)
    z = np.where(flip_vec, -(1 << (zb - 1)), z)

    quo_frac = cfg.zw - 2
    # One mode for every sample (each call of the IK): the same micro-rotations with
    # its own direction rule only.
    only = int(mode[0]) if n and np.all(mode == mode[0]) else None
    for i in range(cfg.iterations if only is not None else 0):
        if only == Mode.DIVIDE:
            d = np.where((y < 0) != (x < 0), 1, -1)
            y = y + d * (x >> i)
            z = _wrap(z - d * (1 << (quo_frac - i)), zb)
            continue
        d = np.where(z >= 0, 1, -1) if only == Mode.ROTATE else np.where(y < 0, 1, -1)
        x, y = x - d * (y >> i), y + d * (x >> i)
        z = _wrap(z - d * cfg.atan_table[i], zb)
    for i in range(cfg.iterations if only is None else 0):
        d = np.where(rot, np.where(z >= 0, 1, -1),
                     np.where(vec, np.where(y < 0, 1, -1),
                              np.where((y < 0) != (x < 0), 1, -1)))
        xs = x >> i
        ys = y >> i
        step = np.where(div, 1 << (quo_frac - i), cfg.atan_table[i])
        x_new = np.where(div, x, x - d * ys)
        y = y + d * xs
        x = x_new
        z = _wrap(z - d * step, zb)

    out_fmt = cfg.data_out
    x_out = out_fmt.saturate(_scale(cfg, x, div) >> g)
    y_out = out_fmt.saturate(_scale(cfg, y, div) >> g)
    z_ang = _wrap(round_shift(z, g), cfg.angle_width)
    z_quo = cfg.quotient.saturate(round_shift(z, g))
    z_out = np.where(div, z_quo, z_ang)
    return (x_out.reshape(shape), y_out.reshape(shape), z_out.reshape(shape))


def cordic_float(mode, x, y, z=0.0):
    """Float reference (numpy): the exact functions the engine approximates.

    ``x``, ``y`` in full-scale units, ``z`` in radians; returns ``(x, y, z)`` as the engine
    does (``z`` in radians for ROTATE/VECTOR, the quotient for DIVIDE).
    """
    mode = np.asarray(mode)
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    c, s = np.cos(z), np.sin(z)
    rx, ry = x * c - y * s, x * s + y * c
    mag, ang = np.hypot(x, y), np.arctan2(y, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        quo = np.where(x != 0, y / np.where(x != 0, x, 1.0), np.copysign(np.inf, y))
    xo = np.where(mode == Mode.ROTATE, rx, np.where(mode == Mode.VECTOR, mag, x))
    yo = np.where(mode == Mode.ROTATE, ry, np.where(mode == Mode.VECTOR, 0.0, 0.0))
    zo = np.where(mode == Mode.ROTATE, 0.0, np.where(mode == Mode.VECTOR, ang, quo))
    return xo, yo, zo


def angle_error(a, b):
    """Difference of two angles in radians, wrapped to ``[-pi, pi)``."""
    return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi
