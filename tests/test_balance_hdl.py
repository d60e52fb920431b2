"""The balance core (hdl/balance/) equals golden/balance_bittrue.py bit for bit: the gradient
unit on rails and random words (Amaranth, Icarus, Verilator); the core on short traces of
2-3 steps with queries during and after learning, a fallen step, states past capacity and
output stalls; its Verilog on Icarus and Verilator at the same clocks; and the query's
worst-case wait at 32 fields from the model's clock plan and the LWPR core's clocks."""

import dataclasses
import random

import numpy as np
import pytest
from amaranth.hdl import Fragment, Module, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out
from amaranth.sim import Simulator

from gaitcore.cosim.bench.lwpr import balance_config, balance_trace
from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.balance_bittrue import (STEP_ERR, STORE_CAPACITY, BalanceBitTrue,
                                             BalanceCodes, gradient_bittrue)
from gaitcore.golden.lwpr_bittrue import X, FieldCodes, LwprBitTrue, plan_clocks
from gaitcore.golden.pitch_bittrue import PITCH
from gaitcore.hdl.balance import Balance, Gradient, default_core
from gaitcore.hdl.fixed import shape
from gaitcore.hdl.lwpr import Lwpr

IDLE = 200_000
CLOCK_HZ = 100e6


def small_config():
    return dataclasses.replace(balance_config(), max_fields=2)


# --- the gradient unit ------------------------------------------------------------------

def gradient_case(name, n, params=BalanceParams()):
    rng = np.random.default_rng(5)
    th = [PITCH.min_int, PITCH.max_int, 0] + list(rng.integers(PITCH.min_int, PITCH.max_int, n))
    se = [STEP_ERR.min_int, STEP_ERR.max_int, 0] + list(rng.integers(-(1 << 16), 1 << 16, n))
    rng.shuffle(se)
    codes = BalanceCodes.of(params)
    outs = [gradient_bittrue(int(a), int(b), codes) for a, b in zip(th, se)]
    return StreamCase(name, lambda: Gradient(params),
                      [{"theta_e": int(a), "s_err": int(b)} for a, b in zip(th, se)],
                      [{"g": g, "eta_g": eg} for g, eg in outs])


@pytest.mark.parametrize("params", [BalanceParams(), BalanceParams(eta=0.3),
                                    BalanceParams(p_theta=2.5, p_s=200.0, eta=7.3)])
def test_gradient_unit_on_rails_and_random_words(params):
    res = run_amaranth(gradient_case("balance_gradient", 300, params), seed=1, in_stall=0.3,
                       out_stall=0.5)
    assert res.stats["out_backpressure"] > 0


def test_gradient_unit_answers_after_its_latency():
    """One item: its result is valid on the ``Gradient.latency``-th clock edge counting the
    one that took it (24: the slope's product is serial, one of frac's bits a clock)."""
    dut = Gradient()
    sim = Simulator(dut)
    sim.add_clock(1e-8)
    seen = {}

    async def bench(ctx):
        ctx.set(dut.i.payload.theta_e, 1234)
        ctx.set(dut.i.payload.s_err, -4321)
        ctx.set(dut.i.valid, 1)
        await ctx.tick().until(dut.i.ready)
        ctx.set(dut.i.valid, 0)
        n = 1
        while not ctx.get(dut.o.valid):
            await ctx.tick()
            n += 1
        seen["clocks"] = n
        seen["g"] = ctx.get(dut.o.payload.g)

    sim.add_testbench(bench)
    sim.run()
    codes = BalanceCodes.of(BalanceParams())
    assert seen["clocks"] == Gradient.latency == 24
    assert seen["g"] == gradient_bittrue(1234, -4321, codes)[0]


def test_gradient_unit_on_icarus_and_verilator():
    run_backends(gradient_case("balance_gradient_backends", 60), seed=2, out_stall=0.4)


# --- the core, three streams, on the Amaranth simulator ---------------------------------

def run_core(cfg, capacity, steps, *, seed=0, delay=1500):
    """Drive ``steps`` [(states, theta_E, S~, fallen)] through the core; after each step
    end three queries: at once (during the targets' predictions), ``delay`` clocks later
    (during an update) and once learning is done.  Checks every activation against the
    model, placed where the core answered it (its ``pending``), and each query's wait
    against the LWPR core's clocks (Lwpr.command_clocks, exact: tests/test_lwpr_hdl.py):
    the longest command the map could be running (an update of every field, making one)
    and the query's own prediction (Lwpr.clocks_of_ops of the model's operations), plus 8
    of the sequencer.  Returns the pendings seen, the model and the waits."""
    lwpr = Lwpr(cfg)
    dut = Balance(cfg, capacity=capacity)
    model = BalanceBitTrue(cfg, capacity=capacity)
    rng = random.Random(seed)
    seen, waits = [], []

    async def put(ctx, s, payload):
        ctx.set(s.payload, payload)
        ctx.set(s.valid, 1)
        await ctx.tick().until(s.ready)
        ctx.set(s.valid, 0)

    async def ask(ctx, x):
        ctx.set(dut.query.payload, {"x": x})
        ctx.set(dut.query.valid, 1)
        wait = 0
        while True:                     # the activation stalled at random
            ready = rng.random() < 0.3
            ctx.set(dut.act.ready, ready)
            taken = ctx.get(dut.query.valid) and ctx.get(dut.query.ready)
            if ready and ctx.get(dut.act.valid):
                a, pending = ctx.get(dut.act.payload.a), ctx.get(dut.act.payload.pending)
                await ctx.tick()
                break
            if not ctx.get(dut.act.valid):
                wait += 1
            await ctx.tick()
            if taken:
                ctx.set(dut.query.valid, 0)
        ctx.set(dut.query.valid, 0)
        ctx.set(dut.act.ready, 0)
        for _ in range(model.pending - pending):
            model.learn(1)
        before = model.map.ops.copy()
        assert a == model.activation(x), (a, pending)
        own = lwpr.clocks_of_ops(model.map.ops - before, False)[0]
        f = len(model.map.fields)
        assert wait <= lwpr.command_clocks(True, f, f, made=True) + own + 8, (wait, pending)
        seen.append(pending)
        waits.append(wait)

    async def bench(ctx):
        for states, th, se, fallen in steps:
            for x in states:
                await put(ctx, dut.state, {"x": x})
                model.record(x)
            await put(ctx, dut.step, {"theta_e": th, "s_err": se, "fallen": fallen})
            model.learn()
            model.end_step(th, se, fallen)
            await ask(ctx, states[0])
            await ctx.tick().repeat(delay)
            await ask(ctx, states[1])
            while ctx.get(dut.learning):
                await ctx.tick()
            await ask(ctx, states[-1])
            assert ctx.get(dut.dropped) == model.dropped
            assert ctx.get(dut.n_fields) == len(model.map.fields)
            assert ctx.get(dut.refused) == model.map.refused

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return seen, model, waits


def trace_steps(seed, sizes, fallen=()):
    m = LwprBitTrue(small_config())
    xs = [m.encode(x) for x in balance_trace(seed, 600)[::40]]
    rng = np.random.default_rng(seed)
    out, k = [], 0
    for j, n in enumerate(sizes):
        out.append((xs[k:k + n], PITCH.to_int(float(rng.uniform(-0.5, 0.5))),
                    STEP_ERR.to_int(float(rng.normal(0, 0.05))), int(j in fallen)))
        k += n
    return out


def test_core_on_a_short_trace_with_queries_during_learning():
    """Three steps of 3, 4 and 2 states (the second past the capacity of 3), the last one
    fallen; queries during the targets' predictions, during the updates and after."""
    steps = trace_steps(1, (3, 4, 2), fallen=(2,))
    seen, model, waits = run_core(small_config(), 3, steps, seed=3)
    assert model.dropped == 1 and model.map.fields
    # learnt steps: the first query went before every update, the second between two
    # updates, the third after the learning; the fallen step learnt nothing
    assert seen[0] == seen[3] == 3 and 0 < seen[1] < 3 and 0 < seen[4] < 3
    assert seen[2] == seen[5] == 0 and seen[6:] == [0, 0, 0]


# --- Verilog on Icarus and Verilator: the three streams through one tagged stream --------

KIND_STATE, KIND_STEP, KIND_QUERY = range(3)


class Funnel(wiring.Component):
    """Test adapter: one tagged input stream to the core's three, the activation out; a
    query is passed on only once learning is done (outputs independent of timing)."""

    def __init__(self, cfg, capacity):
        self._core = Balance(cfg, capacity=capacity)
        core_sig = self._core.signature.members
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({
                "kind": unsigned(2), "x": data.ArrayLayout(shape(X), cfg.n_in),
                "theta_e": shape(PITCH), "s_err": shape(STEP_ERR), "fallen": unsigned(1)}))),
            "o": Out(core_sig["act"].signature),
        })

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = self._core
        wiring.connect(m, wiring.flipped(self.o), core.act)
        p = self.i.payload
        m.d.comb += [core.state.payload.x.eq(p.x), core.query.payload.x.eq(p.x),
                     core.step.payload.theta_e.eq(p.theta_e),
                     core.step.payload.s_err.eq(p.s_err), core.step.payload.fallen.eq(p.fallen)]
        with m.Switch(p.kind):
            with m.Case(KIND_STATE):
                m.d.comb += [core.state.valid.eq(self.i.valid), self.i.ready.eq(core.state.ready)]
            with m.Case(KIND_STEP):
                m.d.comb += [core.step.valid.eq(self.i.valid), self.i.ready.eq(core.step.ready)]
            with m.Case(KIND_QUERY):
                m.d.comb += [core.query.valid.eq(self.i.valid & ~core.learning),
                             self.i.ready.eq(core.query.ready & ~core.learning)]
        return m


def funnel_case(name, cfg, capacity, steps):
    model = BalanceBitTrue(cfg, capacity=capacity)
    ins, outs = [], []
    blank = {"x": {"0": 0, "1": 0, "2": 0}, "theta_e": 0, "s_err": 0, "fallen": 0}
    for states, th, se, fallen in steps:
        for x in states:
            ins.append({**blank, "kind": KIND_STATE, "x": {str(j): v for j, v in enumerate(x)}})
            model.record(x)
        ins.append({**blank, "kind": KIND_STEP, "theta_e": th, "s_err": se, "fallen": fallen})
        model.end_step(th, se, fallen)
        model.learn()
        ins.append({**blank, "kind": KIND_QUERY, "x": {str(j): v for j, v in
                                                      enumerate(states[-1])}})
        outs.append({"a": model.activation(states[-1]), "pending": 0})
    return StreamCase(name, lambda: Funnel(cfg, capacity), ins, outs)


@pytest.mark.slow       # Verilator builds the LWPR core: minutes of CPU
def test_verilog_on_icarus_and_verilator_at_the_same_clocks():
    case = funnel_case("balance_backends", small_config(), 3, trace_steps(2, (3, 2, 2)))
    outs = run_backends(case, ("amaranth", "icarus", "verilator"), seed=4, out_stall=0.9,
                        idle_limit=IDLE)
    assert outs["verilator"].stats["out_backpressure"] > 0


# --- the query's worst-case wait, from the model's clock plan ---------------------------

def full_map(n_fields):
    """A bit-true map of ``n_fields`` new fields all at the origin (the words a field's
    creation gives): every field takes part in a command at the origin, the plan's worst
    case."""
    m = LwprBitTrue(dataclasses.replace(balance_config(), max_fields=n_fields))
    m.fields = [FieldCodes.new([0, 0, 0], m.codes.g_init) for _ in range(n_fields)]
    m._c = np.zeros((n_fields, 3), dtype=np.int64)
    return m


def command_clocks(m, op):
    before = m.ops.copy()
    m.update([0, 0, 0], 0) if op == "update" else m.predict([0, 0, 0])
    return plan_clocks(m.ops - before)


def test_query_waits_far_less_than_12_ms_at_32_fields():
    m = full_map(32)
    assert int(np.sum(m.activations([0, 0, 0]) > m.codes.w_cutoff)) == 32
    predict, update = command_clocks(m, "predict"), command_clocks(m, "update")
    assert (predict, update) == (3383, 40503)        # the plan's figures (docs/balance.md)
    # the LWPR core's own clocks for the same commands (Lwpr.command_clocks, exact)
    core = Lwpr(balance_config())
    predict, update = core.answer_clocks(32, 32), core.command_clocks(True, 32, 32)
    assert (predict, update) == (5262, 46320)
    # a query behind a whole step's learning (targets, then updates) would wait
    step = STORE_CAPACITY * (predict + update)
    assert step / CLOCK_HZ > 12e-3                    # 32 ms: it must not
    # going first between two commands, it waits for the one in progress, then its own
    worst = update + predict
    assert worst / CLOCK_HZ < 0.55e-3                 # 51,582 clocks, 0.52 ms


def test_bad_settings_are_named_and_the_default_elaborates():
    with pytest.raises(ValueError, match=r"capacity must be an integer in \[1, 1024\]"):
        Balance(small_config(), capacity=0)
    with pytest.raises(ValueError, match=r"config.n_in must be in \[1, 3\]"):
        Balance(dataclasses.replace(balance_config(), n_in=4, norm_in=(1, 1, 1, 1),
                                    init_d=(25,) * 4))
    with pytest.raises(ValueError, match=r"params.p_s must be in"):
        Balance(small_config(), BalanceParams(p_s=1e3))
    core = default_core()
    assert core.capacity == STORE_CAPACITY and core.config.max_fields == 32
    Fragment.get(core, None)
