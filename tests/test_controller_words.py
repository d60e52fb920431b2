"""Every input word of the controller is defined (issue 13, point 5): an out-of-range ``obs``
or configuration write raises a sticky error flag and changes no state, on the bit-true
model, the float model and the core on every backend, and the backends agree bit for bit.

A scenario with bad words interleaved among good ones (:func:`scenario`) runs against the
same scenario without them: every good word's ``cmd`` and the final Q-table must be the
same, and the flags must rise and clear where the scenario says.
"""

import numpy as np
import pytest

from gaitcore.cosim.loop.words import controller_config, words_on
from gaitcore.golden.controller import (LEARNER_REGISTERS, OBS_STATE_BITS, BitTrueController,
                                        ControllerConfig, ControllerError, FloatController,
                                        obs_state_bits, osc_image)
from gaitcore.golden.gait import GaitParams
from gaitcore.golden.learner import PARAM_ONE, Q_FMT, Kind, LearnerConfig
from gaitcore.hdl.controller import ERROR_BITS, OBS_LAYOUT, Controller, obs_layout
from gaitcore.hdl.learner import ERR_ACTION, ERR_CONFIG, ERR_STATE, Reg

SETTINGS = {"alpha": 0.5, "gamma": 0.9, "lam": 0.8, "epsilon": 0.3,
            "algorithm": "SARSA_LAMBDA", "seed": 0x2468_ACE1}
TH = GaitParams().ticks_half
GOOD_IMAGE = osc_image(GaitParams())
BAD_IMAGES = [dict(GOOD_IMAGE, ticks_half=1), dict(GOOD_IMAGE, ticks_half=0),
              dict(GOOD_IMAGE, tick_div=5)]
BAD_LEARNER = [(Reg.ALPHA, PARAM_ONE + 1), (Reg.ALGORITHM, 4), (Reg.TRACE_MODE, 2),
               (Reg.SEED, 0), (Reg.EPSILON, 1 << 31)]
BAD_OBS = [(60, 0), (63, 1), (5, 3), (61, 3), (0, 3), (62, 2)]


def scenario(seed=7):
    """``(ops, bad, flags)``: the operations, which of them are bad words, and the flags
    each one must leave.  Two episodes: the first with two decisions and a target, a few
    ticks after its end, then a short second one; bad words at the first tick of each
    episode, at a decision's tick, after the end, and at random."""
    rng = np.random.default_rng(seed)
    n = 6 * TH + 4
    events = [0] * n
    events[-3] = Kind.TARGET
    good = [["start"]] + [["tick", int(s), int(e)]
                          for s, e in zip(rng.integers(0, 60, n), events)]
    good += [["start"]] + [["tick", int(s), 0] for s in rng.integers(0, 60, 12)]
    # Before: the first tick, the first decision's tick and the one after, the second
    # decision's, the target, the ticks after the end, the second start, its first tick.
    slots = {1, 1 + 2 * TH, 2 + 2 * TH, 1 + 6 * TH, n - 2, n - 1, n, n + 1, n + 2}
    slots |= {int(k) for k in rng.integers(2, len(good), 6)}
    ops, bad, flags, err = [], [], [], 0
    bad_words = ([["tick", s, e] for s, e in BAD_OBS]
                 + [["learner_cfg", a, d] for a, d in BAD_LEARNER]
                 + [["osc_cfg", im] for im in BAD_IMAGES])
    for k, op in enumerate(good):
        if k in slots or k == len(good) // 2:
            word = bad_words[len([b for b in bad if b]) % len(bad_words)]
            ops.append(word)
            bad.append(True)
            err |= {"tick": ControllerError.OBS, "learner_cfg": ControllerError.CONFIG,
                    "osc_cfg": ControllerError.OSC_CONFIG}[word[0]]
            flags.append(int(err))
        if k == len(good) // 2:
            ops.append(["learner_cfg", Reg.ERROR_CLEAR, 0])
            bad.append(False)
            err = 0
            flags.append(0)
        ops.append(op)
        bad.append(False)
        flags.append(int(err))
    return ops, bad, flags


def job(ops, seed=3, n_states=60):
    rng = np.random.default_rng(seed)
    q = Q_FMT.to_int(rng.uniform(-0.5, 0.5, (n_states, 9)))
    return {"settings": dict(SETTINGS, n_states=n_states), "qtable": q.tolist(), "ops": ops,
            "show_progress": False, "max_ticks": len(ops)}


def good_ticks(ops, bad):
    """Indices, among the ticks, of the good ticks."""
    ticks = [b for op, b in zip(ops, bad) if op[0] == "tick"]
    return [k for k, b in enumerate(ticks) if not b]


@pytest.fixture(scope="module")
def case():
    ops, bad, flags = scenario()
    clean = [op for op, b in zip(ops, bad) if not b]
    return ops, bad, flags, words_on("fixed", job(ops)), words_on("fixed", job(clean))


def test_the_maps_agree_with_the_core():
    names = [{"lam": "LAMBDA"}.get(n, n.upper()) for n in LEARNER_REGISTERS]
    assert [getattr(Reg, n) for n in names] == list(range(8))
    assert (ControllerError.STATE, ControllerError.ACTION, ControllerError.CONFIG) == (
        ERR_STATE, ERR_ACTION, ERR_CONFIG)
    assert len(Controller().error) == ERROR_BITS == 5


def test_bad_words_change_nothing_on_the_bit_true_model(case):
    ops, bad, flags, got, clean = case
    keep = good_ticks(ops, bad)
    assert len(keep) == len(clean["goals"]) < len(got["goals"])
    np.testing.assert_array_equal(got["goals"][keep], clean["goals"])
    np.testing.assert_array_equal(got["fields"][keep], clean["fields"])
    np.testing.assert_array_equal(got["q"], clean["q"])
    np.testing.assert_array_equal(got["errors"], flags)
    # The run decides, learns and ends: the comparison has something to see.
    assert clean["fields"][:, 1].sum() >= 2 and (clean["q"] != job([])["qtable"]).any()
    assert not clean["fields"][:, 0].all() and clean["fields"][-1, 0]


def test_a_bad_obs_answers_the_held_goals(case):
    ops, bad, _, got, _ = case
    ticks = [b for op, b in zip(ops, bad) if op[0] == "tick"]
    held = np.zeros(12, dtype=np.int64)
    walking = 1
    for k, b in enumerate(ticks):
        if b:
            np.testing.assert_array_equal(got["goals"][k], held, err_msg=str(k))
            assert list(got["fields"][k]) == [walking, 0, -1, -1, 0, 0], k
        held, walking = got["goals"][k], got["fields"][k][0]
    assert ticks[0]   # the first tick is bad: the goals are 0, as after reset


def test_float_model_ignores_bad_words_too(case):
    ops, bad, flags, _, _ = case
    got = words_on("float", job(ops))
    clean = words_on("float", job([op for op, b in zip(ops, bad) if not b]))
    keep = good_ticks(ops, bad)
    np.testing.assert_array_equal(got["goals"][keep], clean["goals"])
    np.testing.assert_array_equal(got["fields"][keep], clean["fields"])
    np.testing.assert_array_equal(got["q"], clean["q"])
    np.testing.assert_array_equal(got["errors"], flags)


@pytest.mark.parametrize("backend", ["amaranth", "icarus", "verilator"])
def test_core_equals_the_model_on_bad_words(case, backend):
    ops, bad, flags, ref, _ = case
    got = words_on(backend, job(ops))
    for key in ("goals", "fields", "errors", "q"):
        np.testing.assert_array_equal(got[key], ref[key], err_msg=f"{backend} {key}")


def test_the_clear_strobe_clears_every_flag_and_the_table():
    ops = [["start"], ["tick", 60, 0], ["osc_cfg", BAD_IMAGES[0]],
           ["learner_cfg", Reg.GAMMA, 1 << 20], ["clear"], ["tick", 5, 3]]
    want = [0, 8, 24, 28, 0, 8]
    for backend in ("fixed", "amaranth"):
        got = words_on(backend, job(ops))
        assert list(got["errors"]) == want, backend
        assert not got["q"].any(), backend


def edge_ops(n_states: int) -> list:
    """An episode in the table's last state, with the obs state field's edge words between
    its ticks: ``n_states - 1`` (good), ``n_states`` and the field's largest (bad), at the
    first tick and at the decision's."""
    top = (1 << obs_state_bits(LearnerConfig(n_states=n_states))) - 1
    ops = [["start"]]
    for k in range(2 * TH + 3):
        if k in (0, 2 * TH):
            ops += [["tick", n_states, 0], ["tick", top, 0]]
        ops.append(["tick", n_states - 1, 0])
    return ops


@pytest.mark.parametrize("n_states,bits", [(60, 6), (64, 6), (180, 8), (256, 8), (257, 9)])
def test_the_obs_state_field_is_derived_from_the_table(n_states, bits):
    lc = LearnerConfig(n_states=n_states)
    assert obs_state_bits(lc) == bits
    core = Controller(learner_config=lc)
    assert len(core.obs.payload.state) == bits == obs_layout(lc)["state"].shape.width
    assert OBS_LAYOUT == obs_layout(LearnerConfig()) and OBS_STATE_BITS == 6


@pytest.mark.parametrize("n_states", [60, 180, 15])
def test_edge_words_of_the_obs_field_on_the_model(n_states):
    ops = edge_ops(n_states)
    got = words_on("fixed", job(ops, n_states=n_states))
    bad = [op[0] == "tick" and op[1] >= n_states for op in ops]
    clean = words_on("fixed", job([op for op, b in zip(ops, bad) if not b], n_states=n_states))
    keep = good_ticks(ops, bad)
    np.testing.assert_array_equal(got["fields"][keep], clean["fields"])
    np.testing.assert_array_equal(got["q"], clean["q"])
    assert [e & ControllerError.OBS for e in got["errors"][1:3]] == [8, 8]
    decided = got["fields"][got["fields"][:, 1] == 1]
    assert list(decided[:, 2]) == [n_states - 1]     # decided in the table's last state
    top = (1 << obs_state_bits(LearnerConfig(n_states=n_states))) - 1
    model = BitTrueController(controller_config(job([], n_states=n_states)))
    with pytest.raises(ValueError, match=f"state must fit its {top.bit_length()}-bit field"):
        model.tick(top + 1)


@pytest.mark.parametrize("backend,n_states", [("amaranth", 180), ("verilator", 180),
                                              ("amaranth", 15)])
def test_edge_words_of_a_larger_or_smaller_obs_field_core_equals_model(backend, n_states):
    """180 states (the cell and three heading bins) and 15 (``--state row-heading``: the
    row and three bins, the paper's 6-bit word with 15..63 refused)."""
    ops = edge_ops(n_states)
    ref = words_on("fixed", job(ops, n_states=n_states))
    got = words_on(backend, job(ops, n_states=n_states))
    for key in ("goals", "fields", "errors", "q"):
        np.testing.assert_array_equal(got[key], ref[key], err_msg=f"{backend} {key}")


@pytest.mark.parametrize("args, message", [
    ((64, 0), "6-bit field"), ((5, 4), "2-bit field"), ((5, Kind.GIVEN), "GIVEN"),
    ((-1, 0), "6-bit field"), ((2.0, 0), "integer"),
])
def test_words_that_cannot_be_sent_are_host_errors(args, message):
    model = BitTrueController(ControllerConfig())
    with pytest.raises(ValueError, match=message):
        model.tick(*args)
    assert model.error == 0


def test_host_errors_on_configuration_words():
    model = BitTrueController(controller_config({"settings": SETTINGS}))
    for call, message in ((lambda: model.write_learner_cfg(8, 0), "3-bit"),
                          (lambda: model.write_learner_cfg(0, 1 << 32), "32-bit"),
                          (lambda: model.write_osc_cfg({"ticks_half": 5}), "fields"),
                          (lambda: model.write_osc_cfg(dict(GOOD_IMAGE, sway_x=1 << 40)),
                           "sway_x"),
                          (lambda: model.write_osc_cfg(dict(GOOD_IMAGE, inc_half=5)),
                           "ControllerConfig")):
        with pytest.raises(ValueError, match=message):
            call()
    assert model.error == 0
    assert model.write_osc_cfg(GOOD_IMAGE) and model.error == 0
    float_model = FloatController(ControllerConfig())
    assert not float_model.write_learner_cfg(Reg.ALGORITHM, 7)
    assert float_model.error == ControllerError.CONFIG


def random_words(n: int, seed: int) -> list:
    """``n`` operations of random bits over whole fields: ``obs`` words (state 0..63, event
    0..3), now and then a learner register write (any address, any 32-bit value) or a new
    episode.  Oscillator images stay the scenario's (a valid image other than the
    configured gait is outside what the models run)."""
    rng = np.random.default_rng(seed)
    ops = [["start"]]
    for _ in range(n):
        u = rng.random()
        if u < 0.04:
            ops.append(["learner_cfg", int(rng.integers(0, 8)), int(rng.integers(0, 1 << 32))])
        elif u < 0.06:
            ops.append(["start"])
        elif u < 0.08:
            ops.append(["osc_cfg", BAD_IMAGES[int(rng.integers(0, len(BAD_IMAGES)))]])
        else:
            # Mostly in-range states and normal events, so that episodes go on and decide.
            state = int(rng.integers(0, 64)) if rng.random() < 0.3 else int(rng.integers(0, 60))
            event = int(rng.integers(0, 4)) if rng.random() < 0.05 else 0
            ops.append(["tick", state, event])
    return ops


@pytest.mark.parametrize("backend", ["icarus", "verilator"])
def test_random_raw_words_core_equals_model(backend):
    """Random raw words on the Verilog: every cmd, the flags after every word and the final
    table equal the bit-true model's (on Icarus, four-state, an X would differ)."""
    ops = random_words(400, seed=11)
    ref = words_on("fixed", job(ops))
    assert (ref["errors"] != 0).any() and (ref["fields"][:, 1] == 1).any()   # flags, decisions
    got = words_on(backend, job(ops))
    for key in ("goals", "fields", "errors", "q"):
        np.testing.assert_array_equal(got[key], ref[key], err_msg=f"{backend}: {key}")
