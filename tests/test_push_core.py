"""The push-recovery controller core (hdl/push/) equals golden/push_controller.py's
BitTruePushController bit for bit: every cmd (goals, pitch, rate, b, stride, started,
closed, walking) and the balance map's size at every cmd, on a synthetic walk with a
short gait (two learnt step ends at least, a fall, ignored ticks, a restart) on the
Amaranth simulator; the deployable core on the words recorded from a closed-loop run (the
real gait, a push, a fall) on Verilator, and the synthetic walk on Icarus and Verilator at
the same clocks (slow).

The core is driven through :class:`Bench` (one tagged input stream: the oscillator's image,
``start`` strobes and ``obs``; the host-held words constant), so the stream harness
(cosim/verify/harness.py) runs it on all three simulators with random stalls."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from amaranth.hdl import Fragment, Module, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.cosim.experiments.push_recovery.loop import (IN_PLACE_GAIT, LoopConfig,
                                                           make_controller, run_balance)
from gaitcore.cosim.verify.harness import StreamCase, run_amaranth, run_backends, run_cocotb
from gaitcore.golden.balance import BalanceParams
from gaitcore.golden.controller import osc_image
from gaitcore.golden.gait_bittrue import POS
from gaitcore.golden.lwpr import LwprConfig
from gaitcore.golden.pitch_bittrue import ACCEL, GYRO
from gaitcore.golden.push_controller import BitTruePushController, PushSettings
from gaitcore.hdl.oscillator import PARAM_LAYOUT
from gaitcore.hdl.push import CMD_LAYOUT, OBS_LAYOUT, PushController, settings_words
from gaitcore.hdl.push.controller import default_core

KIND_OBS, KIND_START, KIND_CFG = range(3)


class Bench(wiring.Component):
    """Test adapter: one tagged stream (an ``osc_cfg`` image, a ``start`` strobe, an
    ``obs``) into the core, ``cmd`` with the balance core's status out.  A ``start`` is
    taken only while the core waits for an obs (between ticks)."""

    def __init__(self, settings: PushSettings, ik_arch="pipelined"):
        self._core = PushController.from_settings(settings, capacity=settings.capacity,
                                                  ik_arch=ik_arch)
        self._words = settings_words(settings)
        c = self._core
        super().__init__({
            "i": In(stream.Signature(data.StructLayout({
                "kind": unsigned(2), "obs": OBS_LAYOUT, "cfg": PARAM_LAYOUT}))),
            "o": Out(stream.Signature(data.StructLayout({
                "cmd": CMD_LAYOUT, "n_fields": c.n_fields.shape(),
                "dropped": c.dropped.shape(), "refused": c.refused.shape()}))),
        })

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = self._core
        for name, v in self._words.items():
            m.d.comb += getattr(core, name).eq(v)
        p = self.i.payload
        m.d.comb += [core.obs.payload.eq(p.obs), core.osc_cfg.payload.eq(p.cfg),
                     self.o.payload.cmd.eq(core.cmd.payload),
                     self.o.payload.n_fields.eq(core.n_fields),
                     self.o.payload.dropped.eq(core.dropped),
                     self.o.payload.refused.eq(core.refused),
                     self.o.valid.eq(core.cmd.valid), core.cmd.ready.eq(self.o.ready)]
        with m.Switch(p.kind):
            with m.Case(KIND_OBS):
                m.d.comb += [core.obs.valid.eq(self.i.valid), self.i.ready.eq(core.obs.ready)]
            with m.Case(KIND_START):
                m.d.comb += [self.i.ready.eq(core.obs.ready),
                             core.start.eq(self.i.valid & core.obs.ready)]
            with m.Case(KIND_CFG):
                m.d.comb += [core.osc_cfg.valid.eq(self.i.valid),
                             self.i.ready.eq(core.osc_cfg.ready)]
        return m


# --- scenarios -----------------------------------------------------------------------------

def expected(settings: PushSettings, ops):
    """Run the model over ``ops`` (``("start",)``, ``("obs", (gyro, ax, az), lead, fell)``);
    the cmd words it gives, and the held words (``walking`` 0) for an obs the core ignores
    (after a fall, before ``start``: the model refuses such a tick)."""
    model = BitTruePushController(settings)
    blank = {"goals": [0] * 12, "pitch": 0, "rate": 0, "b": 0, "stride": 0, "started": 0,
             "closed": 0, "walking": 0}
    last, outs, walking, summary = dict(blank), [], False, {"closed": 0, "learnt": 0,
                                                            "falls": 0, "ignored": 0}
    status = {"n_fields": 0, "dropped": 0, "refused": 0}
    for op in ops:
        if op[0] == "start":
            model.reset()
            walking = True
            continue
        _, imu, lead, fell = op
        if not walking:
            last = dict(last, started=0, closed=0, walking=0)
            summary["ignored"] += 1
        else:
            cmd = model.tick(imu, lead, fell)
            w = cmd.words
            goals = last["goals"] if cmd.goals is None else [int(g) for g in cmd.goals]
            last = {"goals": goals, "pitch": w["pitch"], "rate": w["rate"], "b": w["b"],
                    "stride": w["stride"], "started": int(cmd.started),
                    "closed": int(cmd.closed is not None), "walking": int(cmd.goals is not None)}
            if cmd.closed is not None:
                summary["closed"] += 1
                summary["learnt"] += int(cmd.closed.learnt > 0)
            if fell:
                summary["falls"] += 1
                walking = False
            status = {"n_fields": len(model.balance.map.fields),
                      "dropped": model.balance.dropped, "refused": model.balance.map.refused}
        outs.append({"cmd": dict(last, goals={str(k): g for k, g in enumerate(last["goals"])}),
                     **status})
    return outs, summary, model


def stimulus(settings: PushSettings, ops):
    blank_obs = {"gyro": 0, "ax": 0, "az": 0, "lead": 0, "fell": 0}
    image = osc_image(settings.gait)
    ins = [{"kind": KIND_CFG, "obs": blank_obs, "cfg": image}]
    for op in ops:
        if op[0] == "start":
            ins.append({"kind": KIND_START, "obs": blank_obs, "cfg": image})
        else:
            _, (g, ax, az), lead, fell = op
            ins.append({"kind": KIND_OBS, "cfg": image,
                        "obs": {"gyro": g, "ax": ax, "az": az, "lead": lead,
                                "fell": int(fell)}})
    return ins


def case(name, settings, ops, ik_arch="pipelined"):
    outs, summary, model = expected(settings, ops)
    return StreamCase(name, lambda: Bench(settings, ik_arch), stimulus(settings, ops),
                      outs), summary, model


def short_settings(**kw) -> PushSettings:
    """The loop's controller settings on a 4-tick step (T = 0.04 s), 2 fields, 3 states a
    step (a 4-tick step drops one: the store's capacity is exercised)."""
    lwpr = dataclasses.replace(LoopConfig().lwpr(), max_fields=2)
    gait = IN_PLACE_GAIT.replace(period=0.04)
    return PushSettings(gait, lwpr, BalanceParams(0.1, 30.0, 0.3),
                        0.9 * gait.max_stride, capacity=3, **kw)


def synthetic_ops(n_first=14, n_second=8, fall_at=10, ignored=2, seed=3, t_restart=8):
    """A pushed robot rocking forward and back: pitch theta(t) with its rate on the gyro,
    gravity's direction on the accelerometer (with noise), the feet's lead swinging step
    by step; a fall at ``fall_at``, ``ignored`` obs before the restart, which replays the
    motion from ``t_restart`` (near learnt states: the first query after the restart must
    see the falling step's learning done)."""
    rng = np.random.default_rng(seed)
    ops, t = [("start",)], 0
    for n, fall in ((n_first, fall_at), (n_second, None)):
        if fall is None:
            t = t_restart
        for k in range(n):
            th = 0.08 * np.sin(2 * np.pi * t / 9) + 0.02 * k / n
            dth = 0.08 * 2 * np.pi / 9 / 0.01 * np.cos(2 * np.pi * t / 9)
            g = int(GYRO.to_int(dth + rng.normal(0, 0.02)))
            ax = int(ACCEL.to_int(-np.sin(th) + rng.normal(0, 0.01)))
            az = int(ACCEL.to_int(np.cos(th) + rng.normal(0, 0.01)))
            lead = int(POS.to_int(0.03 * np.sin(np.pi * (t + 1) / 4) + rng.normal(0, 0.002)))
            ops.append(("obs", (g, ax, az), lead, k == fall))
            t += 1
            if k == fall:
                ops += [("obs", (g, ax, az), lead, False)] * ignored
                break
        ops.append(("start",))
    return ops[:-1]


def test_synthetic_walk_with_learning_a_fall_and_a_restart_equals_the_model():
    settings = short_settings()
    c, summary, model = case("push_core_synthetic", settings, synthetic_ops())
    assert summary["learnt"] >= 2 and summary["falls"] == 1 and summary["ignored"] == 2
    assert model.balance.dropped > 0 and model.balance.map.fields
    cmds = [o["cmd"] for o in c.expected]
    fell = next(k for k, o in enumerate(cmds) if o["closed"] and not o["walking"])
    restart = next(k for k in range(fell + 1, len(cmds)) if cmds[k]["walking"])
    # the restart's first query reads the falling step's map: the core must wait for it
    assert cmds[restart]["started"] and cmds[restart]["b"] != 0
    res = run_amaranth(c, seed=1, in_stall=0.2, out_stall=0.3, idle_limit=100_000)
    assert res.stats["out_backpressure"] > 0


def test_the_iterative_ik_one_leg_at_a_time():
    """The deployable core's IK (iterative, one lane: it takes the right leg once the left
    one's result is taken): two learnt step ends."""
    ops = synthetic_ops(n_first=9, n_second=0, fall_at=None, ignored=0)
    c, summary, _ = case("push_core_iterative", short_settings(), ops, ik_arch="iterative")
    assert summary["learnt"] == 2
    run_amaranth(c, seed=6, idle_limit=100_000)


def test_no_learning_keeps_b_zero_and_the_map_empty():
    settings = short_settings(learn=False)
    ops = synthetic_ops(n_first=9, n_second=0, fall_at=6, ignored=1)
    c, summary, model = case("push_core_nolearn", settings, ops)
    assert summary["closed"] >= 2 and not model.balance.map.fields
    assert all(o["cmd"]["b"] == 0 for o in c.expected)
    run_amaranth(c, seed=2, idle_limit=100_000)


def test_a_dropped_falling_step_learns_nothing():
    settings = short_settings(learn_falling_step=False)
    ops = synthetic_ops(n_first=10, n_second=3, fall_at=8, ignored=0, seed=5)
    c, summary, model = case("push_core_dropfall", settings, ops)
    assert summary["falls"] == 1
    run_amaranth(c, seed=3, idle_limit=100_000)


# --- words recorded from the closed loop ---------------------------------------------------

class Recorder(BitTruePushController):
    """The loop's bit-true controller, recording what it is given."""

    def __init__(self, settings):
        self.ops = []
        super().__init__(settings)

    def reset(self):
        if hasattr(self, "ops"):
            self.ops.append(("start",))
        super().reset()

    def tick(self, imu_words, lead, fell):
        self.ops.append(("obs", tuple(int(v) for v in imu_words), int(lead), bool(fell)))
        return super().tick(imu_words, lead, fell)


def recorded_ops(config: LoopConfig, settings: PushSettings, seed=0):
    ctl = Recorder(settings)
    run_balance(config, seed, controller=ctl, keep_maps=False)
    ops = ctl.ops
    while ops and ops[0] == ("start",) and len(ops) > 1 and ops[1] == ("start",):
        ops.pop(0)
    return ops, ctl


@pytest.mark.slow       # a MuJoCo run, a Verilator build and ~200k clocks: ~3 min
def test_the_deployable_core_on_the_words_of_a_closed_loop_run():
    """4 s of the closed loop (the real gait, T = 0.44 s) with a push heavy enough to
    fell the robot: 393 ticks, 9 learnt step ends, the fall, the restart, on the deployable
    core (the loop's settings: 64 states a step, 32 fields; the iterative IK), every cmd
    equal to the model's.  Clocks obs to cmd: a plain tick under 2,000; a step end
    (44 states learnt at up to 15 fields) under the 10 ms tick even at the core's
    39 MHz fmax (docs/performance.md)."""
    config = LoopConfig(duration=4.0, push_times=(2.0,), mass_scale=2.0, backend="fixed",
                        lie_s=0.1)
    settings = make_controller(config).settings
    ops, ctl = recorded_ops(config, settings)
    c, summary, model = case("push_core_loop", settings, ops, ik_arch="iterative")
    assert summary["learnt"] >= 2 and summary["falls"] == 1
    assert ops.count(("start",)) == 2 and len(model.balance.map.fields) > 2
    # the loop's own controller saw the same words and learnt the same map
    assert len(ctl.balance.map.fields) == len(model.balance.map.fields)
    res = run_cocotb(c, "verilator", seed=0, in_stall=0.0, out_stall=0.0,
                     idle_limit=2_000_000)
    kinds = [i["kind"] for i in c.inputs]
    taken = [cyc for cyc, k in zip(res.stats["in_cycles"], kinds) if k == KIND_OBS]
    clocks = np.array(res.stats["out_cycles"]) - np.array(taken)
    cmds = [o["cmd"] for o in c.expected]
    plain = [n for n, o in zip(clocks, cmds) if not (o["started"] or o["closed"])]
    # a walk's first tick: its query may wait for the LWPR core to finish the falling
    # step's last update (it goes on a little after its answer)
    first = [n for n, o in zip(clocks, cmds) if o["started"] and not o["closed"]]
    ends = [n for n, o in zip(clocks, cmds) if o["closed"]]
    assert max(plain) < 2_000 and max(first) < 10_000 and max(ends) < 0.01 * 39e6, (
        max(plain), max(first), max(ends))


@pytest.mark.slow       # Verilator builds the LWPR core: minutes of CPU
def test_verilog_on_icarus_and_verilator_at_the_same_clocks():
    c, summary, _ = case("push_core_backends", short_settings(), synthetic_ops())
    assert summary["learnt"] >= 2
    outs = run_backends(c, ("amaranth", "icarus", "verilator"), seed=5, out_stall=0.5,
                        idle_limit=100_000)
    assert outs["verilator"].stats["out_backpressure"] > 0


def test_bad_settings_are_named_and_the_default_elaborates():
    with pytest.raises(ValueError, match="n_in 3"):
        PushController(LwprConfig(n_in=2, norm_in=(1.0, 1.0)))
    with pytest.raises(ValueError, match="capacity"):
        PushController(LoopConfig().lwpr(), capacity=0)
    Fragment.get(default_core(), None)


def test_a_start_in_the_middle_of_a_step_drops_its_states():
    """A walk restarted without a fall (the field walk's episode ending at the target or in
    danger, the step still open): the model's reset() drops the open step's states, so the
    core's ``start`` must drop them from the balance core's store too; the next step end
    learns only its own states."""
    settings = short_settings()
    ops = synthetic_ops(n_first=13, n_second=14, fall_at=None, ignored=0, seed=7)
    c, summary, model = case("push_core_midstart", settings, ops)
    assert ops.count(("start",)) == 2 and summary["falls"] == 0 and summary["learnt"] >= 3
    run_amaranth(c, seed=4, idle_limit=100_000)
