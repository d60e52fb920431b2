"""The LWPR core (hdl/lwpr/) equals the bit-true LwprBitTrue bit for bit: its microprogram
in Python on long traces (every field's words compared), the core on the Amaranth simulator
(random commands over the whole code range with the rails, a balance trace to max_fields and
refusals, the status outputs, output stalls), its Verilog on Icarus and Verilator at the
same clocks; and its clocks, command by command, against its own formula
(Lwpr.command_clocks)."""

import dataclasses

import numpy as np
import pytest
from amaranth.hdl import Fragment
from amaranth.sim import Simulator

from gaitcore.cosim.bench.lwpr import balance_config, balance_trace
from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.lwpr_bittrue import X, Y, LwprBitTrue
from gaitcore.hdl.lwpr import OP_PREDICT, OP_UPDATE, Lwpr, default_core
from gaitcore.hdl.lwpr.program import Machine, Program, command

IDLE = 200_000     # clocks without a transfer before the harness calls it a deadlock


def rails_and_random(rng, n, n_in=3):
    """Commands over every code of x and y, the rails included."""
    cmds = []
    for _ in range(n):
        pick = lambda fmt: int(rng.choice([fmt.min_int, fmt.max_int, 0,
                                           int(rng.integers(fmt.min_int, fmt.max_int + 1))]))
        x = [pick(X) for _ in range(n_in)]
        cmds.append((OP_UPDATE if rng.random() < 0.7 else OP_PREDICT, x, pick(Y)))
    return cmds


def near(rng, cmds, scale):
    """Each command followed by a predict near its x (the map read back after it)."""
    out = []
    for op, x, y in cmds:
        out.append((op, x, y))
        out.append((OP_PREDICT, [int(np.clip(v + rng.integers(-scale, scale + 1),
                                             X.min_int, X.max_int)) for v in x], 0))
    return out


def balance_commands(seed, n, stride):
    cfg = balance_config()
    m = LwprBitTrue(cfg)
    cmds = []
    for x in balance_trace(seed)[::stride][:n]:
        code = m.encode(x)
        cmds.append((OP_UPDATE, code, Y.to_int(np.clip(3 * np.tanh(4 * x[0] + x[1]), -4, 4))))
    return cmds


def model_run(cfg, cmds):
    """Expected outputs, and per command the model's operations and the state after it."""
    m = LwprBitTrue(cfg)
    outs, opss, states = [], [], []
    for op, x, y in cmds:
        before = m.ops.copy()
        outs.append(m.update(x, y) if op == OP_UPDATE else m.predict(x))
        opss.append(m.ops - before)
        states.append((len(m.fields), m.refused))
    return outs, opss, states, m


def case_of(name, cfg, cmds):
    outs, _, _, _ = model_run(cfg, cmds)
    ins = [{"op": op, "x": {str(j): v for j, v in enumerate(x)}, "y": y} for op, x, y in cmds]
    return StreamCase(name, lambda: Lwpr(cfg), ins, [{"y": v} for v in outs])


# --- the microprogram, in Python, against the model (no simulator: long traces) ----------

def field_words(prog, mach, k):
    f = mach.fields[k]
    return {"c": [f[r.slot] for r in prog.c], "g": f[prog.g.slot], "W": f[prog.W.slot],
            "x0": [f[r.slot] for r in prog.x0], "b0": f[prog.b0.slot],
            "u": [[f[r.slot] for r in row] for row in prog.u],
            "ss": [f[r.slot] for r in prog.ss], "sr": [f[r.slot] for r in prog.sr],
            "sz": [[f[r.slot] for r in row] for row in prog.sz],
            "u_hat": [[f[r.slot] for r in row] for row in prog.uh],
            "beta": [f[r.slot] for r in prog.beta],
            "p": [[f[r.slot] for r in row] for row in prog.p]}


def model_words(fc):
    return {k: getattr(fc, k) for k in ("c", "g", "W", "x0", "b0", "u", "ss", "sr", "sz",
                                        "u_hat", "beta", "p")}


@pytest.mark.parametrize("kind", ["balance", "rails"])
def test_program_equals_the_model_word_for_word(kind):
    rng = np.random.default_rng(7)
    if kind == "balance":
        cfg = dataclasses.replace(balance_config(), max_fields=5)
        cmds = near(rng, balance_commands(3, 400, 6), 300)
    else:
        cfg = LwprConfig(n_in=3, max_fields=4, init_d=(1.0, 4.0, 25.0))
        cmds = near(rng, rails_and_random(rng, 150), 3000)
    prog = Program(cfg)
    mach, m = Machine(prog), LwprBitTrue(cfg)
    for k, (op, x, y) in enumerate(cmds):
        want = m.update(x, y) if op == OP_UPDATE else m.predict(x)
        assert command(mach, "update" if op == OP_UPDATE else "predict", x, y) == want, k
        assert len(mach.fields) == len(m.fields) and mach.refused == m.refused
        if op == OP_UPDATE:
            for j, fc in enumerate(m.fields):
                assert field_words(prog, mach, j) == model_words(fc), (k, j)
    # the trace reached max_fields and refused inputs
    assert len(m.fields) == cfg.max_fields and m.refused > 0


# --- the core on the Amaranth simulator --------------------------------------------------

def test_core_on_rails_and_random_words_with_stalls():
    """(a), (c), (d): updates and predicts over the whole code range, each followed by a
    predict nearby; the output stalled at random."""
    rng = np.random.default_rng(1)
    cfg = LwprConfig(n_in=3, max_fields=2, init_d=(1.0, 4.0, 25.0))
    cmds = near(rng, rails_and_random(rng, 5), 3000)
    case = case_of("lwpr_rails", cfg, cmds)
    res = run_amaranth(case, seed=2, in_stall=0.3, out_stall=0.5, idle_limit=IDLE)
    assert res.stats["out_backpressure"] > 0


async def one_command(ctx, dut, op, x, y):
    """One command through the core: its answer, the clocks to it, and the clocks until
    the core takes the next command."""
    ctx.set(dut.i.payload, {"op": op, "x": x, "y": y})
    ctx.set(dut.i.valid, 1)
    await ctx.tick().until(dut.i.ready)
    ctx.set(dut.i.valid, 0)
    ctx.set(dut.o.ready, 1)
    n_pred = 0
    while not ctx.get(dut.o.valid):
        await ctx.tick()
        n_pred += 1
    y_out = ctx.get(dut.o.payload.y)
    await ctx.tick()
    ctx.set(dut.o.ready, 0)
    n_all = n_pred + 1
    while not ctx.get(dut.i.ready):
        await ctx.tick()
        n_all += 1
    return y_out, n_pred, n_all


def run_status(cfg, cmds):
    """Run ``cmds`` on the core; per command the output, n_fields and refused as they stand
    when the core is ready for the next command, and the clocks of each command."""
    dut = Lwpr(cfg)
    got = []

    async def bench(ctx):
        for op, x, y in cmds:
            y_out, n_pred, n_all = await one_command(ctx, dut, op, x, y)
            got.append((y_out, ctx.get(dut.n_fields), ctx.get(dut.refused), n_pred, n_all))

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return got


def test_core_on_a_balance_trace_to_max_fields_and_refusals():
    """(b): a balance trace's updates, fields made up to max_fields, then refused; the
    status outputs after each command; and the clocks, exactly the core's formula."""
    cfg = dataclasses.replace(balance_config(), max_fields=2)
    cmds = balance_commands(1, 2500, 1)
    cmds = [cmds[i] for i in (0, 1, 667, 668, 675, 695)]
    cmds = near(np.random.default_rng(3), cmds, 2000)
    outs, opss, states, m = model_run(cfg, cmds)
    assert m.refused > 0 and len(m.fields) == cfg.max_fields
    got = run_status(cfg, cmds)
    assert [g[0] for g in got] == outs
    assert [g[1:3] for g in got] == states
    # Clocks: each command's exactly the core's formula (Lwpr.clocks_of_ops on the model's
    # operations for the command: its fields, those taking part, a new field), the answer's
    # and the whole command's.
    dut = Lwpr(cfg)
    for (op, _, _), ops, g in zip(cmds, opss, got):
        assert g[3:5] == dut.clocks_of_ops(ops, op == OP_UPDATE), (op, dict(ops), g)
    # both kinds of command, with one and two fields taking part and a field made, ran
    assert {g[3] for g in got} >= {209, 264, 372} and max(g[4] for g in got) > 2800


def test_latency_figures():
    """The latency string and the worst case at 32 fields all taking part (docs/balance.md):
    a prediction 5,262 clocks, an update 46,320."""
    core = default_core()
    assert core.latency.startswith("predict: 23 + 55 F + 108 A + 23 clocks")
    assert "1283 A + (F - A) + 2 clocks, + 1357 when it makes a field" in core.latency
    assert core.answer_clocks(32, 32) == 5262
    assert core.command_clocks(True, 32, 32) == 46320


def test_verilog_on_icarus_and_verilator_at_the_same_clocks():
    rng = np.random.default_rng(4)
    cfg = LwprConfig(n_in=3, max_fields=2, init_d=(1.0, 4.0, 25.0))
    cmds = near(rng, rails_and_random(rng, 4), 3000)
    case = case_of("lwpr_backends", cfg, cmds)
    outs = run_backends(case, ("amaranth", "icarus", "verilator"), seed=5, out_stall=0.4,
                        idle_limit=IDLE)
    assert outs["verilator"].stats["out_backpressure"] > 0


@pytest.mark.parametrize("kwargs, match", [
    ({"n_in": 4}, r"config.n_in must be in \[1, 3\]"),
    ({"max_fields": 256}, r"max_fields must be in \[1, 255\]"),
])
def test_bad_settings_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Lwpr(LwprConfig(**{"n_in": 3, **kwargs}))


def test_default_core_is_the_balance_learner():
    core = default_core()
    assert core.config.n_in == 3 and core.config.max_fields == 32
    Fragment.get(core, None)        # it elaborates
    with pytest.raises(TypeError, match="config must be an LwprConfig"):
        Lwpr("3")


def test_the_read_out_port_gives_the_models_field_words():
    """The map's read-out port (dump_req -> dump): after each update every field's stored
    words equal the model's state (Program.field_image), read with the output stalled; the
    reads change nothing (the next command's answer is the model's)."""
    cfg = dataclasses.replace(balance_config(), max_fields=3)
    cmds = balance_commands(2, 2500, 1)
    cmds = [cmds[i] for i in (0, 1, 2, 667, 668)]
    prog, m, dut = Program(cfg), LwprBitTrue(cfg), Lwpr(cfg)
    rng = np.random.default_rng(4)
    checked = []

    async def bench(ctx):
        for op, x, y in cmds:
            want = m.update(x, y)
            ctx.set(dut.i.payload, {"op": op, "x": x, "y": y})
            ctx.set(dut.i.valid, 1)
            await ctx.tick().until(dut.i.ready)
            ctx.set(dut.i.valid, 0)
            ctx.set(dut.o.ready, 1)
            y_out, = await ctx.tick().sample(dut.o.payload.y).until(dut.o.valid)
            ctx.set(dut.o.ready, 0)
            assert y_out == want
            await ctx.tick().until(dut.i.ready)
            assert ctx.get(dut.n_fields) == len(m.fields)
            for k, fc in enumerate(m.fields):
                for slot, word in prog.field_image(fc).items():
                    ctx.set(dut.dump_req.payload, {"field": k, "slot": slot})
                    ctx.set(dut.dump_req.valid, 1)
                    await ctx.tick().until(dut.dump_req.ready)
                    ctx.set(dut.dump_req.valid, 0)
                    for _ in range(int(rng.integers(0, 3))):   # the answer stalled
                        await ctx.tick()
                    ctx.set(dut.dump.ready, 1)
                    got, = await ctx.tick().sample(dut.dump.payload.word).until(dut.dump.valid)
                    ctx.set(dut.dump.ready, 0)
                    assert got == word, (k, prog.slot_names[slot])
                    checked.append(slot)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    # 5 updates, the second field made at the fourth: 1 + 1 + 1 + 2 + 2 field dumps
    assert len(m.fields) == 2 and len(checked) == 7 * (prog.field_slots - 1)


def test_reads_during_commands_change_nothing():
    """Read-out requests issued back to back while updates run (the port borrows the
    datapath's second field-memory read port in its NOP clocks): every answer, the clocks
    of each command and the map after it are the model's, as without the reads."""
    cfg = dataclasses.replace(balance_config(), max_fields=3)
    cmds = balance_commands(2, 2500, 1)
    cmds = [cmds[i] for i in (0, 1, 667, 668)]
    prog, m, dut = Program(cfg), LwprBitTrue(cfg), Lwpr(cfg)
    quiet = [g[3:] for g in run_status(cfg, cmds)]   # clocks with no read requested
    reads = []
    got = []
    done = []

    async def reader(ctx):
        ctx.set(dut.dump.ready, 1)
        ctx.set(dut.dump_req.valid, 1)
        k = 0
        while not done:
            ctx.set(dut.dump_req.payload, {"field": 0, "slot": k % prog.field_slots})
            _, _, valid = await ctx.tick().sample(dut.dump.valid)
            k += 1
            if valid:
                reads.append(k)
        ctx.set(dut.dump_req.valid, 0)

    async def bench(ctx):
        for op, x, y in cmds:
            want = m.update(x, y)
            y_out, n_pred, n_all = await one_command(ctx, dut, op, x, y)
            got.append((n_pred, n_all))
            assert y_out == want and ctx.get(dut.n_fields) == len(m.fields)
        done.append(True)
        await ctx.tick().repeat(8)       # the last read drained (dump.ready still 1)
        ctx.set(dut.dump.ready, 0)
        for k, fc in enumerate(m.fields):
            for slot, word in prog.field_image(fc).items():
                ctx.set(dut.dump_req.payload, {"field": k, "slot": slot})
                ctx.set(dut.dump_req.valid, 1)
                await ctx.tick().until(dut.dump_req.ready)
                ctx.set(dut.dump_req.valid, 0)
                ctx.set(dut.dump.ready, 1)
                w, = await ctx.tick().sample(dut.dump.payload.word).until(dut.dump.valid)
                ctx.set(dut.dump.ready, 0)
                assert w == word, (k, prog.slot_names[slot])

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(reader, background=True)
    sim.add_testbench(bench)
    sim.run()
    assert got == quiet
    assert len(reads) > 100       # words read while the commands ran
