"""The hexapod controller core (hdl/hexapod/controller.py) equals golden/hexapod/
controller.py's BitTrueHexapodController on every cmd word: random tick sequences of raw
words (every event, rails of every field) and a realistic walk (the learners' actions on
the kinematic body, its rewards, states, falls and poses) in the Amaranth simulator with
random stalls on both streams; the clocks per tick measured and bounded; one run on
Verilator with the same bits at the same clocks as the Amaranth simulator.

The core is driven through :class:`Bench` (its ``obs`` and ``cmd`` as the harness's ``i``
and ``o``)."""

from __future__ import annotations

import numpy as np
import pytest
from amaranth.hdl import Fragment, Module
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.cosim.verify.payload import as_index_dicts
from gaitcore.golden.hexapod.controller import (EVENT_BAD, EVENT_FELL, EVENT_NORMAL,
                                                EVENT_START, BitTrueHexapodController,
                                                HexapodControllerConfig)
from gaitcore.golden.hexapod.learning import ALL_GROUND
from gaitcore.golden.hexapod.navigation_bittrue import (ANGLE, NAV_STEP, NAV_Y,
                                                        foot_strokes_bittrue, pose_codes)
from gaitcore.golden.hexapod.steering_bittrue import SteeredGaitConfig
from gaitcore.golden.learner import REWARD_FMT
from gaitcore.golden.learner import Q_FMT
from gaitcore.hdl.hexapod.controller import (OBS_LAYOUT, TABLE_CMD_LAYOUT, TABLE_ROW_LAYOUT,
                                             HexapodController, cmd_layout, default_core)
from gaitcore.hdl.hexapod.learners import iteration_cycles
from gaitcore.hdl.hexapod.leg_ik import LegIK
from gaitcore.sim.hexapod.steered import KinematicLegPlant

SHORT = HexapodControllerConfig(gait=SteeredGaitConfig(samples=3))
IDLE = 20_000
#: Clocks obs to cmd: a sample is six leg IK solutions (301 each) and a few of glue; a
#: step adds the learners' iteration (at most iteration_cycles()), the gait's command and
#: its first target.
SAMPLE_CLOCKS = 6 * LegIK().latency + 10
STEP_CLOCKS = SAMPLE_CLOCKS + iteration_cycles() + 450


class Bench(wiring.Component):
    """Test adapter: one of the core's stream pairs as ``i`` and ``o`` (by default ``obs``
    and ``cmd``; :func:`table_bench`: ``table_cmd`` and ``table_row``)."""

    def __init__(self, config: HexapodControllerConfig, ports=("obs", "cmd"), layouts=None):
        self._core = HexapodController(config)
        self._ports = ports
        i_layout, o_layout = layouts or (OBS_LAYOUT, cmd_layout(config))
        super().__init__({"i": In(stream.Signature(i_layout)),
                          "o": Out(stream.Signature(o_layout))})

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = self._core
        wiring.connect(m, wiring.flipped(self.i), getattr(core, self._ports[0]))
        wiring.connect(m, getattr(core, self._ports[1]), wiring.flipped(self.o))
        return m


def table_bench(config: HexapodControllerConfig) -> Bench:
    """The core's ``table_cmd`` and ``table_row`` as ``i`` and ``o``."""
    return Bench(config, ("table_cmd", "table_row"), (TABLE_CMD_LAYOUT, TABLE_ROW_LAYOUT))


def obs_words(event, s=0, r=(0,) * 6, y=0, theta=0) -> dict:
    return {"event": int(event), "s": int(s), "r": as_index_dicts([int(c) for c in r]),
            "y": int(y), "theta": int(theta)}


def cmd_words(t) -> dict:
    return {"goals": as_index_dicts(list(t.goals)), "unreachable": t.unreachable,
            "actions": t.actions, "forward": t.forward, "lateral": t.lateral,
            "turn": t.turn, "sample": t.sample, "walking": int(t.walking),
            "decided": int(t.decided), "refused": int(t.refused)}


def feed(model, o: dict):
    return model.tick(o["event"], o["s"], [o["r"][str(j)] for j in range(6)], o["y"],
                      o["theta"])


def random_ticks(config, n, seed):
    """Raw words: every event (mostly normal), any state, reward, y and theta code, the
    rails among them; two ticks before the first start."""
    rng = np.random.default_rng(seed)
    rails = {"r": (REWARD_FMT.min_int, REWARD_FMT.max_int), "y": (NAV_Y.min_int, NAV_Y.max_int),
             "theta": (ANGLE.min_int, ANGLE.max_int)}
    ins = [obs_words(EVENT_NORMAL), obs_words(EVENT_FELL)]
    for k in range(n):
        event = EVENT_START if k == 0 else rng.choice(
            [EVENT_NORMAL, EVENT_FELL, EVENT_START, EVENT_BAD], p=[0.7, 0.1, 0.1, 0.1])
        pick = {f: int(rng.choice(v)) if rng.random() < 0.2 else None for f, v in rails.items()}
        r = [pick["r"] if pick["r"] is not None else
             int(rng.integers(REWARD_FMT.min_int, REWARD_FMT.max_int + 1)) for _ in range(6)]
        y = pick["y"] if pick["y"] is not None else int(rng.integers(-(1 << 18), 1 << 18))
        th = pick["theta"] if pick["theta"] is not None else \
            int(rng.integers(ANGLE.min_int, ANGLE.max_int + 1))
        ins.append(obs_words(event, int(rng.integers(0, 64)), r, y, th))
    model = BitTrueHexapodController(config)
    return ins, [cmd_words(feed(model, o)) for o in ins]


def walk_ticks(config, iterations, seed, y0=0.3, theta0=0.5):
    """A walk on the kinematic body: each iteration's actions are the model's, the plant
    gives the rewards, the state, a fall and the pose the next step reads; a fall is
    reported after half the iteration's samples (the iteration stops there)."""
    n = config.gait.samples
    plant = KinematicLegPlant(gait=config.gait.gait)
    plant.reset(0.0, y0, theta0)
    model = BitTrueHexapodController(config)
    ins, outs, falls = [], [], 0

    def tick(o):
        ins.append(o)
        t = feed(model, o)
        outs.append(cmd_words(t))
        return t

    t = tick(obs_words(EVENT_START, ALL_GROUND, (0,) * 6, *pose_codes(y0, theta0)))
    for _ in range(iterations):
        acts = [(t.actions >> j) & 1 for j in range(6)]
        strokes = foot_strokes_bittrue(t.forward, t.lateral, t.turn, config.consts)
        it = plant.step(acts, NAV_STEP.to_float(strokes))
        for _ in range((n // 2 if it.fell else n) - 1):
            tick(obs_words(EVENT_NORMAL, int(seed) & 63, (1,) * 6))
        falls += it.fell
        r = [int(REWARD_FMT.to_int(v)) for v in it.rewards]
        t = tick(obs_words(EVENT_FELL if it.fell else EVENT_NORMAL, it.state, r,
                           *pose_codes(*plant.xy_yaw()[1:])))
    return ins, outs, falls


def case(name, ins, outs, config=SHORT):
    return StreamCase(name, lambda: Bench(config), ins, outs)


def tick_clocks(res) -> np.ndarray:
    return np.array(res.stats["out_cycles"]) - np.array(res.stats["in_cycles"])


def test_random_raw_ticks_with_stalls_equal_the_model():
    ins, outs = random_ticks(SHORT, 24, seed=2)
    assert {o["event"] for o in ins} == {0, 1, 2, 3}
    assert any(o["refused"] for o in outs) and any(o["decided"] for o in outs)
    assert not outs[0]["walking"] and not outs[1]["walking"]
    res = run_amaranth(case("hexctl_random", ins, outs), seed=2, in_stall=0.3,
                       out_stall=0.4, idle_limit=IDLE)
    assert res.stats["out_backpressure"] > 0


def test_a_walk_on_the_kinematic_body_equals_the_model_and_its_clocks_are_bounded():
    """Eight iterations from a start off the path (learning, Watkins Q(lambda)): every cmd
    the model's; then the same words with no stall, the clocks obs to cmd per tick."""
    ins, outs, falls = walk_ticks(SHORT, 8, seed=5)
    assert sum(o["decided"] for o in outs) == 9
    assert any(o["turn"] for o in outs) and not any(o["unreachable"] for o in outs)
    run_amaranth(case("hexctl_walk", ins, outs), seed=3, in_stall=0.4, out_stall=0.3,
                 idle_limit=IDLE)
    res = run_amaranth(case("hexctl_walk_clocks", ins, outs), in_stall=0.0, out_stall=0.0,
                       idle_limit=IDLE)
    clocks = tick_clocks(res)
    step = np.array([o["decided"] for o in outs], bool)
    print(f"\nclocks per tick: sample {clocks[~step].min()}-{clocks[~step].max()}, "
          f"step {clocks[step].min()}-{clocks[step].max()} ({falls} falls)")
    assert clocks[~step].max() <= SAMPLE_CLOCKS
    assert clocks[step].max() <= STEP_CLOCKS
    assert STEP_CLOCKS < 0.01 * 100e6 / 100     # 1 % of the 10 ms tick at 100 MHz


@pytest.mark.slow       # a Verilator build of the whole controller and ~110k clocks
def test_verilator_default_core_same_bits_same_clocks():
    """The registered configuration (25 samples an iteration): a start, two iterations and
    a fall, refused and idle ticks, on the Amaranth simulator and Verilator."""
    cfg = HexapodControllerConfig()
    ins, outs, _ = walk_ticks(cfg, 2, seed=7)
    ins = [obs_words(EVENT_NORMAL), obs_words(EVENT_BAD)] + ins + [
        obs_words(EVENT_BAD, 5), obs_words(EVENT_FELL, 63, (REWARD_FMT.min_int,) * 6),
        obs_words(EVENT_NORMAL)]
    model = BitTrueHexapodController(cfg)
    outs = [cmd_words(feed(model, o)) for o in ins]
    res = run_backends(case("hexctl_verilator", ins, outs, cfg), ("amaranth", "verilator"),
                       seed=9, in_stall=0.2, out_stall=0.2, idle_limit=IDLE)
    assert len(res["verilator"]) == len(ins)


def test_table_rows_written_and_read_back_with_stalls_equal_the_model():
    """Random row writes (any code, the rails among them) and reads of every leg, legs 6
    and 7 refused: every answer the model's, and the rows read are those written."""
    rng = np.random.default_rng(4)
    model = BitTrueHexapodController(SHORT)
    ins, outs, written = [], [], {}
    rails = (Q_FMT.min_int, Q_FMT.max_int)
    for k in range(120):
        # rows 0-3 mostly, so that reads find rows written; 63 and the rest sometimes
        write, leg = int(rng.random() < 0.5), int(rng.integers(0, 8))
        s = int(rng.integers(64)) if rng.random() < 0.3 else int(rng.integers(4))
        q = [int(rng.choice(rails)) if rng.random() < 0.2 else
             int(rng.integers(Q_FMT.min_int, Q_FMT.max_int + 1)) for _ in range(2)]
        t = model.table(write, leg, s, q)
        if write and leg < 6:
            written[leg, s] = tuple(q)
        elif leg < 6 and (leg, s) in written:
            assert t.q == written[leg, s]
        ins.append({"write": write, "leg": leg, "s": s, "q": as_index_dicts(q)})
        outs.append({"q": as_index_dicts(list(t.q)), "error": int(t.error)})
    assert sum(o["error"] for o in outs) > 10
    assert sum(1 for i, o in zip(ins, outs) if not i["write"] and any(o["q"].values())) > 5
    run_amaranth(StreamCase("hexctl_table", lambda: table_bench(SHORT), ins, outs), seed=4,
                 in_stall=0.3, out_stall=0.3, idle_limit=IDLE)


def test_bad_words_are_named_and_the_default_elaborates():
    model = BitTrueHexapodController(SHORT)
    with pytest.raises(ValueError, match="event must fit"):
        model.tick(4)
    with pytest.raises(ValueError, match="y must fit"):
        model.tick(0, y=NAV_Y.max_int + 1)
    with pytest.raises(ValueError, match="r must hold 6"):
        model.tick(0, r=(0,) * 5)
    with pytest.raises(ValueError, match="leg must fit"):
        model.table(0, 8, 0)
    with pytest.raises(ValueError, match=r"q\[1\] must fit"):
        model.table(1, 0, 0, (0, Q_FMT.max_int + 1))
    with pytest.raises(TypeError, match="HexapodControllerConfig"):
        HexapodController(SHORT.gait)
    with pytest.raises(ValueError, match="gait must be a SteeredGaitConfig"):
        HexapodControllerConfig(gait=None)
    Fragment.get(default_core(), None)
