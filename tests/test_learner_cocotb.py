"""Learner core as Verilog under cocotb (Icarus, Verilator), both architectures: bit for bit
against the bit-true model, timer rail, a full recorded learning run, and (slow) 100,000
experiences per algorithm."""

import numpy as np
import pytest

from gaitcore.cosim.verify.learner import (expected, param_ops, random_experiences, run_cocotb)
from gaitcore.golden.gridfield import GridField, record_learning_run
from gaitcore.golden.learner import (
    Q_FMT, TIMER_FMT, Algorithm, Experience, Kind, LearnerConfig, LearnerFloat,
    LearnerParams, TraceMode, greedy_policy, run_error_bound)
from gaitcore.golden.learner_bittrue import LearnerBitTrue, target_reward_code
from gaitcore.hdl.learner import ARCHS, ERR_STATE, Reg

#: One configuration for every test here, so that each simulator builds the core once.
SMALL = LearnerConfig(tick_hz=2)
SEGMENTS = [(Algorithm.Q, TraceMode.REPLACING), (Algorithm.SARSA, TraceMode.REPLACING),
            (Algorithm.WATKINS, TraceMode.ACCUMULATING),
            (Algorithm.SARSA_LAMBDA, TraceMode.REPLACING)]


def all_algorithms(cfg, n_per, seed):
    """One scenario: for each algorithm a clear, its registers, then random traffic."""
    rng = np.random.default_rng(seed)
    ops = []
    for alg, mode in SEGMENTS:
        p = LearnerParams(alpha=float(rng.uniform(0.05, 1)), gamma=float(rng.uniform(0.5, 1)),
                          lam=float(rng.uniform(0, 1)), epsilon=0.2, algorithm=alg,
                          trace_mode=mode)
        ops += [("clear",)] + param_ops(p, seed=int(rng.integers(1, 2**32)))
        xs = (random_experiences(cfg, n_per // 2, rng, hot_states=4)
              + random_experiences(cfg, n_per - n_per // 2, rng))
        for x in xs:
            ops.append(("exp", x))
            if rng.random() < 0.05:
                ops.append(("act", int(rng.integers(cfg.n_states))))
        ops += [("dump", 1), ("act", 61)]
    return ops


def check(cfg, ops, name, simulator, arch="pipelined"):
    answers, table, flags = expected(cfg, ops)
    out = run_cocotb(cfg, ops, name, simulator, expected_answers=answers, arch=arch)
    assert len(out.answers) == len(answers)
    bad = np.argwhere(out.table != table)
    assert bad.size == 0, f"{name}: table differs at {bad[:4].tolist()}"
    assert out.error == flags
    return out


@pytest.mark.parametrize("simulator,n_per,arch", [
    ("icarus", 500, "pipelined"), ("verilator", 2000, "pipelined"),
    ("verilator", 1500, "sequential"),
    # The long one (40,000 experiences through cocotb, minutes): make test-slow.
    pytest.param("verilator", 10_000, "pipelined", marks=pytest.mark.slow)])
def test_bit_exact_all_algorithms(simulator, n_per, arch):
    out = check(SMALL, all_algorithms(SMALL, n_per, seed=11), f"mixed_{n_per}", simulator,
                arch)
    assert out.error & ERR_STATE


@pytest.mark.parametrize("arch", ARCHS)
def test_timer_saturates_and_the_reward_follows(arch):
    """The rail, then a restart: the next target's reward is 60/t of its own 7 ticks."""
    p = LearnerParams(alpha=1.0, gamma=0.0)
    ops = param_ops(p) + [("exp", Experience(0, 0, Kind.TARGET, 0, 0,
                                             ticks=TIMER_FMT.max_int + 3000)),
                          ("tick", 500), ("restart",),
                          ("exp", Experience(1, 1, Kind.TARGET, 0, 0, ticks=7))]
    out = check(SMALL, ops, "timer_rail", "verilator", arch)
    assert out.table[0, 0] == target_reward_code(TIMER_FMT.max_int, SMALL) > 0
    assert out.table[1, 1] == target_reward_code(7, SMALL)


def recorded_run(alg, episodes, name, arch="pipelined"):
    """A learning run on the grid field: the core picks every action the bit-true learner
    picked and ends with its table; the float model, fed the same experiences, stays
    within the bound, so their greedy actions agree wherever the float margin exceeds twice
    the bound."""
    p = LearnerParams(alpha=0.2, gamma=0.95, lam=0.8, epsilon=0.1, algorithm=alg)
    b = LearnerBitTrue(SMALL, p)
    ops, _ = record_learning_run(b, GridField(), episodes, seed=1)
    scenario = param_ops(p) + [op[:2] for op in ops]
    recorded = [(op[2], op[3], False) for op in ops if op[0] == "act"]
    out = run_cocotb(SMALL, scenario, name, "verilator", expected_answers=recorded, arch=arch)
    assert np.array_equal(out.table, b.q)
    f = LearnerFloat(SMALL, p)
    xs = [op[1] for op in ops if op[0] == "exp"]
    for x in xs:
        f.update(x)
    diff = np.abs(Q_FMT.to_float(b.q) - f.q).max()
    bound = (run_error_bound(p, len(xs)) if not alg.uses_traces
             else 64 * Q_FMT.lsb)   # measured drift is a few LSBs; see docs/learner.md
    assert diff <= bound
    top2 = np.sort(f.q, axis=1)[:, -2:]
    clear = top2[:, 1] - top2[:, 0] > 2 * bound
    assert clear.sum() >= 25
    assert np.array_equal(greedy_policy(out.table)[clear], greedy_policy(f.q)[clear])


def test_recorded_learning_run_same_greedy_policy():
    recorded_run(Algorithm.Q, 600, "recorded_q_600")


@pytest.mark.slow
@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("alg", list(Algorithm))
def test_recorded_600_episodes(alg, arch):
    recorded_run(alg, 600, f"recorded_{alg.name}_600", arch)


@pytest.mark.slow
@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("alg,mode", SEGMENTS + [(Algorithm.SARSA_LAMBDA,
                                                  TraceMode.ACCUMULATING)])
def test_100k_experiences(alg, mode, arch):
    rng = np.random.default_rng(100 + int(alg))
    p = LearnerParams(alpha=0.4, gamma=0.9, lam=0.85, epsilon=0.2, algorithm=alg,
                      trace_mode=mode)
    ops = param_ops(p, seed=777)
    xs = (random_experiences(SMALL, 50_000, rng, hot_states=4)
          + random_experiences(SMALL, 50_000, rng))
    for k, x in enumerate(xs):
        ops.append(("exp", x))
        if k % 50 == 0:
            ops.append(("act", int(rng.integers(SMALL.n_states))))
        if k % 20_000 == 0:
            ops.append(("cfg", Reg.ALPHA, int(rng.integers(1, 1 << 16))))
    check(SMALL, ops, f"100k_{alg.name}_{mode.name}", "verilator", arch)
