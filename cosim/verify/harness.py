"""One scenario layer, several backends: stream cores checked bit for bit against their models.

A :class:`StreamCase` names a core (through a factory), the input transactions and the
outputs its bit-true model expects.  :func:`run_amaranth` runs it in the Amaranth simulator;
:func:`run_cocotb` converts the core to Verilog and runs it under cocotb on Icarus Verilog or
Verilator.  Both backends drive the case through the same cycle-level bench
(:class:`StreamBench`), so a given seed produces the same valid/ready pattern, cycle for
cycle, in every simulator: a disagreement between backends is reproducible.

The bench, per clock cycle:

* driver: presents the next input with probability ``1 - in_stall`` (random payload bits
  while ``valid`` is low, so a core that looks at an invalid payload is caught), and holds
  it until the core takes it;
* monitor: drives the output ``ready`` high with probability ``1 - out_stall`` and checks
  the stream rules on the output (``valid`` must not drop and the payload must hold still
  while the transfer waits);
* scoreboard: compares each output transfer, in order and bit for bit, with ``expected``;
  outputs beyond ``expected`` are errors, and a run with no transfer for ``idle_limit``
  cycles stops as a deadlock.

Payloads are packed and unpacked from the component's signature (the ``StructLayout`` field
offsets; signed fields are sign-extended), never by hand per core.  Nothing here imports the
cocotb runtime: the cocotb side (:mod:`gaitcore.cosim.verify.stream_cocotb`) imports this module.

A failing case raises :class:`HarnessError` naming the transaction, the fields and the VCD
of a rerun with waves on, under ``build/cosim/<case>/<backend>/``.  ``GAITCORE_WAVES=1``
records waves on every run.
"""

from __future__ import annotations

import json
import random
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from amaranth.lib import wiring
from amaranth.sim import Simulator

from gaitcore.cosim.verify import simulators
from gaitcore.cosim.verify.payload import PayloadCodec

__all__ = ["StreamCase", "run_amaranth", "run_cocotb", "run_backends", "HarnessError",
           "Outputs", "StreamBench", "CASE_ENV"]

#: Environment variable through which the cocotb test finds its case file.
CASE_ENV = "GAITCORE_STREAM_CASE"
_CASE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
_MAX_REPORTED = 12


class HarnessError(AssertionError):
    """A case failed: its message names the case, backend, transactions and VCD.

    Attributes
    ----------
    errors : list of str
        Every error found (the message shows the first few).
    vcd : Path or None
        Waves of the failing run.
    """

    def __init__(self, message: str, errors: list[str], vcd: Path | None):
        super().__init__(message)
        self.errors = errors
        self.vcd = vcd


class Outputs(list):
    """The output transactions of a run (dicts of field values), plus run statistics.

    Attributes
    ----------
    stats : dict
        ``cycles``; ``in_transfers`` / ``out_transfers``; ``in_backpressure`` (cycles with
        input ``valid & ~ready``: the core stalled the driver); ``in_idle`` (driver stalls,
        ``valid`` low with inputs left); ``out_backpressure`` (output ``valid & ~ready``: the
        monitor stalled the core); ``in_cycles`` / ``out_cycles`` (cycle index of every
        transfer).
    sim_seconds : float
        Wall-clock time of the simulation loop alone (no conversion, build or simulator
        start-up): ``cycles / sim_seconds`` is the simulator's speed on this case.
    """

    stats: dict
    sim_seconds: float

    @property
    def cycles(self) -> int:
        """Clock cycles simulated (after reset)."""
        return self.stats["cycles"]


# --- the cycle-level bench shared by every backend ------------------------------------------

class StreamBench:
    """Driver, monitor and in-order scoreboard of a one-in, one-out stream core.

    The backend calls :meth:`drive` at the start of each clock cycle (after the rising
    edge) and applies the returned ``(in_valid, in_payload, out_ready)``; once the design
    has settled, it calls :meth:`sample` with ``(in_ready, out_valid, out_payload)`` as
    they stand at the next rising edge.  :attr:`done` says when to stop.
    """

    def __init__(self, inputs: list[int], expected: list[dict], out_codec: PayloadCodec,
                 in_width: int, *, seed: int = 0, in_stall: float = 0.3,
                 out_stall: float = 0.3, idle_limit: int = 1000, drain: int = 32,
                 input_dicts: list[dict] | None = None):
        self.inputs = inputs
        self.expected = expected
        self.codec = out_codec
        self.in_width = in_width
        self.in_stall = in_stall
        self.out_stall = out_stall
        self.idle_limit = idle_limit
        self.drain = drain
        self.input_dicts = input_dicts
        self._rng_in = random.Random(f"{seed}/in")
        self._rng_out = random.Random(f"{seed}/out")
        self.cycle = 0
        self.next_in = 0
        self.holding = False
        self.payload = 0
        self.ready = 0
        self.outputs: list[int] = []
        self.errors: list[str] = []
        self.stats = {"cycles": 0, "in_transfers": 0, "out_transfers": 0,
                      "in_backpressure": 0, "in_idle": 0, "out_backpressure": 0,
                      "in_cycles": [], "out_cycles": []}
        self._last_transfer = 0
        self._done_at = None
        self._stalled_payload = None
        self._stopped = False
        self._refill = True

    def drive(self) -> tuple[int, int, int]:
        if self._refill:
            # One filler per idle stretch: garbage enough to catch a core that reads an
            # invalid payload, without rewriting the payload port every idle cycle.
            self._refill = False
            self.payload = self._rng_in.getrandbits(self.in_width) if self.in_width else 0
        if not self.holding and self.next_in < len(self.inputs):
            if self._rng_in.random() >= self.in_stall:
                self.holding = True
                self.payload = self.inputs[self.next_in]
        self.ready = int(self._rng_out.random() >= self.out_stall)
        return int(self.holding), self.payload, self.ready

    def sample(self, in_ready: int, out_valid: int, out_payload: int) -> None:
        c = self.cycle
        st = self.stats
        if self.holding:
            if in_ready:
                self.holding = False
                self._refill = True
                self.next_in += 1
                st["in_transfers"] += 1
                st["in_cycles"].append(c)
                self._last_transfer = c
            else:
                st["in_backpressure"] += 1
        elif self.next_in < len(self.inputs):
            st["in_idle"] += 1

        if self._stalled_payload is not None:
            if not out_valid:
                self.errors.append(f"cycle {c}: output valid dropped before transfer "
                                   f"{len(self.outputs)} was taken (payload must hold still)")
            elif out_payload != self._stalled_payload:
                self.errors.append(f"cycle {c}: output payload changed while transfer "
                                   f"{len(self.outputs)} waited for ready")
        self._stalled_payload = None
        if out_valid and self.ready:
            self._observe(c, out_payload)
        elif out_valid:
            st["out_backpressure"] += 1
            self._stalled_payload = out_payload

        self.cycle += 1
        st["cycles"] = self.cycle
        if (self._done_at is None and self.next_in == len(self.inputs)
                and len(self.outputs) >= len(self.expected)):
            self._done_at = self.cycle
        if self._done_at is None and self.cycle - self._last_transfer > self.idle_limit:
            self.errors.append(f"cycle {c}: no transfer for {self.idle_limit} cycles "
                               f"(deadlock?) after {self.next_in} of {len(self.inputs)} "
                               f"inputs and {len(self.outputs)} of {len(self.expected)} "
                               f"outputs")
            self._stopped = True

    def _observe(self, c: int, bits: int) -> None:
        k = len(self.outputs)
        self.outputs.append(bits)
        self.stats["out_transfers"] += 1
        self.stats["out_cycles"].append(c)
        self._last_transfer = c
        if k >= len(self.expected):
            self.errors.append(f"transaction {k} (cycle {c}): unexpected extra output "
                               f"{self.codec.unpack(bits)}; only {len(self.expected)} "
                               f"expected")
            return
        lines = self.codec.diff(self.codec.unpack(bits), self.expected[k])
        if lines:
            given = ""
            if self.input_dicts is not None and len(self.input_dicts) == len(self.expected):
                given = f" for input {self.input_dicts[k]}"
            self.errors.append(f"transaction {k} (cycle {c}){given}: " + "; ".join(lines))

    @property
    def done(self) -> bool:
        if self._stopped:
            return True
        return self._done_at is not None and self.cycle >= self._done_at + self.drain


# --- cases -------------------------------------------------------------------------------

@dataclass
class StreamCase:
    """A scenario: a core, its input transactions and the outputs its bit-true model gives.

    Parameters
    ----------
    name : str
        Names the build folder ``build/cosim/<name>/`` and the error messages; letters,
        digits, ``_ . -``.
    make_core : callable
        Returns a fresh ``wiring.Component`` with an input stream member ``i`` and an output
        stream member ``o`` whose payloads are ``data.StructLayout``\\ s.
    inputs : list of dict
        Input payloads, field name -> integer code (nested dicts for nested layouts).
    expected : list of dict
        Output payloads, in order, as the bit-true model computes them.
    check_float : callable, optional
        ``check_float(inputs, outputs) -> list[str]``: errors (empty if fine) of the outputs
        against the float model, with the bound the formats give.
    """

    name: str
    make_core: Callable[[], wiring.Component]
    inputs: list
    expected: list
    check_float: Callable[[list, list], list] | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not _CASE_NAME.match(self.name):
            raise ValueError(f"StreamCase.name must be letters, digits and _ . - (starting "
                             f"with a letter or digit), got {self.name!r}")
        if not callable(self.make_core):
            raise TypeError(f"StreamCase.make_core must be callable, got {self.make_core!r}")
        self.inputs = list(self.inputs)
        self.expected = list(self.expected)


@dataclass
class _Prepared:
    core: wiring.Component
    in_codec: PayloadCodec
    out_codec: PayloadCodec
    inputs: list[int]
    drain: int
    idle_limit: int
    kwargs: dict = field(default_factory=dict)


def _check_stall(name: str, p) -> float:
    try:
        p = float(p)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number in [0, 1), got {p!r}") from None
    if not 0.0 <= p < 1.0:
        raise ValueError(f"{name} must be in [0, 1), got {p}")
    return p


def _prepare(case: StreamCase, seed, in_stall, out_stall, idle_limit) -> _Prepared:
    if not isinstance(case, StreamCase):
        raise TypeError(f"case must be a StreamCase, got {case!r}")
    seed = int(seed)
    in_stall = _check_stall("in_stall", in_stall)
    out_stall = _check_stall("out_stall", out_stall)
    if int(idle_limit) < 1:
        raise ValueError(f"idle_limit must be >= 1, got {idle_limit}")
    core = case.make_core()
    if not isinstance(core, wiring.Component):
        raise TypeError(f"case {case.name}: make_core() must return a wiring.Component, "
                        f"got {core!r}")
    members = core.signature.members
    for mname, flow in (("i", wiring.In), ("o", wiring.Out)):
        if mname not in members or members[mname].is_port or members[mname].flow != flow:
            raise ValueError(f"case {case.name}: the core needs an {flow.name} stream member "
                             f"{mname!r} (one-in/one-out); write its own testbench otherwise")
    in_codec = PayloadCodec.from_layout(core.i.payload.shape())
    out_codec = PayloadCodec.from_layout(core.o.payload.shape())
    inputs = [in_codec.pack(d, f"case {case.name}: input {k}") for k, d in enumerate(case.inputs)]
    for k, d in enumerate(case.expected):
        out_codec.pack(d, f"case {case.name}: expected {k}")
    # A core whose timing depends on the data states it in words: no figure to size by.
    latency = getattr(core, "latency", None)
    latency = latency if isinstance(latency, int) else 0
    interval = getattr(core, "interval", None)
    interval = interval if isinstance(interval, int) else 1
    drain = 2 * latency + 16
    idle_limit = max(int(idle_limit), 4 * (latency + interval) + 64)
    return _Prepared(core, in_codec, out_codec, inputs, drain, idle_limit,
                     dict(seed=seed, in_stall=in_stall, out_stall=out_stall))


def _bench(case: StreamCase, prep: _Prepared) -> StreamBench:
    return StreamBench(prep.inputs, case.expected, prep.out_codec, prep.in_codec.width,
                       idle_limit=prep.idle_limit, drain=prep.drain,
                       input_dicts=case.inputs, **prep.kwargs)


def _finish(case: StreamCase, backend: str, prep: _Prepared, bits: list[int], stats: dict,
            sim_seconds: float, errors: list[str], rerun_with_waves: Callable[[], Path | None],
            vcd: Path | None) -> Outputs:
    outputs = Outputs(prep.out_codec.unpack(b) for b in bits)
    outputs.stats = stats
    outputs.sim_seconds = sim_seconds
    errors = list(errors)
    if not errors and case.check_float is not None:
        errors.extend(f"float check: {e}" for e in case.check_float(case.inputs, list(outputs)))
    if errors:
        if vcd is None:
            vcd = rerun_with_waves()
        shown = "\n  ".join(errors[:_MAX_REPORTED])
        hidden = len(errors) - _MAX_REPORTED
        more = f"\n  ... and {hidden} more" if hidden > 0 else ""
        seed = prep.kwargs["seed"]
        raise HarnessError(
            f"case {case.name} on {backend} (seed {seed}): {len(errors)} error(s)\n  "
            f"{shown}{more}\n  waves: {vcd if vcd else '(none recorded)'}", errors, vcd)
    return outputs


# --- backend: Amaranth simulator ------------------------------------------------------------

def _simulate_amaranth(case: StreamCase, prep: _Prepared, core, vcd: Path | None):
    bench = _bench(case, prep)
    i_payload = core.i.payload.as_value()
    o_payload = core.o.payload.as_value()

    async def testbench(ctx):
        # One loop drives both sides, cycle for cycle as the cocotb bench does.
        while not bench.done:
            valid, payload, ready = bench.drive()
            ctx.set(core.i.valid, valid)
            ctx.set(i_payload, payload)
            ctx.set(core.o.ready, ready)
            _, _, in_ready, out_valid, out_bits = await ctx.tick().sample(
                core.i.ready, core.o.valid, o_payload)
            bench.sample(in_ready, out_valid, out_bits)

    sim = Simulator(core)
    sim.add_clock(1e-8)
    sim.add_testbench(testbench)
    t0 = time.perf_counter()
    if vcd is None:
        sim.run()
    else:
        with sim.write_vcd(str(vcd)):
            sim.run()
    return bench, time.perf_counter() - t0


def run_amaranth(case: StreamCase, seed: int = 0, in_stall: float = 0.3,
                 out_stall: float = 0.3, *, idle_limit: int = 1000) -> Outputs:
    """Run ``case`` in the Amaranth simulator; return the outputs (raise on any error).

    Parameters
    ----------
    seed : int
        Seeds the stall pattern and the filler payloads.
    in_stall, out_stall : float in [0, 1)
        Probability, each cycle, that the driver holds ``valid`` low (while it has inputs
        left) and that the monitor holds ``ready`` low.
    idle_limit : int
        Cycles without any transfer after which the run stops as a deadlock (raised to at
        least ``4 (latency + interval) + 64``).

    Raises
    ------
    HarnessError
        On any mismatch, protocol violation, missing or extra output, deadlock or float
        check error; the message names the VCD of a rerun with waves.
    """
    prep = _prepare(case, seed, in_stall, out_stall, idle_limit)
    folder = simulators.case_dir(case.name, "amaranth")
    vcd_path = folder / f"{case.name}.vcd"
    first_vcd = vcd_path if simulators.waves_requested() else None
    bench, seconds = _simulate_amaranth(case, prep, prep.core, first_vcd)

    def rerun():
        # The same seed reproduces the run exactly; a fresh core gets fresh signals.
        _simulate_amaranth(case, prep, case.make_core(), vcd_path)
        return vcd_path

    if first_vcd is None and vcd_path.exists():
        vcd_path.unlink()
    return _finish(case, "amaranth", prep, bench.outputs, bench.stats, seconds, bench.errors,
                   rerun, first_vcd)


# --- backend: cocotb over the generated Verilog ---------------------------------------------

def run_cocotb(case: StreamCase, simulator: str = "icarus", seed: int = 0,
               in_stall: float = 0.3, out_stall: float = 0.3, *,
               idle_limit: int = 1000) -> Outputs:
    """Run ``case`` under cocotb on the generated Verilog; return the outputs.

    The core is converted to ``build/cosim/<case>/<simulator>/dut.v`` and built there
    (an unchanged ``.v`` is not rebuilt).  Stimulus and expected outputs reach the cocotb
    test (:mod:`gaitcore.cosim.verify.stream_cocotb`) through ``case.json``, whose path is
    passed in the ``GAITCORE_STREAM_CASE`` environment variable; the test writes
    ``result.json``.  Parameters as :func:`run_amaranth`, plus ``simulator`` (``"icarus"``
    or ``"verilator"``).  Under pytest a missing simulator skips the test with the reason.
    """
    simulators.require(simulator)
    prep = _prepare(case, seed, in_stall, out_stall, idle_limit)
    folder = simulators.case_dir(case.name, simulator)
    with simulators.folder_lock(folder):
        return _run_cocotb_in(case, simulator, prep, folder)


def _run_cocotb_in(case: StreamCase, simulator: str, prep: _Prepared, folder: Path) -> Outputs:
    # Waves support is always compiled in (cheap); dumping is switched on per run, so a
    # failing case is rerun with waves without a second build.
    built = simulators.build(prep.core, simulator, folder, waves=True,
                             what=f"case {case.name}: ")
    if json.loads(built.port_map.read_text())["clock"] is None:
        raise ValueError(f"case {case.name}: the core has no clock (no sync logic); the "
                         f"cocotb bench drives clk and rst")

    spec = {
        "case": case.name, "simulator": simulator, **prep.kwargs,
        "idle_limit": prep.idle_limit, "drain": prep.drain,
        "inputs": prep.inputs, "input_dicts": case.inputs, "expected": case.expected,
        "in_codec": prep.in_codec.to_json(), "out_codec": prep.out_codec.to_json(),
        "result": str(folder / "result.json"),
    }
    case_file = folder / "case.json"
    case_file.write_text(json.dumps(spec))
    vcd_path = folder / f"{case.name}.vcd"

    def simulate(waves: bool) -> dict:
        result = Path(spec["result"])
        if result.exists():
            result.unlink()
        if vcd_path.exists():
            vcd_path.unlink()  # a VCD in the folder always belongs to the last run
        log = simulators.run_test(built, "gaitcore.cosim.verify.stream_cocotb",
                                  {CASE_ENV: str(case_file)},
                                  waves_to=vcd_path if waves else None)
        if not result.exists():
            raise RuntimeError(f"case {case.name} on {simulator}: the simulation left no "
                               f"result; see {log}")
        return json.loads(result.read_text())

    waves = simulators.waves_requested()
    res = simulate(waves)

    def rerun():
        simulate(True)
        return vcd_path if vcd_path.exists() else None

    return _finish(case, simulator, prep, res["outputs"], res["stats"], res["sim_seconds"],
                   res["errors"], rerun, vcd_path if waves else None)


def run_backends(case: StreamCase, backends=("amaranth", "icarus", "verilator"),
                 seed: int = 0, in_stall: float = 0.3, out_stall: float = 0.3, *,
                 idle_limit: int = 1000) -> dict[str, Outputs]:
    """Run ``case`` on each backend with the same seed; return the outputs by backend.

    Each run is checked as :func:`run_amaranth` / :func:`run_cocotb` check it; then the
    backends are held to one another cycle by cycle: every input must be taken, and every
    output offered and taken, at the same clock on each (the bench makes the same
    valid/ready pattern on all of them), so a core whose timing differs between the
    Amaranth simulator and its Verilog fails here even when its values agree.
    """
    outs = {}
    kw = {"seed": seed, "in_stall": in_stall, "out_stall": out_stall,
          "idle_limit": idle_limit}
    for b in backends:
        outs[b] = (run_amaranth(case, **kw) if b == "amaranth"
                   else run_cocotb(case, simulator=b, **kw))
    first, *rest = backends
    for b in rest:
        for key in ("in_cycles", "out_cycles", "cycles"):
            got, want = outs[b].stats[key], outs[first].stats[key]
            if got != want:
                k = next((i for i, (g, w) in enumerate(zip(got, want)) if g != w),
                         min(len(got), len(want)))
                raise HarnessError(
                    f"case {case.name}: {key} differ between {first} and {b} (first at "
                    f"transaction {k}: {want[k:k + 1]} against {got[k:k + 1]})", [key], None)
    return outs
