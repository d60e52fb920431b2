"""The options of a training run: a preset, a TOML config file, the command line's flags.

``gaitcore train`` resolves a run's settings in layers: the preset (``--preset``, by
default ``results``, :data:`~.settings.PRESETS`), then the config file (``--config
FILE.toml``, its keys the long option names with underscores: ``target_band = [51, 68]``),
then the flags given on the command line.  A resumed run starts from the settings its run
folder holds instead of a preset, and refuses a preset, config value or flag that contradicts
them.  The resolved settings are saved in the run folder as ``settings.json`` and as
``run.toml`` (:func:`write_run_toml`), a config file that repeats the run.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.settings import (
    ALGORITHMS, DEFAULT_PRESET, LEGACY_SETTINGS, MAX_EPISODES, PRESETS, STATES, TRACKINGS,
    check_settings)
from gaitcore.cosim.loop.ports import BACKENDS
from gaitcore.files import atomic_write_text

__all__ = ["Option", "OPTIONS", "RUN_FILE", "read_config", "resolve", "run_toml", "typed",
           "write_run_toml"]

#: The run folder's config file, written with ``settings.json``.
RUN_FILE = "run.toml"


@dataclass(frozen=True)
class Option:
    """One option of a run: its name (the config key; ``--`` and dashes make the flag),
    its settings key (``None`` for options that are not settings), the kind of its value
    (``int``, ``float``, ``str``, ``bool``, ``pair``, two numbers, or ``list``, numbers)
    and its choices."""
    name: str
    key: str | None
    kind: str
    choices: tuple[str, ...] = ()

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")


#: Every option a config file may set, in the order ``run.toml`` writes them.
OPTIONS = {o.name: o for o in (
    Option("preset", None, "str", tuple(PRESETS)),
    Option("episodes", None, "int"),
    Option("out", None, "str"),
    Option("backend", "backend", "str", BACKENDS),
    Option("robot", "robot", "str"),
    Option("seed", "seed", "int"),
    Option("algorithm", "algorithm", "str", ALGORITHMS),
    Option("alpha", "alpha", "float"),
    Option("gamma", "gamma", "float"),
    Option("lam", "lam", "float"),
    Option("epsilon", "epsilon", "float"),
    Option("epsilon_final", "epsilon_final", "float"),
    Option("epsilon_decay", "epsilon_decay", "int"),
    Option("max_seconds", "max_seconds", "float"),
    Option("carry_back", "carry_back", "bool"),
    Option("tracking", "tracking", "str", TRACKINGS),
    Option("target_band", "target_band_cm", "pair"),
    Option("target_line", "target_line_cm", "float"),
    Option("start", "start_cm", "pair"),
    Option("state", "state", "str", STATES),
    Option("heading_edges", "heading_edges_deg", "list"),
    Option("heading_noise", "heading_noise_deg", "float"),
    Option("actions", "actions_deg", "list"),
)}
_BY_KEY = {o.key: o for o in OPTIONS.values() if o.key}
_KINDS = {"int": "an integer", "float": "a number", "str": "a string",
          "bool": "true or false", "pair": "a list of two numbers",
          "list": "a list of numbers"}


def typed(option: Option, value, where: str):
    """``value`` as the option's kind, or an error naming ``where``."""
    number = (int, float)
    if option.kind == "int":
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif option.kind == "float":
        ok = isinstance(value, number) and not isinstance(value, bool)
        value = float(value) if ok else value
    elif option.kind == "str":
        ok = isinstance(value, str)
    elif option.kind == "bool":
        ok = isinstance(value, bool)
    else:
        ok = (isinstance(value, list) and (option.kind == "list" or len(value) == 2)
              and all(isinstance(v, number) and not isinstance(v, bool) for v in value))
        value = [float(v) for v in value] if ok else value
    if not ok:
        raise ValueError(f"{where} must be {_KINDS[option.kind]}, got {value!r}")
    if option.choices and value not in option.choices:
        raise ValueError(f"{where} must be one of {', '.join(option.choices)}, got {value!r}")
    return value


def read_config(path) -> dict:
    """The options of the TOML config file ``path`` (``--config``), typed and checked: an
    unknown key, a value of the wrong kind or not among the choices is an error naming the
    key and what it may be."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--config: no file {path}")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"--config {path} is not TOML: {exc}") from None
    config = {}
    for key, value in data.items():
        option = OPTIONS.get(key) or OPTIONS.get(key.replace("-", "_"))
        if option is None:
            raise ValueError(f"--config {path}: unknown key {key!r}; the keys are "
                             f"{', '.join(OPTIONS)}")
        if option.name != key:
            raise ValueError(f"--config {path}: write the key {key!r} as {option.name!r}")
        config[key] = typed(option, value, f"--config {path}: {key}")
    return config


def _label(name: str, flags: dict, config_path) -> str:
    """How an error names option ``name``: by the flag or the config key that set it."""
    if name in flags or config_path is None:
        return OPTIONS[name].flag
    return f"--config {config_path}: {name}"


def resolve(flags: dict, config: dict | None = None, config_path=None,
            resume: bool = False) -> tuple[dict, int, Path]:
    """A run's ``(settings, episodes, out)`` from the flags given on the command line (by
    option name; none for those not given) over the config file's options (``config``,
    read from ``config_path``) over the preset, or, on ``resume``, over the settings of
    the run folder, which they may not contradict."""
    config = config or {}
    opts = {**config, **flags}

    def name(key: str) -> str:
        return _label(_BY_KEY[key].name, flags, config_path)

    if opts.get("out") is None:
        raise ValueError("--out is required (a flag, or the key out of the --config file)")
    out = Path(opts["out"])
    saved = _saved(out) if resume else None
    preset = opts.get("preset", DEFAULT_PRESET)
    if saved is None:
        base = PRESETS[preset]
    else:
        settings_of_preset = PRESETS[preset] if "preset" in opts else {}
        base = {**saved, **settings_of_preset}
    settings = {k: opts[_BY_KEY[k].name] if _BY_KEY[k].name in opts else v
                for k, v in base.items()}
    if saved is not None and settings != saved:
        raise ValueError(_contradiction(out, saved, settings, opts, flags, config_path))
    check_settings(settings, name)
    episodes = opts.get("episodes")
    if episodes is None and saved is not None:
        episodes = _saved_episodes(out)
    if episodes is None:
        raise ValueError("--episodes is required (a flag, or the key episodes of the "
                         "--config file)")
    if not 1 <= episodes <= MAX_EPISODES:
        raise ValueError(f"{_label('episodes', flags, config_path)} must be in "
                         f"[1, {MAX_EPISODES}], got {episodes}")
    return settings, int(episodes), out


def _saved(out: Path) -> dict | None:
    """The settings of the run folder ``out``, keys its settings predate filled in."""
    path = out / runfolder.SETTINGS_FILE
    if not path.is_file():
        return None
    return {**LEGACY_SETTINGS, **json.loads(path.read_text())}


def _saved_episodes(out: Path) -> int | None:
    path = out / RUN_FILE
    return tomllib.loads(path.read_text()).get("episodes") if path.is_file() else None


def _contradiction(out, saved, settings, opts, flags, config_path) -> str:
    parts = []
    for key in settings:
        if settings[key] == saved[key]:
            continue
        option = _BY_KEY[key]
        source = _label(option.name, flags, config_path) if option.name in opts else \
            _label("preset", flags, config_path) + f" {opts['preset']}"
        parts.append(f"{option.name} is {_toml(saved[key])} there, {_toml(settings[key])} "
                     f"from {source}")
    return (f"--resume: --out {out} holds a run with other settings ({'; '.join(parts)}); "
            f"drop the contradicting options to resume it, or choose another folder")


def _toml(value) -> str:
    """``value`` (a string, number, bool or list of numbers) as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)    # a JSON string is a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def run_toml(settings: dict, episodes: int) -> str:
    """The config file that repeats a run of ``episodes`` episodes with ``settings``."""
    same = [n for n, p in PRESETS.items() if p == settings]
    lines = ["# gaitcore train: the settings of this run (preset, --config and flags",
             "# resolved; every one explicit, so the run repeats whatever the presets become).",
             "# Repeat it:  gaitcore train --config run.toml --out NEW_FOLDER",
             "# Go on:      gaitcore train --config run.toml --out THIS_FOLDER --resume "
             "--episodes N",
             *([f"# These are the settings of --preset {same[0]}."] if same else []),
             f"episodes = {int(episodes)}"]
    lines += [f"{_BY_KEY[k].name} = {_toml(v)}" for k, v in settings.items()]
    return "\n".join(lines) + "\n"


def write_run_toml(out: Path, settings: dict, episodes: int) -> None:
    atomic_write_text(Path(out) / RUN_FILE, run_toml(settings, episodes))
