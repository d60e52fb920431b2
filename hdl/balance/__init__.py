"""The balance core (issue 15): paper 002's eq. 4 and 5 around the LWPR core, bit for bit
:class:`gaitcore.golden.balance_bittrue.BalanceBitTrue` (:mod:`.core`; the gradient unit
:mod:`.gradient`)."""

from __future__ import annotations

from gaitcore.golden.lwpr import LwprConfig

from .core import DROPPED_WIDTH, Balance
from .gradient import Gradient

__all__ = ["Balance", "Gradient", "DROPPED_WIDTH", "default_core"]


def default_core() -> Balance:
    """The balance learner: 3 inputs and golden/lwpr.py's defaults (32 fields, ``init_d``
    25) as the LWPR core's default, the paper's constants, 64 states a step; the input
    scales (``norm_in``) are applied before the core."""
    return Balance(LwprConfig(n_in=3))
