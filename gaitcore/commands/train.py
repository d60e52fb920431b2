"""``gaitcore train``: Q-learning to walk straight, in closed loop with the MuJoCo humanoid.

The settings come from a preset, a TOML config file and the flags, in that order
(:mod:`gaitcore.cosim.experiments.straight_walk.config`); the run folder, its checkpoints
and its report: :mod:`gaitcore.cosim.experiments.straight_walk.train`.
"""

from __future__ import annotations

import argparse
import textwrap

from gaitcore.cosim.experiments.straight_walk.config import OPTIONS, read_config, resolve
from gaitcore.cosim.experiments.straight_walk.settings import (
    ALGORITHMS, DEFAULT_PRESET, MAX_EPISODES, PRESETS, RANGES, STATES, TRACKINGS)
from gaitcore.cosim.experiments.straight_walk.train import train
from gaitcore.cosim.experiments.straight_walk.trim import measure_trim, write_trim
from gaitcore.cosim.loop.ports import BACKENDS

__all__ = ["configure", "run", "flags_of", "Degrees"]

#: The option of each settings key.
OPTIONS_BY_KEY = {o.key: o.name for o in OPTIONS.values() if o.key}
#: What each preset is, for --help.
PRESET_HELP = {
    "results": "the protocol of docs/results.md, whose final stage meets the goals",
    "first-protocol": "docs/results.md's first protocol, kept for comparison (the defaults "
                      "of gaitcore train before the presets, but for --no-carry-back)",
}


class _Formatter(argparse.HelpFormatter):
    """Wraps each line of the description and epilog on its own (the preset list), and
    never inside a hyphenated name (``first-protocol``, ``--epsilon-final``)."""

    def _split_lines(self, text, width):
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)

    def _fill_text(self, text, width, indent):
        return "\n".join(super(_Formatter, self)._fill_text(line, width, indent)
                         for line in text.splitlines())


def _shown(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return " ".join(f"{v:g}" for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _default(key: str) -> str:
    """The default of a setting, as the presets set it."""
    values = {name: p[key] for name, p in PRESETS.items()}
    if len({repr(v) for v in values.values()}) == 1:
        return f"default {_shown(values[DEFAULT_PRESET])}, every preset"
    others = "; ".join(f"{n}: {_shown(v)}" for n, v in values.items() if n != DEFAULT_PRESET)
    return f"default {_shown(values[DEFAULT_PRESET])}: preset {DEFAULT_PRESET}; {others}"


def _epilog() -> str:
    lines = ["presets (--preset; explicit flags and --config values override them):"]
    for name, preset in PRESETS.items():
        lines.append(f"  {name}{' (default)' if name == DEFAULT_PRESET else ''}: "
                     f"{PRESET_HELP[name]}: " + ", ".join(
                         f"{OPTIONS_BY_KEY[k]} {_shown(v)}" for k, v in preset.items()))
    lines.append("--config FILE.toml: the options as TOML keys (long names, underscores: "
                 "episodes = 300, algorithm = \"watkins\", target_band = [51, 68], "
                 "carry_back = false; paths, as out and robot, from the working folder); "
                 "every run folder holds its run.toml, which repeats the run.")
    return "\n".join(lines)



def _range(key: str) -> str:
    lo, hi = RANGES[key]
    return f"in [{lo}, {hi}]"


def configure(parser):
    parser.formatter_class = _Formatter
    parser.epilog = _epilog()
    parser.add_argument("--episodes", type=int,
                        help=f"episodes to run in all, 1..{MAX_EPISODES} (required, as a "
                             f"flag or in --config; default on --resume: the run's run.toml)")
    parser.add_argument("--out", help="run folder, e.g. runs/NAME (required, as a flag or in "
                                      "--config)")
    parser.add_argument("--preset", choices=tuple(PRESETS),
                        help=f"the settings to start from (default {DEFAULT_PRESET}; on "
                             f"--resume, the run folder's); the list below")
    parser.add_argument("--config", metavar="FILE.toml",
                        help="options from a TOML file; flags override them (default none)")
    parser.add_argument("--resume", action="store_true",
                        help="go on with an interrupted run, with its own settings (default "
                             "off; an option that contradicts them is refused)")
    parser.add_argument("--backend", choices=BACKENDS,
                        help="controller: fixed (bit-true model), float, or the core itself, "
                             "learning in the loop: amaranth (its simulator), icarus or "
                             "verilator (its Verilog), checked at every tick against the "
                             f"bit-true model ({_default('backend')})")
    parser.add_argument("--robot",
                        help="robot instance: a name in sim/humanoid/robots or a TOML path "
                             f"({_default('robot')})")
    parser.add_argument("--seed", type=int, help=f"run seed, >= 0 ({_default('seed')})")
    parser.add_argument("--algorithm", choices=ALGORITHMS,
                        help=f"update rule ({_default('algorithm')})")
    parser.add_argument("--alpha", type=float,
                        help=f"learning rate, {_range('alpha')} ({_default('alpha')})")
    parser.add_argument("--gamma", type=float,
                        help=f"discount factor, {_range('gamma')} ({_default('gamma')})")
    parser.add_argument("--lam", type=float,
                        help=f"lambda of the trace variants, {_range('lam')} "
                             f"({_default('lam')})")
    parser.add_argument("--epsilon", type=float,
                        help=f"initial exploration rate, {_range('epsilon')}, decays to "
                             f"--epsilon-final ({_default('epsilon')})")
    parser.add_argument("--epsilon-final", type=float,
                        help=f"exploration rate after --epsilon-decay episodes, "
                             f"{_range('epsilon_final')} ({_default('epsilon_final')})")
    parser.add_argument("--epsilon-decay", type=int,
                        help=f"episodes over which epsilon falls to --epsilon-final, "
                             f"{_range('epsilon_decay')} ({_default('epsilon_decay')})")
    parser.add_argument("--max-seconds", type=float,
                        help=f"longest walk of an episode, s of simulated time, "
                             f"{_range('max_seconds')} ({_default('max_seconds')})")
    parser.add_argument("--carry-back", action=argparse.BooleanOptionalAction,
                        help="between episodes the platform lifts the robot, carries it "
                             "back and lowers it on the start cell (the paper's cycle); "
                             "--no-carry-back sets it there directly, the same placement "
                             f"in less simulated time ({_default('carry_back')})")
    parser.add_argument("--tracking", choices=TRACKINGS,
                        help=f"how the platform senses the robot ({_default('tracking')})")
    parser.add_argument("--target-band", type=float, nargs=2, metavar=("LO", "HI"),
                        help="target region across the field past the target line, "
                             "LO <= y < HI in cm; 51 68 is the one cell centred on the start "
                             f"row, 34 85 three cells ({_default('target_band_cm')})")
    parser.add_argument("--target-line", type=float, metavar="CM",
                        help="target line x in cm; nearer the start, episodes are shorter "
                             f"({_default('target_line_cm')}, the paper's)")
    parser.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"),
                        help=f"start position in cm ({_default('start_cm')}, the paper's "
                             f"start cell)")
    parser.add_argument("--state", choices=STATES,
                        help="what the learner's state sees: cell, the robot's cell (paper "
                             "000's 60 states); cell-heading, the cell and the bin of the "
                             "heading the platform's overhead camera reads (60 states per "
                             "bin: cell + 60 * bin); or row-heading, the cell's row and the "
                             "heading's bin (5 states per bin: row + 5 * bin; docs/learner.md) "
                             f"({_default('state')})")
    parser.add_argument("--heading-edges", nargs="+", action=Degrees, metavar="DEG",
                        help="with --state cell-heading or row-heading: the heading bins' edges in "
                             "degrees, strictly increasing, in (-180, 180), as -8 8 or "
                             "=-8,8 (a first edge below 0 needs one of these two forms) "
                             f"({_default('heading_edges_deg')}: three bins)")
    parser.add_argument("--heading-noise", type=float, metavar="DEG",
                        help="with --state cell-heading or row-heading: the camera heading's noise, one "
                             f"standard deviation in degrees, {_range('heading_noise_deg')} "
                             f"({_default('heading_noise_deg')})")
    parser.add_argument("--actions", nargs="+", action=Degrees, metavar="DEG",
                        help="phi of each action, whole degrees of hip yaw per stride, 2..16 "
                             "values strictly increasing in [-30, 30], as =-12,-7,...,12 "
                             "(a first value below 0 needs the = form) "
                             f"({_default('actions_deg')}: paper 000's Table 5)")
    parser.add_argument("--trim", action="store_true",
                        help="measure the robot's turning trim first (three open-loop walks, "
                             "gaitcore trim) and learn with paper 000's nine actions around "
                             "it; its record goes to trim.json in the run folder, the table "
                             "into the settings (so --resume and run.toml need no --trim); "
                             "default off: the table of --actions")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: a bar)")


class Degrees(argparse.Action):
    """Numbers given apart or comma-separated (``-8 8``, ``=-8,8``) as one list of floats."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            degrees = [float(v) for value in values for v in value.split(",") if v != ""]
        except ValueError:
            parser.error(f"{option_string}: numbers in degrees, got {' '.join(values)!r}")
        setattr(namespace, self.dest, degrees)


def flags_of(args) -> dict:
    """The options given on the command line, by name (those not given are absent)."""
    return {name: getattr(args, name) for name in OPTIONS
            if getattr(args, name, None) is not None}


def run(args) -> int:
    flags = flags_of(args)
    config = read_config(args.config) if args.config else {}
    record = None
    if args.trim:
        if "actions" in flags or "actions" in config:
            raise ValueError("--trim sets the actions from the robot's trim: drop --actions")
        robot = resolve(flags, config, args.config, resume=args.resume)[0]["robot"]
        record = measure_trim(robot, progress=not args.no_progress)
        flags["actions"] = record["actions_deg"]
        print(f"trim {record['trim_deg']:+d} (straight at phi {record['straight_phi_deg']:+.2f}, "
              f"three calibration walks): --actions="
              + ",".join(str(p) for p in record["actions_deg"]))
    settings, episodes, out = resolve(flags, config, args.config, resume=args.resume)
    rows = train(settings, episodes, out, resume=args.resume, progress=not args.no_progress)
    if record is not None:
        write_trim(out, record)
    print(f"{len(rows)} episodes; report: {out / 'report.md'}; settings: {out / 'run.toml'}")
    return 0
