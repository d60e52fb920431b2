"""Hexapod navigation core against nav_command_bittrue and foot_strokes_bittrue (bit for
bit) in the Amaranth simulator and, as Verilog, on Icarus and Verilator at the same clocks;
the law's words at the rails and beyond the law's range."""

import numpy as np
import pytest

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.navigation import NavigationParams
from gaitcore.golden.hexapod.navigation_bittrue import (ANGLE, NAV_STEP, NAV_Y, NavConstants,
                                                        foot_strokes_bittrue,
                                                        nav_command_bittrue)
from gaitcore.hdl.hexapod.navigation import Navigation, default_core

CONST = NavConstants.of(DEFAULT_GAIT)


def expected_of(y, theta, const=CONST):
    forward, lateral, turn = nav_command_bittrue(int(y), int(theta), const)
    s = foot_strokes_bittrue(forward, lateral, turn, const)
    return {"forward": forward, "lateral": lateral, "turn": turn,
            "strokes": {str(j): {"x": int(s[j, 0]), "y": int(s[j, 1])} for j in range(6)}}


def nav_case(poses, name, const=CONST):
    inputs = [{"y": int(y), "theta": int(t)} for y, t in poses]
    expected = [expected_of(y, t, const) for y, t in poses]
    return StreamCase(name=name, make_core=lambda: Navigation(const), inputs=inputs,
                      expected=expected)


def mixed_poses(n, seed):
    """The rails and their neighbours, poses the law meets (up to 2 m off, any heading),
    and raw words over the whole of both formats."""
    rng = np.random.default_rng(seed)
    rails_y = [NAV_Y.min_int, NAV_Y.min_int + 1, NAV_Y.max_int, -1, 0, 1]
    rails_t = [ANGLE.min_int, ANGLE.min_int + 1, ANGLE.max_int, -1, 0, 1]
    poses = [(y, t) for y in rails_y for t in rails_t]
    k = max(n - len(poses), 0) // 2
    poses += list(zip(NAV_Y.to_int(rng.uniform(-2.0, 2.0, k)),
                      rng.integers(ANGLE.min_int, ANGLE.max_int + 1, k)))
    poses += list(zip(rng.integers(NAV_Y.min_int, NAV_Y.max_int + 1, k),
                      rng.integers(ANGLE.min_int, ANGLE.max_int + 1, k)))
    return poses


def test_amaranth_rails_law_and_raw_words_with_stalls():
    poses = mixed_poses(100, seed=1)
    outs = run_amaranth(nav_case(poses, "hexnav_mixed"), seed=2)
    assert len(outs) == len(poses)
    # The clamps were driven on both sides, and inside.
    turns = {o["turn"] for o in outs}
    assert {CONST.turn_max, -CONST.turn_max} <= turns and len(turns) > 3


def test_latency_and_interval():
    core = default_core()
    outs = run_amaranth(nav_case(mixed_poses(4, seed=3)[:4], "hexnav_timing"),
                        in_stall=0.0, out_stall=0.0)
    ins, got = outs.stats["in_cycles"], outs.stats["out_cycles"]
    assert [o - i for i, o in zip(ins, got)] == [core.latency] * 4
    assert np.diff(ins).tolist() == [core.interval] * 3
    assert core.latency == 108


def test_other_constants_same_bits():
    """A stronger law (gains, limits) and a shorter step: the widths follow the constants."""
    const = NavConstants.of(TripodGait(stride=0.15),
                            NavigationParams(k_y=50.0, approach_max=1.5, k_theta=1.0,
                                             turn_max=0.2))
    core = Navigation(const)
    assert core.mul_width > default_core().mul_width
    run_amaranth(nav_case(mixed_poses(40, seed=4), "hexnav_other", const), seed=5)


def test_strokes_saturate_in_model_and_core():
    """Feet far out make ``turn y_j`` exceed the stroke format: both saturate, never wrap."""
    wide = NavConstants(**{**CONST.__dict__,
                           "feet": tuple((x * 40, y * 40) for x, y in CONST.feet)})
    poses = [(0, ANGLE.min_int // 2), (0, ANGLE.max_int // 2), (NAV_Y.min_int, 12345)]
    exp = [expected_of(y, t, wide) for y, t in poses]
    values = [s[a] for e in exp for s in e["strokes"].values() for a in "xy"]
    assert NAV_STEP.max_int in values and NAV_STEP.min_int in values
    run_amaranth(nav_case(poses, "hexnav_saturate", wide), seed=6)


def test_constructor_refuses_a_step_beyond_the_cordic_input():
    long = NavConstants(**{**CONST.__dict__, "stroke": 1 << 15})
    with pytest.raises(ValueError, match="step length must stay"):
        Navigation(long)
    with pytest.raises(TypeError, match="const must be a NavConstants"):
        Navigation(0.1)


def test_verilog_on_icarus_and_verilator_same_bits_same_clocks():
    poses = mixed_poses(24, seed=7)
    outs = run_backends(nav_case(poses, "hexnav_verilog"), ("amaranth", "icarus", "verilator"),
                        seed=8)
    assert len(outs["verilator"]) == len(poses)


@pytest.mark.slow
def test_amaranth_sweep():
    run_amaranth(nav_case(mixed_poses(2000, seed=9), "hexnav_sweep"), seed=10)
