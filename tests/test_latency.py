"""Every core's timing, transaction by transaction, on the Amaranth simulator, Icarus and
Verilator: the same clock for every input taken and every output produced on all three, and
the latency and interval the port map documents (a formula evaluated per transaction where
it depends on the data).  The stream cores run on random raw input words (every field's
full bit range, out-of-range codes included) against their bit-true models, with Icarus
checking that no output bit is X or Z after reset."""

import random

import numpy as np
import pytest

from gaitcore.cosim.bench.ik import stream_case as ik_case
from gaitcore.cosim.verify import learner as learner_bench
from gaitcore.cosim.verify.harness import StreamCase, run_backends
from gaitcore.cosim.verify.oscillator import WalkScenario, check_walk, random_walk
from gaitcore.cosim.verify.oscillator import run_amaranth as walk_amaranth
from gaitcore.cosim.verify.oscillator import run_cocotb as walk_cocotb
from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.golden.cordic import DEFAULT_CONFIG, Mode, cordic_bittrue
from gaitcore.golden.gait import GaitParams
from gaitcore.golden.ik_bittrue import DEFAULT_IK
from gaitcore.golden.isqrt import IsqrtConfig, isqrt_bittrue
from gaitcore.golden.learner import Algorithm, Experience, Kind, LearnerConfig, LearnerParams
from gaitcore.golden.learner_bittrue import LearnerBitTrue
from gaitcore.hdl.cordic import Cordic
from gaitcore.hdl.ik import LegIK
from gaitcore.hdl.isqrt import Isqrt
from gaitcore.hdl.learner import Learner
from gaitcore.hdl.oscillator import Oscillator

BACKENDS = ("amaranth", "icarus", "verilator")
#: The learner configuration of tests/test_learner_cocotb.py: its builds are shared.
LEARNER = LearnerConfig(tick_hz=2)


def raw_words(core, n: int, seed: int) -> list[dict]:
    """``n`` input payloads of uniformly random bits over the whole input word."""
    codec = PayloadCodec.from_layout(core.i.payload.shape())
    rng = random.Random(seed)
    return [codec.unpack(rng.getrandbits(codec.width)) for _ in range(n)]


def check_fixed_timing(stats: dict, latency: int, interval: int):
    """With the output always ready: every result exactly ``latency`` clocks after its input,
    and inputs never closer than ``interval`` (reached while the driver waits)."""
    ins, outs = stats["in_cycles"], stats["out_cycles"]
    assert len(ins) == len(outs) > 2
    assert [o - i for i, o in zip(ins, outs)] == [latency] * len(ins)
    assert min(np.diff(ins)) == interval


# --- stream cores ------------------------------------------------------------------------

def cordic_case(arch: str, n: int, seed: int) -> StreamCase:
    ins = raw_words(Cordic(DEFAULT_CONFIG, arch), n, seed)
    # Mode code 3 names no mode: the engine computes it as its first mode (docs/cordic.md).
    mode = [m if m in tuple(Mode) else Mode.ROTATE for m in (d["mode"] for d in ins)]
    xo, yo, zo = cordic_bittrue(DEFAULT_CONFIG, mode, [d["x"] for d in ins],
                                [d["y"] for d in ins], [d["z"] for d in ins])
    exp = [{"x": int(a), "y": int(b), "z": int(c)} for a, b, c in zip(xo, yo, zo)]
    assert any(d["mode"] == 3 for d in ins)
    return StreamCase(f"latency_cordic_{arch}", lambda: Cordic(DEFAULT_CONFIG, arch), ins, exp)


@pytest.mark.parametrize("arch, n", [("pipelined", 200), ("iterative", 30)])
def test_cordic_timing_and_raw_words(arch, n):
    outs = run_backends(cordic_case(arch, n, seed=1), BACKENDS, seed=2, out_stall=0.0)
    it, gains = DEFAULT_CONFIG.iterations, len(DEFAULT_CONFIG.gain_terms)
    # docs/cordic.md: pipelined iterations + 4, one result per clock; iterative two clocks
    # per iteration and gain term plus the input and output registers.
    latency = it + 4 if arch == "pipelined" else 2 * (it + gains + 1)
    interval = 1 if arch == "pipelined" else latency
    assert Cordic(DEFAULT_CONFIG, arch).latency == latency
    check_fixed_timing(outs["verilator"].stats, latency, interval)


ISQRT = IsqrtConfig(32)


@pytest.mark.parametrize("arch, n", [("pipelined", 200), ("iterative", 40)])
def test_isqrt_timing_and_raw_words(arch, n):
    ins = raw_words(Isqrt(ISQRT, arch), n, seed=3)
    exp = [{"r": int(r)} for r in isqrt_bittrue(ISQRT, [d["x"] for d in ins])]
    case = StreamCase(f"latency_isqrt_{arch}", lambda: Isqrt(ISQRT, arch), ins, exp)
    outs = run_backends(case, BACKENDS, seed=4, out_stall=0.0)
    # docs/verification.md: a register per root digit; iterative: load, digits, rounding.
    digits = ISQRT.digits
    latency = digits if arch == "pipelined" else digits + 3
    check_fixed_timing(outs["verilator"].stats, latency, 1 if arch == "pipelined" else latency)


def ik_raw_case(arch: str, n: int, seed: int) -> StreamCase:
    """Every field random over its whole word: coordinates beyond the input format and
    below the hip included (the IK saturates them radially, docs/ik.md)."""
    words = raw_words(LegIK(DEFAULT_IK, arch), n, seed)
    lx, ly, lz, yaw, side = (np.array([d[k] for d in words])
                             for k in ("lx", "ly", "lz", "yaw", "side"))
    return ik_case(DEFAULT_IK, arch, (lx, ly, lz, yaw), side, f"latency_ik_{arch}")


def ik_alone(arch: str) -> int:
    """The documented latency of a leg alone in the core (LegIK.latency's formula)."""
    lc, lq = DEFAULT_IK.cordic.latency(arch), DEFAULT_IK.isqrt.latency(arch)
    if arch == "iterative":
        return 5 * lc + 7
    return max(3 * (lc + 2) + 3, LegIK(DEFAULT_IK, arch).setup_cycles + lq + lc + 7)


def test_ik_iterative_timing():
    outs = run_backends(ik_raw_case("iterative", 6, seed=5), BACKENDS, seed=6, out_stall=0.0)
    core = LegIK(DEFAULT_IK, "iterative")
    assert core.latency == ik_alone("iterative") == 317
    assert core.interval == 318
    check_fixed_timing(outs["verilator"].stats, 317, 318)


def test_ik_pipelined_timing():
    """Two lanes: a leg alone in the core takes the documented figure exactly; one that
    overlaps the other lane's may lose clocks to the CORDIC arbiter, never gain any."""
    # Sparse inputs (a leg every 100 clocks on average): some legs alone, some overlapping.
    outs = run_backends(ik_raw_case("pipelined", 40, seed=7), BACKENDS, seed=8,
                        in_stall=0.99, out_stall=0.0)
    alone = ik_alone("pipelined")
    core = LegIK(DEFAULT_IK, "pipelined")
    assert alone == 81 and core.latency.startswith(f"{alone} clocks for a leg alone")
    ins, out = (outs["verilator"].stats[k] for k in ("in_cycles", "out_cycles"))
    solo = shared = 0
    for k, (i, o) in enumerate(zip(ins, out)):
        by_itself = (k == 0 or out[k - 1] < i) and (k + 1 == len(ins) or ins[k + 1] > o)
        if by_itself:
            assert o - i == alone, k
            solo += 1
        else:
            assert alone <= o - i <= alone + 2, k
            shared += 1
    assert solo >= 3 and shared >= 10
    # Two lanes: two legs per alone + 1 clocks at most.
    assert core.interval == f"2 legs per {alone + 1} clocks (one leg per lane)"
    assert min(b - a for a, b in zip(ins, ins[2:])) >= alone + 1


# --- the oscillator ----------------------------------------------------------------------

def test_oscillator_cycles_per_sample_on_every_backend(waves_off):
    sc = WalkScenario(GaitParams(period=0.08), [4.0], out_stall=0.3, max_gap=2,
                      name="latency")
    runs = {"amaranth": walk_amaranth(sc, measure=True, busy_cfg=False)}
    runs.update({sim: walk_cocotb(sc, sim) for sim in BACKENDS[1:]})
    n = Oscillator().max_cycles_per_sample
    # docs/gait.md: the tick's clock, the sequencer, ten rounds, the last coordinate's steps.
    assert n == 2 + 6 * 10 + 21
    for sim, r in runs.items():
        check_walk(sc, r)
        assert len(r.cycles_to_valid) == len(r.samples) > 10, sim
        assert set(r.cycles_to_valid) == {n}, sim
    assert Oscillator().latency.startswith(f"{n} clocks from the clock a tick is taken")


def test_oscillator_divider_cycles_agree(waves_off):
    """With the internal divider the bench counts from each transfer to the next sample:
    the same clocks on every backend."""
    sc = random_walk(31, max_ticks_half=3, cycles=2, name="latency_div")
    sc = WalkScenario(sc.params, sc.phis, out_stall=0.3, tick_div=120, seed=3,
                      name="latency_div")
    runs = {"amaranth": walk_amaranth(sc, measure=True, busy_cfg=False)}
    runs.update({sim: walk_cocotb(sc, sim) for sim in BACKENDS[1:]})
    for r in runs.values():
        check_walk(sc, r)
    assert runs["amaranth"].cycles_to_valid == runs["icarus"].cycles_to_valid \
        == runs["verilator"].cycles_to_valid


# --- the learner -------------------------------------------------------------------------

def learner_scenario(alg: Algorithm, n: int, seed: int):
    """Experiences back to back (no ticks between them), a few states so the trace list
    fills and empties; returns the operations and the trace-list length after each visit,
    from the bit-true model."""
    rng = np.random.default_rng(seed)
    p = LearnerParams(alpha=0.3, gamma=0.9, lam=0.8, epsilon=0.2, algorithm=alg)
    model = LearnerBitTrue(LEARNER, p)
    ops = learner_bench.param_ops(p, seed=99)
    lengths = []
    for _ in range(n):
        x = Experience(int(rng.integers(6)), int(rng.integers(9)),
                       Kind.DANGER if rng.random() < 0.05 else Kind.NORMAL,
                       int(rng.integers(6)), int(rng.integers(9)))
        # The list after the visit: the pair moved to the front, or added (the oldest
        # entry evicted from a full list); the update's trimming comes after.
        listed = [(s, a) for s, a, _ in model.trace_list]
        lengths.append(len(listed) if (x.s, x.a) in listed
                       else min(len(listed) + 1, LEARNER.max_traces))
        model.update(x)
        ops.append(("exp", x))
    return ops, lengths


@pytest.mark.parametrize("arch, alg", [("pipelined", Algorithm.SARSA_LAMBDA),
                                       ("sequential", Algorithm.WATKINS),
                                       ("sequential", Algorithm.Q)])
def test_learner_cycles_per_experience(arch, alg):
    ops, lengths = learner_scenario(alg, 40, seed=int(alg))
    answers, _, _ = learner_bench.expected(LEARNER, ops)
    runs = {"amaranth": learner_bench.run_amaranth(LEARNER, ops, arch=arch)}
    runs.update({sim: learner_bench.run_cocotb(LEARNER, ops, f"latency_{alg.name}", sim,
                                               expected_answers=answers, arch=arch)
                 for sim in BACKENDS[1:]})
    gaps = {sim: np.diff(r.exp_cycles).tolist() for sim, r in runs.items()}
    assert gaps["amaranth"] == gaps["icarus"] == gaps["verilator"]
    core = Learner(LEARNER, arch)
    # Experience k + 1 is taken exactly the documented clocks after experience k.
    want = [core.cycles_per_update(alg, n) for n in lengths[:-1]]
    assert gaps["verilator"] == want
    if alg.uses_traces:
        assert len(set(lengths)) > 3
    if arch == "pipelined":
        assert core.latency.startswith("exp: 4 clocks per Q-learning or SARSA experience, "
                                       "9 + 5 n clocks with traces")
