"""One run of the push-recovery loop on any backend: the models in this process
(:func:`.loop.run_balance`), the push controller's core in a simulator
(:func:`.jobs.run_on_hardware`)."""

from __future__ import annotations

from gaitcore.cosim.loop.ports import HARDWARE_BACKENDS

from .jobs import run_on_hardware
from .loop import BalanceRun, LoopConfig, run_balance

__all__ = ["run_config"]


def run_config(config: LoopConfig, seed: int, *, keep_maps: bool = True,
               instance=None) -> BalanceRun:
    """``config`` on ``config.backend`` with ``seed`` (a hardware run keeps no maps)."""
    if config.backend in HARDWARE_BACKENDS:
        return run_on_hardware(config, seed, instance=instance)
    return run_balance(config, seed, keep_maps=keep_maps, instance=instance)
