"""The one way a core is simulated: in the Amaranth simulator (:func:`simulate`), or as
generated Verilog built and run under cocotb (Icarus Verilog, Verilator).

Every cocotb run of the project goes through here: the stream harness
(:mod:`.harness`), the oscillator and learner benches (:mod:`.oscillator`, :mod:`.learner`)
and the closed loop (:mod:`gaitcore.cosim.loop.cocotb_run`).  This module is the one place
that knows

* which simulators there are and how a missing one is reported (:func:`require`);
* what each simulator needs of Amaranth's Verilog: Icarus the time-zero copy
  (:func:`icarus_time_zero`), Verilator the project's waivers
  (:data:`gaitcore.cosim.rtl.verilog.VERILATOR_WAIVERS`) and the PCH make fix
  (:func:`verilator_make_env`);
* where builds live (:func:`build_root`, :func:`case_dir`), how two sessions share a build
  folder (:func:`folder_lock`), and that an unchanged ``.v`` is not rebuilt;
* the cocotb runner's settings (``timescale``, VCD rather than FST from Icarus).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from amaranth.lib import wiring
from amaranth.sim import Simulator
from cocotb_tools.runner import Icarus, Runner, Verilator, get_runner

from gaitcore.cosim.rtl.verilog import VERILATOR_WAIVERS, write_core
from gaitcore.files import atomic_write_text

__all__ = ["simulate", "in_ci", "SIMULATORS", "TOPLEVEL", "TIMESCALE", "CLOCK_NS", "RESET_CYCLES", "Build", "require", "build", "run_test",
           "build_root", "case_dir", "folder_lock", "waves_requested", "icarus_time_zero",
           "verilator_make_env", "clocked_top", "wrap_toplevel", "BUILD_STAMP"]

#: The cocotb simulators the project runs on.
SIMULATORS = ("icarus", "verilator")
#: Toplevel module name of every Verilog built for cocotb.
TOPLEVEL = "dut"
#: cocotb time unit and precision of every build and run.
TIMESCALE = ("1ns", "1ps")
#: Clock period of every cocotb bench (ns).
CLOCK_NS = 10
#: Clocks of reset at the start of every cocotb bench.
RESET_CYCLES = 3

_EXECUTABLE = {"icarus": "iverilog", "verilator": "verilator"}
_NAME = {"icarus": "Icarus Verilog", "verilator": "Verilator"}
#: File in a build folder naming the hash of what was built (:func:`build` skips the
#: simulator's build when it matches).
BUILD_STAMP = "build.stamp"
#: Marks the skip of a cocotb test for a missing simulator (the test summary counts them).
MISSING = "is not on PATH"


def in_ci() -> bool:
    """True under continuous integration (``CI`` set to ``true`` or ``1``, as CI services
    and ``.ci/run`` do): there every simulator is required."""
    return os.environ.get("CI", "").lower() in ("true", "1", "yes")


def simulate(design, *testbenches, vcd=None) -> None:
    """Run async ``testbenches`` on ``design`` in the Amaranth simulator, with the clock of
    every bench (:data:`CLOCK_NS`); with ``vcd``, waves go to that file."""
    sim = Simulator(design)
    sim.add_clock(CLOCK_NS * 1e-9)
    for bench in testbenches:
        sim.add_testbench(bench)
    if vcd is None:
        sim.run()
    else:
        with sim.write_vcd(str(vcd)):
            sim.run()


def require(simulator: str) -> None:
    """Check that ``simulator`` is one we run and that its tool is on PATH.

    A missing tool is an error naming it (``ValueError``; the CLI reports it as one line,
    exit 2), also under pytest when :func:`in_ci`; a developer's local pytest run skips the
    test instead, with the reason, and the run's summary line counts those skips.
    """
    if simulator not in SIMULATORS:
        raise ValueError(f"simulator must be one of {', '.join(SIMULATORS)}, got "
                         f"{simulator!r}")
    if available(simulator):
        return
    exe = _EXECUTABLE[simulator]
    reason = (f"{_NAME[simulator]} ({exe}) {MISSING} (Icarus: apt-get install iverilog; "
              f"Verilator: pip install 'gaitcore[verilator]', or . scripts/env.sh)")
    if in_ci():
        raise ValueError(f"{reason}; CI requires every simulator")
    if os.environ.get("PYTEST_CURRENT_TEST"):
        import pytest  # only inside a pytest test, where it is already loaded

        print(f"SKIPPED: {reason}", file=sys.stderr)
        pytest.skip(reason)
    raise ValueError(reason)


def available(simulator: str) -> bool:
    """Whether ``simulator``'s tool can run here (on PATH, or the PyPI Verilator)."""
    exe = _EXECUTABLE[simulator]
    if simulator == "verilator" and shutil.which(exe) is None:
        use_pypi_verilator()
    return shutil.which(exe) is not None


def use_pypi_verilator() -> bool:
    """Put the Verilator of the ``verilator`` PyPI package (``gaitcore[verilator]``) on
    this process's PATH, with its ``VERILATOR_ROOT``, as ``scripts/env.sh`` does for the
    shell; return whether there is one."""
    spec = importlib.util.find_spec("verilator")
    if spec is None or not spec.origin:
        return False
    root = Path(spec.origin).parent
    if not (root / "bin" / "verilator").is_file():
        return False
    os.environ["VERILATOR_ROOT"] = str(root)
    os.environ["PATH"] = f"{root / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"
    return True


def build_root() -> Path:
    """Folder for generated builds and waves: ``$GAITCORE_BUILD_DIR``, else ``build/`` of
    the source checkout (or of the current folder for an installed package)."""
    env = os.environ.get("GAITCORE_BUILD_DIR")
    if env:
        return Path(env).resolve()
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").is_file():
        return checkout / "build"
    return Path.cwd() / "build"


def case_dir(case_name: str, backend: str) -> Path:
    """``build/cosim/<case>/<backend>/``, created."""
    d = build_root() / "cosim" / case_name / backend
    d.mkdir(parents=True, exist_ok=True)
    return d


def waves_requested() -> bool:
    """True when ``GAITCORE_WAVES=1`` (record waves on every run, not only on failure)."""
    return os.environ.get("GAITCORE_WAVES", "") not in ("", "0")


@contextlib.contextmanager
def folder_lock(folder: Path):
    """Hold ``folder`` for this process: two test sessions on one checkout may build and run
    the same case, one at a time."""
    with open(Path(folder) / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


@contextlib.contextmanager
def verilator_make_env():
    """Build environment for Verilator's generated Makefile.

    The PyPI Verilator's ``verilated.mk`` leaves ``CFG_CXXFLAGS_PCH_I`` empty, so as soon as
    a design is large enough for Verilator to precompile a header, the compile rule passes
    the header's name to the compiler as a bare file and the build fails ("linker input file
    not found").  A variable definition in ``MAKEFLAGS`` acts as one on make's command line
    and overrides the Makefile's empty value with GCC's ``-include``.

    Where ``ccache`` is on the PATH (``make tools`` installs it when it can) and the user
    set no ``OBJCACHE`` of their own, the compiler runs under it (``OBJCACHE=ccache``,
    the Makefile's own hook): Verilator's runtime, about 16 s of compiling a build, and the
    model of a core built before under another name come from the cache.
    ``GAITCORE_CCACHE=0`` turns it off.
    """
    saved = {k: os.environ.get(k) for k in ("MAKEFLAGS", "OBJCACHE")}
    fix = "CFG_CXXFLAGS_PCH_I=-include"
    old = saved["MAKEFLAGS"]
    os.environ["MAKEFLAGS"] = f"{old} {fix}" if old else fix
    if (saved["OBJCACHE"] is None and os.environ.get("GAITCORE_CCACHE", "1") != "0"
            and shutil.which("ccache")):
        os.environ["OBJCACHE"] = "ccache"
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def icarus_time_zero(v_path) -> Path:
    """A copy of the Verilog (``<name>_icarus.v``) whose ``always @*`` blocks all run once
    before the first clock edge.

    Yosys makes every combinational block read a dummy register initialised to 0 so that it
    runs at time zero; Icarus applies declaration initialisers before the blocks wait, so an
    output that depends only on registers still at their initial value stays X.  Changing
    every module's dummy at 1 ns wakes every block.
    """
    v_path = Path(v_path)
    text = v_path.read_text()
    fixed = re.sub(r"(reg (\\\$auto\$verilog_backend\S*)\s*= 0;)",
                   lambda mt: f"{mt.group(1)}\n  initial #1 {mt.group(2)} = 1;", text)
    out = v_path.with_name(f"{v_path.stem}_icarus.v")
    if not (out.is_file() and out.read_text() == fixed):
        atomic_write_text(out, fixed)
    return out


def wrap_toplevel(v_path, suffix: str, *, inner: tuple[str, ...] = (), body: tuple[str, ...],
                  connect=None, needs: tuple[str, ...] = (), toplevel: str = TOPLEVEL) -> Path:
    """A copy of the Verilog (``<name>_<suffix>.v``) whose toplevel ``toplevel`` becomes
    module ``<toplevel>_core`` inside a wrapper of the old name.

    The wrapper has the core's ports except ``inner`` (signals it makes itself in ``body``,
    its lines of Verilog); ``connect(port)`` names what drives each core port (default:
    the wrapper's signal of the same name); ``needs`` are ports ``body`` reads, which the
    core must have.  A copy whose text is unchanged is not rewritten.
    """
    v_path = Path(v_path)
    text = v_path.read_text()
    head = re.search(rf"^module {toplevel}\((.*?)\);\n(.*?)^endmodule", text, re.S | re.M)
    if head is None:
        raise ValueError(f"{v_path}: no module {toplevel}")
    ports = [p.strip() for p in head.group(1).split(",")]
    for name in (*inner, *needs):
        if name not in ports:
            raise ValueError(f"{v_path}: module {toplevel} has no {name} port")
    decls = [ln for ln in head.group(2).splitlines()
             if re.match(r"\s*(input|output)\b", ln)
             and not any(re.search(rf"\b{n};", ln) for n in inner)]
    outer = [p for p in ports if p not in inner]
    connect = connect or (lambda port: port)
    wrapper = "\n".join([
        f"module {toplevel}({', '.join(outer)});", *decls, *body,
        f"  {toplevel}_core core ({', '.join(f'.{p}({connect(p)})' for p in ports)});",
        "endmodule", ""])
    core = text[:head.start()] + f"module {toplevel}_core(" + text[head.start(1):]
    out = v_path.with_name(f"{v_path.stem}_{suffix}.v")
    fixed = core + "\n" + wrapper
    if not (out.is_file() and out.read_text() == fixed):
        atomic_write_text(out, fixed)
    return out


def clocked_top(v_path) -> Path:
    """A copy of the Verilog (``<name>_clocked.v``) whose toplevel :data:`TOPLEVEL` runs its
    own clock: the core becomes module ``<TOPLEVEL>_core`` and a wrapper of that name drives
    its ``clk`` from ``always #(CLOCK_NS/2)`` (``clk`` stays visible as the wrapper's
    signal, so cocotb waits on its edges but never drives it).

    The simulator then toggles the clock itself, with no VPI write and no callback into
    the cocotb scheduler per edge (Verilator needs ``--timing`` for the delay).
    """
    half = CLOCK_NS / 2
    return wrap_toplevel(v_path, "clocked", inner=("clk",),
                         body=("  reg clk = 1'b0;", f"  always #{half:g} clk = ~clk;"))


class _IcarusVcd(Icarus):
    """Icarus writing VCD rather than FST, so every backend leaves the same format."""

    def _test_command(self):
        return [["-vcd" if a == "-fst" else a for a in cmd] for cmd in super()._test_command()]


class _VerilatorPorts(Verilator):
    """Verilator with only the toplevel module's own signals visible to VPI.

    The cocotb runner passes ``--public-flat-rw``, which keeps every signal of every
    submodule public and stops Verilator from optimising through them (the controller's
    model then runs about 3x slower).  Here a control file makes the toplevel's ports and
    signals public instead; cocotb reaches nothing below them.
    """

    def _build_command(self):
        cmds = super()._build_command()
        vlt = self.build_dir / "ports.vlt"
        atomic_write_text(vlt, f'`verilator_config\npublic_flat_rw -module "{TOPLEVEL}" '
                               f'-var "*"\n')
        cmds[0] = [a for a in cmds[0] if a != "--public-flat-rw"]
        cmds[0].insert(-1, str(vlt))
        return cmds


def _build_key(simulator: str, sources, args, waves: bool, ports_only: bool) -> str:
    """Hash of everything a build depends on: the sources' text, the arguments, the tools."""
    h = hashlib.sha256()
    tool = shutil.which(_EXECUTABLE[simulator]) or ""
    h.update(repr((simulator, list(args), waves, ports_only, tool,
                   os.environ.get("VERILATOR_ROOT", ""))).encode())
    for src in sources:
        h.update(Path(src).read_bytes())
    return h.hexdigest()


@dataclass(frozen=True)
class Build:
    """A core built for one simulator: its runner, folder, Verilog and port map."""

    simulator: str
    runner: Runner
    folder: Path
    verilog: Path
    port_map: Path


def build(component: wiring.Component, simulator: str, folder, *, waves: bool = False,
          verilator_args: tuple = (), what: str = "", ports_only: bool = False,
          own_clock: bool = False) -> Build:
    """Write ``component``'s Verilog into ``folder`` as module :data:`TOPLEVEL` and build it.

    ``waves`` compiles wave support in (dumping is switched on per run by
    :func:`run_test`); ``verilator_args`` are added to the waivers; ``what`` prefixes the
    error of a failed build.  ``ports_only`` (Verilator) keeps only the toplevel's own
    signals visible to cocotb, so that Verilator optimises everything below.  ``own_clock``
    builds :func:`clocked_top`: the simulator runs the clock, cocotb must not.  Checks the
    simulator first (:func:`require`).

    The build is cached by the hash of the Verilog, the arguments and the tool
    (:data:`BUILD_STAMP` in ``folder``): an unchanged design is not built again.
    """
    require(simulator)
    folder = Path(folder)
    v_path, j_path = write_core(component, TOPLEVEL, folder, TOPLEVEL)
    if simulator == "icarus":
        v_path = icarus_time_zero(v_path)
    if own_clock:
        v_path = clocked_top(v_path)
    if simulator == "icarus":
        runner = _IcarusVcd()
    else:
        runner = _VerilatorPorts() if ports_only else get_runner(simulator)
    # The PyPI Verilator's verilated.mk leaves CFG_CXXFLAGS_COROUTINES empty.
    timing = ("--timing", "-CFLAGS", "-fcoroutines") if own_clock else ()
    args = ([*VERILATOR_WAIVERS, *timing, *verilator_args] if simulator == "verilator"
            else [])
    key = _build_key(simulator, [v_path], args, waves, ports_only)
    stamp = folder / BUILD_STAMP
    product = folder / ("sim.vvp" if simulator == "icarus" else TOPLEVEL)
    if product.is_file() and stamp.is_file() and stamp.read_text() == key:
        return Build(simulator, runner, folder, v_path, j_path)
    stamp.unlink(missing_ok=True)
    try:
        with verilator_make_env():
            runner.build(sources=[v_path], hdl_toplevel=TOPLEVEL, build_dir=folder,
                         timescale=TIMESCALE, waves=waves, log_file=folder / "build.log",
                         build_args=args, always=True)
    except (subprocess.CalledProcessError, SystemExit, RuntimeError) as exc:
        raise RuntimeError(f"{what}{simulator} build of {v_path} failed ({exc}); see "
                           f"{folder / 'build.log'}") from None
    atomic_write_text(stamp, key)
    return Build(simulator, runner, folder, v_path, j_path)


def run_test(built: Build, test_module: str, env: dict, *, log_name: str = "sim.log",
             waves_to: Path | None = None) -> Path:
    """Run the cocotb test module ``test_module`` on a build; return the log's path.

    ``env`` is added to the simulator's environment (the case or job file the test reads),
    which is otherwise this process's: a ``MUJOCO_GL`` the user set, or none, and the display
    reach the plant as they are, so it renders as it would here (:mod:`gaitcore.sim.offscreen`).
    ``waves_to`` dumps waves to that file.  A failing cocotb test is not an exception here: each test writes its own result
    file, which the caller reads (and whose absence it reports with the log).
    """
    args = {}
    if waves_to is not None:
        args = ({"plusargs": [f"+dumpfile_path={waves_to}"]} if built.simulator == "icarus"
                else {"test_args": ["--trace-file", str(waves_to)]})
    log = built.folder / log_name
    try:
        built.runner.test(test_module=test_module, hdl_toplevel=TOPLEVEL,
                          hdl_toplevel_lang="verilog",
                          test_dir=built.folder, build_dir=built.folder, extra_env=env,
                          waves=waves_to is not None, timescale=TIMESCALE, log_file=log,
                          **args)
    except SystemExit:
        pass  # a failed cocotb test: the reasons are in the test's result file
    return log
