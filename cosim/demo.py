"""``gaitcore demo``: the main job of the README's first command.

Until the closed loop lands it generates the Verilog of every core with its port map, runs
the CORDIC benchmark, plots the CORDIC error against iterations and writes a report, all
under the run folder.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from gaitcore.files import atomic_write_json, atomic_write_text, ensure_out_dir


def configure(parser):
    parser.add_argument("--out", default="runs/demo", help="run folder (default runs/demo)")
    parser.add_argument("--quick", action="store_true", help="fewer samples")


def run(args) -> int:
    from gaitcore.cosim import bench_cordic
    from gaitcore.cosim.verilog import write_cores
    from gaitcore.hdl.registry import CORES

    out = ensure_out_dir(args.out)
    vdir = out / "verilog"
    print(f"[1/3] Verilog for {len(CORES)} cores -> {vdir}")
    written = write_cores(vdir, list(CORES))
    print("[2/3] CORDIC benchmark (accuracy on >= 100,000 inputs per mode, latency, "
          "simulator speed)")
    ns = argparse.Namespace(quick=args.quick, samples=100_000, transactions=2000,
                            plot=str(out / "cordic_error_vs_iterations.png"),
                            simulators="amaranth,icarus,verilator")
    figures = bench_cordic.run(ns)
    atomic_write_json(out / "cordic.json", figures)
    print("[3/3] report")
    report = cordic_report(figures, [Path(p).name for p in written])
    atomic_write_text(out / "report.md", report)
    print(report)
    print(f"wrote {out}/report.md, {out}/cordic.json, {out}/cordic_error_vs_iterations.png")
    return 0


def cordic_report(f: dict, files: list[str]) -> str:
    t = f["targets"]

    def row(key, fmt):
        ok = "yes" if f[key] <= t[key] else "NO"
        return f"| `{key}` | {f[key]:{fmt}} | {t[key]:{fmt}} | {ok} |"

    lines = [
        "# gaitcore demo report", "",
        "## CORDIC engine (default configuration)", "",
        f"Configuration: {json.dumps(f['config'])}; samples per mode: "
        f"{json.dumps(f['samples'])}.", "",
        "| figure | measured | target | met |", "|---|---|---|---|",
        row("atan2_max_err_deg", ".3g"), row("magnitude_max_rel_err", ".3g"),
        row("sincos_max_abs_err", ".3g"), row("div_max_rel_err", ".3g"), "",
        "| architecture | latency (cycles) | results per clock |", "|---|---|---|",
    ]
    for arch, a in f["arch"].items():
        lines.append(f"| {arch} | {a['latency_cycles']} | {a['results_per_clock']:.4f} |")
    lines += ["", "| simulator | cycles per second |", "|---|---|"]
    for sim, v in f["sim_cycles_per_s"].items():
        lines.append(f"| {sim} | {'not installed' if v is None else f'{v:,.0f}'} |")
    lines += ["", "## Verilog", "", "Written to `verilog/`: " + ", ".join(sorted(files)), ""]
    return "\n".join(lines)
