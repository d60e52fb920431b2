"""The straight walk's sweep adapter (:mod:`gaitcore.cosim.experiments.sweep.registry`).

A point is one ``gaitcore train`` run: the preset (``fixed.preset``, by default
``results``), the fixed settings and the point's grid values as ``--config`` keys, and
the point's derived run seed.  ``fixed`` takes every ``gaitcore train --config`` key but
``out`` and ``seed``; ``grid`` every one that is a run setting (not ``episodes`` or
``preset``).  A robot in the grid is a shipped config name or TOML path (from the working
folder), or an integer: that instance seed of ``sim/humanoid/robots/default.toml``, whose
config is written to ``SWEEP_DIR/robots/default-seed<N>.toml`` (the shipped ``seed1``,
``seed2``, ``seed8`` are such instances).  The point runs :func:`.train.train` in its own
run folder and resumes it from its checkpoint when the folder holds its run.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.straight_walk.config import OPTIONS, typed
from gaitcore.cosim.experiments.straight_walk.settings import (DEFAULT_PRESET,
                                                               LEGACY_SETTINGS, MAX_EPISODES,
                                                               PRESETS, check_settings)
from gaitcore.cosim.experiments.straight_walk.train import train
from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.sim.humanoid.instances import ROBOTS_DIR, load_config

__all__ = ["FIGURES", "GOALS", "check", "point_job", "setup", "run", "figures",
           "instance_config_text", "upgrade_job", "relocate_job"]

#: The final-stage figures of a point (docs/results.md's table), as ``stages.json`` names them.
FIGURES = {"walking_distance_cm": "walking distance (cm)",
           "lateral_offset_cm": "lateral offset (cm)",
           "target_fraction": "share at the target",
           "mean_path_deviation_cm": "mean path deviation (cm)",
           "fall_fraction": "share fallen"}
#: docs/results.md's goals for the final stage.
GOALS = {"walking_distance_cm": (">=", 195.0), "lateral_offset_cm": ("<=", 5.0),
         "target_fraction": (">=", 0.9)}

_NOT_FIXED = {"out": "the sweep places each point's run folder",
              "seed": "every point's run seed is derived"}
_INSTANCE_BASE = ROBOTS_DIR / "default.toml"


def check(fixed: dict, grid: dict, where) -> None:
    """Type and choice checks of the spec's ``fixed`` table and ``grid`` lists."""
    for key, value in fixed.items():
        if key in _NOT_FIXED:
            raise ValueError(f"{where('fixed', key)}: not a sweep setting ({_NOT_FIXED[key]})")
        if key not in OPTIONS:
            raise ValueError(f"{where('fixed', key)}: unknown key; the keys are "
                             f"{', '.join(k for k in OPTIONS if k not in _NOT_FIXED)}")
        _check_value(OPTIONS[key], value, where("fixed", key))
    if "episodes" not in fixed:
        raise ValueError(f"{where('fixed', 'episodes')} is required")
    for key, values in grid.items():
        option = OPTIONS.get(key)
        if option is None or option.key is None:
            raise ValueError(f"{where('grid', key)}: not a run setting to sweep; the keys are "
                             f"{', '.join(o.name for o in OPTIONS.values() if o.key)}")
        if key in fixed:
            raise ValueError(f"{where('grid', key)}: also in fixed; a key is fixed or swept")
        for i, value in enumerate(values):
            _check_value(option, value, f"{where('grid', key)}[{i}]")


def _check_value(option, value, where: str) -> None:
    """A ``--config`` value; a robot may also be an instance seed (an integer >= 0)."""
    if option.name == "robot" and isinstance(value, int) and not isinstance(value, bool):
        if value < 0:
            raise ValueError(f"{where}: an instance seed must be >= 0, got {value}")
        return
    typed(option, value, where)


def _robot(value, sweep_dir: Path) -> str:
    if isinstance(value, int):
        return str((sweep_dir / "robots" / f"default-seed{value}.toml").resolve())
    if value.endswith(".toml"):
        return str(Path(value).resolve())
    return value


def point_job(fixed: dict, values: dict, run_seed: int, sweep_dir: Path, where) -> dict:
    """The point's ``{"settings", "episodes"}``, checked as ``gaitcore train`` checks them."""
    opts = {**fixed, **values}
    preset = opts.pop("preset", DEFAULT_PRESET)
    episodes = opts.pop("episodes")
    settings = dict(PRESETS[preset])
    for name, value in opts.items():
        settings[OPTIONS[name].key] = typed(OPTIONS[name], value, name) \
            if name != "robot" else _robot(value, sweep_dir)
    settings["seed"] = run_seed
    by_key = {o.key: o.name for o in OPTIONS.values() if o.key}

    def name(key: str) -> str:
        option = by_key[key]
        if option in values:
            return f"{where('grid', option)} = {json.dumps(values[option])}:"
        return where("fixed", option) if option in fixed else \
            f"{where('fixed', 'preset')} {preset}: {option}"

    robot = opts.get("robot")
    checked = dict(settings, robot="default") if isinstance(robot, int) else settings
    check_settings(checked, name)
    typed(OPTIONS["episodes"], episodes, where("fixed", "episodes"))
    if not 1 <= episodes <= MAX_EPISODES:
        raise ValueError(f"{where('fixed', 'episodes')} must be in [1, {MAX_EPISODES}], got "
                         f"{episodes}")
    return {"settings": settings, "episodes": int(episodes)}


def instance_config_text(seed: int) -> str:
    """``default.toml`` as instance ``seed``: the same error distribution, another draw."""
    text = _INSTANCE_BASE.read_text()
    text, n_seed = re.subn(r"(?m)^seed = \d+", f"seed = {seed}", text)
    text, n_name = re.subn(r'(?m)^name = "[^"]*"', f'name = "default-seed{seed}"', text)
    if (n_seed, n_name) != (1, 1):
        raise ValueError(f"{_INSTANCE_BASE}: expected one 'seed = N' and one 'name = ...' line")
    return ("# Written by gaitcore sweep: sim/humanoid/robots/default.toml drawn with "
            f"instance seed {seed}.\n" + text)


def setup(sweep_dir: Path, jobs: list[dict]) -> None:
    """Write the robot config of every instance seed the points use."""
    for job in jobs:
        path = Path(job["settings"]["robot"])
        m = re.fullmatch(r"default-seed(\d+)\.toml", path.name)
        if m and path.parent == (Path(sweep_dir) / "robots").resolve():
            if not path.is_file():
                atomic_write_text(path, instance_config_text(int(m.group(1))))
            if load_config(path).seed != int(m.group(1)):
                raise ValueError(f"{path} is not instance seed {m.group(1)}; remove it")


def run(job: dict, folder: Path) -> None:
    """Train the point in ``folder``; resume it if the folder holds its run (a run begun
    where the sweep's folder was elsewhere: its instance config's path moved here)."""
    sfile = Path(folder) / runfolder.SETTINGS_FILE
    resume = sfile.is_file()
    if resume:
        old = json.loads(sfile.read_text())
        robot = old.get("robot")
        if robot != job["settings"]["robot"] and isinstance(robot, str) and \
                _relocated(robot, Path(folder).parent) == job["settings"]["robot"]:
            atomic_write_json(sfile, {**old, "robot": job["settings"]["robot"]})
    train(job["settings"], job["episodes"], Path(folder), resume=resume, progress=False,
          log=lambda *_: None)


def _relocated(robot: str, sweep_dir: Path) -> str:
    """A robot setting as this sweep folder would write it: an instance config that a
    sweep wrote into its own ``robots/`` (``.../robots/default-seed<N>.toml``) is this
    folder's; any other robot is itself."""
    path = Path(robot)
    if path.parent.name == "robots" and re.fullmatch(r"default-seed\d+\.toml", path.name):
        return str((Path(sweep_dir) / "robots" / path.name).resolve())
    return robot


def relocate_job(job: dict, sweep_dir: Path) -> dict:
    """A point's job as recorded in a ``sweep.json`` whose folder was elsewhere (copied to
    another machine or path): its instance config's path is this folder's."""
    if not isinstance(job, dict) or not isinstance(job.get("settings"), dict) or \
            not isinstance(job["settings"].get("robot"), str):
        return job
    return {**job, "settings": {**job["settings"],
                                "robot": _relocated(job["settings"]["robot"], sweep_dir)}}


def upgrade_job(job: dict) -> dict:
    """A point's job from an older ``sweep.json``: the settings it predates filled in with
    what they meant then (``LEGACY_SETTINGS``, as a run folder's on ``--resume``)."""
    if not isinstance(job, dict) or not isinstance(job.get("settings"), dict):
        return job
    return {**job, "settings": {**LEGACY_SETTINGS, **job["settings"]}}


def figures(folder: Path) -> dict:
    """The finished run's final-stage figures (its ``stages.json``)."""
    stages = json.loads((Path(folder) / "stages.json").read_text())
    final = stages[-1]
    return {k: float(final[k]) for k in FIGURES}
