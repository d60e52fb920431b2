"""The SPEC's arbiter properties of the gait reading, on the float golden model.

Hypothesis draws valid parameters, per-cycle turning directions from the nine actions and
per-cycle stride commands; every walk is checked against the properties that decide our
reading of Table 3 (SPEC section 1): continuity at every phase boundary, feet never below
the floor, feet together and at rest at start and end, swing foot and CoM side per phase,
and the 3:7 split of eq. 17-18.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from gaitcore.golden.gait import (DEFAULT_TOML, PHASES, Coord, FloatGait, GaitParams,
                                  heading_from_yaw, trajectory, yaw_split)
from gaitcore.golden.shared.actions import ACTION_PHI

# Which side of the middle the CoM is on in each phase (SPEC table): +1 left, -1 right.
COM_SIDE = {1: +1, 2: +1, 3: -1, 4: +1, 5: -1, 6: -1}
SWING = {1: None, 2: "R", 3: "L", 4: "R", 5: "L", 6: None}


@st.composite
def gait_params(draw):
    rate = draw(st.sampled_from([50.0, 83.3, 100.0, 200.0, 500.0]))
    return GaitParams(
        period=draw(st.floats(0.3, 0.8)),
        stride=draw(st.floats(0.0, 0.12)),
        sway_y=draw(st.floats(0.0, 0.04)),
        sway_x=draw(st.floats(-0.02, 0.02)),
        bob_z=draw(st.floats(0.0, 0.01)),
        lift_start=draw(st.floats(0.0, 0.03)),
        lift_gait=draw(st.floats(0.0, 0.03)),
        lift_end=draw(st.floats(0.0, 0.03)),
        height=draw(st.floats(0.16, 0.2)),
        tick_rate=rate,
    )


@st.composite
def walks(draw):
    p = draw(gait_params())
    phis = draw(st.lists(st.sampled_from(ACTION_PHI), min_size=0, max_size=6))
    strides = draw(st.lists(st.tuples(st.floats(0.0, 0.1), st.floats(0.0, 0.03)),
                            min_size=len(phis), max_size=len(phis)))
    return p, phis, strides


def run_walk(p: GaitParams, phis, strides):
    """Walk with FloatGait directly, recording where each phase ends (peek(1))."""
    gait = FloatGait(p, phi=phis[0] if phis else 0.0)
    if strides:
        gait.set_stride(*strides[0])
    if not phis:
        gait.request_stop()
    samples, ends = [], []
    while True:
        s = gait.tick()
        if s.phase == 0:
            ends.append(gait.peek(1.0))
            break
        if s.stride_boundary and s.mode == "gait":
            k = s.stride
            if k < len(phis):
                gait.set_phi(phis[k])
                gait.set_stride(*strides[k])
            else:
                gait.request_stop()
        if samples and s.phase != samples[-1].phase:
            ends.append(prev_end)
        samples.append(s)
        prev_end = gait.peek(1.0)
    return samples, ends


def flat(s) -> np.ndarray:
    return np.array(s.waist + s.left + s.right)


@settings(max_examples=40, deadline=None)
@given(walks())
def test_every_coordinate_continuous_at_every_phase_boundary(walk):
    p, phis, strides = walk
    samples, ends = run_walk(p, phis, strides)
    firsts = [flat(s) for k, s in enumerate(samples)
              if k > 0 and s.phase != samples[k - 1].phase]
    assert len(firsts) == len(ends) - 1 == 3 + 2 * len(phis)
    for end, first in zip(ends, firsts):
        np.testing.assert_allclose(first, np.array(end), rtol=0, atol=1e-12)
    # ... and the walk ends where it started: the rest pose.
    np.testing.assert_allclose(np.array(ends[-1]), flat(samples[0]), rtol=0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(walks())
def test_feet_never_below_floor_and_only_swing_foot_lifts(walk):
    p, phis, strides = walk
    samples, _ = run_walk(p, phis, strides)
    for s in samples:
        assert s.swing == SWING[s.phase]
        assert s.mode == PHASES[s.phase].mode
        for side, foot in (("L", s.left), ("R", s.right)):
            assert foot[2] >= -p.height - 1e-12
            if s.swing != side:
                assert foot[2] == pytest.approx(-p.height, abs=1e-12)
        assert s.left[1] == pytest.approx(p.hip_y, abs=1e-15)
        assert s.right[1] == pytest.approx(-p.hip_y, abs=1e-15)


@settings(max_examples=40, deadline=None)
@given(walks())
def test_com_side_per_phase(walk):
    p, phis, strides = walk
    samples, _ = run_walk(p, phis, strides)
    for s in samples:
        y = s.waist[1]
        assert COM_SIDE[s.phase] * y >= -1e-12, (s.phase, y)
    if p.sway_y > 1e-3:
        # Mid-phase the CoM is well off the middle, on the side the table says.
        for ph in PHASES:
            ys = [s.waist[1] for s in samples if s.phase == ph]
            if ys:
                assert COM_SIDE[ph] * max(ys, key=abs) > 0.3 * p.sway_y


@settings(max_examples=40, deadline=None)
@given(walks())
def test_feet_together_and_at_rest_at_start_and_end(walk):
    p, phis, strides = walk
    samples, _ = run_walk(p, phis, strides)
    rest = flat(samples[0])
    assert rest[Coord.LX] == rest[Coord.RX] == 0.0
    assert rest[Coord.LYAW] == rest[Coord.RYAW] == 0.0
    for s in samples:
        if s.phase in (1, 6):
            feet = np.array(s.left + s.right)
            np.testing.assert_allclose(feet, rest[3:], rtol=0, atol=1e-12)
    assert samples[-1].phase == 6


@settings(max_examples=40, deadline=None)
@given(walks())
def test_phase_lengths_exact(walk):
    p, phis, strides = walk
    samples, _ = run_walk(p, phis, strides)
    runs, last = [], None
    for s in samples:
        if s.phase != last:
            runs.append([s.phase, 0])
            last = s.phase
        runs[-1][1] += 1
    assert [r[0] for r in runs] == [1, 2] + [3, 4] * len(phis) + [5, 6]
    for ph, n in runs:
        assert n == (p.ticks_half if PHASES[ph].half else p.ticks_gait)


@settings(max_examples=40, deadline=None)
@given(walks())
def test_three_to_seven_split_and_heading(walk):
    p, phis, strides = walk
    samples, ends = run_walk(p, phis, strides)
    # ends[i] is where phase i+1 of the walk ends: p1, p2, (p3, p4) per cycle, p5, p6.
    for k, phi in enumerate(phis):
        end3, end4 = ends[2 + 2 * k], ends[3 + 2 * k]
        split = np.radians(yaw_split(phi))
        if phi > 0:
            np.testing.assert_allclose([end3[Coord.LYAW], end3[Coord.RYAW]], split, atol=1e-12)
            np.testing.assert_allclose([end4[Coord.LYAW], end4[Coord.RYAW]], 0, atol=1e-12)
        elif phi < 0:
            np.testing.assert_allclose([end4[Coord.LYAW], end4[Coord.RYAW]], split, atol=1e-12)
        else:
            np.testing.assert_allclose([end4[Coord.LYAW], end4[Coord.RYAW]], 0, atol=1e-12)
    # The moving foot takes 0.3, the support foot 0.7: |phi_L| : |phi_R| = 3 : 7 or 7 : 3.
    for phi in phis:
        l, r = yaw_split(phi)
        if phi:
            assert abs(l + r) == pytest.approx(0.4 * abs(phi))
            assert (abs(l), abs(r)) == pytest.approx((0.3 * abs(phi), 0.7 * abs(phi))
                                                     if phi > 0 else
                                                     (0.7 * abs(phi), 0.3 * abs(phi)))
    # Kinematic heading of a non-slipping robot: phi degrees per gait cycle.
    traj = {"t": np.array([s.t for s in samples]),
            "swing": np.array([s.swing or "" for s in samples]),
            "left": np.array([s.left for s in samples]),
            "right": np.array([s.right for s in samples])}
    heading = math.degrees(heading_from_yaw(traj)[-1])
    # The last tick of p6 is one tick short of the end; no yaw moves in p6.
    assert heading == pytest.approx(sum(phis), abs=1e-9)


@settings(max_examples=25, deadline=None)
@given(gait_params(), st.permutations(ACTION_PHI), st.integers(0, 8))
def test_new_phi_only_at_stride_boundary(p, phis, k):
    """Changing the phi of cycle k leaves the walk untouched up to cycle k's boundary."""
    a = trajectory(p, list(phis))
    changed = list(phis)
    changed[k] = ACTION_PHI[(ACTION_PHI.index(phis[k]) + 4) % 9]
    b = trajectory(p, changed)
    first_tick = int(np.flatnonzero(a["boundary"] & (a["stride"] == k + 1))[0])
    for key in ("waist", "left", "right"):
        np.testing.assert_array_equal(a[key][:first_tick], b[key][:first_tick])
    # The latched phi is constant within each stride and changes only on boundaries.
    changes = np.flatnonzero(np.diff(a["phi"]) != 0) + 1
    assert np.all(a["boundary"][changes])


def test_heading_grows_monotonically_with_phi():
    p = GaitParams()
    headings = [heading_from_yaw(trajectory(p, [phi] * 3))[-1] for phi in ACTION_PHI]
    assert np.all(np.diff(headings) > 0)
    np.testing.assert_allclose(np.degrees(headings), 3 * np.array(ACTION_PHI), atol=1e-9)


def test_straight_walk_advances_stride_per_cycle():
    """With phi = 0 the swing foot moves S^G over the floor per step (S^G/2 at start/end)."""
    p = GaitParams()
    tr = trajectory(p, [0.0] * 4)
    ends = {}
    for ph in range(1, 7):
        idx = np.flatnonzero(tr["phase"] == ph)
        ends[ph] = (tr["left"][idx[0], 0], tr["right"][idx[0], 0])
    # Relative to the body, the swing foot goes from -S/4 to +S/4 in a gait phase.
    assert ends[3] == pytest.approx((-p.stride / 4, p.stride / 4))
    assert ends[4] == pytest.approx((p.stride / 4, -p.stride / 4))
    assert ends[5] == pytest.approx((-p.stride / 4, p.stride / 4))


# --- parameters ------------------------------------------------------------------------

def test_default_toml_equals_defaults():
    assert GaitParams.from_toml(DEFAULT_TOML) == GaitParams()


def test_toml_round_trip(tmp_path):
    p = GaitParams(period=0.5, stride=0.06, tick_rate=200.0)
    f = tmp_path / "g.toml"
    f.write_text(p.to_toml())
    assert GaitParams.from_toml(f) == p


def test_defaults_within_spec_walking_ranges():
    p = GaitParams()
    assert 0.4 <= p.period <= 0.5 and 0.06 <= p.stride <= 0.08
    assert 0.015 <= p.sway_y <= 0.025 and p.sway_x == 0 and p.bob_z == 0
    assert all(0.015 <= h <= 0.02 for h in (p.lift_start, p.lift_gait, p.lift_end))
    assert p.height == 0.19 and p.tick_rate == 100
    from gaitcore.golden.shared.geometry import DEFAULT_LEG
    assert p.hip_y == DEFAULT_LEG.hip_spacing / 2


@pytest.mark.parametrize("kw, needle", [
    (dict(period=0.0), "period must be in (0, 2]"),
    (dict(period=-1.0), "period"),
    (dict(lift_gait=0.18), "lift_gait must be in [0, 0.17)"),
    (dict(lift_start=0.5), "lift_start"),
    (dict(stride=0.5), "stride must be in [0, 0.43"),
    (dict(tick_rate=10.0), "tick_rate must be in [50, 1000] Hz"),
    (dict(height=0.3), "height"),
    (dict(sway_y=-0.01), "sway_y"),
    (dict(phi_max=0.0), "phi_max"),
    (dict(period=float("nan")), "period"),
    (dict(stride="far"), "stride must be a number"),
])
def test_bad_parameters_refused(kw, needle):
    with pytest.raises(ValueError) as exc:
        GaitParams(**kw)
    assert needle in str(exc.value)


def test_unknown_toml_key_refused(tmp_path):
    f = tmp_path / "g.toml"
    f.write_text("period = 0.45\nstrid = 0.07\n")
    with pytest.raises(ValueError, match="unknown gait parameter.*strid"):
        GaitParams.from_toml(f)


def test_bad_commands_refused():
    g = FloatGait(GaitParams())
    with pytest.raises(ValueError, match=r"phi must be in \[-10, 10\] deg"):
        g.set_phi(12)
    with pytest.raises(ValueError, match="stride length"):
        g.set_stride(0.9, 0.01)
    with pytest.raises(ValueError, match="lift"):
        g.set_stride(0.05, 0.3)


def _run_steps(p: GaitParams, steps: list, phi: float = 0.0):
    """The default walk with ``steps[k]`` (stride, lift) set just after step ``k`` has
    begun; the samples and, per step (phase 3 or 4), the swing foot's x at its end."""
    gait = FloatGait(p, phi=phi)
    ends, samples, k = [], [], 0
    while True:
        s = gait.tick()
        samples.append(s)
        if s.phase == 0:
            break
        first_of_phase = len(samples) == 1 or samples[-2].phase != s.phase
        if first_of_phase and s.phase in (3, 4):
            end = gait.peek(1.0)
            ends.append((s.phase, end[Coord.LX], end[Coord.RX]))
            if k < len(steps):
                gait.set_stride(*steps[k])
                k += 1
            else:
                gait.request_stop()
    return samples, ends


def test_each_step_takes_the_stride_set_during_the_step_before():
    p = GaitParams.from_toml(DEFAULT_TOML)
    steps = [(0.08, 0.02), (-0.04, 0.015), (0.0, 0.01), (0.06, 0.02)]
    _, ends = _run_steps(p, steps)
    # Step 0 (the first p3) runs the parameters' stride; step j + 1 the one set in step j;
    # the stop asked in step 4 lets its gait cycle finish, with the last stride.
    strides = [p.stride] + [s for s, _ in steps] + [steps[-1][0]]
    assert len(ends) == len(strides)
    for (phase, lx, rx), s in zip(ends, strides):
        swing, stance = (lx, rx) if phase == 3 else (rx, lx)
        assert swing == pytest.approx(s / 4, abs=1e-12), (phase, s)
        assert stance == pytest.approx(-s / 4, abs=1e-12), (phase, s)


def test_a_negative_stride_steps_backwards_and_stays_continuous():
    p = GaitParams.from_toml(DEFAULT_TOML)
    samples, ends = _run_steps(p, [(-0.06, 0.02)] * 4)
    assert all((lx if ph == 3 else rx) < 0 for ph, lx, rx in ends[1:])
    xs = np.array([[s.left[0], s.right[0]] for s in samples])
    # No jump: a tick moves a foot by at most its step over the phase's ticks, times pi/2.
    assert np.abs(np.diff(xs, axis=0)).max() <= 0.5 * (0.06 + p.stride) * np.pi / p.ticks_gait


def test_a_stride_beyond_the_reach_is_refused_either_way():
    p = GaitParams.from_toml(DEFAULT_TOML)
    gait = FloatGait(p)
    for bad in (p.max_stride, -p.max_stride):
        with pytest.raises(ValueError, match="stride length must be in"):
            gait.set_stride(bad, 0.01)
