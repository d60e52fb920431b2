"""Paper 003's navigation with the hexapod controller's core in the loop
(cosim/experiments/hexapod_hil): on Verilator, Icarus and the Amaranth simulator every
tick's cmd and every table row equals the bit-true model's, and the whole run (every cmd
word, the CoG tracks, the actions, the final Q-tables) equals the run on ``fixed``; the
port's check catches a word that differs."""

import json

import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.hexapod_hil.jobs import job_of, run_on_backend
from gaitcore.cosim.experiments.hexapod_hil.ports import HexPort
from gaitcore.cosim.experiments.hexapod_hil.run import same_run
from gaitcore.cosim.loop.ports import run_sync
from gaitcore.golden.hexapod.controller import (EVENT_START, BitTrueHexapodController,
                                                HexapodControllerConfig)
from gaitcore.golden.hexapod.learning import ALL_GROUND


def job(**kw):
    return job_of(show_progress=False, **kw)


def check_hil(hw: dict, fx: dict, job: dict) -> None:
    assert hw["equal_bittrue"], hw["first_mismatch"]
    assert hw["mismatches"] == 0 and len(hw["tick_cycles"]) == hw["ticks"] == fx["ticks"]
    assert same_run(hw, fx)
    # the tables read back are the loaded ones, learnt on in the walk
    loaded = np.array(job["tables"])
    assert np.any(loaded != 0) and np.any(hw["tables"] != loaded)


def test_verilator_navigates_as_the_bit_true_controller():
    # pose 2 (off the path: the navigation core turns), 3 iterations, after 200 iterations
    # of learning to walk on the host
    j = job(poses=(2,), max_iterations=3, pretrain=200)
    fx, hw = run_on_backend("fixed", j), run_on_backend("verilator", j)
    check_hil(hw, fx, j)
    turns = np.asarray(hw["fields"])[:, 5]
    assert np.any(turns != 0) and hw["ticks"] == 3 * 25 + 1
    # the trained tables decide the legs: an untrained controller steps otherwise
    untrained = run_on_backend("fixed", dict(j, tables=np.zeros((6, 64, 2), int).tolist()))
    assert not np.array_equal(untrained["actions"][0], fx["actions"][0])
    c, step = hw["tick_cycles"], np.asarray(hw["fields"])[:, 7].astype(bool)
    assert np.all(c[~step] <= 6 * 301 + 10) and c[step].max() < 8000


def test_verilator_drives_mujoco_as_the_bit_true_controller():
    j = job(plant="mujoco", poses=(1,), max_iterations=2, pretrain=20)
    fx, hw = run_on_backend("fixed", j), run_on_backend("verilator", j)
    check_hil(hw, fx, j)
    assert fx["tracks"][0][-1][0] > 0.05       # it walked forward on the core's goals


def test_icarus_runs_a_few_ticks_as_the_bit_true_controller():
    j = job(poses=(1,), max_iterations=1, pretrain=50)
    fx, hw = run_on_backend("fixed", j), run_on_backend("icarus", j)
    check_hil(hw, fx, j)


@pytest.mark.slow        # the Amaranth simulator: about a minute for one iteration
def test_amaranth_runs_an_iteration_as_the_bit_true_controller():
    j = job(poses=(3,), max_iterations=1, pretrain=50)
    fx, hw = run_on_backend("fixed", j), run_on_backend("amaranth", j)
    check_hil(hw, fx, j)


class FakeBus:
    """A bus whose core answers what ``answer(name, last payload)`` says."""

    def __init__(self, answer):
        self.answer, self.clock, self.sent = answer, 0, []

    def now(self):
        return self.clock

    async def put(self, name, payload):
        self.sent.append((name, payload))
        self.clock += 1

    async def get(self, name):
        self.clock += 7
        return self.answer(name, self.sent[-1][1])


def honest_core(config, corrupt=None):
    """A core that is the model, but for ``corrupt(name, answer)``."""
    ref = BitTrueHexapodController(config)

    def answer(name, p):
        if name == "cmd":
            t = ref.tick(p["event"], p["s"], p["r"], p["y"], p["theta"])
            a = {"goals": list(t.goals), **{k: int(getattr(t, k)) for k in t._fields[1:]}}
        else:
            row = ref.table(p["write"], p["leg"], p["s"], p["q"])
            a = {"q": list(row.q), "error": int(row.error)}
        return corrupt(name, a) if corrupt else a
    return answer


def test_the_port_catches_a_word_that_differs():
    cfg = HexapodControllerConfig()
    port = HexPort(FakeBus(honest_core(cfg)), BitTrueHexapodController(cfg))
    run_sync(port.table(1, 2, 5, (300, -40)))
    assert run_sync(port.table(0, 2, 5)).q == (300, -40)
    run_sync(port.tick(EVENT_START, ALL_GROUND, (0,) * 6, 1000, 0))
    assert port.mismatches == 0 and port.tick_cycles == [7]

    def bad_goal(name, a):
        if name == "cmd":
            a["goals"][4] += 1
        return a
    port = HexPort(FakeBus(honest_core(cfg, bad_goal)), BitTrueHexapodController(cfg))
    got = run_sync(port.tick(EVENT_START, ALL_GROUND, (0,) * 6, 1000, 0))
    assert port.mismatches == 1 and set(port.first_mismatch) == {"tick", "goals"}
    g, want = port.first_mismatch["goals"]
    assert g[4] == want[4] + 1 and list(got.goals) == g      # the loop goes on the core's

    def bad_row(name, a):
        if name == "table_row":
            a["q"][1] -= 1
        return a
    port = HexPort(FakeBus(honest_core(cfg, bad_row)), BitTrueHexapodController(cfg))
    run_sync(port.table(0, 0, 63))
    assert port.first_mismatch == {"table": 0, "q": [[0, -1], [0, 0]]}


def test_the_command_writes_equal_bittrue_and_refuses_bad_backends(tmp_path, capsys):
    out = tmp_path / "hil"
    assert main(["hexapod", "hil", "--out", str(out), "--backend", "fixed", "verilator",
                 "--max-iterations", "1", "--pretrain", "20", "--quiet"]) == 0
    res = json.loads((out / "hil.json").read_text())
    assert res["equal_bittrue"] == {"fixed": True, "verilator": True}
    v = res["summary"]["verilator"]
    assert v["equal_bittrue"] is True and v["same_as_fixed"] is True
    assert v["ticks"] == 26 and v["wall_s"] > 0 and v["clocks_per_tick"]["sample_max"] > 1800
    with pytest.raises(SystemExit):
        main(["hexapod", "hil", "--out", str(out), "--backend", "float"])
    err = capsys.readouterr().err
    assert "--backend" in err and "verilator" in err and "'float'" in err
