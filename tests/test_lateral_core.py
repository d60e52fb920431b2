"""The lateral reflex's core (hdl/lateral.py) equals golden/lateral_bittrue.py's
LateralBitTrue bit for bit, on the Amaranth simulator: a walk's phase sequence on a
rocking torso's words, and edge cases (saturating roll words, the limit hit, the gain 0,
ankle codes at the format's rails, phases longer than the blend ROM, idle samples).  The
push controller's core with the reflex (hdl/push/, ``lateral=``) in the closed loop on the
knee-error robot, on Verilator and Icarus: every tick's cmd equals BitTruePushController's
with the reflex, and the run the fixed backend's; the port sends the roll words and
catches a core that ignores them."""

from __future__ import annotations

import math

import numpy as np
from amaranth.hdl import Module, Mux, Signal, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from test_push_hil import FakeBus, same_run

from gaitcore.cosim.experiments.push_recovery import loop as L
from gaitcore.cosim.experiments.push_recovery.jobs import PushPort
from gaitcore.cosim.experiments.push_recovery.runner import run_config
from gaitcore.cosim.verify.harness import StreamCase, run_amaranth
from gaitcore.golden.gait import Coord
from gaitcore.golden.gait_bittrue import POS, STRIDE_BITS, YAW, BitTrueGait, CodeSample
from gaitcore.golden.lateral import LateralConfig
from gaitcore.golden.lateral_bittrue import LateralBitTrue, LateralCodes
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO
from gaitcore.golden.push_controller import BitTruePushController
from gaitcore.hdl.lateral import IMU_LAYOUT, ROLL_LAYOUT, SAMPLE_CLOCKS, Lateral
from gaitcore.hdl.oscillator import SAMPLE_LAYOUT
from gaitcore.sim.humanoid.instances import load_instance
from gaitcore.sim.humanoid.walker import WALK_GAIT

KIND_IMU, KIND_SAMPLE = range(2)
N_CYCLE = 2 * WALK_GAIT.ticks_gait
_FIELDS = [("waist", "x"), ("waist", "y"), ("waist", "z"), ("left", "x"), ("left", "y"),
           ("left", "z"), ("left", "yaw"), ("right", "x"), ("right", "y"), ("right", "z"),
           ("right", "yaw")]


class Bench(wiring.Component):
    """Test adapter: one tagged stream (the roll axis's words, or a sample) into the core,
    one answer out per input (the roll, or the sample and the offset); the next input is
    taken only once the answer is."""

    def __init__(self, codes: LateralCodes):
        self._core = Lateral(codes)
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({
                "kind": unsigned(1), "imu": IMU_LAYOUT, "sample": SAMPLE_LAYOUT}))),
            "o": Out(stream.Signature(data.StructLayout({
                "roll": ROLL_LAYOUT, "sample": SAMPLE_LAYOUT,
                "offset": self._core.offset.shape()}))),
        })

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = self._core
        busy, kind = Signal(), Signal()
        p = self.i.payload
        m.d.comb += [core.imu.payload.eq(p.imu), core.i.payload.eq(p.sample),
                     core.imu.valid.eq(self.i.valid & ~busy & (p.kind == KIND_IMU)),
                     core.i.valid.eq(self.i.valid & ~busy & (p.kind == KIND_SAMPLE)),
                     self.i.ready.eq(~busy & Mux(p.kind == KIND_IMU, core.imu.ready,
                                                 core.i.ready))]
        with m.If(self.i.valid & self.i.ready):
            m.d.sync += [busy.eq(1), kind.eq(p.kind)]
        with m.If(kind == KIND_IMU):
            m.d.comb += [self.o.valid.eq(busy & core.roll.valid),
                         core.roll.ready.eq(busy & self.o.ready),
                         self.o.payload.roll.eq(core.roll.payload)]
        with m.Else():
            m.d.comb += [self.o.valid.eq(busy & core.o.valid),
                         core.o.ready.eq(busy & self.o.ready),
                         self.o.payload.sample.eq(core.o.payload),
                         self.o.payload.offset.eq(core.offset)]
        with m.If(self.o.valid & self.o.ready):
            m.d.sync += busy.eq(0)
        return m


def sample_dict(s: CodeSample, extra) -> dict:
    d = {"waist": {}, "left": {}, "right": {}}
    for (part, axis), code in zip(_FIELDS, s.codes):
        d[part][axis] = int(code)
    mode, swing = extra
    return {**d, "phase": s.phase, "mode": mode, "swing": swing, "stride": s.stride,
            "boundary": int(s.boundary), "last": int(s.last)}


def blank_sample() -> dict:
    return sample_dict(CodeSample(0, 0, False, False, (0,) * 11), (0, 0))


def case(name, config, ticks, seed=0):
    """``ticks``: (roll words, CodeSample) per tick; the model's answers."""
    codes = LateralCodes(config, WALK_GAIT)
    model = LateralBitTrue(config, WALK_GAIT)
    rng = np.random.default_rng(seed)
    blank_imu = {"gyro_x": 0, "ay": 0, "az": 0}
    zero_roll = {"roll": 0, "rate": 0}
    ins, outs = [], []
    for words, s in ticks:
        gx, ay, az = (int(v) for v in words)
        ins.append({"kind": KIND_IMU, "imu": {"gyro_x": gx, "ay": ay, "az": az},
                    "sample": blank_sample()})
        model.sense(gx, ay, az)
        outs.append({"roll": {"roll": model.roll_code, "rate": model.rate_code},
                     "sample": blank_sample(), "offset": 0})
        extra = (int(rng.integers(4)), int(rng.integers(4)))
        ins.append({"kind": KIND_SAMPLE, "imu": blank_imu, "sample": sample_dict(s, extra)})
        out = model.apply(s)
        outs.append({"roll": zero_roll, "sample": sample_dict(out, extra),
                     "offset": model.offset})
    return StreamCase(name, lambda: Bench(codes), ins, outs), model


def walk_samples(cycles: int) -> list[CodeSample]:
    """A walk of the oscillator's bit-true model: start, ``cycles`` gait cycles, end."""
    g, out = BitTrueGait(WALK_GAIT), []
    n_walk = WALK_GAIT.ticks_gait + cycles * N_CYCLE
    while (s := g.tick_codes()) is not None:
        out.append(s)
        if len(out) == n_walk:
            g.request_stop()
    return out


def rocking_words(n: int, amp: float, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    for t in range(n):
        roll = amp * math.sin(2 * math.pi * t / N_CYCLE) + 0.02 * rng.normal()
        rate = amp * 2 * math.pi / (N_CYCLE / WALK_GAIT.tick_rate) * math.cos(
            2 * math.pi * t / N_CYCLE)
        out.append((int(GYRO.to_int(-rate)), int(ACCEL.to_int(-math.sin(roll))),
                    int(ACCEL.to_int(math.cos(roll)))))
    return out


def nominal(amp: float) -> tuple[float, ...]:
    return tuple(amp * math.sin(2 * math.pi * (k + 10) / N_CYCLE) for k in range(N_CYCLE))


def test_the_core_runs_a_walk_as_the_model():
    samples = walk_samples(2)
    phases = [s.phase for s in samples]
    assert phases[0] == 1 and phases[-1] == 6 and {3, 4} <= set(phases)
    cfg = LateralConfig(0.05, nominal(0.12))
    c, model = case("lateral_walk", cfg, list(zip(rocking_words(len(samples), 0.15, 1),
                                                   samples)))
    outs = run_amaranth(c, seed=1)
    # The reflex acts: five gait steps latched a target, most of them not 0.
    targets = [t for _, _, t in model.latches if t]
    assert len(outs) == 2 * len(samples) and len(targets) >= 4
    assert max(abs(o["offset"]) for o in outs) > 1000


def _edge_samples(rng, n: int) -> list[CodeSample]:
    """Runs of one phase (0 idle, 1-6, the gait steps 3 and 4 more often) of 1 to 11 ticks,
    a fifth of them 45 to 60 (past the 44-word ROM), each
    sample's codes random, a quarter of them at POS's rails."""
    out = []
    while len(out) < n:
        phase = int(rng.choice([0, 1, 2, 3, 3, 4, 4, 5, 6]))
        length = int(rng.integers(45, 61) if rng.random() < 0.2 else rng.integers(1, 12))
        for _ in range(length):
            codes = [int(rng.integers(POS.min_int, POS.max_int + 1)) for _ in range(11)]
            for k in (Coord.LYAW, Coord.RYAW):
                codes[k] = int(rng.integers(YAW.min_int, YAW.max_int + 1))
            for k in (Coord.LY, Coord.RY):
                if rng.random() < 0.25:
                    codes[k] = POS.min_int if rng.random() < 0.5 else POS.max_int
            out.append(CodeSample(phase, int(rng.integers(1 << STRIDE_BITS)),
                                  bool(rng.integers(2)), bool(rng.integers(2)), tuple(codes)))
    return out[:n]


def _edge_words(rng, n: int):
    """Raw words over each field's full range, a third of them at the rails (the most
    negative gyro word, whose negation saturates, among them)."""
    out = []
    for _ in range(n):
        if rng.random() < 1 / 3:
            out.append((GYRO.min_int if rng.random() < 0.7 else GYRO.max_int,
                        ACCEL.max_int if rng.random() < 0.5 else ACCEL.min_int,
                        ACCEL.min_int if rng.random() < 0.5 else ACCEL.max_int))
        else:
            out.append((int(rng.integers(GYRO.min_int, GYRO.max_int + 1)),
                        int(rng.integers(ACCEL.min_int, ACCEL.max_int + 1)),
                        int(rng.integers(ACCEL.min_int, ACCEL.max_int + 1))))
    return out


def test_the_core_saturates_and_clips_as_the_model():
    rng = np.random.default_rng(7)
    n = 360
    # The largest gain, a small limit and a nominal profile at its rails: the product and
    # the clip at both ends, the deviation's saturation.
    cfg = LateralConfig(0.5, tuple(0.5 if k % 2 else -0.5 for k in range(N_CYCLE)), 0.004)
    c, model = case("lateral_edges", cfg, list(zip(_edge_words(rng, n),
                                                   _edge_samples(rng, n))), seed=2)
    outs = run_amaranth(c, seed=2)
    limit = LateralCodes(cfg, WALK_GAIT).limit
    targets = {t for _, _, t in model.latches}
    assert {limit, -limit} <= targets
    offsets = [o["offset"] for o in outs[1::2]]
    assert max(abs(o) for o in offsets) <= limit and len(set(offsets)) > 50
    # ankle codes at the rails saturated after the offset
    assert any(o["sample"]["left"]["y"] in (POS.min_int, POS.max_int) and o["offset"]
               for o in outs[1::2])


def test_gain_zero_leaves_every_sample_alone():
    rng = np.random.default_rng(11)
    n = 150
    cfg = LateralConfig(0.0, nominal(0.3))
    samples = _edge_samples(rng, n)
    c, model = case("lateral_gain0", cfg, list(zip(_edge_words(rng, n), samples)), seed=3)
    outs = run_amaranth(c, seed=3, in_stall=0.0, out_stall=0.0)
    assert all(o["offset"] == 0 for o in outs[1::2]) and model.latches
    assert [o["sample"] for o in outs[1::2]] == [sample_dict(s, (0, 0)) | {
        "mode": o["sample"]["mode"], "swing": o["sample"]["swing"]}
        for s, o in zip(samples, outs[1::2])]
    # without stalls a sample's answer is SAMPLE_CLOCKS after it is taken
    ins_at, outs_at = outs.stats["in_cycles"][1::2], outs.stats["out_cycles"][1::2]
    assert {o - i for i, o in zip(ins_at, outs_at)} == {SAMPLE_CLOCKS}


# --- the push controller's core with the reflex, in the closed loop ---------------------------

KNEE_ROBOT = "knee_error/right_knee_0045"


def _knee_runs(backend: str, **cfg):
    inst = load_instance(KNEE_ROBOT)
    hw = run_config(L.LoopConfig(**cfg, lateral_gain=0.05, backend=backend), 0,
                    instance=inst)
    assert hw.equal_bittrue, (hw.first_mismatch, hw.map_mismatch)
    fixed = L.run_balance(L.LoopConfig(**cfg, lateral_gain=0.05, backend="fixed"), 0,
                          instance=inst, keep_maps=False)
    same_run(hw, fixed)
    # the reflex acts: without it the same walk is another one
    off = L.run_balance(L.LoopConfig(**cfg, backend="fixed"), 0, instance=inst,
                        keep_maps=False)
    assert not np.array_equal(hw.theta, off.theta, equal_nan=True)
    return hw


def test_verilator_runs_the_knee_robot_with_the_reflex_as_the_bit_true_controller():
    # 3 s walking in place, learner on: steps learnt, a fall and the restart (the reflex
    # reset with the walk)
    hw = _knee_runs("verilator", duration=3.0, push_times=())
    assert sum(1 for s in hw.steps if s.learnt) >= 4 and hw.falls


def test_icarus_runs_the_knee_robot_with_the_reflex_as_the_bit_true_controller():
    hw = _knee_runs("icarus", duration=2.0, push_times=(), capacity=4)
    assert sum(1 for s in hw.steps if s.learnt) >= 2


def test_the_port_sends_the_roll_words_and_catches_a_core_that_ignores_them():
    settings = L.push_settings(L.LoopConfig(lateral_gain=0.05, backend="fixed"))
    # the torso rolled 0.1 rad to the left, still: its deviation moves the ankles from the
    # first gait step on (tick 2 ticks_half)
    words = (12, -40, 8150, 0, int(ACCEL.to_int(-math.sin(0.1))),
             int(ACCEL.to_int(math.cos(0.1))))

    def core(roll_of):
        ref = BitTruePushController(settings)

        def answer(obs):
            c = ref.tick((obs["gyro"], obs["ax"], obs["az"], *roll_of(obs)), obs["lead"],
                         bool(obs["fell"]))
            return {"goals": list(map(int, c.goals)), "started": int(c.started),
                    "closed": int(c.closed is not None), "walking": 1,
                    **{k: c.words[k] for k in ("pitch", "rate", "b", "stride")}}
        return answer

    ticks = 2 * settings.gait.ticks_half + 10
    honest = PushPort(FakeBus(core(lambda o: (o["gyro_x"], o["ay"], o["az_roll"]))),
                      BitTruePushController(settings))
    for _ in range(ticks):
        L.run_sync(honest.tick(words, 0, False))
    assert honest.mismatches == 0
    assert set(honest.bus.sent[0][1]) == {"gyro", "ax", "az", "gyro_x", "ay", "az_roll",
                                          "lead", "fell"}
    deaf = PushPort(FakeBus(core(lambda o: (0, 0, int(ACCEL.to_int(1.0))))),
                    BitTruePushController(settings))
    for _ in range(ticks):
        L.run_sync(deaf.tick(words, 0, False))
    assert deaf.mismatches > 0 and set(deaf.first_mismatch) == {"tick", "goals"}
    assert deaf.first_mismatch["tick"] >= 2 * settings.gait.ticks_half
