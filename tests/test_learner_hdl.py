"""Learner core on the Amaranth simulator, both architectures: bit for bit against the
bit-true model (answers, final table, error flags), cycles per update, rails, the 60/t
divider, bad input, clear, the episode restart, and a recorded learning run on the grid
field."""

import math
from fractions import Fraction

import numpy as np
import pytest

from gaitcore.cosim.verify.learner import (expected, param_ops, random_experiences,
                                       run_amaranth)
from gaitcore.golden.gridfield import GridField, record_learning_run
from gaitcore.golden.learner import (
    PARAM_ONE, Q_FMT, REWARD_FMT, Algorithm, Experience, Kind, LearnerConfig, LearnerFloat,
    LearnerParams, TraceMode, run_error_bound)
from gaitcore.golden.learner_bittrue import LearnerBitTrue, target_reward_code
from gaitcore.hdl.learner import (ARCHS, ERR_ACTION, ERR_CONFIG, ERR_STATE, Learner, Reg,
                                  cycles_per_update)

SMALL = LearnerConfig(tick_hz=4)
#: Experiences per random scenario: the sequential core takes 80-800 clocks per update, so
#: the Amaranth simulator gets fewer (the cocotb tests run many more on Verilator).
N_RANDOM = {"pipelined": 1000, "sequential": 120}

arch_param = pytest.mark.parametrize("arch", ARCHS)


def check(cfg, ops, label, out_delay=0, arch="pipelined"):
    answers, table, flags = expected(cfg, ops)
    out = run_amaranth(cfg, ops, out_delay=out_delay, arch=arch)
    for k, (got, want) in enumerate(zip(out.answers, answers)):
        assert got == want, f"{label}: answer {k}: core {got}, model {want}"
    assert len(out.answers) == len(answers), f"{label}: {len(out.answers)} answers, " \
                                             f"model {len(answers)}"
    bad = np.argwhere(out.table != table)
    assert bad.size == 0, (f"{label}: table differs at {bad[:4].tolist()}: core "
                           f"{out.table[tuple(bad[0])]}, model {table[tuple(bad[0])]}")
    assert out.error == flags, f"{label}: error flags {out.error:03b}, model {flags:03b}"
    return out


def mixed_scenario(cfg, alg, mode, n, seed):
    """Experiences (hot rows for saturation, repeats and ties), actions, loads, dumps,
    parameter changes, bad indices."""
    rng = np.random.default_rng(seed)
    p = LearnerParams(alpha=0.5, gamma=0.9, lam=0.8, epsilon=0.3, algorithm=alg,
                      trace_mode=mode)
    ops = param_ops(p, seed=int(rng.integers(1, 2**32)))
    ops.append(("load", 2, [Q_FMT.max_int] * 4 + [Q_FMT.min_int] * 5))
    xs = (random_experiences(cfg, n // 2, rng, hot_states=4)
          + random_experiences(cfg, n - n // 2, rng))
    for k, x in enumerate(xs):
        ops.append(("exp", x))
        u = rng.random()
        if u < 0.1:
            ops.append(("act", int(rng.integers(cfg.n_states))))
        elif u < 0.12:
            ops.append(("dump", int(rng.integers(cfg.n_states))))
        elif u < 0.13:
            ops.append(("cfg", Reg.ALPHA, int(rng.integers(0, PARAM_ONE + 1))))
        elif u < 0.14:
            ops.append(("cfg", Reg.GAMMA, int(rng.choice([0, PARAM_ONE, 40000]))))
        elif u < 0.145:
            ops.append(("exp", Experience(60, 1, Kind.NORMAL, 3, 3)))       # bad s
        elif u < 0.15:
            ops.append(("exp", Experience(1, 9, Kind.NORMAL, 3, 3)))        # bad a
        elif u < 0.155:
            ops.append(("act", 63))
    # Bad indices at least once, however few the experiences.
    ops += [("exp", Experience(60, 1, Kind.NORMAL, 3, 3)),
            ("exp", Experience(1, 9, Kind.NORMAL, 3, 3))]
    return ops


@arch_param
@pytest.mark.parametrize("alg,mode", [
    (Algorithm.Q, TraceMode.REPLACING), (Algorithm.SARSA, TraceMode.REPLACING),
    (Algorithm.WATKINS, TraceMode.REPLACING), (Algorithm.WATKINS, TraceMode.ACCUMULATING),
    (Algorithm.SARSA_LAMBDA, TraceMode.REPLACING),
    (Algorithm.SARSA_LAMBDA, TraceMode.ACCUMULATING)])
def test_bit_exact_random(alg, mode, arch):
    out = check(SMALL, mixed_scenario(SMALL, alg, mode, N_RANDOM[arch],
                                      seed=int(alg) * 10 + mode),
                f"{arch} {alg.name}/{mode.name}", arch=arch)
    assert out.error == ERR_STATE | ERR_ACTION


@arch_param
def test_outputs_hold_still_until_taken(arch):
    """Action and dump answers wait 5 clocks for ready: valid and payload must not move."""
    rng = np.random.default_rng(8)
    p = LearnerParams(epsilon=0.5)
    ops = param_ops(p) + [("load", 3, list(range(-4, 5)))]
    for x in random_experiences(SMALL, 60, rng, hot_states=4):
        ops += [("exp", x), ("act", int(rng.integers(4))), ("dump", int(rng.integers(4)))]
    ops += [("act", 62), ("dump", 63)]
    check(SMALL, ops, "held outputs", out_delay=5, arch=arch)


def _lengths_after_visit(cfg, p, xs):
    m = LearnerBitTrue(cfg, p)
    lengths = []
    for x in xs:
        found = any(t[0] == x.s and t[1] == x.a for t in m.trace_list)
        lengths.append(min(len(m.trace_list) + (0 if found else 1), cfg.max_traces))
        m.update(x)
    return lengths


@arch_param
@pytest.mark.parametrize("alg", list(Algorithm))
def test_cycles_per_update(alg, arch):
    """Back-to-back experiences: pipelined 4 clocks for Q/SARSA, 9 + 5n with n traces
    listed; sequential as :func:`cycles_per_update` counts its states (84, 131 + 50 (n-1)
    for 9 actions)."""
    cfg = LearnerConfig(max_traces=8)
    p = LearnerParams(alpha=0.3, gamma=0.9, lam=0.9, epsilon=0.0, algorithm=alg)
    rng = np.random.default_rng(5)
    n = {"pipelined": 150, "sequential": 70}[arch]
    xs = [Experience(int(rng.integers(6)), int(rng.integers(3)), Kind.NORMAL,
                     int(rng.integers(6)), int(rng.integers(3))) for _ in range(n)]
    out = check(cfg, param_ops(p) + [("exp", x) for x in xs], alg.name, arch=arch)
    gaps = np.diff(out.exp_cycles)
    if alg.uses_traces:
        lengths = _lengths_after_visit(cfg, p, xs)[:-1]
        assert list(gaps) == [cycles_per_update(alg, n, arch) for n in lengths]
        assert max(lengths) == cfg.max_traces   # the list filled and evicted
    else:
        want = {"pipelined": 4, "sequential": 84}[arch]
        assert set(gaps) == {cycles_per_update(alg, arch=arch)} == {want}


@arch_param
@pytest.mark.parametrize("alg", [Algorithm.Q, Algorithm.SARSA])
def test_back_to_back_hazards(alg, arch):
    """Two states, two actions, experiences back to back: every update meets the rows the
    two before it are still computing or writing (the pipeline's forwarding paths), with
    rewards of both signs, terminals and ties; bit for bit, 4 clocks each."""
    cfg = LearnerConfig(n_states=2, n_actions=2, tick_hz=4)
    p = LearnerParams(alpha=0.7, gamma=0.9, epsilon=0.0, algorithm=alg)
    rng = np.random.default_rng(11 + int(alg))
    xs = []
    for _ in range(300):
        r = int(rng.choice([0, 1 << 16, -(3 << 16), REWARD_FMT.max_int, REWARD_FMT.min_int]))
        xs.append(Experience(int(rng.integers(2)), int(rng.integers(2)), Kind.GIVEN,
                             int(rng.integers(2)), int(rng.integers(2)), r=r,
                             terminal=bool(rng.random() < 0.2)))
    out = check(cfg, param_ops(p) + [("exp", x) for x in xs], f"hazards {alg.name}", arch=arch)
    assert set(np.diff(out.exp_cycles)) == {cycles_per_update(alg, arch=arch, n_actions=2)}


@arch_param
@pytest.mark.parametrize("sign", [1, -1])
def test_values_saturate_at_the_rails_in_hardware(sign, arch):
    p = LearnerParams(alpha=1.0, gamma=1.0, algorithm=Algorithm.Q)
    r = REWARD_FMT.max_int if sign > 0 else REWARD_FMT.min_int
    ops = param_ops(p) + [("exp", Experience(4, 1, Kind.GIVEN, 4, 1, r=r))] * 6
    ops += [("dump", 4)]
    out = check(SMALL, ops, "rails", arch=arch)
    rail = Q_FMT.max_int if sign > 0 else Q_FMT.min_int
    assert out.answers[-1][0][1] == rail
    assert out.table[4, 1] == rail


@arch_param
def test_target_reward_divider(arch):
    """alpha = 1, gamma = 0: Q(s, a) becomes the reward, 60/t rounded, from the divider."""
    cfg = LearnerConfig(tick_hz=100)
    p = LearnerParams(alpha=1.0, gamma=0.0)
    ticks = [0, 1, 2, 46, 47, 48, 99, 100, 333, 1000, 2999]
    ops = param_ops(p)
    for k, t in enumerate(ticks):
        ops.append(("exp", Experience(k, 0, Kind.TARGET, 0, 0, ticks=t)))
    ops.append(("exp", Experience(30, 3, Kind.DANGER, 0, 0, ticks=5)))
    out = check(cfg, ops, "divider", arch=arch)
    for k, t in enumerate(ticks):
        want = (REWARD_FMT.max_int if t == 0 else
                min(math.floor(Fraction(6000 << 16, t) + Fraction(1, 2)), REWARD_FMT.max_int))
        assert out.table[k, 0] == want
    assert out.table[30, 3] == REWARD_FMT.to_int(-1.0)


@arch_param
def test_bad_config_values_refused_and_flagged(arch):
    ops = [("cfg", Reg.ALPHA, PARAM_ONE + 1), ("cfg", Reg.ALGORITHM, 4),
           ("cfg", Reg.TRACE_MODE, 2), ("cfg", Reg.SEED, 0), ("cfg", Reg.ALPHA, 2 * PARAM_ONE),
           ("cfg", Reg.ALPHA, PARAM_ONE | PARAM_ONE >> 1), ("cfg", Reg.ALPHA, 1 << 31),
           ("cfg", Reg.ALGORITHM, 1 << 20), ("cfg", Reg.TRACE_MODE, 1 << 31),
           ("act", 3), ("act", 3),
           ("exp", Experience(1, 1, Kind.DANGER, 0, 0))]
    out = check(SMALL, ops, "bad config", arch=arch)
    assert out.error == ERR_CONFIG
    # The default alpha (0.1) stayed: -1 * 0.1.
    assert out.table[1, 1] == round(-0.1 * PARAM_ONE)
    out = check(SMALL, ops + [("cfg", Reg.ERROR_CLEAR, 0)], "error clear", arch=arch)
    assert out.error == 0


@arch_param
def test_out_of_range_indices_write_nothing(arch):
    ops = [("load", 61, [5] * 9), ("exp", Experience(59, 8, Kind.DANGER, 60, 0)),
           ("exp", Experience(59, 8, Kind.NORMAL, 0, 15)), ("dump", 62)]
    out = check(SMALL, ops, "bad indices", arch=arch)
    assert not out.table.any()
    assert out.answers == [((0,) * 9, True)]
    assert out.error == ERR_STATE | ERR_ACTION


@arch_param
def test_clear_empties_table_traces_and_timer(arch):
    p = LearnerParams(alpha=0.5, gamma=0.9, lam=0.9, algorithm=Algorithm.SARSA_LAMBDA)
    xs = [Experience(s, s % 9, Kind.GIVEN, s + 1, 0, r=1 << 16, ticks=2) for s in range(10)]
    ops = param_ops(p) + [("load", 40, list(range(9)))] + [("exp", x) for x in xs]
    ops += [("clear",), ("exp", Experience(3, 3, Kind.GIVEN, 4, 4, r=1 << 16)),
            ("exp", Experience(5, 5, Kind.TARGET, 0, 0, ticks=3))]
    out = check(SMALL, ops, "clear", arch=arch)
    assert np.count_nonzero(out.table) == 2   # only the two updates after the clear


@arch_param
def test_restart_forgets_a_timed_out_episode(arch):
    """An episode that ends by timeout (37 ticks, no terminal), the restart strobe, then one
    that reaches the target after 5 ticks: its reward is 60/t of those 5 ticks, as after
    reset; without the restart it would be that of 42."""
    p = LearnerParams(alpha=1.0, gamma=0.0)
    ops = param_ops(p) + [("exp", Experience(1, 2, Kind.NORMAL, 3, 0, ticks=37)),
                          ("restart",), ("exp", Experience(3, 4, Kind.TARGET, 0, 0, ticks=5))]
    fresh = param_ops(p) + [("exp", Experience(3, 4, Kind.TARGET, 0, 0, ticks=5))]
    out = check(SMALL, ops, "restart", arch=arch)
    _, fresh_table, _ = expected(SMALL, fresh)
    assert out.table[3, 4] == fresh_table[3, 4] == target_reward_code(5, SMALL)
    assert target_reward_code(5, SMALL) != target_reward_code(42, SMALL)


@arch_param
def test_restart_empties_the_traces(arch):
    """Watkins Q(lambda): a rewarded pair leaves a trace (the next action is greedy, no cut);
    after the restart strobe the next episode's update moves only its own pair, where
    without the restart the old pair would share its TD error.  The strobe comes right
    behind the first experience, while its update is still in flight."""
    p = LearnerParams(alpha=0.5, gamma=0.5, lam=1.0, algorithm=Algorithm.WATKINS)
    one = Q_FMT.to_int(1.0)
    first = ("exp", Experience(1, 2, Kind.GIVEN, 3, 0, r=one))
    second = ("exp", Experience(5, 5, Kind.GIVEN, 6, 0, r=one))
    out = check(SMALL, param_ops(p) + [first, ("restart",), second], "restart", arch=arch)
    _, carried, _ = expected(SMALL, param_ops(p) + [first, second])
    _, alone, _ = expected(SMALL, param_ops(p) + [first])
    assert out.table[1, 2] == alone[1, 2] == Q_FMT.to_int(0.5)
    assert out.table[5, 5] == carried[5, 5] == Q_FMT.to_int(0.5)
    assert carried[1, 2] > alone[1, 2]        # the trace would have carried over
    assert np.count_nonzero(out.table) == 2


@arch_param
def test_recorded_learning_run_replays_bit_exact(arch):
    """A short learning run on the grid field: every action the core picks is the one the
    bit-true learner picked, and the tables end equal."""
    cfg = LearnerConfig(tick_hz=2)
    p = LearnerParams(alpha=0.2, gamma=0.95, lam=0.8, epsilon=0.1,
                      algorithm=Algorithm.WATKINS)
    episodes = {"pipelined": 25, "sequential": 10}[arch]
    ops, _ = record_learning_run(LearnerBitTrue(cfg, p), GridField(), episodes, seed=3)
    scenario = param_ops(p) + [op[:2] for op in ops]
    answers, _, _ = expected(cfg, scenario)
    assert [a[:2] for a in answers] == [op[2:] for op in ops if op[0] == "act"]
    check(cfg, scenario, "recorded run", arch=arch)


def test_float_model_replays_the_run_within_the_bound():
    cfg = LearnerConfig(tick_hz=2)
    p = LearnerParams(alpha=0.2, gamma=0.95, epsilon=0.1, algorithm=Algorithm.Q)
    b = LearnerBitTrue(cfg, p)
    ops, _ = record_learning_run(b, GridField(), 200, seed=4)
    f = LearnerFloat(cfg, p)
    n = 0
    for op in ops:
        if op[0] == "exp":
            f.update(op[1])
            n += 1
    assert np.abs(Q_FMT.to_float(b.q) - f.q).max() <= run_error_bound(p, n)


def test_constructor_checks():
    with pytest.raises(TypeError, match="config must be a LearnerConfig"):
        Learner({"n_states": 60})
    with pytest.raises(ValueError, match="arch must be one of 'pipelined', 'sequential'"):
        Learner(arch="serial")
    with pytest.raises(ValueError, match="arch must be one of"):
        cycles_per_update(Algorithm.Q, arch="serial")
