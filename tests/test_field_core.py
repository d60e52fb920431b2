"""The field walk's core (hdl/push/field.py: paper 000's turning learner over the push
controller, ``gaitcore push-field --backend verilator``) against the bit-true field
controller (golden/push_field.py): in the closed loop with and without turning, and on a
scripted obs stream with every kind of input word (out of range, a fall, the target, an obs
after the episode's end)."""

import numpy as np
import pytest

from gaitcore.cosim.experiments.push_recovery.field import (field_run, field_settings,
                                                            hardware_job, make_controller)
from gaitcore.cosim.loop.backends import run_backend
from gaitcore.golden.controller import ControllerError
from gaitcore.golden.learner import Kind
from gaitcore.sim.imu import Imu, ImuNoise

SKIP = {"wall_s"}
ROBOT = "knee_error/right_knee_m0045"


def _rows(rows):
    return [{k: v for k, v in r.items() if k not in SKIP} for r in rows]


@pytest.mark.parametrize("turning", [True, False])
def test_the_core_walks_the_field_as_the_bit_true_model(tmp_path, turning):
    """Two 3 s episodes with exploration on Verilator: every cmd word (goals, decisions,
    the push controller's words), the Q-table and the map read back equal the bit-true
    model's, and the episodes are ``--backend fixed``'s to the last digit."""
    s = {"robot": ROBOT, "max_seconds": 3.0, "epsilon": 0.3, "turning": turning}
    hw, summary = field_run({**s, "backend": "verilator"}, 2, tmp_path / "hw", progress=False)
    ref, _ = field_run({**s, "backend": "fixed"}, 2, tmp_path / "ref", progress=False)
    assert summary["equal_bittrue"] and summary["q_equal"] and summary["map_equal"]
    assert summary["mismatches"] == 0 and summary["ticks"] == 600
    assert _rows(hw) == _rows(ref)
    assert [r["decisions"] for r in hw] == [3, 3]
    assert hw[0]["steps"] > 4 and hw[0]["stride_max_m"] > hw[0]["stride_min_m"]


def test_turning_reaches_the_gait(tmp_path):
    """The same episodes with and without turning part: phi reaches the gait (bit-true
    model; the core equals it, above)."""
    s = {"robot": ROBOT, "max_seconds": 3.0, "epsilon": 0.3, "backend": "fixed"}
    on, _ = field_run({**s, "turning": True}, 2, tmp_path / "on", progress=False)
    off, _ = field_run({**s, "turning": False}, 2, tmp_path / "off", progress=False)
    assert [r["decisions"] for r in on] == [r["decisions"] for r in off]
    assert on[1]["end_y_m"] != off[1]["end_y_m"]


def _script(seed: int):
    """Three episodes of scripted words: random cells, an IMU near still with noise; out of
    range words in the first, which ends in a fall (then one obs after its end); the
    second ends at the target; the third runs on."""
    rng = np.random.default_rng(seed)
    ctl = make_controller(field_settings(backend="fixed"))
    imu = Imu(ImuNoise(), seed=seed)

    def tick(state, event=Kind.NORMAL, fell=False):
        gyro = rng.normal(0, 0.3, 3)
        acc = np.array([rng.normal(0, 0.5), rng.normal(0, 0.5), 9.81])
        words = ctl.imu_reading(imu, gyro, acc)
        lead = ctl.lead_reading(float(rng.uniform(-0.08, 0.08)))
        return [int(state), int(event), [int(w) for w in words], int(lead), bool(fell)]

    cells = lambda n: [tick(int(rng.integers(0, 60))) for _ in range(n)]  # noqa: E731
    return ["start", ["epsilon", 0.5], *cells(120), tick(63), tick(5, 3), *cells(80),
            tick(17, Kind.DANGER, fell=True), tick(20), "start", *cells(200),
            tick(30, Kind.TARGET), "start", ["epsilon", 0.0], *cells(100)]


def test_every_input_word_is_the_models_on_the_core():
    """A scripted stream on Verilator: the core's cmd words, its error flags tick by tick,
    its Q-table and its map equal the bit-true model's; the out-of-range words set
    ``ControllerError.OBS`` on both, the learner learnt (the table moved from the shipped
    one)."""
    s = field_settings(robot=ROBOT)
    script = _script(3)
    job = {**hardware_job(s, 1), "replay": script}
    out = run_backend("verilator", job)
    assert out["equal_bittrue"] and out["q_equal"] and out["map_equal"], out["first_mismatch"]
    ticks = [e for e in script if e != "start" and e[0] != "epsilon"]
    assert out["ticks"] == len(ticks)
    errors = out["errors"]
    assert all(model == core for model, core in errors)
    first_bad = ticks.index([t for t in ticks if t[0] == 63][0])
    assert errors[first_bad - 1][0] == 0 and errors[first_bad][0] == ControllerError.OBS
    model = run_backend("fixed", job)
    assert model["errors"] == [[m, None] for m, _ in errors]
    shipped = np.asarray(make_controller(s).learner.q)
    assert not np.array_equal(np.asarray(out["q"]), shipped)
