"""The LWPR core (issue 15): :class:`gaitcore.golden.lwpr_bittrue.LwprBitTrue` in hardware.

Architecture, and why: the bit-true model is a long, exactly specified sequence of
roundings and saturations on many formats; the core runs that sequence as a
microprogram (:mod:`.program`) on one sequential datapath (:mod:`.datapath`), under a
small sequencer over the fields (:mod:`.core`).  The program is written from the model's
equations in the model's formats and is itself executed in Python
(:func:`.program.command`), so its equality with the model is checked on long traces
without a simulator, and the hardware only has to execute instructions faithfully: one
signed ``width x width`` multiply-accumulate into an exact accumulator, one store
(rounded half up once, saturated to the destination), the restoring divider of
:mod:`gaitcore.hdl.divider` (three instances, one per division format, plus the final
mean's), the iterative square root of :mod:`gaitcore.hdl.isqrt`, the kernel's table in a
block RAM, and the field state in a memory of ``max_fields`` x 64 words.  One instruction
issues per clock; a division or a root holds the pipeline until it answers.
"""

from __future__ import annotations

from gaitcore.golden.lwpr import LwprConfig

from .core import OP_PREDICT, OP_UPDATE, REFUSED_WIDTH, Lwpr

__all__ = ["Lwpr", "OP_PREDICT", "OP_UPDATE", "REFUSED_WIDTH", "default_core"]


def default_core() -> Lwpr:
    """The balance learner's configuration (3 inputs, golden/lwpr.py's defaults: 32
    fields, ``init_d`` 25), as ``gaitcore verilog`` emits it; the input scales
    (``norm_in``) are applied before the core."""
    return Lwpr(LwprConfig(n_in=3))
