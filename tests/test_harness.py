"""The harness itself: it fails when it should (naming the transaction and the VCD), it
really stalls both sides, it catches protocol violations, and its payload packing agrees
with Amaranth's own layouts."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from amaranth.hdl import Module, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitcore.cosim.verify import simulators
from gaitcore.cosim.verify.harness import HarnessError, StreamCase, run_amaranth, run_cocotb
from gaitcore.cosim.verify.payload import PayloadCodec
from gaitcore.golden.isqrt import IsqrtConfig, isqrt_bittrue
from gaitcore.hdl.isqrt import Isqrt

CFG = IsqrtConfig(8)
XS = list(range(0, 256, 3))


def good_expected():
    return [{"r": int(r)} for r in isqrt_bittrue(CFG, XS)]


def isqrt_case(name, expected, arch="pipelined", check_float=None):
    return StreamCase(name, lambda: Isqrt(CFG, arch), [{"x": x} for x in XS], expected,
                      check_float=check_float)


def assert_vcd(path):
    path = Path(path)
    assert path.is_file(), path
    text = path.read_text(errors="replace")
    assert "$enddefinitions" in text and "$var" in text


# --- failing on purpose ----------------------------------------------------------------

def wrong_at(k):
    exp = good_expected()
    exp[k] = {"r": exp[k]["r"] + 1}
    return exp


def test_amaranth_wrong_expected_names_transaction_and_vcd(waves_off):
    case = isqrt_case("harness_wrong_amaranth", wrong_at(7))
    with pytest.raises(HarnessError) as info:
        run_amaranth(case, seed=3)
    msg = str(info.value)
    assert "transaction 7 " in msg and f"input {{'x': {XS[7]}}}" in msg
    assert f"expected {good_expected()[7]['r'] + 1}" in msg
    assert str(info.value.vcd) in msg
    assert info.value.vcd.parent == simulators.case_dir(case.name, "amaranth")
    assert_vcd(info.value.vcd)
    assert len(info.value.errors) == 1


def test_amaranth_passing_case_leaves_no_vcd(waves_off):
    case = isqrt_case("harness_good_amaranth", good_expected())
    vcd = simulators.case_dir(case.name, "amaranth") / f"{case.name}.vcd"
    vcd.write_text("stale")
    run_amaranth(case)
    assert not vcd.exists()


def test_waves_on_request(monkeypatch):
    monkeypatch.setenv("GAITCORE_WAVES", "1")
    case = isqrt_case("harness_waves_amaranth", good_expected())
    run_amaranth(case)
    assert_vcd(simulators.case_dir(case.name, "amaranth") / f"{case.name}.vcd")


def test_icarus_wrong_expected_names_transaction_and_vcd(waves_off):
    case = isqrt_case("harness_wrong_icarus", wrong_at(11), arch="iterative")
    with pytest.raises(HarnessError) as info:
        run_cocotb(case, "icarus", seed=3)
    msg = str(info.value)
    assert "icarus" in msg and "transaction 11 " in msg
    assert str(info.value.vcd) in msg
    assert info.value.vcd.parent == simulators.case_dir(case.name, "icarus")
    assert_vcd(info.value.vcd)


@pytest.mark.slow
def test_verilator_wrong_expected_names_transaction_and_vcd(waves_off):
    case = isqrt_case("harness_wrong_verilator", wrong_at(2))
    with pytest.raises(HarnessError) as info:
        run_cocotb(case, "verilator", seed=3)
    assert "transaction 2 " in str(info.value)
    assert_vcd(info.value.vcd)


def test_every_error_is_kept_and_the_message_stays_short(waves_off):
    exp = [{"r": d["r"] ^ 1} for d in good_expected()]
    with pytest.raises(HarnessError) as info:
        run_amaranth(isqrt_case("harness_all_wrong", exp))
    assert len(info.value.errors) == len(XS)
    assert f"... and {len(XS) - 12} more" in str(info.value)
    assert "transaction 12 " not in str(info.value)


def test_missing_output_is_a_deadlock(waves_off):
    exp = good_expected() + [{"r": 0}]
    with pytest.raises(HarnessError, match="no transfer for .* cycles"):
        run_amaranth(isqrt_case("harness_missing", exp), idle_limit=50)


def test_extra_output_is_an_error(waves_off):
    with pytest.raises(HarnessError, match="unexpected extra output"):
        run_amaranth(isqrt_case("harness_extra", good_expected()[:-2]))


def test_float_check_errors_fail_the_case(waves_off):
    def check(ins, outs):
        assert len(ins) == len(outs) == len(XS)
        return ["r is off"]
    with pytest.raises(HarnessError, match="float check: r is off"):
        run_amaranth(isqrt_case("harness_float", good_expected(), check_float=check))


# --- stalls really happen, and the same seed gives the same run everywhere ---------------

def test_stalls_are_exercised():
    out = run_amaranth(isqrt_case("harness_stalls", good_expected(), arch="iterative"),
                       seed=1, in_stall=0.3, out_stall=0.3)
    s = out.stats
    assert s["in_transfers"] == s["out_transfers"] == len(XS)
    assert s["in_backpressure"] > 0   # the core held ready low with an input waiting
    assert s["in_idle"] > 0           # the driver held valid low with inputs left
    assert s["out_backpressure"] > 0  # the monitor held ready low with a result waiting
    calm = run_amaranth(isqrt_case("harness_calm", good_expected()), in_stall=0.0,
                        out_stall=0.0)
    assert calm.stats["in_idle"] == calm.stats["out_backpressure"] == 0
    assert calm.stats["in_backpressure"] == 0


def test_backends_agree_cycle_for_cycle():
    case = isqrt_case("harness_agree", good_expected(), arch="iterative")
    a = run_amaranth(case, seed=5)
    b = run_cocotb(case, "icarus", seed=5)
    assert a == b == good_expected()
    assert a.stats == b.stats


# --- protocol violations -----------------------------------------------------------------

class Leaky(wiring.Component):
    """A one-register 'core' that breaks the stream rules on purpose.

    ``drop``: the output valid lasts one cycle whether or not it was taken.
    ``wobble``: the output payload changes while it waits for ready.
    """

    i: In(stream.Signature(data.StructLayout({"x": unsigned(8)})))
    o: Out(stream.Signature(data.StructLayout({"x": unsigned(8)})))

    def __init__(self, fault):
        self.fault = fault
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        m.d.comb += self.i.ready.eq(~self.o.valid | self.o.ready)
        with m.If(self.i.ready):
            m.d.sync += [self.o.valid.eq(self.i.valid), self.o.payload.eq(self.i.payload)]
        if self.fault == "drop":
            with m.If(self.o.valid & ~self.o.ready):
                m.d.sync += self.o.valid.eq(0)
        else:
            with m.If(self.o.valid & ~self.o.ready):
                m.d.sync += self.o.payload.x.eq(self.o.payload.x + 1)
        return m


@pytest.mark.parametrize("fault, match", [("drop", "valid dropped before transfer"),
                                          ("wobble", "payload changed while transfer")])
def test_protocol_violations_are_caught(fault, match, waves_off):
    xs = list(range(40))
    case = StreamCase(f"harness_{fault}", lambda: Leaky(fault), [{"x": x} for x in xs],
                      [{"x": x} for x in xs])
    with pytest.raises(HarnessError, match=match):
        run_amaranth(case, seed=2, out_stall=0.5)


def test_core_ignoring_valid_is_caught(waves_off):
    """Random filler payloads while valid is low catch a core that takes them anyway."""

    class Greedy(Leaky):
        def elaborate(self, platform):
            m = Module()
            m.d.comb += self.i.ready.eq(1)
            m.d.sync += [self.o.valid.eq(1), self.o.payload.eq(self.i.payload)]
            return m

    xs = list(range(20))
    case = StreamCase("harness_greedy", lambda: Greedy("none"), [{"x": x} for x in xs],
                      [{"x": x} for x in xs])
    with pytest.raises(HarnessError, match="transaction"):
        run_amaranth(case, seed=1)


# --- payload packing -------------------------------------------------------------------

INNER = data.StructLayout({"a": signed(5), "b": unsigned(3)})
LAYOUT = data.StructLayout({"s": signed(9), "u": unsigned(7), "flag": unsigned(1),
                            "pos": INNER, "wide": signed(40)})


def field_values():
    def sint(w):
        return st.integers(-(1 << (w - 1)), (1 << (w - 1)) - 1)
    return st.fixed_dictionaries({
        "s": sint(9), "u": st.integers(0, 127), "flag": st.integers(0, 1),
        "pos": st.fixed_dictionaries({"a": sint(5), "b": st.integers(0, 7)}),
        "wide": sint(40)})


@settings(max_examples=200, deadline=None)
@given(field_values())
def test_codec_matches_amaranth_layout(values):
    codec = PayloadCodec.from_layout(LAYOUT)
    bits = codec.pack(values)
    # Amaranth's own constant of the layout is the independent reference.
    assert bits == LAYOUT.const(values).as_bits()
    assert codec.unpack(bits) == values
    assert PayloadCodec.from_json(codec.to_json()).unpack(bits) == values
    assert codec.width == LAYOUT.size


def test_codec_refuses_bad_values():
    codec = PayloadCodec.from_layout(LAYOUT)
    ok = {"s": 0, "u": 0, "flag": 0, "pos": {"a": 0, "b": 0}, "wide": 0}
    with pytest.raises(ValueError, match=r"field pos\.a = 16 does not fit \[-16, 15\]"):
        codec.pack({**ok, "pos": {"a": 16, "b": 0}}, "input 3")
    with pytest.raises(ValueError, match="field u = -1 does not fit"):
        codec.pack({**ok, "u": -1})
    with pytest.raises(ValueError, match="missing field wide"):
        codec.pack({k: v for k, v in ok.items() if k != "wide"})


def test_stimulus_out_of_range_names_the_input():
    case = StreamCase("harness_range", lambda: Isqrt(CFG), [{"x": 1}, {"x": 300}], [])
    with pytest.raises(ValueError, match="input 1: field x = 300"):
        run_amaranth(case)


# --- bad parameters ----------------------------------------------------------------------

def test_bad_parameters():
    case = isqrt_case("harness_params", good_expected())
    for kw in (dict(in_stall=1.0), dict(out_stall=-0.1), dict(idle_limit=0)):
        with pytest.raises(ValueError, match=next(iter(kw))):
            run_amaranth(case, **kw)
    with pytest.raises(ValueError, match="simulator must be one of"):
        run_cocotb(case, "modelsim")
    with pytest.raises(ValueError, match="StreamCase.name"):
        StreamCase("a/b", lambda: Isqrt(CFG), [], [])
    with pytest.raises(TypeError, match="make_core"):
        StreamCase("ok", Isqrt(CFG), [], [])


def test_core_without_streams_is_refused():
    class NoStreams(wiring.Component):
        a: In(8)
        b: Out(8)

        def elaborate(self, platform):
            m = Module()
            m.d.comb += self.b.eq(self.a)
            return m

    with pytest.raises(ValueError, match="needs an In stream member 'i'"):
        run_amaranth(StreamCase("harness_nostreams", NoStreams, [], []))


def test_missing_simulator_skips_with_reason(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    real = shutil.which
    monkeypatch.setattr(simulators.shutil, "which",
                        lambda exe: None if exe == "verilator" else real(exe))
    with pytest.raises(pytest.skip.Exception, match="Verilator .verilator. is not on PATH"):
        run_cocotb(isqrt_case("harness_skip", good_expected()), "verilator")


def test_missing_simulator_outside_a_test_is_an_error_naming_it(monkeypatch):
    """The CLI (no pytest test running, even with pytest imported) gets a ValueError, which
    it prints as one line, not a pytest skip."""
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("PYTEST_CURRENT_TEST", raising=False)
    monkeypatch.setattr(simulators.shutil, "which", lambda exe: None)
    with pytest.raises(ValueError, match="Icarus Verilog .iverilog. is not on PATH"):
        simulators.require("icarus")


def test_missing_simulator_fails_in_ci_naming_it(monkeypatch):
    monkeypatch.setenv("CI", "true")
    real = shutil.which
    monkeypatch.setattr(simulators.shutil, "which",
                        lambda exe: None if exe == "iverilog" else real(exe))
    with pytest.raises(ValueError, match="Icarus Verilog .iverilog. is not on PATH.*CI"):
        run_cocotb(isqrt_case("harness_ci_missing", good_expected()), "icarus")


@pytest.mark.parametrize("ci, want_ok", [("", True), ("true", False)])
def test_make_test_with_no_tests_fails_only_in_ci(tmp_path, ci, want_ok):
    """``make test`` maps pytest's "no tests collected" to success locally, not in CI."""
    root = Path(__file__).resolve().parents[1]
    empty = tmp_path / "none"
    empty.mkdir()
    (empty / "test_nothing.py").write_text("")
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "MAKEFLAGS", "MAKELEVEL")}
    if ci:
        env["CI"] = ci
    res = subprocess.run(["make", "-s", "test", f"TESTS={empty}", "JOBS=1"], cwd=root, env=env,
                         capture_output=True, text=True, timeout=600)
    assert "no tests collected" in res.stdout, res.stdout + res.stderr
    assert (res.returncode == 0) is want_ok, res.stdout + res.stderr
