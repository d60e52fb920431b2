"""Paper 002's balance learner in the closed loop (cosim/experiments/push_recovery/loop.py):
the per-step stride reaching the oscillator, eq. 5 on every state of a step, no learning
from a dropped fallen step, the push's impulse against independent momentum changes, and
``gaitcore push`` on a tiny run."""

import json

import mujoco
import numpy as np
import pytest

from gaitcore.cli import main
from gaitcore.cosim.experiments.push_recovery import loop as L
from gaitcore.cosim.experiments.push_recovery.sweep import summarise
from gaitcore.golden.balance import BalanceLearner, BalanceParams
from gaitcore.golden.gait import FloatGait
from gaitcore.golden.push_controller import starts_step


@pytest.fixture(scope="module")
def short_run():
    """6 s, one push at 4 s, learning."""
    return L.run_balance(L.LoopConfig(duration=6.0, push_times=(4.0,)), 3)


class Recorder(BalanceLearner):
    """A learner that answers a given activation and remembers what it was taught."""

    def __init__(self, answer):
        super().__init__(L.LoopConfig().lwpr(), BalanceParams())
        self.answer, self.taught, self.calls = answer, [], 0

    def activation(self, x):
        self.step_states.append(tuple(x))
        self.calls += 1
        return self.answer(self.calls)

    def end_step(self, theta_end, step_size, step_cmd, fallen):
        states = list(self.step_states)
        g, targets = super().end_step(theta_end, step_size, step_cmd, fallen)
        self.taught.append((states, targets, fallen))
        return g, targets


def test_each_steps_stride_is_the_activation_at_its_first_tick():
    # A different activation every tick: the stride latched for each step must be the
    # one answered at the step's first tick, and the gait's joints stay continuous.
    answers = {}
    rec = Recorder(lambda n: answers.setdefault(n, 0.01 * ((n * 7) % 5 - 2)))
    run = L.run_balance(L.LoopConfig(duration=3.0, push_times=(2.5,), mass_scale=0.01,
                                     learn=True), 0, learner=rec, keep_maps=False)
    for s in run.steps:
        k = int(round(s.t_start / 0.01))
        assert s.stride == pytest.approx(answers[k + 1])   # calls are 1-based per tick
    assert len(run.steps) >= 5 and len({s.stride for s in run.steps}) >= 3
    # The same strides through the gait alone: continuous at every step boundary.
    gait = FloatGait(L.IN_PLACE_GAIT)
    prev = None
    strides = iter([s.stride for s in run.steps])
    for k in range(len(run.t)):
        if starts_step(gait):
            gait.set_stride(next(strides, 0.0), L.IN_PLACE_GAIT.lift_gait)
        smp = gait.tick()
        cur = np.array(smp.waist + smp.left + smp.right)
        if prev is not None:
            assert np.max(np.abs(cur - prev)) < 0.01      # no jump over one 10 ms tick
        prev = cur


def test_eq5_targets_every_recorded_state_of_the_step(short_run):
    # The map's value at each of a step's states moves towards B_p + eta G: replaying a
    # learnt step on a fresh learner with the same states gives the same targets.
    cfg = short_run.config
    learnt = [s for s in short_run.steps if s.learnt]
    assert learnt and all(s.learnt == len(s.states) for s in learnt)
    fresh = BalanceLearner(cfg.lwpr(), cfg.balance())
    s = learnt[0]
    for x in s.states:
        fresh.activation(x)
    g, targets = fresh.end_step(s.theta_end, s.step_size, 0.0, fallen=False)
    assert g == pytest.approx(s.gradient)
    assert len(targets) == len(s.states)
    np.testing.assert_allclose(targets, cfg.eta * g, atol=1e-12)   # B_p = 0 before it


def test_a_dropped_fallen_step_teaches_nothing():
    rec = Recorder(lambda n: 0.0)
    run = L.run_balance(L.LoopConfig(duration=6.0, push_times=(4.0,), mass_scale=1.0,
                                     learn_falling_step=False), 0, learner=rec,
                        keep_maps=False)
    assert run.falls, "the full push fells the untrained robot"
    fallen = [t for t in rec.taught if t[2]]
    assert fallen and all(t[1] == [] for t in fallen)
    assert all(s.learnt == 0 for s in run.steps if s.fallen)
    # ... and the steps that ended standing were learnt, every state of them.
    assert all(len(t[1]) == len(t[0]) for t in rec.taught if not t[2])


def test_the_impulse_equals_the_spheres_momentum_change():
    # Independent of the contact forces: the sphere's momentum along x just before the
    # hit less just after it (its rod is vertical then, so only the robot pushes it
    # along x); and the robot's centre-of-mass velocity change times its mass (the floor
    # adds friction, so within 30 %).
    cfg = L.LoopConfig(duration=4.6, push_times=(4.0,), learn=False)
    rec = {}

    def on_tick(model, data, t):
        if 3.9 <= t <= 4.3:
            sphere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "push_sphere")
            v = np.zeros(6)
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, sphere, v, 0)
            mujoco.mj_subtreeVel(model, data)
            torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
            rec[round(t, 2)] = (v[3], float(data.subtree_linvel[torso][0]),
                                float(model.body_mass[model.body_rootid == torso].sum()))

    run = L.run_balance(cfg, 0, on_tick=on_tick, keep_maps=False)
    ts = sorted(rec)
    vs = np.array([rec[t][0] for t in ts])
    fast = np.flatnonzero(vs > 0.9 * vs.max())
    before, after = fast[-1], fast[-1] + 8
    mass = L.PAPER_PENDULUM.scaled_to(run.robot_mass).mass * cfg.mass_scale
    dp_sphere = mass * (vs[before] - vs[after])
    imp = run.impulses[0][0]
    assert imp > 0.5
    assert imp == pytest.approx(dp_sphere, rel=0.1)
    dv_robot = rec[ts[after]][1] - rec[ts[before]][1]
    assert imp == pytest.approx(run.robot_mass * dv_robot, rel=0.3)


def test_the_untrained_robot_walks_in_place_unpushed():
    run = L.run_balance(L.LoopConfig(duration=5.0, push_times=(4.9,), mass_scale=0.01,
                                     learn=False), 1, keep_maps=False)
    assert not run.falls
    assert np.all(run.activation == 0.0)
    assert max(abs(s.step_size) for s in run.steps) < 0.03


@pytest.mark.parametrize("kwargs, name", [
    ({"duration": 0.0}, "duration"), ({"push_times": (1.0,)}, "push_times"),
    ({"mass_scale": 0.0}, "mass_scale"), ({"eta": 0.0}, "eta"), ({"init_d": -1.0}, "init_d"),
    ({"lie_s": 20.0}, "lie_s"), ({"max_stride_frac": 1.0}, "max_stride_frac"),
    ({"norm_in": (1.0, 1.0)}, "norm_in")])
def test_bad_settings_are_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        L.LoopConfig(**kwargs)


@pytest.mark.parametrize("argv, name", [(["--seeds", "0"], "--seeds"),
                                        (["--sweep-phases", "1.5"], "--sweep-phases"),
                                        (["--eta", "-1"], "eta"),
                                        (["--push-times", "40"], "push_times"),
                                        (["--lateral-gain", "0.7"], "lateral_gain"),
                                        (["--lateral-gain", "-0.01"], "lateral_gain")])
def test_the_command_names_bad_inputs(tmp_path, capsys, argv, name):
    assert main(["push", "--out", str(tmp_path / "r"), *argv]) == 2
    assert name in capsys.readouterr().err


def test_the_command_writes_its_run_folder(tmp_path):
    out, js = tmp_path / "run", tmp_path / "p.json"
    assert main(["push", "--out", str(out), "--seeds", "1", "--duration", "5",
                 "--push-times", "4", "--no-video", "--quiet", "--json", str(js)]) == 0
    for f in ("runs.json", "runs.csv", "fig7.png", "fig7_ticks.csv", "fig7_steps.csv",
              "fig8.png", "fig8.json", "report.md", "push.json", "settings.json"):
        assert (out / f).exists(), f
    res = json.loads(js.read_text())
    row = res["runs"][0]
    for k in ("first_push_fell", "second_push_fell", "impulse_first_ns",
              "return_to_zero_s"):
        assert k in row
    assert res["summary"]["runs"] == 1
    # A second run into the same folder needs --resume, and resumes with nothing to do.
    assert main(["push", "--out", str(out), "--seeds", "1", "--duration", "5",
                 "--push-times", "4", "--no-video", "--quiet"]) == 2
    assert main(["push", "--out", str(out), "--seeds", "1", "--duration", "5",
                 "--push-times", "4", "--no-video", "--quiet", "--resume"]) == 0


def test_the_substep_hook_leaves_the_walk_bit_identical():
    from gaitcore.sim.humanoid.instances import default_instance
    from gaitcore.sim.humanoid.walker import WALK_GAIT, Walker, robot_alone

    inst = default_instance()
    qs, calls = [], []
    for hook in (None, lambda: calls.append(1)):
        model, data = robot_alone(inst, WALK_GAIT)
        w = Walker(model, data, inst, WALK_GAIT, seed=2)
        for _ in range(30):
            w.step_goals(w.home_goals[w._leg] + 5, on_substep=hook)
        qs.append(data.qpos.copy())
    np.testing.assert_array_equal(qs[0], qs[1])
    assert len(calls) == 30 * w.config.n_substeps


def test_a_push_that_never_arrived_is_not_counted_absorbed():
    from gaitcore.cosim.experiments.push_recovery.protocol import summarise

    base = {"first_push_fell": True, "impulse_first_ns": 1.6, "fall_times_s": [14.3],
            "return_to_zero_s": None}
    rows = [{**base, "second_push_fell": False, "impulse_second_ns": 0.0},
            {**base, "second_push_fell": False, "impulse_second_ns": 1.5},
            {**base, "second_push_fell": True, "impulse_second_ns": 1.5}]
    s = summarise(rows, 14.0)
    assert s["second_absorbed_after_first_fell"] == 1 and s["pushes_missed"] == 1


def test_a_fall_before_the_first_push_touched_is_not_a_felling_push():
    from gaitcore.cosim.experiments.push_recovery.protocol import summarise

    base = {"first_push_fell": True, "impulse_first_ns": 1.6, "fall_times_s": [14.3],
            "return_to_zero_s": None, "second_push_fell": False, "impulse_second_ns": 1.5}
    rows = [base, {**base, "impulse_first_ns": 0.0}]
    s = summarise(rows, 14.0)
    assert s["first_push_fell"] == 1 and s["first_push_window_falls_unpushed"] == 1
    assert s["second_absorbed_after_first_fell"] == 1


def _row(m, phase, u_fell, imp, learn_at, rz=None):
    return {"mass_scale": m, "phase": phase, "untrained_fell": u_fell,
            "untrained_impulse_ns": imp, "trained_fell": [], "trained_impulses_ns": [],
            "pushes_to_learn": learn_at, "return_to_zero_s": rz}


def test_the_sweep_summary_counts_a_size_survived_only_at_nine_phases_in_ten():
    """The issue's figures from synthetic rows: a size counts when no fewer than 90 % of
    its phases stand (untrained) or absorb a push of the five (trained)."""
    rows = []
    for k in range(10):
        rows.append(_row(0.35, k / 10, False, 1.30 + 0.002 * k, 0))
        # 0.5: untrained falls at every phase; trained absorbs at 9 of 10 (the 2nd push).
        rows.append(_row(0.5, k / 10, True, 1.55, None if k == 3 else 1, 1.5 if k else 2.5))
        # 0.65: trained absorbs at 8 of 10, below the bar.
        rows.append(_row(0.65, k / 10, True, 1.80, None if k in (2, 7) else 4))
    rows[0]["return_to_zero_s"] = None
    s = summarise(rows)
    assert s["per_size"]["0.5"]["trained_share"] == 0.9
    assert s["per_size"]["0.65"]["trained_share"] == 0.8
    assert s["max_impulse_untrained_ns"] == pytest.approx(1.309)
    assert s["max_impulse_trained_ns"] == pytest.approx(1.55)
    assert s["impulse_ratio"] == pytest.approx(1.55 / 1.309)
    assert s["pushes_to_learn"] == 4 and s["return_to_zero_s"] == 2.5
    # At a bar of 80 % the larger size counts; nothing survived gives no ratio.
    assert summarise(rows, share=0.8)["max_impulse_trained_ns"] == pytest.approx(1.80)
    none = summarise([_row(0.5, 0.1, True, 1.5, None)])
    assert none["impulse_ratio"] is None and none["pushes_to_learn"] is None
    with pytest.raises(ValueError, match="share must be in"):
        summarise(rows, share=0)
