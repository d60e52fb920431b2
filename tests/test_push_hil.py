"""Paper 002's loop with the push controller's core in the loop (cosim/experiments/
push_recovery/jobs.py): on Verilator and Icarus every tick's cmd equals the bit-true
model's, and the whole run (pitch, strides, falls, impulses) equals the run on the bit-true
controller; the port's check catches a word that differs."""

import json

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.push_recovery import loop as L
from gaitcore.cosim.experiments.push_recovery.jobs import PushPort
from gaitcore.cosim.experiments.push_recovery.runner import run_config
from gaitcore.golden.push_controller import BitTruePushController
from gaitcore.hdl.lwpr.program import Program


def same_run(a, b):
    assert np.array_equal(a.theta, b.theta, equal_nan=True)
    assert np.array_equal(a.activation, b.activation, equal_nan=True)
    assert [(s.t_start, s.stride, s.learnt, s.fallen) for s in a.steps] == \
        [(s.t_start, s.stride, s.learnt, s.fallen) for s in b.steps]
    assert a.falls == b.falls and a.impulses == b.impulses
    assert a.n_fields == b.n_fields


def test_verilator_runs_the_push_and_its_fall_as_the_bit_true_controller():
    # 6 s walking in place, a push at 5 s that fells the robot: 13 steps learnt from,
    # the fall's step among them, the map's full store of 64 states a step.
    cfg = dict(duration=6.0, push_times=(5.0,))
    hw = run_config(L.LoopConfig(**cfg, backend="verilator"), 0)
    assert hw.equal_bittrue, hw.first_mismatch
    fx = L.run_balance(L.LoopConfig(**cfg, backend="fixed"), 0, keep_maps=False)
    same_run(hw, fx)
    assert hw.falls and sum(1 for s in hw.steps if s.learnt) >= 10 and hw.n_fields > 3
    # A tick that closes a step waits for its learning: far longer than the others, and
    # within the 10 ms control tick at 100 MHz.
    c = hw.tick_cycles
    assert len(c) == np.count_nonzero(~np.isnan(hw.theta)) + len(hw.falls)
    assert np.median(c) < 2000 < c.max() < 1_000_000


def test_the_learnt_map_read_back_after_two_pushes_is_the_models():
    # 6 s, pushes at 2 s (it fells the robot) and 5 s (absorbed); at the run's end the job
    # reads every field's words back through the core's read-out port (dump_req/dump) and
    # compares them with the bit-true model's state (Program.field_image): map_equal, part
    # of equal_bittrue.
    cfg = dict(duration=6.0, push_times=(2.0, 5.0))
    hw = run_config(L.LoopConfig(**cfg, backend="verilator"), 0)
    assert hw.map_equal is True, hw.map_mismatch
    assert hw.equal_bittrue, hw.first_mismatch
    assert len(hw.impulses) == 2 and all(i[0] > 0.5 for i in hw.impulses)
    assert hw.n_fields > 10 and sum(1 for s in hw.steps if s.learnt) >= 10


def test_icarus_runs_a_short_walk_as_the_bit_true_controller():
    cfg = dict(duration=3.0, push_times=(2.0,), capacity=4)
    hw = run_config(L.LoopConfig(**cfg, backend="icarus"), 0)
    assert hw.equal_bittrue, hw.first_mismatch
    same_run(hw, L.run_balance(L.LoopConfig(**cfg, backend="fixed"), 0, keep_maps=False))
    assert [s.learnt for s in hw.steps if s.learnt] and max(s.learnt for s in hw.steps) == 4


def test_the_command_reports_equal_bittrue(tmp_path):
    out = tmp_path / "push"
    assert main(["push", "--out", str(out), "--seeds", "1", "--duration", "3",
                 "--push-times", "2.5", "--no-video", "--quiet", "--backend",
                 "verilator"]) == 0
    res = json.loads((out / "push.json").read_text())
    assert res["equal_bittrue"] is True and res["summary"]["equal_bittrue"] is True
    assert res["runs"][0]["equal_bittrue"] is True


class FakeBus:
    """A bus whose core answers what the test says."""

    def __init__(self, answer):
        self.answer, self.clock, self.sent = answer, 0, []

    def now(self):
        return self.clock

    def set(self, name, value):
        pass

    async def put(self, name, payload):
        self.sent.append((name, payload))
        self.clock += 1

    async def get(self, name):
        self.clock += 5
        return self.answer(self.sent[-1][1])

    async def pulse(self, name):
        self.clock += 1


def test_the_port_catches_a_word_that_differs():
    settings = L.make_controller(L.LoopConfig(backend="fixed")).settings
    ref = BitTruePushController(settings)
    words, lead = (12, -40, 8150), 0

    def honest(_obs):
        c = ref.tick(words, lead, False)
        return {"goals": list(map(int, c.goals)), "started": int(c.started),
                "closed": 0, "walking": 1, **{k: c.words[k] for k in ("pitch", "rate", "b",
                                                                      "stride")}}

    port = PushPort(FakeBus(honest), BitTruePushController(settings))
    L.run_sync(port.tick(words, lead, False))
    assert port.mismatches == 0 and port.tick_cycles == [5]

    sent = []

    def off_by_one(obs):
        c = honest(obs)
        c["goals"][3] += 1
        sent.append(list(c["goals"]))
        return c

    port.bus = FakeBus(off_by_one)
    cmd = L.run_sync(port.tick(words, lead, False))
    assert port.mismatches == 1 and port.first_mismatch["tick"] == 1
    assert set(port.first_mismatch) == {"tick", "goals"}
    # The robot walks on the core's goals, not the model's.
    assert cmd.goals.tolist() == sent[0]


class MapBus(FakeBus):
    """A bus whose core's map is ``fields`` (slot -> word dicts): n_fields and dump."""

    def __init__(self, fields):
        super().__init__(lambda req: {"word": fields[req["field"]][req["slot"]]})
        self.fields = fields

    async def read(self, name):
        assert name == "n_fields"
        return len(self.fields)


def test_the_port_catches_a_map_word_that_differs():
    settings = L.make_controller(L.LoopConfig(backend="fixed")).settings
    shadow = BitTruePushController(settings)
    shadow.balance.map.update([6000, -2000, 0], 300)
    shadow.balance.map.update([-30000, 20000, 0], -200)
    prog = Program(settings.lwpr)
    fields = [prog.field_image(fc) for fc in shadow.balance.map.fields]
    assert len(fields) == 2
    port = PushPort(MapBus(fields), shadow)
    assert L.run_sync(port.check_map()) and port.map_mismatch is None
    beta0 = prog.slot_names.index("beta0")
    fields[1][beta0] += 1
    assert not L.run_sync(port.check_map())
    assert port.map_mismatch == {"field": 1, "slot": "beta0",
                                 "words": [fields[1][beta0], fields[1][beta0] - 1]}
    port.bus = MapBus(fields[:1])
    assert not L.run_sync(port.check_map()) and port.map_mismatch == {"n_fields": [1, 2]}


@pytest.mark.slow      # the Amaranth simulator: minutes for 2 s of walking
def test_amaranth_runs_a_short_walk_as_the_bit_true_controller():
    cfg = dict(duration=2.1, push_times=(2.0,), capacity=4)
    hw = run_config(L.LoopConfig(**cfg, backend="amaranth"), 0)
    assert hw.equal_bittrue, hw.first_mismatch
    same_run(hw, L.run_balance(L.LoopConfig(**cfg, backend="fixed"), 0, keep_maps=False))
