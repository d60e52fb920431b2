"""The learner's sub-blocks on the Amaranth simulator, each against a plain reference: the
episode timer, the 60/t divider, the sequential learner's shift-and-add multiplier and the
tie rule of the greedy choice."""

import numpy as np
import pytest
from amaranth.hdl import Module, Signal
from amaranth.sim import Simulator

from gaitcore.golden.fixedpoint import round_shift
from gaitcore.golden.learner import (
    Q_FMT, TD_ERROR_FMT, TIMER_FMT, LearnerConfig, greedy_action)
from gaitcore.golden.learner_bittrue import target_reward_code
from gaitcore.hdl.fixed import shape
from gaitcore.hdl.learner.common import EpisodeTimer, RewardDivider, tie_flags, tie_pick
from gaitcore.hdl.learner.sequential import MUL_STEPS, ShiftAddMultiplier


def simulate(dut, bench):
    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()


def test_episode_timer_counts_saturates_and_restarts():
    dut = EpisodeTimer()
    rng = np.random.default_rng(5)
    n = 3000

    async def bench(ctx):
        ctx.set(dut.tick, 1)            # run up to the rail first
        for _ in range(TIMER_FMT.max_int + 3):
            await ctx.tick()
        assert ctx.get(dut.count) == TIMER_FMT.max_int
        count = TIMER_FMT.max_int
        for k in range(n):
            tick, start, zero, restart = (int(rng.random() < p)
                                          for p in (0.5, 0.05, 0.02, 0.02))
            for port, v in ((dut.tick, tick), (dut.start, start), (dut.zero, zero),
                            (dut.restart, restart)):
                ctx.set(port, v)
            await ctx.tick()
            if restart or zero:
                count = 0
            elif start:
                count = tick
            else:
                count = min(count + tick, TIMER_FMT.max_int)
            assert ctx.get(dut.count) == count, f"clock {k}"

    simulate(dut, bench)


@pytest.mark.parametrize("tick_hz", [4, 100, 10000])
def test_reward_divider_gives_60_over_t_after_its_latency(tick_hz):
    cfg = LearnerConfig(tick_hz=tick_hz)
    dut = RewardDivider(cfg)
    ts = [1, 2, 3, 7, 100, 599, 6000, TIMER_FMT.max_int, 0, 1, 5]

    async def bench(ctx):
        for t in ts:
            ctx.set(dut.t, t)
            for k in range(dut.latency):
                await ctx.tick()
                # Not ready before the latency, whatever the old quotient was.
                assert ctx.get(dut.ready) == (k == dut.latency - 1), f"t={t}, clock {k}"
            assert ctx.get(dut.code) == target_reward_code(t, cfg), f"t={t}"
            await ctx.tick()
            assert ctx.get(dut.ready) and ctx.get(dut.code) == target_reward_code(t, cfg)

    simulate(dut, bench)


def test_shift_add_multiplier_rounds_half_up():
    dut = ShiftAddMultiplier()
    rng = np.random.default_rng(7)
    b_max = (1 << MUL_STEPS) - 1
    pairs = [(TD_ERROR_FMT.min_int, b_max), (TD_ERROR_FMT.max_int, b_max), (-1, 1 << 15),
             (1, 1 << 15), (-3, 1 << 15), (0, b_max), (12345, 0)]
    pairs += [(int(rng.integers(TD_ERROR_FMT.min_int, TD_ERROR_FMT.max_int + 1)),
               int(rng.integers(0, b_max + 1))) for _ in range(200)]

    async def bench(ctx):
        for a, b in pairs:
            ctx.set(dut.start, 1)
            ctx.set(dut.a, a)
            ctx.set(dut.b, b)
            await ctx.tick()
            ctx.set(dut.start, 0)
            ctx.set(dut.a, 0)
            ctx.set(dut.b, 0)
            for k in range(dut.latency):
                assert not ctx.get(dut.done), f"{a} * {b}: done after {k} clocks"
                await ctx.tick()
            assert ctx.get(dut.done)
            assert ctx.get(dut.product) == round_shift(a * b, 16), f"{a} * {b}"

    simulate(dut, bench)


@pytest.mark.parametrize("n_actions", [2, 3, 9])
def test_tie_pick_is_the_first_maximum_in_tie_order(n_actions):
    m = Module()
    values = [Signal(shape(Q_FMT), name=f"v{i}") for i in range(n_actions)]
    ge = tie_flags(m, values, "t")
    best, index = tie_pick(m, values, ge, "t")
    rng = np.random.default_rng(n_actions)
    rows = [rng.integers(-2, 2, n_actions) for _ in range(300)]
    rows += [rng.integers(Q_FMT.min_int, Q_FMT.max_int + 1, n_actions) for _ in range(100)]
    rows += [np.full(n_actions, Q_FMT.min_int), np.full(n_actions, Q_FMT.max_int)]

    async def bench(ctx):
        for row in rows:
            for sig, v in zip(values, row):
                ctx.set(sig, int(v))
            want = greedy_action(row)
            assert ctx.get(index) == want, f"row {row.tolist()}"
            assert ctx.get(best) == row[want]

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
