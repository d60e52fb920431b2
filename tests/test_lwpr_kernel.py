"""The LWPR kernel's bit-true table and interpolation (golden/lwpr_bittrue.py) against
numpy's exp, over every input code."""

import math

import numpy as np

from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import (KERNEL_Q, KERNEL_SEGMENTS, KERNEL_W, kernel_bittrue,
                                          kernel_table)


def test_every_code_is_within_two_lsb_of_exp_and_never_rises():
    q = np.arange(KERNEL_Q.max_int + 1)
    w = kernel_bittrue(q)
    exact = np.exp(-(q * KERNEL_Q.lsb) / 2)
    assert np.max(np.abs(w * KERNEL_W.lsb - exact)) < 2 * KERNEL_W.lsb   # measured 1.31 LSB
    assert np.all(np.diff(w) <= 0)
    assert kernel_bittrue(0) == 1 << KERNEL_W.frac_bits                  # exactly 1.0


def test_inputs_past_the_format_saturate_and_the_cutoff_is_inside_it():
    assert kernel_bittrue(KERNEL_Q.max_int + 12345) == kernel_bittrue(KERNEL_Q.max_int)
    q_cut = 2 * math.log(1 / LwprConfig().w_cutoff)        # 13.8: w there is 0.001
    assert q_cut < KERNEL_Q.max_value
    assert abs(kernel_bittrue(KERNEL_Q.to_int(q_cut)) * KERNEL_W.lsb - 0.001) < 2e-5


def test_the_table_fits_one_block_ram():
    t = kernel_table()
    assert len(t) == KERNEL_SEGMENTS + 1 and t.max() < 2 ** KERNEL_W.width
    # a DP16KD holds 1024 x 18 bits: the table's 1025th entry is its only overflow ...
    assert KERNEL_W.width <= 18
    # ... and it is exp(-8), the last segment's far end, which a core can hold as a constant
    assert t[-1] == round(math.exp(-8) * 2 ** KERNEL_W.frac_bits)
