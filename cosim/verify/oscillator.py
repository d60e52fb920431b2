"""Walk scenarios for the oscillator core, and their Amaranth-simulator backend.

The oscillator is not a one-in, one-out stream core (it has a configuration stream, control
pulses, per-stride command inputs and a sample stream out), so it has its own bench in the
harness's style: :class:`WalkBench` is the simulator-free part shared by the Amaranth
backend here and the cocotb test (:mod:`gaitcore.cosim.verify.oscillator_cocotb`).  Per
transaction (one control tick):

* driver: pulses ``tick`` after a random gap (or lets the core's divider tick), and after a
  stride-boundary sample sets the next cycle's ``phi``/``stride``/``lift`` or pulses
  ``stop``, exactly as :func:`gaitcore.golden.gait.drive` does with the models;
* monitor: holds ``ready`` low for a random number of cycles, checking that ``valid`` and
  the payload hold still, then takes the sample;
* scoreboard: compares every sample, bit for bit and in order, with the bit-true model.
"""

from __future__ import annotations

import dataclasses
import json
import random
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from gaitcore.cosim.verify import simulators
from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.golden.gait import PHASES, Coord, GaitParams, trajectory
from gaitcore.golden.gait_bittrue import (DEFAULT_OSC, PHI, POS, YAW, BitTrueGait, CodeSample,
                                          OscConfig, ParamCodes, encode_params)
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.hdl.oscillator import (MODE_CODES, PARAM_LAYOUT, SAMPLE_LAYOUT, SWING_CODES,
                                     Oscillator, cfg_payload)

__all__ = ["random_walk", "float_errors", "phase_runs", "check_walk", "WalkScenario",
           "WalkBench", "expected_payload", "run_amaranth", "run_cocotb", "WalkResult",
           "payload_codec", "cfg_codec", "WALK_ENV"]

#: Environment variable through which the cocotb test finds its scenario file.
WALK_ENV = "GAITCORE_WALK_CASE"



def payload_codec():
    return PayloadCodec.from_layout(SAMPLE_LAYOUT)


def cfg_codec():
    return PayloadCodec.from_layout(PARAM_LAYOUT)


@dataclass
class WalkScenario:
    """One walk: parameters, per-cycle commands and the handshake randomness.

    Parameters
    ----------
    params : GaitParams
    phis : sequence of float
        Turning direction of each gait cycle (deg).
    strides : sequence of (length, lift), optional
        Per-cycle stride and lift (m); default: the parameters'.
    seed : int
        Seed of the stall and gap pattern.
    out_stall : float
        Probability per cycle that ``ready`` stays low while a sample waits, [0, 0.95].
    max_gap : int
        Most idle cycles between taking a sample and the next tick.
    tick_div : int
        0: the bench pulses ``tick``; else the core's divider ticks every ``tick_div``
        cycles (stalls must then stay short of the divider, or ticks are lost).
    config : OscConfig
        Sine table of the core and the model.
    codes : ParamCodes, optional
        Raw register image to load instead of ``encode_params(params)`` (rails tests);
        ``params`` then only validates the commands.
    name : str
        Case name (build folder of the cocotb backends).
    """

    params: GaitParams
    phis: Sequence[float]
    strides: Sequence[tuple[float, float]] | None = None
    seed: int = 0
    out_stall: float = 0.3
    max_gap: int = 5
    tick_div: int = 0
    config: OscConfig = DEFAULT_OSC
    codes: ParamCodes | None = None
    name: str = "walk"

    def __post_init__(self):
        if not 0.0 <= self.out_stall <= 0.95:
            raise ValueError(f"out_stall must be in [0, 0.95], got {self.out_stall!r}")
        self.phis = [self.params.check_phi(p) for p in self.phis]
        if self.strides is not None:
            if len(self.strides) != len(self.phis):
                raise ValueError(f"strides must have one entry per gait cycle "
                                 f"({len(self.phis)}), got {len(self.strides)}")
            self.strides = [self.params.check_stride(s, h) for s, h in self.strides]

    def command_codes(self, k: int) -> tuple[int, int, int]:
        """(phi, stride, lift) codes for gait cycle ``k + 1`` (0-based ``k``)."""
        p = self.params
        phi = self.phis[k] if k < len(self.phis) else (self.phis[-1] if self.phis else 0.0)
        s, h = (self.strides[k] if self.strides and k < len(self.strides)
                else (self.strides[-1] if self.strides else (p.stride, p.lift_gait)))
        return PHI.to_int(phi), POS.to_int(s), POS.to_int(h)

    def cfg(self) -> dict:
        return cfg_payload(self.param_codes(), self.tick_div)

    def param_codes(self) -> ParamCodes:
        return encode_params(self.params) if self.codes is None else self.codes

    def to_json(self) -> dict:
        """Plain data for the cocotb process (see :meth:`from_json`)."""
        return {"params": dataclasses.asdict(self.params), "phis": list(self.phis),
                "strides": [list(x) for x in self.strides] if self.strides else None,
                "seed": self.seed, "out_stall": self.out_stall, "max_gap": self.max_gap,
                "tick_div": self.tick_div, "table_bits": self.config.table_bits,
                "codes": list(self.codes) if self.codes else None, "name": self.name}

    @classmethod
    def from_json(cls, d: dict) -> "WalkScenario":
        return cls(GaitParams(**d["params"]), d["phis"],
                   [tuple(x) for x in d["strides"]] if d["strides"] else None,
                   d["seed"], d["out_stall"], d["max_gap"], d["tick_div"],
                   OscConfig(d["table_bits"]),
                   ParamCodes(*d["codes"]) if d["codes"] else None, d["name"])

    def expected(self) -> list[CodeSample]:
        """The bit-true model's samples for this walk, commands given as the bench does."""
        gait = BitTrueGait(self.params, cfg=self.config, codes=self.param_codes())
        gait.set_codes(*self.command_codes(0))
        if not self.phis:
            gait.request_stop()
        out = []
        while True:
            s = gait.tick_codes()
            if s is None:
                return out
            out.append(s)
            if s.boundary and PHASES[s.phase].mode == "gait":
                if s.stride < len(self.phis):
                    gait.set_codes(*self.command_codes(s.stride))
                else:
                    gait.request_stop()


def random_walk(seed: int, *, max_ticks_half: int = 8, cycles: int = 9,
                name: str | None = None) -> WalkScenario:
    """A random valid walk: parameters, strides, and phi over all nine actions.

    The first nine gait cycles take the nine actions in a random order (more cycles repeat
    random actions); ``max_ticks_half`` bounds the phase length to keep simulations short.
    """
    rng = random.Random(seed)
    rate = rng.choice([50.0, 83.3, 100.0, 200.0, 500.0, 1000.0])
    ticks_half = rng.randint(2, max_ticks_half)
    params = GaitParams(
        period=2 * ticks_half / rate, stride=rng.uniform(0.0, 0.12),
        sway_y=rng.uniform(0.0, 0.04), sway_x=rng.uniform(-0.02, 0.02),
        bob_z=rng.uniform(0.0, 0.01), lift_start=rng.uniform(0.0, 0.03),
        lift_gait=rng.uniform(0.0, 0.03), lift_end=rng.uniform(0.0, 0.03),
        height=rng.uniform(0.16, 0.2), tick_rate=rate)
    phis = list(ACTION_PHI)
    rng.shuffle(phis)
    phis = (phis + [rng.choice(ACTION_PHI) for _ in range(cycles)])[:cycles]
    # Signed strides: a balance learner may step backwards (and each stride is latched at
    # a step, so a cycle's two steps may take different ones).
    strides = [(rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.03)) for _ in phis]
    return WalkScenario(params, phis, strides, seed=seed, out_stall=rng.uniform(0.0, 0.6),
                        max_gap=rng.randint(0, 6), name=name or f"random{seed}")


def expected_payload(s: CodeSample) -> dict:
    """A model sample as the nested payload dict of the core's output."""
    c = s.codes
    info = PHASES[s.phase]
    return {
        "waist": {"x": c[Coord.WX], "y": c[Coord.WY], "z": c[Coord.WZ]},
        "left": {"x": c[Coord.LX], "y": c[Coord.LY], "z": c[Coord.LZ], "yaw": c[Coord.LYAW]},
        "right": {"x": c[Coord.RX], "y": c[Coord.RY], "z": c[Coord.RZ],
                  "yaw": c[Coord.RYAW]},
        "phase": s.phase, "mode": MODE_CODES[info.mode], "swing": SWING_CODES[info.swing],
        "stride": s.stride, "boundary": int(s.boundary), "last": int(s.last),
    }


def payload_codes(p: dict) -> tuple[int, ...]:
    """The eleven coordinate codes of a payload dict, in Coord order."""
    w, l, r = p["waist"], p["left"], p["right"]
    return (w["x"], w["y"], w["z"], l["x"], l["y"], l["z"], l["yaw"],
            r["x"], r["y"], r["z"], r["yaw"])


class WalkBench:
    """Simulator-free driver decisions, monitor rules and scoreboard of one walk."""

    def __init__(self, scenario: WalkScenario, expected: list[CodeSample] | None = None):
        self.sc = scenario
        self.codec = payload_codec()
        exp = scenario.expected() if expected is None else expected
        self.expected = [expected_payload(s) for s in exp]
        self.rng = random.Random(scenario.seed)
        self.got: list[dict] = []
        self.errors: list[str] = []
        self.cycles_to_valid: list[int] = []

    def initial(self) -> tuple[tuple[int, int, int], bool]:
        """Commands on the inputs before ``start``, and whether to pulse ``stop`` at once."""
        return self.sc.command_codes(0), not self.sc.phis

    def stall(self) -> int:
        n = 0
        while self.rng.random() < self.sc.out_stall and n < 50:
            n += 1
        return n

    def gap(self) -> int:
        return self.rng.randint(0, self.sc.max_gap)

    def taken(self, payload: dict):
        """Score a taken sample; return ``(commands or None, pulse_stop)`` for the driver."""
        k = len(self.got)
        self.got.append(payload)
        if k >= len(self.expected):
            self.errors.append(f"sample {k}: beyond the {len(self.expected)} expected")
            return None, False
        diff = self.codec.diff(payload, self.expected[k])
        if diff:
            self.errors.append(f"sample {k} (phase {self.expected[k]['phase']}): "
                               + "; ".join(diff[:4]))
        if payload["boundary"] and payload["mode"] == 2:
            stride = payload["stride"]
            if stride < len(self.sc.phis):
                return self.sc.command_codes(stride), False
            return None, True
        return None, False

    def stalled(self, cycle: int, valid: int, payload_bits: int, held_bits: int):
        if not valid:
            self.errors.append(f"sample {len(self.got)}: valid dropped while waiting "
                               f"({cycle} cycles into the stall)")
        elif payload_bits != held_bits:
            self.errors.append(f"sample {len(self.got)}: payload changed while waiting")

    @property
    def done(self) -> bool:
        return bool(self.got) and bool(self.got[-1]["last"])

    def check_complete(self):
        if len(self.got) != len(self.expected) and not self.errors:
            self.errors.append(f"got {len(self.got)} samples, expected {len(self.expected)}")


@dataclass
class WalkResult:
    samples: list[dict]
    errors: list[str]
    cycles_to_valid: list[int] = field(default_factory=list)
    overrun: int = 0
    busy_after: int = 0

    def codes(self) -> np.ndarray:
        return np.array([payload_codes(p) for p in self.samples], dtype=np.int64)


async def _walk_amaranth(ctx, dut, bench: WalkBench, measure: bool, busy_cfg: int | None):
    """One walk: load the parameters, start, then one transaction per tick."""
    sc = bench.sc
    ctx.set(dut.cfg.payload.as_value(), cfg_codec().pack(sc.cfg(), "cfg"))
    ctx.set(dut.cfg.valid, 1)
    await ctx.tick().until(dut.cfg.ready)
    ctx.set(dut.cfg.valid, 0)
    (phi, stride, lift), stop_now = bench.initial()
    ctx.set(dut.phi, phi)
    ctx.set(dut.stride, stride)
    ctx.set(dut.lift, lift)
    ctx.set(dut.start, 1)
    await ctx.tick()
    ctx.set(dut.start, 0)
    if busy_cfg is not None:
        # Offered all walk long, it must not be taken before the walk is over.
        ctx.set(dut.cfg.payload.as_value(), busy_cfg)
        ctx.set(dut.cfg.valid, 1)
    if stop_now:
        ctx.set(dut.stop, 1)
        await ctx.tick()
        ctx.set(dut.stop, 0)
    out_bits = dut.o.payload.as_value()
    while not bench.done and len(bench.got) <= len(bench.expected):
        if sc.tick_div == 0:
            await ctx.tick().repeat(bench.gap() + 1)
            ctx.set(dut.tick, 1)
            await ctx.tick()
            ctx.set(dut.tick, 0)
        if measure:
            n = 0
            while not ctx.get(dut.o.valid):
                await ctx.tick()
                n += 1
            bench.cycles_to_valid.append(n)
        elif not ctx.get(dut.o.valid):
            await ctx.tick().until(dut.o.valid)
        if ctx.get(dut.cfg.ready):
            bench.errors.append(f"sample {len(bench.got)}: cfg.ready high during a walk")
        held = ctx.get(out_bits)
        for c in range(bench.stall()):
            await ctx.tick()
            bench.stalled(c, ctx.get(dut.o.valid), ctx.get(out_bits), held)
        payload = bench.codec.unpack(ctx.get(out_bits))
        ctx.set(dut.o.ready, 1)
        await ctx.tick()
        ctx.set(dut.o.ready, 0)
        cmds, stop = bench.taken(payload)
        if cmds is not None:
            ctx.set(dut.phi, cmds[0])
            ctx.set(dut.stride, cmds[1])
            ctx.set(dut.lift, cmds[2])
        if stop:
            ctx.set(dut.stop, 1)
            await ctx.tick()
            ctx.set(dut.stop, 0)
        if bench.errors:
            break
    await ctx.tick()
    ctx.set(dut.cfg.valid, 0)
    bench.check_complete()
    return WalkResult(bench.got, bench.errors, bench.cycles_to_valid,
                      overrun=ctx.get(dut.overrun), busy_after=ctx.get(dut.busy))


def run_amaranth(scenarios: WalkScenario | Sequence[WalkScenario], *, measure: bool = False,
                 busy_cfg: bool = True, vcd: str | None = None):
    """Run walks back to back on one Amaranth simulation of the core.

    Each walk loads its own parameters while the core is idle (a new gait, no new
    elaboration).  With ``busy_cfg`` a different configuration is offered on ``cfg`` for
    the whole of each walk; the core must leave it alone until the walk is over.
    ``measure`` counts the clock cycles from each tick to ``valid`` (slower: one wake-up a
    cycle while waiting).  Returns one :class:`WalkResult` per scenario (or the single one
    for a single scenario).
    """

    single = isinstance(scenarios, WalkScenario)
    scenarios = [scenarios] if single else list(scenarios)
    configs = {sc.config for sc in scenarios}
    if len(configs) != 1:
        raise ValueError(f"scenarios of one run must share one OscConfig, got {configs}")
    dut = Oscillator(scenarios[0].config)
    benches = [WalkBench(sc) for sc in scenarios]
    results: list[WalkResult] = []

    async def testbench(ctx):
        for bench in benches:
            decoy = None
            if busy_cfg:
                p = bench.sc.params
                other = encode_params(p.replace(height=0.17 if p.height > 0.18 else 0.195))
                decoy = cfg_codec().pack({**bench.sc.cfg(), **other._asdict()}, "cfg")
            results.append(await _walk_amaranth(ctx, dut, bench, measure, decoy))

    simulators.simulate(dut, testbench, vcd=vcd or None)
    return results[0] if single else results


def float_errors(scenario: WalkScenario, codes: np.ndarray) -> tuple[float, float]:
    """Largest distance of the core's samples from the float model: (mm, degrees).

    Positions: the largest coordinate error of any sample; yaw: of either hip.
    """
    ref = trajectory(scenario.params, scenario.phis, scenario.strides)
    want = np.hstack([ref["waist"], ref["left"], ref["right"]])
    if len(want) != len(codes):
        raise AssertionError(f"{len(codes)} samples, the float model has {len(want)}")
    yaw = [Coord.LYAW, Coord.RYAW]
    pos = [c for c in Coord if c not in yaw]
    got = np.empty_like(want)
    got[:, pos] = POS.to_float(codes[:, pos])
    got[:, yaw] = YAW.to_float(codes[:, yaw])
    err = np.abs(got - want)
    return float(err[:, pos].max() * 1e3), float(np.degrees(err[:, yaw].max()))


def phase_runs(samples: list[dict]) -> list[tuple[int, int]]:
    """``(phase, ticks)`` for each run of equal phases in a walk."""
    runs: list[list[int]] = []
    for s in samples:
        if not runs or runs[-1][0] != s["phase"]:
            runs.append([s["phase"], 0])
        runs[-1][1] += 1
    return [tuple(r) for r in runs]


#: The issue's accuracy bounds against the float model.
POS_TOL_MM = 0.05
YAW_TOL_DEG = 0.01


def check_walk(sc: WalkScenario, r: WalkResult) -> tuple[float, float]:
    """Assert everything a finished walk must show; return its float errors (mm, deg).

    Bit-true on every sample (the bench's scoreboard), exactly one ``last`` at the end, the
    core idle again without a lost tick, the phases in order with exactly their ticks, and
    the float model within :data:`POS_TOL_MM` and :data:`YAW_TOL_DEG` on every sample.
    """
    assert not r.errors, r.errors[:3]
    assert r.samples and r.samples[-1]["last"] == 1
    assert sum(s["last"] for s in r.samples) == 1
    assert r.busy_after == 0 and r.overrun == 0
    runs = phase_runs(r.samples)
    assert [ph for ph, _ in runs] == [1, 2] + [3, 4] * len(sc.phis) + [5, 6]
    th = sc.params.ticks_half
    assert [n for _, n in runs] == [th if PHASES[ph].half else 2 * th for ph, _ in runs]
    pos_mm, yaw_deg = float_errors(sc, r.codes())
    assert pos_mm <= POS_TOL_MM and yaw_deg <= YAW_TOL_DEG, (pos_mm, yaw_deg)
    return pos_mm, yaw_deg


def run_cocotb(scenario, simulator: str = "icarus"):
    """Run a :class:`~gaitcore.cosim.verify.oscillator.WalkScenario` on the generated Verilog.

    Returns a :class:`~gaitcore.cosim.verify.oscillator.WalkResult` with the clocks from
    each tick to its sample (``cycles_to_valid``, as :func:`run_amaranth` counts them with
    ``measure``).  Under pytest a missing simulator skips the test.
    """
    simulators.require(simulator)
    folder = simulators.case_dir(f"oscillator_{scenario.name}_tb{scenario.config.table_bits}",
                                 simulator)
    with simulators.folder_lock(folder):
        built = simulators.build(Oscillator(scenario.config), simulator, folder,
                                 what="oscillator: ")
        return _run_built(built, scenario)


def _run_built(built, scenario) -> WalkResult:
    folder = built.folder
    result = folder / "result.json"
    if result.exists():
        result.unlink()
    case = folder / "walk.json"
    case.write_text(json.dumps({"scenario": scenario.to_json(), "result": str(result)}))
    log = simulators.run_test(built, "gaitcore.cosim.verify.oscillator_cocotb",
                              {WALK_ENV: str(case)})
    if not result.exists():
        raise RuntimeError(f"oscillator walk on {built.simulator} left no result; see {log}")
    res = json.loads(result.read_text())
    return WalkResult(res["samples"], res["errors"], res["cycles_to_valid"],
                      overrun=res["overrun"], busy_after=res["busy"])
