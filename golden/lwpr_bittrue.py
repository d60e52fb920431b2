"""LWPR, bit-true: the formats and the arithmetic the balance learner's core will use.

This module grows with the core (issue 15); the float reference is
:mod:`gaitcore.golden.lwpr`.  It holds, so far, the receptive field's kernel:

``w = exp(-q / 2)`` with ``q = sum_j D_j (x_j - c_j)^2`` in :data:`KERNEL_Q` (uQ4.16,
saturating: any ``q`` at or past 16 is 16), ``w`` in :data:`KERNEL_W` (uQ1.16: 1.0 is
code 65536).  The core reads it from a table of :data:`KERNEL_SEGMENTS` + 1 entries (one
block RAM, 1025 x 17 bits), ``E[i] = round_half_up(exp(-i h / 2) 2**16)`` with segment
``h = 16 / KERNEL_SEGMENTS``, and interpolates linearly::

    i = q >> 10;  f = q & 1023;  w = E[i] - round_half_up((E[i] - E[i + 1]) f / 2**10)

Past the cut-off ``q >= 2 ln(1 / w_cutoff)`` (13.8 for the library's 0.001) no field takes
part, so ``w`` there is never used; the table is still defined up to 16.  Error against
``exp(-q/2)`` of the exact ``q``: the interpolation's ``h**2 / 8 * max|w''|`` (0.48 LSB)
plus the table's and the product's rounding (half an LSB each): under 2 LSB (3.1e-5).
"""

from __future__ import annotations

import math

import numpy as np

from gaitcore.golden.fixedpoint import Fixed, register, round_shift

__all__ = ["KERNEL_Q", "KERNEL_W", "KERNEL_SEGMENTS", "KERNEL_FRAC_BITS", "kernel_table",
           "kernel_bittrue"]

KERNEL_Q = register(Fixed(False, 4, 16, name="lwpr_kernel_q", unit="1",
                          meaning="LWPR kernel's argument q = sum D (x - c)^2, saturating at 16"))
KERNEL_W = register(Fixed(False, 1, 16, name="lwpr_kernel_w", unit="1",
                          meaning="LWPR receptive field's activation exp(-q/2)"))
KERNEL_SEGMENTS = 1024
#: Bits of ``q`` below the table index.
KERNEL_FRAC_BITS = KERNEL_Q.width - (KERNEL_SEGMENTS.bit_length() - 1)


def kernel_table() -> np.ndarray:
    """``E[i]``, i = 0 .. KERNEL_SEGMENTS, as KERNEL_W codes."""
    h = 2.0 ** KERNEL_Q.int_bits / KERNEL_SEGMENTS
    scale = 2 ** KERNEL_W.frac_bits
    return np.array([math.floor(math.exp(-i * h / 2) * scale + 0.5)
                     for i in range(KERNEL_SEGMENTS + 1)], dtype=np.int64)


_TABLE = kernel_table()


def kernel_bittrue(q):
    """``exp(-q/2)`` for KERNEL_Q codes (int or array; saturated to the format first)."""
    q = KERNEL_Q.saturate(np.asarray(q, dtype=np.int64))
    i = q >> KERNEL_FRAC_BITS
    f = q & ((1 << KERNEL_FRAC_BITS) - 1)
    e0, e1 = _TABLE[i], _TABLE[i + 1]
    w = e0 - round_shift((e0 - e1) * f, KERNEL_FRAC_BITS)
    return w if np.ndim(w) else int(w)
