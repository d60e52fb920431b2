"""The ``gaitcore`` command line: one entry point, one subcommand per job.

Each subcommand lives in its own module of :mod:`gaitcore.commands`, which provides
``configure(parser)`` and ``run(args) -> int``; the module is imported only when its
subcommand runs (by name, below), so ``--help`` stays fast and a missing optional tool only
affects the command that needs it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from importlib import metadata

# name -> (module, one-line help, longer description)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "demo": (
        "gaitcore.commands.demo",
        "the main job: build, check and report into a run folder",
        "Run the main job of the README's first command and write its plots and report "
        "under --out.",
    ),
    "train": (
        "gaitcore.commands.train",
        "learn to walk straight: Q-learning in closed loop with the MuJoCo humanoid",
        "Train the controller on the simulated training platform: the bit-true or float "
        "model, or the core itself learning in the loop (Amaranth simulator, Icarus, "
        "Verilator), held to the bit-true model at every tick. Writes per-episode metrics "
        "(JSON, CSV), walking-path plots by stage, learning curves, a Q-table heat map, "
        "the Q-table as CSV and report.md under "
        "--out; checkpoints after every episode, --resume continues an interrupted run. "
        "The settings: a preset (by default results, the protocol of docs/results.md), "
        "then a TOML --config file, then the flags; run.toml in the run folder repeats "
        "the run.",
    ),
    "verilog": (
        "gaitcore.commands.verilog",
        "write Verilog and a JSON port map for each core",
        "Convert cores to Verilog with stable module and port names. For each core CORE, "
        "writes DIR/CORE.v and DIR/CORE.json (ports, widths, fixed-point formats, units, "
        "handshake and latency). With no CORE, writes every core.",
    ),
    "bench": (
        "gaitcore.commands.bench",
        "run a benchmark and report its figures (optionally as JSON)",
        "Measure accuracy, latency, throughput and simulation speed of a part of the "
        "project. `gaitcore bench --list` shows the benchmarks.",
    ),
    "plot": (
        "gaitcore.commands.plot",
        "draw figures (PNG) and write their data (JSON/CSV)",
        "Draw a figure of one part of the project: `gaitcore plot TARGET --out DIR`. "
        "`gaitcore plot --help` lists the targets; each has its own --help.",
    ),
    "synth": (
        "gaitcore.commands.synth",
        "area and fmax of cores on the open ECP5 flow (Yosys + nextpnr)",
        "Synthesise cores with Yosys synth_ecp5 and place and route them with nextpnr-ecp5 "
        "(LFE5U-25F, CABGA256, speed 6, 100 MHz by default; out of context). Prints a "
        "table of LUT4, FF, CCU2C, MULT18X18D, DP16KD and fmax; --json FILE writes it.",
    ),
    "formats": (
        "gaitcore.commands.formats",
        "list every fixed-point format of the project",
        "Print the table of fixed-point formats (the source of docs/fixed-point.md), "
        "or write it as Markdown with --markdown FILE.",
    ),
    "ik": (
        "gaitcore.commands.ik",
        "joint angles and servo goals of one leg for an ankle target",
        "Solve the leg inverse kinematics (docs/ik.md) for the ankle position LX LY LZ "
        "relative to the hip (LZ downwards) and print the six joint angles, the servo "
        "goal positions, the reach flag and the forward-kinematics check as JSON. A target "
        "out of reach or with LZ below 2**-6 m is saturated as the models do (flagged, with "
        "a note).",
    ),
    "render": (
        "gaitcore.commands.render",
        "film an episode of the training platform offscreen (MP4)",
        "Film one episode offscreen: the field with its grid and regions, the gantry and "
        "its rope, the robot walking from the start cell until target, danger or a fall, "
        "then the platform lifting it, carrying it back and lowering it. Writes FILE.mp4, "
        "FILE.json (outcome and platform events) and optionally a still PNG.",
    ),
    "walk": (
        "gaitcore.commands.walk",
        "walk a learned policy with the hardware (or a model) driving the robot",
        "Hardware in the loop: the controller core (Amaranth simulator, or its Verilog on "
        "Icarus or Verilator) or a model runs a Q-table (--qtable, from `gaitcore train`) "
        "and drives the MuJoCo humanoid on the training platform. Writes walk.json, "
        "walk.csv, the paths plot and, with --video, a film of the walk.",
    ),
    "baseline": (
        "gaitcore.commands.baseline",
        "deep-RL baseline: SB3 PPO or DQN on the Gymnasium environment",
        "Train Stable-Baselines3 PPO or DQN on gaitcore/StraightWalk-v0 (the documented "
        "protocol's task) for a budget of strides, evaluate the greedy policy periodically "
        "and report its success beside the strides the tabular learner needed. Writes "
        "curve.json/csv, evaluation and training episodes, summary.json, learning_curve.png "
        "and report.md under --out; checkpoints after every evaluation, --resume continues.",
    ),
    "drift": (
        "gaitcore.commands.drift",
        "walk robot instances untrained (phi = 0) and plot their drift",
        "Seeded open-loop walks of the MuJoCo robot from the start cell towards the target "
        "line, alone on a flat floor. Writes DIR/walk.json, DIR/walk.csv (distance walked, "
        "falls, sideways offset per run) and DIR/drift.png (top view of every path).",
    ),
    "trim": (
        "gaitcore.commands.trim",
        "measure a robot's turning trim and print the action table centred on it",
        "Walk the robot open loop with constant phi -7, 0 and +7 from the start cell, fit "
        "its turn rate against phi, and round the phi of a straight walk to whole degrees "
        "(the trim). Writes DIR/trim.json and DIR/trim.png and prints gaitcore train's "
        "--actions for paper 000's nine actions around the trim.",
    ),
    "push": (
        "gaitcore.commands.push",
        "paper 002's push recovery: the balance learner in closed loop, pushed from behind",
        "Walk the MuJoCo humanoid in place with the LWPR balance function setting each "
        "step's stride from the torso IMU's pitch, push it from behind twice (14 and 24 s "
        "by default), learn online from zero, over seeds. Writes runs.json/csv, Fig. 7 and "
        "8 with their numbers, a film of a push, push.json and report.md under --out; "
        "--sweep adds push sizes and phases, untrained against trained.",
    ),
    "push-field": (
        "gaitcore.commands.push_field",
        "paper 002's balance learner walking paper 000's field (a knee-error robot)",
        "Walk a robot on the training field under the platform, episode after episode, "
        "with the LWPR balance learner setting each step's stride from the torso IMU's "
        "pitch, the lateral reflex shifting the waist against the torso's roll, and paper "
        "000's turning learner choosing phi from its learnt Q-table. Writes episodes.csv/"
        "json, field.json, paths.png, distance.png and report.md under --out; checkpoints "
        "after every episode, --resume continues.",
    ),
    "hexapod": ("gaitcore.commands.hexapod", "paper 003's hexapod: its tripod gait figure, open-loop MuJoCo walks, its legs learning to walk", "Draw the tripod gait (`gaitcore hexapod gait --out DIR`), walk hexapod instances open loop and measure speed, drift and heading change (`gaitcore hexapod walk --out DIR`), or train the six leg agents over seeds and evaluate them against baselines (`gaitcore hexapod learn --out DIR`)."),
    "sweep": (
        "gaitcore.commands.sweep",
        "a grid of training runs on a Dask cluster: results table, plots, summary",
        "Run every point of a sweep spec (SPEC.toml: the experiment, its fixed settings and "
        "the grid) as an ordinary run folder under --out, on a local Dask cluster or a "
        "running one (--scheduler), resumable (--resume); writes results.csv, results.json, "
        "summary.json and plots/ (docs/sweeps.md). Exit status 1 if a point failed.",
    ),
}


def package_version() -> str:
    """The installed package's version (its metadata), or ``unknown``."""
    try:
        return metadata.version("gaitcore")
    except metadata.PackageNotFoundError:
        return "unknown"


class UsageError(Exception):
    """Bad input from the user: printed as one clear line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gaitcore",
        description="gaitcore: a learning gait controller for a small humanoid robot, as "
                    "fixed-point hardware. Each subcommand has its own --help.",
    )
    parser.add_argument("--version", action="version",
                        version=f"gaitcore {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_, desc) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=desc)
        p.set_defaults(_module=module)
        p.set_defaults(_configured=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    # Parse the command name first, then let the command's module add its own options.
    if argv and argv[0] in COMMANDS:
        name = argv[0]
        module = importlib.import_module(COMMANDS[name][0])
        sub = argparse.ArgumentParser(prog=f"gaitcore {name}", description=COMMANDS[name][2])
        module.configure(sub)
        args = sub.parse_args(argv[1:])
        try:
            return int(module.run(args) or 0)
        except (UsageError, ValueError, FileNotFoundError, PermissionError,
                NotADirectoryError, IsADirectoryError) as exc:
            print(f"gaitcore {name}: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"gaitcore {name}: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            # The reader went away (`gaitcore ik ... | head`): nothing more to say.
            sys.stdout = open(os.devnull, "w")
            return 141
    parser.parse_args(argv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
