"""The lateral reflex (golden/lateral.py) and its probe on the knee-error robots
(cosim/experiments/push_recovery/lateral.py, docs/push-recovery.md "The lateral reflex"):
the roll estimator's axis, the latch and its blend against a direct computation, the walk
it reuses unchanged, the push loop's option, and the committed record."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.push_recovery.lateral import lateral_walk, nominal_roll
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig, push_settings
from gaitcore.cosim.experiments.push_recovery.knee_error import FORWARD_S_CMD, loop_falls
from gaitcore.golden.gait import Coord, FloatGait
from gaitcore.golden.gait_bittrue import POS, BitTrueGait
from gaitcore.golden.lateral_bittrue import BLEND_FRAC, LateralBitTrue, LateralCodes
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO
from gaitcore.golden.lateral import LateralConfig, LateralReflex, RollFloat
from gaitcore.golden.push_controller import BitTruePushController, FloatPushController
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT, walk
from gaitcore.sim.imu import Imu
from gaitcore.sim.platform.field import DEFAULT_FIELD

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "docs" / "results" / "push" / "knee_error" / "lateral.json"
DOC = ROOT / "docs" / "push-recovery.md"
N_CYCLE = 2 * WALK_GAIT.ticks_gait


def _flat(deviation=0.0):
    """A nominal profile of zeros: the reflex then answers the roll itself."""
    return tuple([deviation] * N_CYCLE)


def test_roll_estimator_reads_a_left_lean_as_positive():
    # Leaning left by r tilts the body's +y axis down: a_y = -sin r, a_z = cos r (g).
    for r in (0.2, -0.1):
        est = RollFloat()
        for _ in range(400):
            roll, rate = est.step(0.0, -math.sin(r), math.cos(r))
        assert roll == pytest.approx(r, abs=1e-9)
        assert rate == 0.0
    # Rolling to the left is a negative rate about the body's +x axis.
    est = RollFloat()
    est.step(0.0, 0.0, 1.0)
    assert est.step(-0.5, 0.0, 1.0)[1] == pytest.approx(0.5)


def test_reading_the_roll_axis_leaves_the_pitch_axis_as_it_was():
    gyro, acc = (0.1, 0.2, 0.3), (0.5, -0.4, 9.7)
    plain, both = Imu(seed=3), Imu(seed=3)
    for _ in range(5):
        ref = plain.read(gyro, acc)
        both.read_roll(gyro, acc)
        assert both.read(gyro, acc) == ref
    exact = Imu(seed=None)
    assert exact.read_roll(gyro, acc) == pytest.approx((0.1, -0.4 / 9.80665, 9.7 / 9.80665))


@pytest.mark.parametrize("kwargs, message", [
    ({"gain": -0.1}, "gain"), ({"gain": 0.6}, "gain"), ({"limit": 0.0}, "limit"),
    ({"limit": 0.05}, "limit"), ({"nominal": (0.0,)}, "nominal"),
    ({"nominal": (0.0, 0.9)}, "nominal")])
def test_bad_settings_are_named(kwargs, message):
    args = {"gain": 0.05, "nominal": _flat(), **kwargs}
    with pytest.raises(ValueError, match=message):
        LateralConfig(**args)


def test_the_nominal_profile_must_cover_the_gaits_cycle():
    with pytest.raises(ValueError, match="nominal has 10 values"):
        LateralReflex(LateralConfig(0.05, (0.0,) * 10), WALK_GAIT)


def _samples(n):
    g = FloatGait(WALK_GAIT)
    out = []
    for k in range(n):
        out.append(g.tick())
        if k == n - 200:
            g.request_stop()
    return out


def test_the_offset_latches_once_a_step_and_blends_with_a_half_cosine():
    gain, limit, roll = 0.05, 0.02, 0.12
    reflex = LateralReflex(LateralConfig(gain, _flat(), limit), WALK_GAIT)
    reflex.roll = roll
    samples = _samples(600)
    target = min(gain * roll, limit)
    for s in samples:
        out = reflex.apply(s)
        # The ankles move by -offset in y and nothing else changes.
        assert out.left[1] == pytest.approx(s.left[1] - reflex.offset)
        assert out.right[1] == pytest.approx(s.right[1] - reflex.offset)
        assert (out.left[0], out.left[2:], out.right[0], out.right[2:]) == \
            (s.left[0], s.left[2:], s.right[0], s.right[2:])
        assert out.waist == s.waist
    # Independently: the offset of each tick from the phase list.
    reflex = LateralReflex(LateralConfig(gain, _flat(), limit), WALK_GAIT)
    reflex.roll = roll
    offsets = []
    for s in samples:
        reflex.apply(s)
        offsets.append(reflex.offset)
    phases = [s.phase for s in samples]
    modes = [s.mode for s in samples]
    expected, held = [], 0.0
    i = 0
    while i < len(samples):
        j = i
        while j < len(samples) and phases[j] == phases[i]:
            j += 1
        n = WALK_GAIT.ticks_half if phases[i] in (1, 2, 5, 6) else WALK_GAIT.ticks_gait
        to = target if modes[i] == "gait" else 0.0
        for k in range(j - i):
            u = 0.5 - 0.5 * math.cos(math.pi * min(1.0, (k + 1) / n))
            expected.append(held + (to - held) * u)
        held = expected[-1]
        i = j
    assert offsets == pytest.approx(expected, abs=1e-15)
    # It reaches the target by each gait step's end, is 0 in the start mode and back to 0
    # at the end of the walk; no tick moves the waist more than the half-cosine's steepest.
    assert max(offsets) == pytest.approx(target)
    assert all(o == 0.0 for o, m in zip(offsets, modes) if m == "start")
    assert offsets[-1] == pytest.approx(0.0, abs=1e-12)
    steepest = target * math.sin(math.pi / (2 * WALK_GAIT.ticks_half)) + 1e-12
    assert np.abs(np.diff(offsets)).max() <= steepest


def test_the_latch_reads_the_deviation_from_the_nominal_and_clips():
    nominal = tuple(0.01 * (k % 7) for k in range(N_CYCLE))
    reflex = LateralReflex(LateralConfig(0.1, nominal, 0.004), WALK_GAIT)
    reflex.roll = 0.03
    for s in _samples(400):
        reflex.apply(s)
    tick0 = nominal[0]
    tick_half = nominal[WALK_GAIT.ticks_gait]
    targets = [t for _, _, t in reflex.latches]
    # Phase 3 reads the cycle's first tick, phase 4 its middle one.
    assert targets[0] == pytest.approx(min(0.1 * (0.03 - tick0), 0.004))
    assert targets[1] == pytest.approx(float(np.clip(0.1 * (0.03 - tick_half), -0.004,
                                                     0.004)))
    assert all(abs(t) <= 0.004 for t in targets)


def test_gain_zero_is_the_open_loop_walk_tick_for_tick():
    inst = load_instance("knee_error/right_knee_0045")
    f = DEFAULT_FIELD
    r = walk(inst, WALK_GAIT, [0.0] * 40, seed=None, x=f.start[0], y=f.start[1],
             yaw=f.start_yaw, stop_x=f.target_line_x)
    a = lateral_walk(inst, 0.0, None)
    assert r.fell and a.fell
    assert a.t == pytest.approx(r.t[-1])
    assert a.y_end == r.torso[-1][1]
    assert a.x_distance == pytest.approx(r.torso[-1][0] - r.torso[0][0])


def test_the_reflex_keeps_the_issue_robot_up_where_its_walk_falls():
    inst = load_instance("knee_error/right_knee_0045")
    assert lateral_walk(inst, 0.0, 0).fell
    on = lateral_walk(inst, 0.05, 0, max_strides=12)
    assert not on.fell
    assert on.offsets and max(abs(o) for o in on.offsets) <= 0.02


def test_the_nominal_profile_is_the_default_robots_rocking():
    nom = np.array(nominal_roll())
    assert len(nom) == N_CYCLE
    # About +-7 degrees: right at the cycle's start (standing on the right foot as the
    # left swings), left half a cycle on.
    assert math.degrees(nom.min()) < -5 and math.degrees(nom.max()) > 3
    # docs/push-recovery.md quotes the profile's range from the committed record.
    record = np.degrees(json.loads(RECORD.read_text())["nominal_roll_rad"])
    assert np.round(record.min(), 1) == -7.9 and np.round(record.max(), 1) == 4.9
    assert np.abs(np.degrees(nom) - record).max() < 1e-9
    assert nom[0] < 0 < nom[WALK_GAIT.ticks_gait + WALK_GAIT.ticks_gait // 2 - 20]


def test_the_push_loop_takes_the_reflex_on_every_backend():
    settings = push_settings(LoopConfig(lateral_gain=0.05))
    assert settings.lateral.gain == 0.05
    assert len(settings.lateral.nominal) == 2 * settings.gait.ticks_gait
    assert FloatPushController(settings).lateral is not None
    assert BitTruePushController(settings).lateral is not None
    assert push_settings(LoopConfig()).lateral is None
    assert BitTruePushController(push_settings(LoopConfig())).lateral is None
    # the hardware backends build the push controller's core with the reflex's
    for backend in ("amaranth", "icarus", "verilator"):
        assert push_settings(LoopConfig(lateral_gain=0.05, backend=backend)).lateral == \
            settings.lateral
    with pytest.raises(ValueError, match="lateral_gain"):
        LoopConfig(lateral_gain=0.7)
    # The bit-true controller wants the roll axis's three words beside the pitch's.
    ctl = BitTruePushController(settings)
    with pytest.raises(ValueError, match="6 words expected"):
        ctl.tick((0, 0, 8192), 0, False)


def test_the_blend_rom_ends_on_the_target_and_serves_both_phase_lengths():
    codes = LateralCodes(LateralConfig(0.05, _flat()), WALK_GAIT)
    h = np.array(codes.blend)
    assert len(h) == WALK_GAIT.ticks_gait and h[-1] == 1 << BLEND_FRAC
    assert np.all(np.diff(h) > 0)
    # Symmetric about the phase's middle: H[j] + H[n - 2 - j] = 1 (in ROM codes, +-1).
    n = len(h)
    assert np.abs(h[:-1] + h[::-1][1:] - (1 << BLEND_FRAC)).max() <= 1
    # A half phase's tick k reads H[2k + 1]: the half-cosine at (k + 1) / ticks_half.
    k = np.arange(WALK_GAIT.ticks_half)
    ref = (1 - np.cos(np.pi * (k + 1) / WALK_GAIT.ticks_half)) / 2
    assert np.abs(h[2 * k + 1] / 2 ** BLEND_FRAC - ref).max() <= 2 ** -BLEND_FRAC
    assert n == 2 * WALK_GAIT.ticks_half


def _code_samples(n):
    g = BitTrueGait(WALK_GAIT)
    out = []
    for k in range(n):
        out.append(g.tick_codes())
        if k == n - 200:
            g.request_stop()
    return [x for x in out if x is not None]


def test_bit_true_reflex_follows_the_float_one_on_the_same_words():
    """Both models on one stream of roll-axis words (the float one reads them as floats):
    the offsets agree within the estimator's and the products' rounding."""
    rng = np.random.default_rng(5)
    nominal = nominal_roll()
    cfg = LateralConfig(0.05, nominal)
    fl, bt = LateralReflex(cfg, WALK_GAIT), LateralBitTrue(cfg, WALK_GAIT)
    codes = _code_samples(900)
    floats = _samples(900)[:len(codes)]      # the float gait goes on idling after its end
    assert len(codes) > 700 and [s.phase for s in floats] == [c.phase for c in codes]
    worst = 0.0
    for t, (sf, sc) in enumerate(zip(floats, codes)):
        roll = 0.15 * math.sin(2 * math.pi * t / 88) + 0.05 * rng.normal()
        words = (int(GYRO.to_int(-0.15 * 2 * math.pi / 0.88 * math.cos(2 * math.pi * t / 88))),
                 int(ACCEL.to_int(-math.sin(roll))), int(ACCEL.to_int(math.cos(roll))))
        fl.sense(*(float(GYRO.to_float(words[0])), float(ACCEL.to_float(words[1])),
                   float(ACCEL.to_float(words[2]))))
        bt.sense(*words)
        out_f, out_c = fl.apply(sf), bt.apply(sc)
        worst = max(worst, abs(fl.offset - float(POS.to_float(bt.offset))))
        assert out_c.codes[Coord.LY] == int(POS.saturate(sc.codes[Coord.LY] - bt.offset))
        assert out_c.codes[Coord.RY] == int(POS.saturate(sc.codes[Coord.RY] - bt.offset))
        assert [c for i, c in enumerate(out_c.codes) if i not in (Coord.LY, Coord.RY)] == \
            [c for i, c in enumerate(sc.codes) if i not in (Coord.LY, Coord.RY)]
    assert len(bt.latches) == len(fl.latches) > 15
    # The estimators agree within the pitch estimator's bound (docs/balance.md:
    # 2**k * 4e-7 + 1e-5 rad, k = 6), times the gain, plus two gait_pos codes of rounding
    # and the blend ROM's (the limit times 2**-16).  Measured: 1.2e-6 m.
    bound = 0.05 * (2 ** 6 * 4e-7 + 1e-5) + 2 * POS.lsb + cfg.limit * 2.0 ** -BLEND_FRAC
    assert 0 < worst <= bound, worst


def test_bit_true_reflex_defines_every_word():
    cfg = LateralConfig(0.5, tuple([-0.5] * N_CYCLE), 0.03)
    bt = LateralBitTrue(cfg, WALK_GAIT)
    lo, hi = GYRO.min_int, GYRO.max_int
    for s in _code_samples(400):
        bt.sense(lo, ACCEL.max_int, ACCEL.min_int)
        bt.apply(s)
        assert abs(bt.offset) <= bt.codes.limit
    # The gyro's most negative word negates to the most positive, not around.
    bt.reset()
    bt.sense(lo, 0, 8192)
    bt.sense(lo, 0, 8192)
    assert bt.rate_code == hi


def test_the_bit_true_reflex_keeps_the_issue_robot_up_in_the_loop():
    inst = load_instance("knee_error/right_knee_0045")
    for gain, falls in ((0.0, True), (0.05, False)):
        p = loop_falls(inst, s_cmd=FORWARD_S_CMD, learn=False, backend="fixed", seed=0,
                       duration=12.0, config=LoopConfig(lateral_gain=gain, backend="fixed"))
        assert bool(p.falls) is falls, (gain, p.falls)


RANGE = re.compile(r"^(\d+)/(\d+), line (\d+), (-?\d+)(?:(?:-|\.\.)(-?\d+))?$")


def _section(title):
    text = DOC.read_text()
    start = text.index(title)
    return text[start:text.index("\n## ", start)]


def _rows(table_text, header):
    """The rows of the markdown table whose header starts with ``header``."""
    lines = table_text[table_text.index(header):].splitlines()
    out = []
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        out.append([c.strip() for c in line.strip("|").split("|")])
    return out


def _name(robot):
    return "default" if robot == "default" else f"knee_error/{robot}"


def test_the_straight_walk_table_is_the_record():
    walks = json.loads(RECORD.read_text())["walks"]
    rows = _rows(_section("### The lateral reflex"), "| robot | gain 0 (open loop)")
    assert len(rows) == 13
    for robot, *cells in rows:
        for cell, gain in zip(cells, (0.0, 0.03, 0.05, 0.07)):
            rs = [w for w in walks if w["robot"] == _name(robot) and w["law"] == "sway"
                  and w["gain"] == gain]
            m = RANGE.match(cell.replace("**", ""))
            assert m, (robot, cell)
            fell, n, line, lo, hi = m.groups()
            xs = [round(100 * w["x_distance"]) for w in rs]
            assert (int(fell), int(n), int(line)) == (
                sum(w["fell"] for w in rs), len(rs), sum(w["reached_line"] for w in rs))
            assert (int(lo), int(hi if hi is not None else lo)) == (min(xs), max(xs)), \
                (robot, gain, xs)


def test_at_the_kept_gain_no_walk_falls_and_the_other_laws_fall():
    walks = json.loads(RECORD.read_text())["walks"]
    kept = [w for w in walks if w["law"] == "sway" and w["gain"] == 0.05]
    assert len(kept) == 52 and not any(w["fell"] for w in kept)
    assert sum(w["fell"] for w in walks if w["law"] == "sway" and w["gain"] == 0.0) == 37
    place = [w for w in walks if w["law"] == "place"]
    assert len(place) == 24 and all(w["fell"] for w in place)
    legs = {w["gain"]: [] for w in walks if w["law"] == "legs"}
    for w in walks:
        if w["law"] == "legs":
            legs[w["gain"]].append(w["fell"])
    # Stands only at +2 and +2.5 mm of the right leg (docs: a window of about 1 mm).
    assert legs == {0.001: [True, True], 0.002: [False, False], 0.0025: [False, False],
                    0.003: [True, False]}


CELL = re.compile(r"^(\d+)(?: \((-?\d+)\))? / (\d+)(?: \((-?\d+)\))?$")


@pytest.mark.parametrize("record, header, cases, eta", [
    ("lateral_loop.json", "| robot | forward, learner off",
     ((False, 0.07), (True, 0.07), (True, 0.0)), 0.3),
    ("lateral_loop_eta005.json", "| robot | forward, learner on (eta 0.05)",
     ((True, 0.07), (True, 0.0)), 0.05)])
def test_the_push_loop_tables_are_the_records(record, header, cases, eta):
    data = json.loads(RECORD.with_name(record).read_text())
    assert data["eta"] == eta and data["lateral_gain"] == 0.05
    runs = data["runs"]
    rows = _rows(_section("### The lateral reflex"), header)
    assert len(rows) == 13
    for robot, *cells in rows:
        for cell, (learn, s_cmd) in zip(cells, cases):
            m = CELL.match(cell)
            assert m, (robot, cell)
            for gain, falls, best in ((0.0, m.group(1), m.group(2)),
                                      (0.05, m.group(3), m.group(4))):
                rs = [r for r in runs if r["robot"] == _name(robot) and r["learn"] == learn
                      and r["s_cmd"] == s_cmd and r["lateral_gain"] == gain]
                assert len(rs) == 2, (robot, learn, s_cmd, gain)
                assert int(falls) == sum(len(r["falls"]) for r in rs), (robot, cell)
                if best is not None:
                    assert int(best) == round(100 * max(r["best_x"] for r in rs)), \
                        (robot, cell)
    # The summaries' claims: with the reflex on, no robot falls forward with the learner
    # off, nor with it on at eta 0.05.
    forward = [r for r in runs if r["s_cmd"] == 0.07 and r["lateral_gain"] == 0.05
               and (not r["learn"] or eta == 0.05)]
    assert len(forward) == (52 if eta == 0.05 else 26)
    assert not any(r["falls"] for r in forward)


def test_the_push_command_runs_the_reflex_and_records_it(tmp_path):
    out = tmp_path / "run"
    assert main(["push", "--out", str(out), "--seeds", "1", "--duration", "4",
                 "--push-times", "3", "--lateral-gain", "0.05", "--no-video", "--quiet"]) == 0
    assert json.loads((out / "settings.json").read_text())["lateral_gain"] == 0.05
    assert "lateral_gain = 0.05" in (out / "report.md").read_text()
    # Off (the default), the setting stays out of the folder: older folders stay resumable.
    off = tmp_path / "off"
    assert main(["push", "--out", str(off), "--seeds", "1", "--duration", "4",
                 "--push-times", "3", "--no-video", "--quiet"]) == 0
    assert "lateral_gain" not in json.loads((off / "settings.json").read_text())
