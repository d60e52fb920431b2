"""Verilator without cocotb: a core's Verilog and a small C shim compiled into one shared
library, driven from Python through ``ctypes``, one call per stream transaction.

cocotb's Verilator runs the model inside the simulator process and returns into Python
through VPI at every trigger; here Python owns the loop and the library runs whole
transactions in C++ (:meth:`VerilatedCore.put` clocks until the core takes a word,
:meth:`VerilatedCore.take` until it offers one), so a closed-loop tick is two calls.

What the library is built from (:func:`build_library`):

* the core's Verilog (:func:`gaitcore.cosim.rtl.verilog.write_core`, module
  :data:`~gaitcore.cosim.verify.simulators.TOPLEVEL`), wrapped by :func:`registered_reset`:
  the wrapper registers ``rst`` for one clock before the core sees it.  Amaranth's
  synchronous reset reaches every register's next-state logic, and Verilator recomputes
  all logic that depends on a top-level input at every ``eval()``; with the reset coming
  from a register, that logic runs once a clock, after the rising edge, not at every call.
  The core then sees the reset one clock later than the port, which
  :meth:`VerilatedCore.reset` allows for;
* a C shim generated from the core's port map (:func:`shim_source`): ``gc_set``/``gc_get``
  by port index, ``gc_clock`` (rising then falling edge, two ``eval()``), ``gc_put`` and
  ``gc_take`` with the handshake of :data:`gaitcore.cosim.rtl.verilog.HANDSHAKE_RULES`;
* Verilator's options :data:`OPTIONS` beside the project's waivers.

The build is cached by the hash of the Verilog, the shim, the options and the tool: an
unchanged core is not built again, and the library's file name carries the hash, so a
process never loads a stale one.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from amaranth.lib import wiring

from gaitcore.cosim.rtl.verilog import VERILATOR_WAIVERS, write_core
from gaitcore.cosim.verify import simulators
from gaitcore.files import atomic_write_text

__all__ = ["OPTIONS", "registered_reset", "shim_source", "build_library", "Library",
           "VerilatedCore", "TransactionTimeout"]

#: Verilator options of the library (beside :data:`VERILATOR_WAIVERS`): its highest
#: optimisation, X values resolved the cheapest way (Amaranth's Verilog initialises every
#: register, so no X reaches a port), no assertions.
OPTIONS = ("-O3", "--x-assign", "fast", "--x-initial", "fast", "--noassert")
#: Bumped when the shim's C or the wrapper changes (part of the build's hash).
SHIM_VERSION = 1


class TransactionTimeout(RuntimeError):
    """A stream transaction the core did not complete within its clock budget."""


def registered_reset(v_path, toplevel: str = simulators.TOPLEVEL) -> Path:
    """A copy of the Verilog (``<name>_rr.v``) whose toplevel registers ``rst`` once
    before the core (renamed ``<toplevel>_core``) sees it; the register starts at 1, so
    the core is in reset from the first edge."""
    text = Path(v_path).read_text()
    head = re.search(rf"^module {toplevel}\((.*?)\);", text, re.M)
    if head is not None and not {"clk", "rst"} <= {p.strip() for p in head.group(1).split(",")}:
        raise ValueError(f"{v_path}: module {toplevel} needs clk and rst ports")
    return simulators.wrap_toplevel(
        v_path, "rr", toplevel=toplevel,
        body=("  reg rst_q = 1'b1;", "  always @(posedge clk) rst_q <= rst;"),
        connect=lambda port: "rst_q" if port == "rst" else port)


def _cname(port: str) -> str:
    # Verilator's C++ name of a port: "__" is escaped as "___05F".
    return port.replace("__", "___05F")


def shim_source(port_map: dict, prefix: str = "Vdut") -> str:
    """The C shim of a core with ``port_map`` (:func:`gaitcore.cosim.rtl.verilog.port_map`)."""
    ports = port_map["ports"]
    clock = port_map.get("clock", "clk")
    sets, gets = [], []
    for i, p in enumerate(ports):
        n, w = _cname(p["name"]), int(p["width"])
        if w <= 32:
            sets.append(f"  case {i}: t->{n} = w[0] & {(1 << w) - 1}u; break;")
            gets.append(f"  case {i}: w[0] = t->{n}; break;")
        elif w <= 64:
            sets.append(f"  case {i}: t->{n} = ((QData)w[0] | ((QData)w[1] << 32)) & "
                        f"{(1 << w) - 1}ull; break;")
            gets.append(f"  case {i}: w[0] = (uint32_t)t->{n}; "
                        f"w[1] = (uint32_t)(t->{n} >> 32); break;")
        else:
            nw = (w + 31) // 32
            top = (1 << (w - 32 * (nw - 1))) - 1
            sets.append(f"  case {i}: for (int k = 0; k < {nw}; k++) t->{n}[k] = w[k]; "
                        f"t->{n}[{nw - 1}] &= {top}u; break;")
            gets.append(f"  case {i}: for (int k = 0; k < {nw}; k++) w[k] = t->{n}[k]; "
                        "break;")
        if p["direction"] != "input":
            sets.pop()
    c = _cname(clock)
    return "\n".join([
        f"// Generated by gaitcore.cosim.verify.verilated (shim version {SHIM_VERSION}).",
        f'#include "{prefix}.h"', '#include "verilated.h"', "#include <cstdint>",
        f"struct GC {{ VerilatedContext* ctx; {prefix}* top; uint64_t clocks; }};",
        "#define API extern \"C\" __attribute__((visibility(\"default\")))",
        "static inline void edge(GC* g) {",
        f"  g->top->{c} = 1; g->top->eval(); g->top->{c} = 0; g->top->eval(); g->clocks++;",
        "}",
        f"API void gc_set(void* p, int port, const uint32_t* w) {{ {prefix}* t = "
        "((GC*)p)->top;", "  switch (port) {", *sets, "  default: break;", "  }", "}",
        f"API void gc_get(void* p, int port, uint32_t* w) {{ {prefix}* t = ((GC*)p)->top;",
        "  switch (port) {", *gets, "  default: break;", "  }", "}",
        "static inline uint32_t bit(GC* g, int port) { uint32_t w[16]; gc_get(g, port, w); "
        "return w[0] & 1u; }",
        "static inline void setbit(GC* g, int port, uint32_t v) { uint32_t w[2] = {v, 0}; "
        "gc_set(g, port, w); }",
        "API void* gc_new() {",
        f"  GC* g = new GC; g->ctx = new VerilatedContext; g->top = new {prefix}{{g->ctx}};",
        f"  g->clocks = 0; g->top->{c} = 0; g->top->eval(); return g;", "}",
        "API void gc_free(void* p) { GC* g = (GC*)p; g->top->final(); delete g->top; "
        "delete g->ctx; delete g; }",
        "API uint64_t gc_now(void* p) { return ((GC*)p)->clocks; }",
        "API void gc_eval(void* p) { ((GC*)p)->top->eval(); }",
        "API void gc_clock(void* p, int64_t n) { GC* g = (GC*)p; "
        "for (int64_t i = 0; i < n; i++) edge(g); }",
        "// The sink's side: payload and valid up, clock until an edge where ready was 1.",
        "API int64_t gc_put(void* p, int valid, int ready, int payload, const uint32_t* w,",
        "                   int64_t max) {",
        "  GC* g = (GC*)p; gc_set(g, payload, w); setbit(g, valid, 1);",
        "  for (int64_t n = 1; n <= max; n++) {",
        "    g->top->eval(); uint32_t r = bit(g, ready); edge(g);",
        "    if (r) { setbit(g, valid, 0); return n; }",
        "  }",
        "  setbit(g, valid, 0); return -1;", "}",
        "// The source's side: ready up, clock until valid, take the payload at that edge.",
        "API int64_t gc_take(void* p, int valid, int ready, int payload, uint32_t* w,",
        "                    int64_t max) {",
        "  GC* g = (GC*)p; setbit(g, ready, 1); g->top->eval();",
        "  for (int64_t n = 1; n <= max; n++) {",
        "    if (bit(g, valid)) { gc_get(g, payload, w); edge(g); setbit(g, ready, 0); "
        "return n; }",
        "    edge(g);",
        "  }",
        "  setbit(g, ready, 0); return -1;", "}", ""])


@dataclass(frozen=True)
class Library:
    """A built core: its shared library and its port map."""

    path: Path
    port_map: dict
    build_s: float = 0.0
    cached: bool = True


def _key(sources: list[Path], args: list[str]) -> str:
    h = hashlib.sha256()
    h.update(repr((SHIM_VERSION, args, shutil.which("verilator") or "",
                   os.environ.get("VERILATOR_ROOT", ""))).encode())
    for src in sources:
        h.update(Path(src).read_bytes())
    return h.hexdigest()


def build_library(component: wiring.Component, folder, *, what: str = "") -> Library:
    """Write ``component``'s Verilog into ``folder``, wrap it, generate the shim and build
    ``lib<hash>.so`` (cached: an unchanged core only converts).  Needs Verilator
    (:func:`gaitcore.cosim.verify.simulators.require`)."""
    simulators.require("verilator")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    v_path, j_path = write_core(component, simulators.TOPLEVEL, folder, simulators.TOPLEVEL)
    port_map = json.loads(Path(j_path).read_text())
    top = registered_reset(v_path)
    shim = folder / "shim.cpp"
    text = shim_source(port_map)
    if not (shim.is_file() and shim.read_text() == text):
        atomic_write_text(shim, text)
    args = [*VERILATOR_WAIVERS, *OPTIONS]
    key = _key([top, shim], args)
    lib = folder / f"lib{key[:16]}.so"
    if lib.is_file():
        return Library(lib, port_map, time.perf_counter() - t0, True)
    mdir = folder / "obj"
    cmd = ["verilator", "--cc", str(top), "--top-module", simulators.TOPLEVEL,
           "--prefix", "Vdut", "--Mdir", str(mdir), *args,
           "-CFLAGS", "-fPIC", "-LDFLAGS", "-shared -Wl,-Bsymbolic",
           "--exe", str(shim), "--build", "-j", str(max(1, os.cpu_count() or 1)),
           "-o", lib.name]
    log = folder / "build.log"
    with simulators.verilator_make_env(), open(log, "w") as out:
        done = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT)
    if done.returncode != 0 or not (mdir / lib.name).is_file():
        raise RuntimeError(f"{what}verilator library build of {top} failed (exit "
                           f"{done.returncode}); see {log}")
    tmp = lib.with_suffix(".so.tmp")
    shutil.copyfile(mdir / lib.name, tmp)
    os.replace(tmp, lib)
    return Library(lib, port_map, time.perf_counter() - t0, False)


_U32P = ctypes.POINTER(ctypes.c_uint32)


def _load(path: Path):
    lib = ctypes.CDLL(str(path))
    vp, i64, c_int = ctypes.c_void_p, ctypes.c_int64, ctypes.c_int
    for name, res, args in (("gc_new", vp, []), ("gc_free", None, [vp]),
                            ("gc_now", ctypes.c_uint64, [vp]), ("gc_eval", None, [vp]),
                            ("gc_clock", None, [vp, i64]),
                            ("gc_set", None, [vp, c_int, _U32P]),
                            ("gc_get", None, [vp, c_int, _U32P]),
                            ("gc_put", i64, [vp, c_int, c_int, c_int, _U32P, i64]),
                            ("gc_take", i64, [vp, c_int, c_int, c_int, _U32P, i64])):
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    return lib


class VerilatedCore:
    """One instance of a built core.

    Ports are read and written as unsigned ints by name; time is counted in clocks
    (:meth:`now`).  ``max_clocks`` bounds every transaction: a core that never takes or
    offers a word raises :class:`TransactionTimeout` naming the stream.
    """

    def __init__(self, library: Library, max_clocks: int = 1_000_000):
        self.library = library
        self.max_clocks = int(max_clocks)
        self._lib = _load(library.path)
        self._h = self._lib.gc_new()
        self._index, self._words, self._width = {}, {}, {}
        for i, p in enumerate(library.port_map["ports"]):
            self._index[p["name"]] = i
            self._width[p["name"]] = int(p["width"])
            self._words[p["name"]] = (ctypes.c_uint32 * max(2, (int(p["width"]) + 31) // 32))()
        self._streams = {}
        for p in library.port_map["ports"]:
            s = p.get("stream")
            if s and p.get("role") == "payload":
                self._streams[s] = tuple(self._index[f"{s}__{r}"]
                                         for r in ("valid", "ready", "payload"))

    def close(self) -> None:
        if self._h:
            self._lib.gc_free(self._h)
            self._h = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _port(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ValueError(f"port must be one of {', '.join(self._index)}, got "
                             f"{name!r}") from None

    def _buf(self, name: str, value: int):
        buf = self._words[name]
        width = self._width[name]
        value = int(value) & ((1 << width) - 1)
        ctypes.memmove(buf, value.to_bytes(ctypes.sizeof(buf), "little"), ctypes.sizeof(buf))
        return buf

    def set(self, name: str, value: int) -> None:
        """Hold input ``name`` at ``value`` (masked to its width), from the next edge."""
        self._lib.gc_set(self._h, self._port(name), self._buf(name, value))

    def get(self, name: str) -> int:
        """The port as it stands (outputs as of the last :meth:`eval` or edge)."""
        buf = self._words[name]
        self._lib.gc_get(self._h, self._port(name), buf)
        return int.from_bytes(bytes(buf), "little") & ((1 << self._width[name]) - 1)

    def eval(self) -> None:
        """Settle the combinational logic after input changes."""
        self._lib.gc_eval(self._h)

    def clock(self, n: int = 1) -> None:
        """``n`` clocks (rising and falling edge each)."""
        self._lib.gc_clock(self._h, int(n))

    def now(self) -> int:
        """Clocks so far."""
        return int(self._lib.gc_now(self._h))

    def reset(self, cycles: int) -> None:
        """``rst`` at the port for ``cycles`` edges, then one clock out of reset at the
        core: the wrapper's register holds the core in reset one edge longer, so it is in
        reset for ``cycles + 1`` edges and has run one clock when this returns."""
        self.set("rst", 1)
        self.clock(cycles)
        self.set("rst", 0)
        self.clock(2)

    def _stream(self, name: str):
        try:
            return self._streams[name]
        except KeyError:
            raise ValueError(f"stream must be one of {', '.join(self._streams)}, got "
                             f"{name!r}") from None

    def put(self, stream: str, bits: int) -> int:
        """Offer ``bits`` on sink ``stream`` until the core takes it; return the clocks."""
        valid, ready, payload = self._stream(stream)
        n = self._lib.gc_put(self._h, valid, ready, payload,
                             self._buf(f"{stream}__payload", bits), self.max_clocks)
        if n < 0:
            raise TransactionTimeout(f"the core did not take a word on {stream!r} within "
                                     f"{self.max_clocks} clocks")
        return n

    def take(self, stream: str) -> int:
        """Be ready on source ``stream`` until the core offers a word; return its bits."""
        valid, ready, payload = self._stream(stream)
        name = f"{stream}__payload"
        buf = self._words[name]
        n = self._lib.gc_take(self._h, valid, ready, payload, buf, self.max_clocks)
        if n < 0:
            raise TransactionTimeout(f"the core offered no word on {stream!r} within "
                                     f"{self.max_clocks} clocks")
        return int.from_bytes(bytes(buf), "little") & ((1 << self._width[name]) - 1)
