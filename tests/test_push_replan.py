"""The float gait's mid-swing re-plan (docs/push-recovery.md, "Re-planning the stride
mid-step"): off by default and then nothing changes; on, a stride re-planned mid-swing keeps
every coordinate's position and velocity and every joint goal free of jumps, and the foot
lands where the new stride puts it."""

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery import loop as L
from gaitcore.cosim.experiments.push_recovery import oracle as O
from gaitcore.golden.controller import float_leg_goals
from gaitcore.golden.gait import FloatGait, GaitParams, drive, hermite_replan

GAIT = L.IN_PLACE_GAIT


def _walk(replan=None, at=None, stride=0.3, n=200):
    """The in-place gait for ``n`` ticks; with ``at = (tick, stride)`` a re-plan asked
    before tick ``tick`` (inside a gait step).  Returns the samples and the goals."""
    g = FloatGait(GAIT, replan=replan)
    rows = []
    for k in range(n):
        if at is not None and k == at:
            assert g.can_replan()
            assert g.replan_stride(stride)
        rows.append(g.tick())
    goals, unreachable = float_leg_goals(rows)
    assert not unreachable.any()
    return rows, goals


def test_off_by_default_and_the_walk_unchanged():
    p = GaitParams()
    strides = [(0.07, 0.018), (0.12, 0.02), (-0.05, 0.018), (0.2, 0.018)]
    ref = drive(FloatGait(p, phi=0.0), [0, 2, -4, 7], strides)
    assert FloatGait(p).replan is None
    with pytest.raises(RuntimeError):
        FloatGait(p).replan_stride(0.1)
    for mode in (None, "both", "swing"):
        # the option set, no re-plan asked: the same samples, bit for bit
        assert drive(FloatGait(p, phi=0.0, replan=mode), [0, 2, -4, 7], strides) == ref


def test_the_loop_is_unchanged_with_the_option_off_or_never_triggered():
    base = dict(duration=3.0, push_times=(2.5,), mass_scale=0.5)
    keys = ("t", "theta", "rate", "activation", "query", "theta_true")
    for learn, mode in ((True, None), (False, "both")):
        # learning, the option off; untrained (A_p = 0 every tick), the option on but
        # nothing to re-plan: the default run, bit for bit
        ref = L.run_balance(L.LoopConfig(**base, learn=learn), 0, keep_maps=False)
        run = L.run_balance(L.LoopConfig(**base, learn=learn, replan=mode), 0,
                            keep_maps=False)
        for k in keys:
            np.testing.assert_array_equal(getattr(run, k), getattr(ref, k))
        assert run.impulses == ref.impulses and run.falls == ref.falls
        assert run.controller.replans == []
    with pytest.raises(ValueError):
        L.LoopConfig(replan="both", backend="fixed")


@pytest.mark.parametrize("u_at", [0.3, 0.7])
@pytest.mark.parametrize("mode", ["both", "swing"])
def test_a_replan_keeps_every_joint_continuous(u_at, mode):
    n_gait = GAIT.ticks_gait
    at = n_gait + round(u_at * n_gait)              # inside the first p3 (left swings)
    plain, g0 = _walk()
    rows, g1 = _walk(mode, at)
    # untouched up to the re-plan
    assert rows[:at] == plain[:at]
    np.testing.assert_array_equal(g1[:at], g0[:at])
    # position and velocity continuous at the re-plan: the cubic leaves the last sample
    # with the blend's slope (second differences of the coordinate stay small)
    lx = np.array([r.left[0] for r in rows])
    d = np.diff(lx)
    assert abs(d[at - 1] - d[at - 2]) < 2e-3 and abs(d[at] - d[at - 1]) < 2e-3
    # the swing foot lands at +S/4 at the step's end; the stance foot at -S/4 ("both")
    end = 2 * n_gait                                 # first tick of p4 = end of p3
    assert lx[end] == pytest.approx(0.3 / 4, abs=1e-12)
    rx_end = rows[end].right[0]
    assert rx_end == pytest.approx(-0.3 / 4 if mode == "both" else 0.0, abs=1e-12)
    # no joint jumps: the re-plan tick changes no goal more than the ticks around it do
    step = np.abs(np.diff(g1, axis=0))              # step[k]: goals[k] - goals[k - 1]
    k = at - 1
    neighbours = np.maximum(step[k - 1], step[k + 1])
    assert np.all(step[k] <= neighbours + 0.05 * step.max())
    # and no tick of the re-planned walk moves a joint much more than a normal tick of a
    # walk that takes the same stride at the step's start (a late re-plan lands in less
    # time, so faster, but by a bounded factor)
    normal = _walk_latched(0.3)
    ratio = step.max() / np.abs(np.diff(normal, axis=0)).max()
    assert ratio < (1.2 if u_at < 0.5 else 2.0)     # measured: 1.04, 1.72


def _walk_latched(stride, n=200):
    g = FloatGait(GAIT)
    rows = []
    for k in range(n):
        if k == GAIT.ticks_gait - 1:
            g.set_stride(stride, GAIT.lift_gait)     # latched at the first p3 (tick 44)
        if k == GAIT.ticks_gait + 1:
            g.set_stride(0.0, GAIT.lift_gait)
        rows.append(g.tick())
    return float_leg_goals(rows)[0]


def test_hermite_ends_and_a_second_replan():
    v, s = hermite_replan(0.4, 0.01, -0.2, 0.05, 0.4)
    assert v == pytest.approx(0.01) and s == pytest.approx(-0.2)
    v, s = hermite_replan(0.4, 0.01, -0.2, 0.05, 1.0)
    assert v == pytest.approx(0.05) and s == pytest.approx(0.0, abs=1e-12)
    # a re-plan on a re-planned coordinate starts from the cubic (no jump either)
    g = FloatGait(GAIT, replan="both")
    rows = []
    for k in range(140):
        if k in (50, 70):                            # inside the first p3
            assert g.replan_stride(0.2 if k == 50 else -0.1)
        rows.append(g.tick())
    lx = np.array([r.left[0] for r in rows])
    d2 = np.abs(np.diff(lx, 2))
    assert d2.max() < 2e-3
    assert lx[2 * GAIT.ticks_gait] == pytest.approx(-0.1 / 4, abs=1e-12)
    assert rows[2 * GAIT.ticks_gait].left[2] == pytest.approx(-GAIT.height)


def test_the_scripted_replan_reaches_the_gait_within_a_tick_of_the_hit():
    cfg = L.LoopConfig(mass_scale=0.01, replan="both")
    hit = O.hit_time(cfg, 0.3)
    tr = O.try_strides(cfg, hit, (0.1, 0.05, 0.0), hold_s=1.2, replan_delay=1)
    assert tr.replans == ((0.01, 0.1),)
    assert tr.latched == (0.05, 0.0)


def test_a_cut_replan_ends_the_step_sooner_without_jumps():
    # re-planned at 0.3 of the first p3 and cut to end 8 ticks later: the next step starts
    # there, the swing foot has landed at +S/4 and on the floor, and no coordinate jumps
    n_gait = GAIT.ticks_gait
    at = n_gait + round(0.3 * n_gait)
    g = FloatGait(GAIT, replan="both")
    rows = []
    for k in range(200):
        if k == at:
            assert g.replan_stride(0.2, ticks=8)
        rows.append(g.tick())
    end = at - 1 + 8
    assert rows[end].phase == 4 and rows[end - 1].phase == 3
    assert rows[end].left[0] == pytest.approx(0.05, abs=1e-12)
    assert rows[end].left[2] == pytest.approx(-GAIT.height, abs=1e-12)
    # a gait cycle later the walk runs on at its period
    assert rows[end + n_gait].phase == 3 and rows[end + n_gait - 1].phase == 4
    coords = np.array([(*r.waist, *r.left, *r.right) for r in rows])
    assert np.abs(np.diff(coords, axis=0)).max() < 0.02
    lx = coords[:, 3]
    # sagittal velocity kept at the cut: second differences within the cubic's own
    # acceleration (at most 6 dx / n**2 = 4.7e-3 m for 0.05 m in 8 ticks; measured 3.5e-3)
    assert np.abs(np.diff(lx, 2)).max() < 4.7e-3
    goals, unreachable = float_leg_goals(rows)
    assert not unreachable.any()
    # and the step counter of the scripted function follows the cut step
    cfg = L.LoopConfig(mass_scale=0.01, replan="both", replan_ticks=8)
    hit = O.hit_time(cfg, 0.3)
    tr = O.try_strides(cfg, hit, (0.1, 0.05, 0.0), hold_s=1.2, replan_delay=1)
    assert tr.replans == ((0.01, 0.1),) and tr.latched == (0.05, 0.0)
