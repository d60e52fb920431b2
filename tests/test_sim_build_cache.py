"""The simulator builds are cached by the hash of the Verilog (simulators.build): a second
build of an unchanged design does not run the simulator's build, a changed one does; and
the closed loop's clocked toplevel (simulators.clocked_top) keeps the core's ports."""


import os

import pytest
from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from gaitcore.cosim.rtl.verilog import write_core
from gaitcore.cosim.verify import simulators


class Counter(wiring.Component):
    """A counter that adds ``step`` each clock."""

    step: In(4)
    count: Out(8)

    def elaborate(self, platform):
        m = Module()
        m.d.sync += self.count.eq(self.count + self.step)
        return m


@pytest.mark.parametrize("simulator", simulators.SIMULATORS)
def test_second_build_of_unchanged_verilog_does_not_rebuild(simulator, tmp_path):
    simulators.require(simulator)
    built = simulators.build(Counter(), simulator, tmp_path, ports_only=True,
                             own_clock=True)
    product = tmp_path / ("sim.vvp" if simulator == "icarus" else simulators.TOPLEVEL)
    stamp = tmp_path / simulators.BUILD_STAMP
    assert product.is_file() and stamp.is_file()
    first = product.stat().st_mtime_ns
    os.utime(product, ns=(first - 10**9, first - 10**9))   # any rebuild would renew it
    again = simulators.build(Counter(), simulator, tmp_path, ports_only=True,
                             own_clock=True)
    assert again.verilog == built.verilog
    assert product.stat().st_mtime_ns == first - 10**9
    # Other build options are another build.
    key = stamp.read_text()
    simulators.build(Counter(), simulator, tmp_path, ports_only=True, own_clock=False)
    assert stamp.read_text() != key


def test_clocked_top_wraps_the_core(tmp_path):
    v, _ = write_core(Counter(), simulators.TOPLEVEL, tmp_path, simulators.TOPLEVEL)
    text = simulators.clocked_top(v).read_text()
    assert f"module {simulators.TOPLEVEL}_core(" in text
    wrapper = text[text.rindex(f"module {simulators.TOPLEVEL}("):]
    assert "clk" not in wrapper.split(")", 1)[0]              # not a port any more
    assert f"always #{simulators.CLOCK_NS / 2:g} clk = ~clk;" in wrapper
    for port in ("step", "count", "rst"):
        assert f".{port}({port})" in wrapper


def test_verilator_compiles_under_ccache_when_there(monkeypatch):
    # The Makefile's OBJCACHE hook: set inside the build environment when ccache is on the
    # PATH, kept when the user set one, off with GAITCORE_CCACHE=0, and restored after.
    monkeypatch.delenv("OBJCACHE", raising=False)
    monkeypatch.delenv("GAITCORE_CCACHE", raising=False)
    monkeypatch.setattr(simulators.shutil, "which",
                        lambda name: "/usr/bin/ccache" if name == "ccache" else None)
    with simulators.verilator_make_env():
        assert os.environ["OBJCACHE"] == "ccache"
        assert "CFG_CXXFLAGS_PCH_I=-include" in os.environ["MAKEFLAGS"]
    assert "OBJCACHE" not in os.environ
    monkeypatch.setenv("GAITCORE_CCACHE", "0")
    with simulators.verilator_make_env():
        assert "OBJCACHE" not in os.environ
    monkeypatch.delenv("GAITCORE_CCACHE")
    monkeypatch.setenv("OBJCACHE", "sccache")
    with simulators.verilator_make_env():
        assert os.environ["OBJCACHE"] == "sccache"
    assert os.environ["OBJCACHE"] == "sccache"
    monkeypatch.delenv("OBJCACHE")
    monkeypatch.setattr(simulators.shutil, "which", lambda name: None)
    with simulators.verilator_make_env():
        assert "OBJCACHE" not in os.environ
