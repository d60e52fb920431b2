"""The Verilator library harness (gaitcore.cosim.verify.verilated) on a small core of its
own: handshakes clock for clock, ports of every C width class, the registered reset,
errors that name what was wrong, the build cache, and two libraries in one process.

The closed loop on this harness is held to the bit-true model in tests/test_loop.py.
"""

import pytest
from amaranth.hdl import Module, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.cosim.verify import simulators
from gaitcore.cosim.verify.verilated import (
    TransactionTimeout, VerilatedCore, build_library, registered_reset)

WIDTH = 100      # a VlWide payload (more than 64 bits)
LEVEL = 40       # a QData level port (33 to 64 bits)


class Scale(wiring.Component):
    """Takes a word, offers ``k`` times it (mod 2**WIDTH) ``latency`` clocks later; holds a
    level input one clock later on an output; counts clocks since reset (16 bits)."""

    def __init__(self, k: int = 3, latency: int = 4):
        self.k, self.latency = k, latency
        super().__init__({"inp": In(stream.Signature(WIDTH)),
                          "out": Out(stream.Signature(WIDTH)),
                          "level": In(LEVEL), "level_q": Out(LEVEL), "count": Out(16)})

    def elaborate(self, platform):
        m = Module()
        busy = Signal()
        left = Signal(range(self.latency + 1))
        data = Signal(WIDTH)
        m.d.comb += [self.inp.ready.eq(~busy),
                     self.out.valid.eq(busy & (left == 0)), self.out.payload.eq(data)]
        with m.If(self.inp.valid & self.inp.ready):
            m.d.sync += [data.eq(self.inp.payload * self.k), busy.eq(1), left.eq(self.latency)]
        with m.Elif(busy & (left != 0)):
            m.d.sync += left.eq(left - 1)
        with m.If(self.out.valid & self.out.ready):
            m.d.sync += busy.eq(0)
        m.d.sync += [self.level_q.eq(self.level), self.count.eq(self.count + 1)]
        return m


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    simulators.require("verilator")
    root = tmp_path_factory.mktemp("verilated")
    return {"a": build_library(Scale(3, 4), root / "a"),
            "b": build_library(Scale(5, 1), root / "b"), "root": root}


def test_the_wrapper_registers_only_the_reset(libs):
    v = libs["a"].path.parent / "dut_rr.v"
    text = v.read_text()
    assert "module dut_core(" in text and "always @(posedge clk) rst_q <= rst;" in text
    assert "reg rst_q = 1'b1;" in text
    wrapper = text[text.index("module dut("):]
    assert "dut_core core (" in wrapper and ".rst(rst_q)" in wrapper and ".clk(clk)" in wrapper
    with pytest.raises(ValueError, match="no module top"):
        registered_reset(v, toplevel="top")


def test_a_transaction_takes_the_clocks_of_the_handshake(libs):
    with VerilatedCore(libs["a"]) as core:
        core.reset(3)
        x = (1 << 99) | 12345
        t0 = core.now()
        assert core.put("inp", x) == 1           # ready at once: taken at the first edge
        got = core.take("out")
        assert got == (3 * x) % (1 << WIDTH)
        # Taken at edge 1, valid after 4 more, transferred at the edge after that.
        assert core.now() - t0 == 1 + 4 + 1
        # Back to back: the core is busy until its word has gone.
        assert core.put("inp", 7) == 1 and core.take("out") == 21


def test_ports_of_every_width_and_masking(libs):
    with VerilatedCore(libs["a"]) as core:
        core.reset(2)
        value = (1 << 39) | 0xABCDE12345
        core.set("level", value | (1 << 45))     # above the port's 40 bits: dropped
        core.clock(1)
        core.eval()
        assert core.get("level_q") == value & ((1 << LEVEL) - 1)
        assert core.get("level") == value & ((1 << LEVEL) - 1)
        assert core.put("inp", (1 << 120) | 5) == 1     # masked to the payload's 100 bits
        assert core.take("out") == 15


def test_the_reset_holds_the_core_for_its_cycles(libs):
    with VerilatedCore(libs["a"]) as core:
        core.reset(5)
        # Out of reset for exactly the clock the reset ends with: the counter has counted
        # one edge (the wrapper's extra reset edge is inside reset(5)).
        core.eval()
        assert core.get("count") == 1
        assert core.now() == 5 + 2
        core.clock(10)
        core.eval()
        assert core.get("count") == 11


def test_bad_names_and_a_stuck_core_are_errors(libs):
    with VerilatedCore(libs["a"], max_clocks=20) as core:
        core.reset(2)
        with pytest.raises(ValueError, match="port must be one of .*level_q.*got 'nope'"):
            core.set("nope", 1)
        with pytest.raises(ValueError, match="stream must be one of inp, out, got 'level'"):
            core.put("level", 1)
        core.put("inp", 1)
        # The core waits for its word to be taken: a second word is not taken.
        with pytest.raises(TransactionTimeout, match="did not take a word on 'inp' within 20"):
            core.put("inp", 2)
        assert core.take("out") == 3
        with pytest.raises(TransactionTimeout, match="offered no word on 'out' within 20"):
            core.take("out")


def test_two_libraries_in_one_process_stay_apart(libs):
    with VerilatedCore(libs["a"]) as a, VerilatedCore(libs["b"]) as b:
        a.reset(2)
        b.reset(2)
        assert a.put("inp", 10) == 1 and b.put("inp", 10) == 1
        assert b.take("out") == 50 and a.take("out") == 30
        assert a.library.path != b.library.path


def test_an_unchanged_core_is_not_built_again(libs):
    again = build_library(Scale(3, 4), libs["root"] / "a")
    assert again.cached and again.path == libs["a"].path
    assert not libs["a"].cached
