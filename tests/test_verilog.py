"""``gaitcore verilog``: every registered core converts, compiles with iverilog -g2012, passes
Verilator lint with only the documented waivers, and its JSON port map matches the
signature; bad input is refused with a clear message."""

import json
import re
import subprocess

import pytest
from amaranth.hdl import Module, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from gaitcore.cli import main
from gaitcore.cosim.rtl.verilog import VERILATOR_WAIVERS, port_map, write_core
from gaitcore.cosim.verify import simulators
from gaitcore.hdl import registry
from gaitcore.hdl.registry import CORES, load_core


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    """All registered cores, written once through the command line."""
    out = tmp_path_factory.mktemp("verilog")
    assert main(["verilog", "--out", str(out)]) == 0
    return out


def module_header_ports(text, module):
    m = re.search(rf"^module {module}\(([^)]*)\);", text, re.MULTILINE)
    assert m, f"module {module} not found"
    return {p.strip() for p in m.group(1).split(",")}


@pytest.mark.parametrize("core", sorted(CORES))
def test_files_and_module_name(out_dir, core):
    text = (out_dir / f"{core}.v").read_text()
    pmap = json.loads((out_dir / f"{core}.json").read_text())
    assert pmap["module"] == f"gaitcore_{core}" and pmap["core"] == core
    assert {p["name"] for p in pmap["ports"]} == module_header_ports(text, f"gaitcore_{core}")


@pytest.mark.parametrize("core", sorted(CORES))
def test_iverilog_compiles(out_dir, core, tmp_path):
    simulators.require("icarus")
    res = subprocess.run(["iverilog", "-g2012", "-o", str(tmp_path / "a.vvp"),
                          str(out_dir / f"{core}.v")], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "warning" not in res.stderr.lower(), res.stderr


@pytest.mark.parametrize("core", sorted(CORES))
def test_verilator_lint(out_dir, core):
    simulators.require("verilator")
    v = str(out_dir / f"{core}.v")
    # Every lint warning on; only the named, documented waivers off.
    strict = subprocess.run(["verilator", "--lint-only", "-Wall", *VERILATOR_WAIVERS, v],
                            capture_output=True, text=True)
    assert strict.returncode == 0 and "%Warning" not in strict.stderr, strict.stderr


@pytest.mark.parametrize("core", sorted(CORES))
def test_port_map_matches_signature(out_dir, core):
    component = load_core(core)
    pmap = json.loads((out_dir / f"{core}.json").read_text())
    ports = {p["name"]: p for p in pmap["ports"]}
    flat = list(component.signature.flatten(component))
    assert set(ports) == {"__".join(path) for path, _, _ in flat} | {"clk", "rst"}
    for path, member, value in flat:
        p = ports["__".join(path)]
        assert p["width"] == len(value.as_value() if isinstance(value, data.View) else value)
        assert p["direction"] == ("input" if member.flow == wiring.In else "output")
        if isinstance(value, data.View):
            layout = value.shape()
            fields = p["fields"]
            # Fields tile the payload exactly: no gaps, no overlaps, widths sum to the port.
            assert sum(f["width"] for f in fields) == p["width"] == layout.size
            covered = sorted((f["offset"], f["offset"] + f["width"]) for f in fields)
            assert covered[0][0] == 0 and covered[-1][1] == p["width"]
            assert all(a[1] == b[0] for a, b in zip(covered, covered[1:]))
            for f in fields:
                ref = layout[f["name"]] if "." not in f["name"] else None
                if ref is not None:
                    assert f["offset"] == ref.offset and f["width"] == ref.width
                    assert f["signed"] == ref.shape.signed
                if f["format"] is not None:
                    assert f["format"]["width"] == f["width"]
                    assert f["format"]["signed"] == f["signed"]
                assert f["meaning"], f"{p['name']}.{f['name']} has no meaning"
    for p in ports.values():
        assert p["meaning"] or "fields" in p, p["name"]
    assert ports["clk"]["direction"] == ports["rst"]["direction"] == "input"
    assert pmap["latency"] == component.latency
    assert pmap["interval"] == getattr(component, "interval", None)
    # Every core states its timing: a number of clocks, or a formula in words.
    for figure in (pmap["latency"], pmap["interval"]):
        assert (isinstance(figure, int) and figure >= 1) or (
            isinstance(figure, str) and "clock" in figure), (core, figure)
    streams = pmap["handshake"]["streams"]
    members = component.signature.members
    assert set(streams) == {n for n, m in members.items()
                            if not m.is_port and isinstance(m.signature, stream.Signature)}
    for name, s in streams.items():
        assert s["direction"] == ("sink" if members[name].flow == wiring.In else "source")
        assert ports[s["valid"]]["direction"] == ports[s["payload"]]["direction"]
        assert ports[s["ready"]]["direction"] != ports[s["valid"]]["direction"]


def test_isqrt_port_formats(out_dir):
    pmap = json.loads((out_dir / "isqrt.json").read_text())
    ports = {p["name"]: p for p in pmap["ports"]}
    (x,) = ports["i__payload"]["fields"]
    (r,) = ports["o__payload"]["fields"]
    assert x["format"]["q"] == "uQ32.0" and r["format"]["q"] == "uQ17.0"
    assert pmap["latency"] == 16 and pmap["interval"] == 1


def test_unchanged_verilog_is_not_rewritten(tmp_path):
    core = load_core("isqrt")
    v1, _ = write_core(core, "gaitcore_isqrt", tmp_path, "isqrt")
    before = v1.stat().st_mtime_ns
    v2, _ = write_core(load_core("isqrt"), "gaitcore_isqrt", tmp_path, "isqrt")
    assert v2.stat().st_mtime_ns == before


# --- bad input ---------------------------------------------------------------------------

def test_unknown_core(tmp_path, capsys):
    assert main(["verilog", "--out", str(tmp_path), "isqrt", "nosuchcore"]) == 2
    err = capsys.readouterr().err
    assert "unknown core 'nosuchcore'" in err
    assert all(name in err for name in CORES)
    assert not any(tmp_path.iterdir()), "nothing is written when a name is bad"


def test_out_is_not_a_folder(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("")
    assert main(["verilog", "--out", str(target), "isqrt"]) == 2
    assert "--out" in capsys.readouterr().err


def test_broken_core_does_not_stop_the_others(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(registry.CORES, "broken", "gaitcore.hdl.no_such_module:default_core")
    assert main(["verilog", "--out", str(tmp_path), "broken", "isqrt"]) == 1
    assert "core broken failed" in capsys.readouterr().err
    assert (tmp_path / "isqrt.v").is_file() and not (tmp_path / "broken.v").exists()


class Tiny(wiring.Component):
    i: In(stream.Signature(data.StructLayout({"a": unsigned(4)})))
    o: Out(stream.Signature(data.StructLayout({"b": unsigned(4)})))

    def __init__(self, docs):
        self._docs = docs
        super().__init__()

    def port_docs(self):
        return self._docs

    def elaborate(self, platform):
        m = Module()
        wiring.connect(m, wiring.flipped(self.i), wiring.flipped(self.o))
        return m


def test_port_docs_typo_is_an_error():
    from gaitcore.cosim.rtl.verilog import convert
    core = Tiny({"i.payload.aa": {"format": None, "unit": "", "meaning": "typo"}})
    with pytest.raises(ValueError, match="do not exist: i.payload.aa"):
        port_map(core, "tiny", convert(core, "tiny"))
    ok = Tiny({"i.payload.a": {"format": None, "unit": "m", "meaning": "length"}})
    pmap = port_map(ok, "tiny", convert(ok, "tiny"))
    (field,) = next(p for p in pmap["ports"] if p["name"] == "i__payload")["fields"]
    assert field["unit"] == "m" and field["meaning"] == "length"
    assert pmap["latency"] is None and pmap["clock"] is None
