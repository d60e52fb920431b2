"""The hexapod's six-leg learner core against ``LegLearners(bit_true=True)``, bit for bit:
every answer (the six next actions, the Q-table rows read back: all six tables at the end
of a run) over random episodes, for Watkins Q(lambda), SARSA(lambda) and one-step Q, in the
Amaranth simulator and, as Verilog, on Icarus and Verilator; bad words (leg 6-7, refused
config values, ops 5-7, an iteration before a begin) answered as the module says."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_cocotb
from gaitcore.cosim.verify.payload import as_index_dicts
from gaitcore.golden import lfsr
from gaitcore.golden.hexapod.learning import (ALL_GROUND, LEG_PARAMS, LegLearners,
                                              leg_seeds)
from gaitcore.golden.learner import (PARAM_ONE, Q_FMT, REWARD_FMT, Algorithm, LearnerParams, Reg,
                                     TraceMode)
from gaitcore.hdl.hexapod.learners import (OP_BEGIN, OP_CLEAR, OP_CONFIG, OP_ITERATE,
                                           OP_READ, OP_WRITE, HexapodLearners, iteration_cycles)
from gaitcore.hdl.learner import Learner

IDLE = 20_000   # clocks without a transfer: an iteration with full trace lists is ~5,500


class CommandModel:
    """What the core answers, command by command, from :class:`LegLearners`."""

    def __init__(self, params=LEG_PARAMS, seeds=None):
        self.legs = LegLearners(params, seed=0, bit_true=True)
        for ag, s in zip(self.legs.agents, leg_seeds(0) if seeds is None else seeds):
            ag.reseed(s)
        self.begun = False

    def answer(self, c: dict) -> dict:
        op, legs = c["op"], self.legs
        out = {"op": op, "a": 0, "q": {"0": 0, "1": 0}, "error": 0}
        if op == OP_ITERATE:
            if not self.begun:
                out["error"] = 1
            else:
                r = [REWARD_FMT.to_float(c["r"][str(j)]) for j in range(6)]
                out["a"] = word(legs.observe(r, c["s"], bool(c["fell"])))
        elif op == OP_BEGIN:
            out["a"] = word(legs.begin(c["s"]))
            self.begun = True
        elif op == OP_READ:
            if c["leg"] < 6:
                row = legs.agents[c["leg"]].q[c["s"]]
                out["q"] = {"0": int(row[0]), "1": int(row[1])}
            else:
                out["error"] = 1
        elif op == OP_CONFIG:
            out["error"] = int(not self.config(c["addr"], c["data"], c["leg"]))
        elif op == OP_WRITE:
            if c["leg"] < 6:
                legs.agents[c["leg"]].load_row(c["s"], [c["q"]["0"], c["q"]["1"]])
            else:
                out["error"] = 1
        elif op == OP_CLEAR:
            for ag in legs.agents:
                ag.clear()
            self.begun = False
        else:
            out["error"] = 1
        return out

    def config(self, addr, v, leg) -> bool:
        legs = self.legs
        names = {Reg.ALPHA: "alpha", Reg.GAMMA: "gamma", Reg.LAMBDA: "lam",
                 Reg.EPSILON: "epsilon"}
        if addr in names:
            if v > PARAM_ONE:
                return False
            for ag in legs.agents:
                setattr(ag, names[addr], v)
        elif addr in (Reg.ALGORITHM, Reg.TRACE_MODE):
            if v >= (len(Algorithm) if addr == Reg.ALGORITHM else len(TraceMode)):
                return False
            field = ("algorithm", Algorithm) if addr == Reg.ALGORITHM else ("trace_mode",
                                                                           TraceMode)
            p = dataclasses.replace(legs.params, **{field[0]: field[1](v)})
            legs.params = p
            for ag in legs.agents:
                ag.params = p
        elif addr == Reg.SEED:
            if v == 0 or leg >= 6:
                return False
            legs.agents[leg].reseed(v)
        return True


def word(actions) -> int:
    return sum(int(a) << j for j, a in enumerate(actions))


def cmd(op, s=0, fell=0, r=(0,) * 6, leg=0, addr=0, data=0, q=(0, 0)) -> dict:
    return {"op": op, "s": s, "fell": fell, "r": as_index_dicts([int(x) for x in r]),
            "leg": leg, "addr": addr, "data": data, "q": as_index_dicts([int(x) for x in q])}


def config_cmds(p: LearnerParams, seeds) -> list[dict]:
    c = p.codes()
    out = [cmd(OP_CONFIG, addr=reg, data=c[name]) for reg, name in (
        (Reg.ALPHA, "alpha"), (Reg.GAMMA, "gamma"), (Reg.LAMBDA, "lam"),
        (Reg.EPSILON, "epsilon"))]
    out += [cmd(OP_CONFIG, addr=Reg.ALGORITHM, data=int(p.algorithm)),
            cmd(OP_CONFIG, addr=Reg.TRACE_MODE, data=int(p.trace_mode))]
    return out + [cmd(OP_CONFIG, addr=Reg.SEED, leg=j, data=s) for j, s in enumerate(seeds)]


REWARDS = [REWARD_FMT.to_int(v) for v in (10.0, -1.0, 0.0)]


def episode_cmds(model: CommandModel, n_iter: int, rng, raw=0.05) -> list[dict]:
    """Random iterations driven by the model's own actions (the state is mostly the legs'
    air/ground word the actions give, sometimes any word), Table 10's reward values with
    a few raw codes (rails included), falls and a new episode after some of them."""
    cmds = [cmd(OP_BEGIN, s=ALL_GROUND)]
    model.answer(cmds[-1])
    for _ in range(n_iter):
        a = model.legs.actions
        s = word(a) if rng.random() < 0.8 else int(rng.integers(64))
        r = [int(rng.choice(REWARDS)) if rng.random() >= raw
             else int(rng.choice([REWARD_FMT.min_int, REWARD_FMT.max_int,
                                  rng.integers(REWARD_FMT.min_int, REWARD_FMT.max_int)]))
             for _ in range(6)]
        fell = int(rng.random() < 0.04)
        cmds.append(cmd(OP_ITERATE, s=s, fell=fell, r=r))
        model.answer(cmds[-1])
        if fell and rng.random() < 0.5:
            cmds.append(cmd(OP_BEGIN, s=int(rng.integers(64))))
            model.answer(cmds[-1])
    return cmds


def read_all() -> list[dict]:
    return [cmd(OP_READ, s=s, leg=j) for j in range(6) for s in range(64)]


def scenario(algs, n_iter, seed, *, bad_words=True):
    """A run: for each (algorithm, trace mode) a clear, its registers and seeds, random
    episodes and every row of the six tables read back; the expected answers."""
    rng = np.random.default_rng(seed)
    model = CommandModel()
    inputs, expected = [], []

    def add(cs):
        for c in cs:
            inputs.append(c)
            expected.append(model.answer(c))

    if bad_words:
        add([cmd(OP_ITERATE, s=5, r=[7] * 6),             # before any begin
             cmd(OP_READ, s=3, leg=6), cmd(OP_READ, s=63, leg=7),
             cmd(6, s=9), cmd(7), cmd(OP_WRITE, s=4, leg=6, q=(5, 5)),
             cmd(OP_CONFIG, addr=Reg.ALPHA, data=PARAM_ONE + 1),
             cmd(OP_CONFIG, addr=Reg.ALGORITHM, data=4),
             cmd(OP_CONFIG, addr=Reg.TRACE_MODE, data=2),
             cmd(OP_CONFIG, addr=Reg.SEED, leg=2, data=0),
             cmd(OP_CONFIG, addr=Reg.SEED, leg=6, data=5),
             cmd(OP_CONFIG, addr=Reg.ERROR_CLEAR)])
    for alg, mode in algs:
        p = LearnerParams(alpha=float(rng.uniform(0.1, 0.6)), gamma=0.9,
                          lam=float(rng.uniform(0.6, 0.95)), epsilon=0.2, algorithm=alg,
                          trace_mode=mode)
        seeds = leg_seeds(int(rng.integers(1 << 30)))
        add([cmd(OP_CLEAR)] + config_cmds(p, seeds))
        # A few rows loaded, rails included, for the first episode to start from.
        add([cmd(OP_WRITE, s=int(rng.integers(64)), leg=int(rng.integers(6)),
                 q=(int(rng.integers(Q_FMT.min_int, Q_FMT.max_int + 1)),
                    int(rng.choice([Q_FMT.min_int, Q_FMT.max_int, 0]))))
             for _ in range(6)])
        if bad_words:
            add([cmd(OP_ITERATE, s=1)])                   # cleared: no episode
        cmds = episode_cmds(model, n_iter, rng)
        # episode_cmds advanced the model already; only record its answers.
        inputs.extend(cmds)
        expected.extend(None for _ in cmds)
        add(read_all())
    return inputs, expected


def replay(inputs):
    """Expected answers of ``inputs`` from a fresh model (episode_cmds ran one already)."""
    model = CommandModel()
    return [model.answer(c) for c in inputs]


def case(name, algs, n_iter, seed, **kw):
    inputs, _ = scenario(algs, n_iter, seed, **kw)
    expected = replay(inputs)
    return StreamCase(name=name, make_core=HexapodLearners, inputs=inputs,
                      expected=expected), expected


WATKINS = (Algorithm.WATKINS, TraceMode.ACCUMULATING)
SARSA_L = (Algorithm.SARSA_LAMBDA, TraceMode.ACCUMULATING)
ONE_STEP_Q = (Algorithm.Q, TraceMode.ACCUMULATING)


def check_learned(expected, n_algs):
    """The run did learn: some table entries moved, some iterations were answered."""
    reads = [e for e in expected if e["op"] == OP_READ and not e["error"]]
    assert len(reads) == n_algs * 384
    assert sum(e["q"]["0"] != 0 or e["q"]["1"] != 0 for e in reads) > 10 * n_algs


@pytest.mark.parametrize("alg", [WATKINS, SARSA_L, ONE_STEP_Q], ids=lambda a: a[0].name)
def test_amaranth_bit_exact(alg):
    c, expected = case(f"hexlearn_{alg[0].name}", [alg], 12, seed=int(alg[0]) + 1,
                       bad_words=alg == WATKINS)
    outs = run_amaranth(c, seed=3, in_stall=0.2, out_stall=0.3, idle_limit=IDLE)
    assert len(outs) == len(expected)
    check_learned(expected, 1)


def test_reset_values_are_leg_learners_defaults():
    """No config: the core starts as LegLearners() (LEG_PARAMS, leg_seeds(0))."""
    model = CommandModel()
    inputs = [cmd(OP_BEGIN, s=ALL_GROUND)]
    inputs += [cmd(OP_ITERATE, s=k * 7 % 64, r=[REWARDS[k % 3]] * 6, fell=int(k == 5))
               for k in range(8)]
    inputs += [cmd(OP_READ, s=s, leg=j) for j in range(6) for s in (63, 0, 21, 42)]
    c = StreamCase(name="hexlearn_reset", make_core=HexapodLearners, inputs=inputs,
                   expected=[model.answer(x) for x in inputs])
    run_amaranth(c, seed=5, idle_limit=IDLE)


@pytest.mark.parametrize("simulator", ["icarus", "verilator"])
def test_cocotb_bit_exact(simulator):
    c, expected = case("hexlearn_all", [WATKINS, SARSA_L, ONE_STEP_Q], 20, seed=7)
    outs = run_cocotb(c, simulator, seed=4, idle_limit=IDLE)
    assert len(outs) == len(expected)
    check_learned(expected, 3)


@pytest.mark.slow
def test_verilator_long_episodes():
    algs = [WATKINS, SARSA_L, ONE_STEP_Q, (Algorithm.SARSA, TraceMode.REPLACING),
            (Algorithm.WATKINS, TraceMode.REPLACING)]
    c, expected = case("hexlearn_long", algs, 300, seed=11)
    outs = run_cocotb(c, "verilator", seed=6, in_stall=0.1, out_stall=0.1, idle_limit=IDLE)
    assert len(outs) == len(expected)


def test_iteration_fits_the_gait():
    """Six legs with full trace lists: well inside 0.5 s of gait at 100 MHz."""
    n = iteration_cycles()
    upd = Learner(arch="sequential").cycles_per_update(Algorithm.WATKINS, 16)
    assert n > 6 * upd
    assert n / 100e6 < 1e-3 * 0.5


def test_tables_need_the_sequential_core():
    with pytest.raises(ValueError, match="sequential"):
        Learner(tables=6)
    with pytest.raises(ValueError, match="one seed per table"):
        Learner(arch="sequential", tables=6, seeds=[1, 2])
    with pytest.raises(ValueError):
        HexapodLearners(seeds=[1] * 5)
    assert lfsr.check_seed(leg_seeds(0)[0])
