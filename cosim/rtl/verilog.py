"""Verilog for a core, and the JSON port map written beside it.

The port map is derived from the component's signature (names, directions, widths, the
payload layouts with their field offsets) and from the core's ``port_docs()`` (formats,
units, meanings), then cross-checked against the ports Yosys actually wrote, so the map can
never describe a port the ``.v`` does not have.

``port_docs()`` keys are the signature paths, dotted: ``"i.payload.x"`` for a payload field
(nested fields continue the path: ``"i.payload.pos.x"``), ``"i.payload"`` or ``"i.valid"``
for a stream's port, ``"start"`` for a plain port.  A key that names nothing is an error (a
typo would otherwise silently drop a meaning).
"""

from __future__ import annotations

import re
from pathlib import Path

from amaranth.back import verilog as amaranth_verilog
from amaranth.hdl import Shape
from amaranth.lib import data, stream, wiring

from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.golden.fixedpoint import Fixed

__all__ = ["convert", "verilog_ports", "payload_fields", "stream_members", "port_map",
           "write_core", "HANDSHAKE_RULES", "VERILATOR_WAIVERS"]

HANDSHAKE_RULES = [
    "A transfer happens at a rising clk edge where valid and ready are both 1.",
    "valid does not depend on ready; once valid is 1, valid and payload hold still until "
    "the transfer.",
    "ready may depend on valid and on the other stream's ready.",
    "rst is synchronous and active high; it empties the core (every valid goes to 0).",
]


#: Verilator warnings waived for Amaranth/Yosys Verilog, in ``--lint-only -Wall`` and in
#: cocotb builds; each is justified in docs/verification.md.  Nothing else is waived.
VERILATOR_WAIVERS = [
    "-Wno-WIDTHEXPAND",   # Yosys relies on Verilog's implicit zero/sign extension
    "-Wno-WIDTHTRUNC",    # ... and on assignment truncation; Amaranth fixed every width
    "-Wno-UNUSEDSIGNAL",  # unused high bits of intermediate wires, payload views
    "-Wno-PROCASSINIT",   # registers get their reset value as a declaration initialiser
    "-Wno-DECLFILENAME",  # files are named after the core, modules gaitcore_<core>
    "-Wno-ALWNEVER",      # a payload field tied to a constant becomes an always @* with
                          # no inputs; its declaration initialiser holds the same constant
    "-Wno-CASEINCOMPLETE",  # a Switch becomes a casez without default after a default
                            # assignment: uncovered values keep it, no latch
]

_PORT_DECL = re.compile(
    r"^\s*(input|output|inout)\s+(?:signed\s+)?(?:\[(\d+):(\d+)\]\s+)?\\?([\w$.]+)\s*;",
    re.MULTILINE)


def convert(component: wiring.Component, name: str) -> str:
    """Verilog text of ``component`` as module ``name``.

    Source locations are left out so that the text depends on the design only (stable
    across checkouts and reruns, and an unchanged design does not trigger a rebuild).
    """
    return amaranth_verilog.convert(component, name=name, emit_src=False)


def verilog_ports(text: str, module: str | None = None) -> dict[str, dict]:
    """Ports declared in Yosys Verilog: name -> {"direction", "width"}.

    With ``module``, only that module's declarations count: a design with submodules has
    their ports in the same text, often under the same names (``i__payload``).
    """
    if module is not None:
        found = re.search(rf"^module\s+\\?{re.escape(module)}\s*\(.*?^endmodule",
                          text, re.MULTILINE | re.DOTALL)
        if found is None:
            raise ValueError(f"module {module} is not in the Verilog")
        text = found.group(0)
    ports = {}
    for direction, msb, lsb, name in _PORT_DECL.findall(text):
        width = abs(int(msb) - int(lsb)) + 1 if msb else 1
        ports[name] = {"direction": direction, "width": width}
    return ports


def payload_fields(layout: data.Layout, prefix: tuple = (), offset: int = 0) -> list[dict]:
    """Leaf fields of a payload layout, nested layouts flattened, with absolute bit offsets.

    Each entry: ``path`` (tuple of field names), ``offset``, ``width``, ``signed``.
    """
    fields = []
    for fname, field in layout:
        path = (*prefix, str(fname))
        shape = field.shape
        if isinstance(shape, data.Layout):
            fields.extend(payload_fields(shape, path, offset + field.offset))
            continue
        cast = Shape.cast(shape)
        fields.append({"path": path, "offset": offset + field.offset, "width": cast.width,
                       "signed": cast.signed})
    return fields


def stream_members(component: wiring.Component) -> dict[str, str]:
    """Top-level stream members: name -> ``"sink"`` (data flows in) or ``"source"``."""
    out = {}
    for name, member in component.signature.members.items():
        if member.is_port:
            continue
        if isinstance(member.signature, stream.Signature):
            out[name] = "sink" if member.flow == wiring.In else "source"
    return out


def _doc_entry(docs: dict, key: str, used: set) -> dict:
    if key in docs:
        used.add(key)
        return docs[key]
    return {}


def _format_dict(doc: dict):
    fmt = doc.get("format")
    if fmt is None:
        return None
    if not isinstance(fmt, Fixed):
        raise TypeError(f"port_docs format must be a Fixed or None, got {fmt!r}")
    return fmt.as_dict()


def port_map(component: wiring.Component, name: str, verilog_text: str,
             core: str | None = None) -> dict:
    """The JSON-ready port map of ``component`` converted as module ``name``.

    Raises ``ValueError`` if the signature and the Verilog disagree, or if ``port_docs()``
    names a port or field that does not exist.
    """
    docs = component.port_docs() if hasattr(component, "port_docs") else {}
    used: set = set()
    declared = verilog_ports(verilog_text, name)
    ports = []
    seen = set()
    streams = stream_members(component)
    for path, member, value in component.signature.flatten(component):
        pname = "__".join(str(p) for p in path)
        dotted = ".".join(str(p) for p in path)
        shape = value.shape()
        as_value = value.as_value() if isinstance(value, data.View) else value
        width = len(as_value)
        direction = "input" if member.flow == wiring.In else "output"
        if pname not in declared:
            raise ValueError(f"module {name}: signature port {pname} is missing from the "
                             f"Verilog")
        if declared[pname]["width"] != width or declared[pname]["direction"] != direction:
            raise ValueError(f"module {name}: port {pname} is {direction} [{width}] in the "
                             f"signature but {declared[pname]} in the Verilog")
        doc = _doc_entry(docs, dotted, used)
        entry = {
            "name": pname, "direction": direction, "width": width,
            "signed": bool(isinstance(shape, Shape) and shape.signed),
            "format": _format_dict(doc), "unit": doc.get("unit", ""),
            "meaning": doc.get("meaning", ""),
        }
        if len(path) == 2 and path[0] in streams:
            entry["stream"] = str(path[0])
            entry["role"] = str(path[1])
            if path[1] == "valid" and not entry["meaning"]:
                entry["meaning"] = f"stream {path[0]}: payload is valid"
            if path[1] == "ready" and not entry["meaning"]:
                entry["meaning"] = f"stream {path[0]}: receiver takes the payload"
        if isinstance(shape, data.Layout):
            fields = []
            for f in payload_fields(shape):
                fdoc = _doc_entry(docs, ".".join((dotted, *f["path"])), used)
                fields.append({
                    "name": ".".join(f["path"]), "offset": f["offset"], "width": f["width"],
                    "signed": f["signed"], "format": _format_dict(fdoc),
                    "unit": fdoc.get("unit", ""), "meaning": fdoc.get("meaning", ""),
                })
            entry["fields"] = fields
        ports.append(entry)
        seen.add(pname)
    for extra, decl in sorted(declared.items()):
        if extra in seen:
            continue
        if extra == "clk":
            meaning = "clock; every register updates on its rising edge"
        elif extra == "rst":
            meaning = "synchronous reset, active high"
        else:
            raise ValueError(f"module {name}: Verilog port {extra} is not in the signature")
        doc = _doc_entry(docs, extra, used)
        ports.append({"name": extra, "direction": decl["direction"], "width": decl["width"],
                      "signed": False, "format": None, "unit": doc.get("unit", ""),
                      "meaning": doc.get("meaning", meaning)})
    unknown = sorted(set(docs) - used)
    if unknown:
        raise ValueError(f"module {name}: port_docs() names ports or fields that do not exist: "
                         f"{', '.join(unknown)}")
    handshake_streams = {
        sname: {"direction": role, "valid": f"{sname}__valid", "ready": f"{sname}__ready",
                "payload": f"{sname}__payload"}
        for sname, role in streams.items()}
    latency = getattr(component, "latency", None)
    interval = getattr(component, "interval", None)
    return {
        "module": name,
        "core": core,
        "clock": "clk" if "clk" in declared else None,
        "reset": {"port": "rst", "active": "high", "synchronous": True}
                 if "rst" in declared else None,
        "ports": ports,
        "handshake": {"protocol": "valid/ready stream (amaranth.lib.stream)",
                      "rules": HANDSHAKE_RULES, "streams": handshake_streams},
        "latency": latency,
        "latency_meaning": "clock edges from an accepted input to the first edge at which "
                           "its result can be taken; where it depends on the data or on "
                           "other transactions, a formula in words",
        "interval": interval,
        "interval_meaning": "clock edges between accepted inputs with the output always "
                            "ready (1: one result per clock); a formula in words where it "
                            "depends on the data",
    }


def write_core(component: wiring.Component, module: str, out_dir, stem: str,
               core: str | None = None) -> tuple[Path, Path]:
    """Write ``out_dir/stem.v`` and ``out_dir/stem.json``; return both paths.

    A ``.v`` whose text is unchanged is not rewritten, so simulators that compare file
    times (the cocotb runners) do not rebuild it.
    """
    out_dir = Path(out_dir)
    text = convert(component, module)
    pmap = port_map(component, module, text, core=core)
    v_path = out_dir / f"{stem}.v"
    if not (v_path.is_file() and v_path.read_text() == text):
        atomic_write_text(v_path, text)
    j_path = atomic_write_json(out_dir / f"{stem}.json", pmap)
    return v_path, j_path
