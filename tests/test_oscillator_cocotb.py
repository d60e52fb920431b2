"""The oscillator's generated Verilog under cocotb: the same walk bench as the Amaranth tests.

Two random parameter sets on Icarus Verilog and one on Verilator (every sample bit-true,
within the float bounds, exact phase lengths); more under ``-m slow``.
"""

from __future__ import annotations

import pytest

from gaitcore.cosim.verify.oscillator import run_cocotb
from gaitcore.cosim.verify.oscillator import WalkScenario, check_walk, random_walk
from gaitcore.golden.gait import GaitParams


@pytest.mark.parametrize("simulator, seed", [("icarus", 101), ("icarus", 102),
                                             ("verilator", 103)])
def test_random_walk_on_verilog(simulator, seed, waves_off):
    sc = random_walk(seed, max_ticks_half=4, name=f"random{seed}")
    check_walk(sc, run_cocotb(sc, simulator))


def test_internal_divider_on_icarus(waves_off):
    sc = WalkScenario(GaitParams(period=0.08), [4.0, -4.0], out_stall=0.0, tick_div=100,
                      name="divider")
    check_walk(sc, run_cocotb(sc, "icarus"))


@pytest.mark.slow
@pytest.mark.parametrize("simulator", ["icarus", "verilator"])
@pytest.mark.parametrize("seed", range(200, 210))
def test_random_walks_on_verilog_slow(simulator, seed, waves_off):
    sc = random_walk(seed, max_ticks_half=25, cycles=12, name=f"slow{seed}")
    check_walk(sc, run_cocotb(sc, simulator))
