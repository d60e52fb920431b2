"""Bit-true gait model against the float model, at realistic phase lengths.

The core equals the bit-true model bit for bit (tests/test_oscillator_*.py, on short
phases to keep the simulations quick); here the bit-true model itself is held to the
issue's bounds over the full parameter ranges, up to 1 kHz and 1000 ticks a phase.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from gaitcore.cosim.verify.oscillator import POS_TOL_MM, YAW_TOL_DEG
from gaitcore.golden.fixedpoint import registered_formats
from gaitcore.golden.gait import FloatGait, GaitParams, trajectory
from gaitcore.golden.gait_bittrue import PHI, POS, BitTrueGait, bittrue_trajectory, encode_params
from gaitcore.golden.shared.actions import ACTION_PHI


@st.composite
def long_walks(draw):
    rate = draw(st.sampled_from([50.0, 100.0, 250.0, 1000.0]))
    period = draw(st.floats(0.3, 1.0 if rate < 1000 else 0.5))
    p = GaitParams(period=period, tick_rate=rate, stride=0.0,
                   sway_y=draw(st.floats(0.0, 0.05)), sway_x=draw(st.floats(-0.05, 0.05)),
                   bob_z=draw(st.floats(0.0, 0.02)), lift_gait=draw(st.floats(0.0, 0.05)),
                   lift_start=draw(st.floats(0.0, 0.05)), lift_end=draw(st.floats(0.0, 0.05)),
                   height=draw(st.floats(0.1, 0.19)), phi_max=10.0)
    # Strides up to the leg's reach (and at most 20 cm).
    reach = min(0.2, 0.999 * p.max_stride)
    p = p.replace(stride=draw(st.floats(0.0, 1.0)) * reach)
    phis = draw(st.lists(st.sampled_from(ACTION_PHI), min_size=1, max_size=3))
    strides = draw(st.lists(st.tuples(st.floats(-1.0, 1.0).map(lambda f: f * 0.999 * reach),
                                      st.floats(0.0, 0.05)),
                            min_size=len(phis), max_size=len(phis)))
    return p, phis, strides


@settings(max_examples=12, deadline=None)
@given(long_walks())
def test_bittrue_within_bounds_of_float_model(walk):
    p, phis, strides = walk
    f = trajectory(p, phis, strides)
    b = bittrue_trajectory(p, phis, strides)
    for key in ("phase", "stride", "boundary", "mode", "swing"):
        np.testing.assert_array_equal(f[key], b[key])
    for key in ("waist", "left", "right"):
        err = np.abs(f[key] - b[key])
        assert err[:, :3].max() * 1e3 <= POS_TOL_MM
        if err.shape[1] == 4:
            assert np.degrees(err[:, 3].max()) <= YAW_TOL_DEG
    assert b["last"][-1] and b["last"].sum() == 1


def test_bittrue_api_matches_float_model():
    p = GaitParams()
    f, b = FloatGait(p, phi=4.0), BitTrueGait(p, phi=4.0)
    for g in (f, b):
        g.set_stride(0.06, 0.02)
        g.request_stop()
    sf, sb = [], []
    while not f.done:
        sf.append(f.tick())
    while not b.done:
        sb.append(b.tick())
    assert [s.phase for s in sf] == [s.phase for s in sb]
    assert [s.t for s in sf] == [s.t for s in sb]
    assert sf[-1].phase == sb[-1].phase == 0 and sf[-1].mode == "idle"
    np.testing.assert_allclose([s.left for s in sf], [s.left for s in sb], atol=5e-5)


def test_formats_registered_and_commands_quantised():
    names = registered_formats()
    for n in ("gait_pos", "gait_yaw", "gait_coef", "gait_shape", "gait_phase", "gait_phi",
              "gait_yaw_per_deg"):
        assert n in names
    for phi in ACTION_PHI:
        assert PHI.to_float(PHI.to_int(phi)) == phi   # the nine actions are exact codes
    for rate, period in ((50.0, 2.0), (100.0, 0.44), (1000.0, 2.0), (1000.0, 0.004)):
        p = GaitParams(period=period, tick_rate=rate)
        codes = encode_params(p)
        assert codes.ticks_half == p.ticks_half
        for n, inc in ((codes.ticks_half, codes.inc_half), (p.ticks_gait, codes.inc_gait)):
            # The accumulator never wraps within a phase and ends within half an LSB per
            # tick of a full phase.
            assert (n - 1) * inc < 1 << 28
            assert abs(n * inc - (1 << 28)) <= n / 2
    assert encode_params(GaitParams()).height == POS.to_int(0.19)


def test_step_commands_latched_at_every_step_on_both_models():
    """A new step command (signed stride, lift) every few ticks: float and bit-true take
    each at the same step starts (phase 3 and phase 4), phi only at a gait cycle."""
    p = GaitParams()
    f, b = FloatGait(p), BitTrueGait(p)
    rng = np.random.default_rng(5)
    n = 0
    sf, sb = [], []
    while not f.done:
        if n % 7 == 0:
            cmd = (float(rng.uniform(-0.9, 0.9) * p.max_stride), float(rng.uniform(0, 0.02)))
            phi = float(rng.choice(ACTION_PHI))
            for g in (f, b):
                g.set_stride(*cmd)
                g.set_phi(phi)
        if n == 900:
            f.request_stop()
            b.request_stop()
        sf.append(f.tick())
        sb.append(b.tick())
        n += 1
    assert b.done
    np.testing.assert_allclose([s.left + s.right for s in sf], [s.left + s.right for s in sb],
                               atol=5e-5)
    assert [s.phi for s in sf] == [s.phi for s in sb]
