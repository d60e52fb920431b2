"""``gaitcore bench cordic``: accuracy, latency, throughput and simulator speed of the CORDIC.

* Accuracy comes from the bit-true model over >= 100,000 inputs per mode
  (:mod:`gaitcore.golden.cordic_accuracy`); the harness proves the hardware equals it.
* Latency and results per clock are measured on the Amaranth simulator for both
  architectures: a burst of operands with the output always ready.
* Simulation speed (``sim_cycles_per_s``) is one and the same stream testbench (random
  operands and stalls, full scoreboard) run on the Amaranth simulator, Icarus and Verilator,
  side by side in this run; it counts clock cycles per wall-clock second of the simulation
  (Verilog builds excluded).
"""

from __future__ import annotations

import math
import shutil

import numpy as np
from amaranth.sim import Simulator

from gaitcore.cosim.verify import harness
from gaitcore.cosim.verify.harness import StreamCase
from gaitcore.golden.cordic import DEFAULT_CONFIG, CordicConfig, Mode, cordic_bittrue
from gaitcore.golden.cordic_accuracy import measure
from gaitcore.hdl.cordic import ARCHS, Cordic
from gaitcore.plots import pyplot, save_png


def configure(parser):
    parser.add_argument("--samples", type=int, default=100_000,
                        help="random inputs per mode for the accuracy figures (default 100000)")
    parser.add_argument("--transactions", type=int, default=2000,
                        help="transactions in the simulator-speed testbench (default 2000)")
    parser.add_argument("--plot", metavar="FILE",
                        help="also plot the error against the number of iterations to FILE")
    parser.add_argument("--simulators", default="amaranth,icarus,verilator",
                        help="simulators for sim_cycles_per_s (comma separated)")


def measure_timing(cfg: CordicConfig, arch: str, burst: int = 64) -> dict:
    """Latency and results per clock of the core, measured in the Amaranth simulator."""

    dut = Cordic(cfg, arch=arch)
    accepts, results = [], []

    async def clock_counter(ctx):
        cycle = 0
        while True:
            _, _, i_fire, o_fire = await ctx.tick().sample(
                dut.i.valid & dut.i.ready, dut.o.valid & dut.o.ready)
            if i_fire:
                accepts.append(cycle)
            if o_fire:
                results.append(cycle)
            cycle += 1

    async def driver(ctx):
        ctx.set(dut.o.ready, 1)
        ctx.set(dut.i.valid, 1)
        ctx.set(dut.i.payload, {"mode": int(Mode.VECTOR), "x": 1000, "y": 300, "z": 0})
        while len(accepts) < burst:
            await ctx.tick()
        ctx.set(dut.i.valid, 0)
        while len(results) < burst:
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_process(clock_counter)
    sim.add_testbench(driver)
    sim.run()
    latency = results[0] - accepts[0]
    span = results[burst - 1] - results[0]
    return {"latency_cycles": latency,
            "results_per_clock": (burst - 1) / span if span else 1.0,
            "interval_cycles": span / (burst - 1)}


def error_vs_iterations(width: int, samples: int) -> list[dict]:
    rows = []
    for n in range(8, width + 1, 2):
        cfg = CordicConfig(width=width, iterations=n, angle_width=max(24, n + 2))
        f = measure(cfg, n=samples, seed=3)
        rows.append({"iterations": n, **{k: f[k] for k in (
            "atan2_max_err_deg", "magnitude_max_rel_err", "sincos_max_abs_err",
            "div_max_rel_err")}})
    return rows


def plot_iterations(rows: list[dict], path: str) -> None:
    plt = pyplot()

    it = [r["iterations"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.semilogy(it, [math.radians(r["atan2_max_err_deg"]) for r in rows], "o-",
                label="atan2 max error (rad), |v| >= FS/64")
    ax.semilogy(it, [r["magnitude_max_rel_err"] for r in rows], "s-",
                label="magnitude max rel. error, |v| >= FS/100")
    ax.semilogy(it, [r["sincos_max_abs_err"] for r in rows], "^-", label="sin/cos max abs. error")
    ax.semilogy(it, [r["div_max_rel_err"] for r in rows], "d-",
                label="division max rel. error, 2^-5 <= |q| < 2")
    ax.axhline(2 ** -14, color="grey", ls="--", lw=0.8)
    ax.text(it[0], 2 ** -14 * 1.3, "2^-14", color="grey", fontsize=8)
    ax.set_xlabel("iterations (width 24 bits)")
    ax.set_ylabel("error")
    ax.set_title("CORDIC error against iterations (bit-true model = hardware)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_png(fig, path)


def _speed_case(cfg: CordicConfig, n: int, seed: int = 11):
    rng = np.random.default_rng(seed)
    f, a = cfg.data_in, cfg.angle
    modes = rng.integers(0, 3, n)
    x = rng.integers(f.min_int, f.max_int + 1, n)
    y = rng.integers(f.min_int, f.max_int + 1, n)
    z = rng.integers(a.min_int, a.max_int + 1, n)
    xo, yo, zo = cordic_bittrue(cfg, modes, x, y, z)
    inputs = [{"mode": int(m), "x": int(p), "y": int(q), "z": int(r)}
              for m, p, q, r in zip(modes, x, y, z)]
    expected = [{"x": int(p), "y": int(q), "z": int(r)} for p, q, r in zip(xo, yo, zo)]
    return StreamCase(name=f"bench_cordic_{n}", make_core=lambda: Cordic(cfg, "pipelined"),
                      inputs=inputs, expected=expected)


def sim_speed(cfg: CordicConfig, simulators: list[str], n: int) -> dict:
    out = {}
    case = _speed_case(cfg, n)
    for sim in simulators:
        if sim == "verilator" and shutil.which("verilator") is None:
            out[sim] = None
            print("bench cordic: verilator not on PATH, sim_cycles_per_s.verilator skipped "
                  "(source scripts/env.sh or install gaitcore[verilator])")
            continue
        if sim == "amaranth":
            res = harness.run_amaranth(case, seed=1, in_stall=0.2, out_stall=0.2)
        else:
            res = harness.run_cocotb(case, simulator=sim, seed=1, in_stall=0.2,
                                     out_stall=0.2)
        out[sim] = res.cycles / res.sim_seconds
    return out


def run(args) -> dict:
    cfg = DEFAULT_CONFIG
    samples = 10_000 if args.quick else args.samples
    transactions = 200 if args.quick else args.transactions
    acc = measure(cfg, n=samples, seed=1)
    figures = {
        "config": {"width": cfg.width, "iterations": cfg.iterations,
                   "angle_width": cfg.angle_width, "guard_bits": cfg.guard},
        "atan2_max_err_deg": acc["atan2_max_err_deg"],
        "magnitude_max_rel_err": acc["magnitude_max_rel_err"],
        "sincos_max_abs_err": acc["sincos_max_abs_err"],
        "div_max_rel_err": acc["div_max_rel_err"],
        "div_range": acc["div_range"],
        "atan2_bands": acc["atan2_bands"],
        "samples": acc["samples"],
        "targets": {"atan2_max_err_deg": 0.002, "magnitude_max_rel_err": 2 ** -14,
                    "sincos_max_abs_err": 2 ** -14, "div_max_rel_err": 2 ** -13},
    }
    figures["arch"] = {arch: measure_timing(cfg, arch) for arch in ARCHS}
    sims = [s.strip() for s in args.simulators.split(",") if s.strip()]
    figures["sim_cycles_per_s"] = sim_speed(cfg, sims, transactions)
    if args.plot:
        rows = error_vs_iterations(cfg.width, 5_000 if args.quick else 20_000)
        plot_iterations(rows, args.plot)
        figures["error_vs_iterations"] = rows
    return figures
