"""Scenarios for the learner core, and their Amaranth-simulator backend.

A *scenario* is a list of operations, the same for every backend (this module's Amaranth
testbench, and the cocotb testbench in :mod:`gaitcore.cosim.verify.learner_cocotb`):

* ``("cfg", addr, value)`` -- a register write (:class:`gaitcore.hdl.learner.Reg`);
* ``("clear",)`` -- the clear strobe (the backend waits until the core is idle again);
* ``("restart",)`` -- the restart strobe (an episode begins: the timer to 0);
* ``("tick", n)`` -- ``n`` cycles with the timer tick high;
* ``("exp", Experience)`` -- an experience (its ``ticks`` are emitted as a ``tick`` op
  before it by :func:`expand`);
* ``("act", s)`` -- an action request, answered by ``(a, explored, error)``;
* ``("load", s, row)`` -- write a row; ``("dump", s)`` -- read a row, answered by
  ``(row, error)``.

:func:`expected` runs the bit-true model over a scenario and returns the answers it must
give and the final table; the backends return what the core answered, the cycle at which
each experience was accepted, the error flags and the table read back at the end.
Consecutive experiences are offered back to back (``valid`` held high), so the accept
cycles measure sustained throughput.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
from amaranth.hdl import Module, Signal

from gaitcore.cosim.verify import simulators
from gaitcore.cosim.verify.learner_cocotb import CASE_ENV
from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.golden.learner import (PARAM_FMT, PARAM_ONE, Q_FMT, REWARD_FMT, Experience, Kind,
                                     LearnerConfig, LearnerParams)
from gaitcore.golden.learner_bittrue import LearnerBitTrue
from gaitcore.hdl.learner import ERR_ACTION, ERR_CONFIG, ERR_STATE, Learner, Reg

__all__ = ["register_writes", "param_ops", "expand", "expected", "Outcome", "run_amaranth",
           "run_cocotb", "random_experiences"]


def register_writes(params: LearnerParams, seed: int | None = None) -> list[tuple[int, int]]:
    """``(addr, data)`` register writes that put ``params`` (and optionally an LFSR seed)
    into the learner core."""
    c = params.codes()
    writes = [(Reg.ALPHA, c["alpha"]), (Reg.GAMMA, c["gamma"]), (Reg.LAMBDA, c["lam"]),
              (Reg.EPSILON, c["epsilon"]), (Reg.ALGORITHM, int(params.algorithm)),
              (Reg.TRACE_MODE, int(params.trace_mode))]
    if seed is not None:
        writes.append((Reg.SEED, seed))
    return writes


def param_ops(params: LearnerParams, seed: int | None = None) -> list[tuple]:
    """Scenario operations that put ``params`` (and optionally an LFSR seed) into the core."""
    return [("cfg", addr, value) for addr, value in register_writes(params, seed)]


def expand(ops) -> list[tuple]:
    """Split each experience's ``ticks`` into a ``tick`` op before it."""
    out = []
    for op in ops:
        if op[0] == "exp" and op[1].ticks:
            out.append(("tick", int(op[1].ticks)))
            out.append(("exp", op[1]._replace(ticks=0)))
        else:
            out.append(op)
    return out


def expected(config: LearnerConfig, ops) -> tuple[list, np.ndarray, int]:
    """What the core must do, by the bit-true model: answers, final table, error flags.

    Starts from reset.  Where the model refuses bad input (an index out of range, a
    register value out of range) the core drops the operation and raises a flag; this
    function does the same, so a scenario may contain bad input on purpose.
    """
    model = LearnerBitTrue(config, LearnerParams())
    ns, na = config.n_states, config.n_actions
    flags = 0
    regs = dict(model.params.codes())
    alg, mode = model.params.algorithm, model.params.trace_mode
    answers = []
    names = {Reg.ALPHA: "alpha", Reg.GAMMA: "gamma", Reg.LAMBDA: "lam",
             Reg.EPSILON: "epsilon"}
    dirty = False
    for op in ops:
        kind = op[0]
        if kind == "cfg":
            addr, value = op[1], op[2]
            dirty = True
            if addr in names and value <= PARAM_ONE:
                regs[names[addr]] = value
            elif addr == Reg.ALGORITHM and value < 4:
                alg = value
            elif addr == Reg.TRACE_MODE and value < 2:
                mode = value
            elif addr == Reg.SEED and 0 < value < 1 << 32:
                model.reseed(value)
            elif addr == Reg.ERROR_CLEAR:
                flags = 0
            else:
                flags |= ERR_CONFIG
            continue
        if kind == "clear":
            model.clear()
            flags = 0
            continue
        if kind == "restart":
            model.restart_timer()
            continue
        if dirty:
            model.set_params(LearnerParams(
                alpha=PARAM_FMT.to_float(regs["alpha"]),
                gamma=PARAM_FMT.to_float(regs["gamma"]),
                lam=PARAM_FMT.to_float(regs["lam"]),
                epsilon=PARAM_FMT.to_float(regs["epsilon"]), algorithm=alg, trace_mode=mode))
            dirty = False
        if kind == "tick":
            model.tick(op[1])
        elif kind == "exp":
            x = op[1]
            bad_s = not (x.s < ns and x.s_next < ns)
            bad_a = not (x.a < na and x.a_next < na)
            if bad_s or bad_a:
                # The core drops it and flags; the model would refuse it.
                flags |= (ERR_STATE if bad_s else 0) | (ERR_ACTION if bad_a else 0)
                model.tick(x.ticks)
            else:
                model.update(x)
        elif kind == "act":
            if op[1] < ns:
                answers.append((*model.act(op[1]), False))
            else:
                answers.append((0, False, True))
                flags |= ERR_STATE
        elif kind == "load":
            if op[1] < ns:
                model.load_row(op[1], op[2])
            else:
                flags |= ERR_STATE
        elif kind == "dump":
            if op[1] < ns:
                answers.append((tuple(int(v) for v in model.q[op[1]]), False))
            else:
                answers.append(((0,) * na, True))
                flags |= ERR_STATE
        else:
            raise ValueError(f"unknown scenario operation {op!r}")
    return answers, model.q.copy(), flags


@dataclass
class Outcome:
    """What a backend saw: answers in order, accept cycle of each experience, flags, table."""
    answers: list = field(default_factory=list)
    exp_cycles: list = field(default_factory=list)
    error: int = 0
    table: np.ndarray | None = None
    cycles: int = 0


def _row_codes(view_value, n_actions: int) -> tuple[int, ...]:
    return tuple(Q_FMT.wrap(int(view_value[i])) for i in range(n_actions))


def run_amaranth(config: LearnerConfig, ops, vcd: str | None = None,
                 out_delay: int = 0, arch: str = "pipelined") -> Outcome:
    """Run a scenario on the Amaranth simulator; the table is dumped at the end.

    ``out_delay``: clocks the bench holds an output stream's ``ready`` low after each
    request; meanwhile it checks that ``valid``, once high, stays high and the payload
    holds still (raises ``AssertionError`` otherwise).
    """
    dut = Learner(config, arch=arch)
    top = Module()
    top.submodules.dut = dut
    cycle = Signal(32)
    top.d.sync += cycle.eq(cycle + 1)
    na = config.n_actions
    out = Outcome()
    ops = expand(ops)

    async def put(ctx, port, fields):
        ctx.set(port.payload, fields)
        ctx.set(port.valid, 1)
        (now,) = await ctx.tick().sample(cycle).until(port.ready)
        return now

    async def get(ctx, port):
        first = None
        for k in range(out_delay):
            _, _, valid, value = await ctx.tick().sample(port.valid, port.payload)
            if first is not None:
                assert valid and value == first, (
                    f"{port.signature}: valid or payload changed while ready was low "
                    f"({first} -> {value}, valid {valid}), clock {k} of the wait")
            elif valid:
                first = value
        ctx.set(port.ready, 1)
        (value,) = await ctx.tick().sample(port.payload).until(port.valid)
        ctx.set(port.ready, 0)
        return value

    async def bench(ctx):
        for k, op in enumerate(ops):
            kind = op[0]
            following = ops[k + 1][0] if k + 1 < len(ops) else None
            if kind == "cfg":
                await put(ctx, dut.cfg, {"addr": op[1], "data": op[2]})
                ctx.set(dut.cfg.valid, 0)
            elif kind == "clear":
                ctx.set(dut.clear, 1)
                await ctx.tick()
                ctx.set(dut.clear, 0)
                await ctx.tick().until(~dut.busy)
            elif kind == "restart":
                ctx.set(dut.restart, 1)
                await ctx.tick()
                ctx.set(dut.restart, 0)
            elif kind == "tick":
                ctx.set(dut.tick, 1)
                await ctx.tick().repeat(op[1])
                ctx.set(dut.tick, 0)
            elif kind == "exp":
                x = op[1]
                now = await put(ctx, dut.exp, {
                    "s": x.s, "a": x.a, "kind": int(x.kind), "s_next": x.s_next,
                    "a_next": x.a_next, "r": int(x.r), "terminal": int(bool(x.terminal))})
                out.exp_cycles.append(now)
                if following != "exp":
                    ctx.set(dut.exp.valid, 0)
            elif kind == "act":
                await put(ctx, dut.action_req, {"s": op[1]})
                ctx.set(dut.action_req.valid, 0)
                p = await get(ctx, dut.action)
                out.answers.append((int(p.a), bool(p.explored), bool(p.error)))
            elif kind == "load":
                await put(ctx, dut.load, {"s": op[1], "q": [int(v) for v in op[2]]})
                ctx.set(dut.load.valid, 0)
            elif kind == "dump":
                await put(ctx, dut.dump_req, {"s": op[1]})
                ctx.set(dut.dump_req.valid, 0)
                p = await get(ctx, dut.dump)
                out.answers.append((_row_codes(p.q, na), bool(p.error)))
            else:
                raise ValueError(f"unknown scenario operation {op!r}")
        await ctx.tick().until(~dut.busy)
        out.error = ctx.get(dut.error)
        out.cycles = ctx.get(cycle)
        table = np.zeros((config.n_states, na), dtype=np.int64)
        for s in range(config.n_states):
            await put(ctx, dut.dump_req, {"s": s})
            ctx.set(dut.dump_req.valid, 0)
            table[s] = _row_codes((await get(ctx, dut.dump)).q, na)
        out.table = table

    simulators.simulate(top, bench, vcd=vcd or None)
    return out


def random_experiences(config: LearnerConfig, n: int, rng: np.random.Generator, *,
                       terminal_rate: float = 0.1, tick_max: int = 3,
                       hot_states: int | None = None) -> list[Experience]:
    """Random experiences: all kinds, terminals, given rewards across the whole range.

    ``hot_states`` restricts states to a few so that rows saturate and pairs repeat (trace
    list hits, ties).
    """
    ns = hot_states or config.n_states
    out = []
    for _ in range(n):
        u = rng.random()
        if u < terminal_rate / 2:
            kind = Kind.TARGET
        elif u < terminal_rate:
            kind = Kind.DANGER
        elif u < 0.3:
            kind = Kind.GIVEN
        else:
            kind = Kind.NORMAL
        out.append(Experience(
            s=int(rng.integers(ns)), a=int(rng.integers(config.n_actions)), kind=kind,
            s_next=int(rng.integers(ns)), a_next=int(rng.integers(config.n_actions)),
            r=int(rng.integers(REWARD_FMT.min_int, REWARD_FMT.max_int + 1)) if rng.random() < 0.2
            else int(rng.integers(-(1 << 17), 1 << 17)),
            terminal=bool(rng.random() < 0.1), ticks=int(rng.integers(0, tick_max + 1))))
    return out


def _ops_to_json(ops) -> list:
    out = []
    for op in expand(ops):
        if op[0] == "exp":
            x = op[1]
            out.append(["exp", int(x.s), int(x.a), int(x.kind), int(x.s_next), int(x.a_next),
                        int(x.r), int(bool(x.terminal))])
        elif op[0] == "load":
            out.append(["load", int(op[1]), [int(v) for v in op[2]]])
        else:
            out.append([op[0], *(int(v) for v in op[1:])])
    return out


#: The core is big enough for Verilator to split its C++; one file builds faster here.
_VERILATOR_ARGS = ("-Wno-fatal", "--output-split", "0")


def run_cocotb(config: LearnerConfig, ops, name: str, simulator: str = "icarus",
               expected_answers=None, arch: str = "pipelined") -> Outcome:
    """Run a scenario named ``name`` under cocotb on the generated Verilog.

    The Verilog is built once per configuration under ``build/cosim/learner_.../SIM/``
    (an unchanged design is not rebuilt); the scenario and result files carry ``name``.

    ``expected_answers`` (from :func:`expected`) are scored inside the testbench, answer by
    answer; a mismatch raises ``AssertionError`` naming the operation.  Under pytest a
    missing simulator skips the test.
    """
    core = Learner(config, arch=arch)
    # One build per configuration, architecture and simulator, shared by every scenario.
    simulators.require(simulator)
    folder = simulators.case_dir(f"learner_{arch}_s{config.n_states}_a{config.n_actions}"
                                 f"_k{config.max_traces}_t{config.tick_hz}", simulator)
    with simulators.folder_lock(folder):
        built = simulators.build(core, simulator, folder, verilator_args=_VERILATOR_ARGS,
                                 what=f"{name}: ")
        return _run_built(built, core, config, ops, name, expected_answers)


def _run_built(built, core, config: LearnerConfig, ops, name: str, expected_answers):
    folder, simulator = built.folder, built.simulator
    codecs = {port: PayloadCodec.from_layout(getattr(core, port).payload.shape()).to_json()
              for port in ("action_req", "action", "exp", "load", "dump_req", "dump", "cfg")}
    result = folder / f"{name}.result.json"
    if result.exists():
        result.unlink()
    spec = {"ops": _ops_to_json(ops), "codecs": codecs,
            "n_actions": config.n_actions,
            "n_states": config.n_states, "result": str(result),
            "expected": [[list(a[0]), a[1]] if isinstance(a[0], tuple) else list(a)
                         for a in (expected_answers or [])]}
    case_file = folder / f"{name}.case.json"
    case_file.write_text(json.dumps(spec))
    log = simulators.run_test(built, "gaitcore.cosim.verify.learner_cocotb",
                              {CASE_ENV: str(case_file)}, log_name=f"{name}.sim.log")
    if not result.exists():
        raise RuntimeError(f"{name} on {simulator}: the simulation left no result; see "
                           f"{log}")
    res = json.loads(result.read_text())
    if expected_answers is not None and res["errors"]:
        raise AssertionError(f"{name} on {simulator}: {len(res['errors'])} answers differ "
                             f"from the bit-true model: {'; '.join(res['errors'][:6])}")
    answers = [(tuple(a[0]), a[1]) if isinstance(a[0], list) else tuple(a)
               for a in res["answers"]]
    return Outcome(answers=answers, exp_cycles=res["exp_cycles"], error=res["error"],
                   table=np.array(res["table"], dtype=np.int64), cycles=res["cycles"])
