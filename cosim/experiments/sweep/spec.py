"""A sweep spec (TOML): the experiment, its fixed settings, the grid; the points and seeds.

```toml
experiment = "straight_walk"   # an experiment with a sweep adapter (:mod:`.registry`)
seed = 1                       # the sweep seed, >= 0

[fixed]                        # the experiment's settings that every point shares
episodes = 300

[grid]                         # lists: every combination is one point
robot = ["default", 3, 4]
seed = [0, 1, 2]               # replicate labels; each run's own seed is derived
```

A point's run seed is drawn with :class:`numpy.random.SeedSequence` from the sweep seed
and a digest of the point's own identity (experiment, fixed settings, grid values), never
from its index or the order of the grid, so a point runs the same wherever and whenever it
runs, and adding values to the grid leaves the other points as they were.  Its folder name
is made of its grid values and the same digest.  Every error names the key in the spec.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments.sweep import registry

__all__ = ["Point", "Sweep", "read_spec", "parse_spec", "run_seed", "point_name", "REPLICATE"]

#: The grid key of the replicates: labels from which each run's seed is derived.
REPLICATE = "seed"
_TOP_KEYS = ("experiment", "seed", "fixed", "grid")
_SLUG = re.compile(r"[^A-Za-z0-9.+-]+")


@dataclass(frozen=True)
class Point:
    """One grid point: its folder name, its grid values, its run seed and its job."""
    name: str
    values: dict
    run_seed: int
    job: dict


@dataclass(frozen=True)
class Sweep:
    """A checked spec and its points, in grid order."""
    experiment: str
    seed: int
    fixed: dict
    grid: dict
    points: list[Point] = field(default_factory=list)

    def identity(self) -> dict:
        """What the sweep is (a resume must find the same): the spec's four parts."""
        return {"experiment": self.experiment, "seed": self.seed, "fixed": self.fixed,
                "grid": self.grid}


def _digest(identity: dict) -> bytes:
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).digest()


def run_seed(sweep_seed: int, identity: dict) -> int:
    """The run seed (>= 0, below 2**31) of the point ``identity`` in the sweep seeded
    ``sweep_seed``: SeedSequence entropy from the sweep seed, spawn key from the point."""
    words = np.frombuffer(_digest(identity), dtype=np.uint32)
    ss = np.random.SeedSequence(entropy=sweep_seed, spawn_key=tuple(int(w) for w in words))
    return int(ss.generate_state(1, dtype=np.uint32)[0] >> 1)


def _slug(value) -> str:
    if isinstance(value, str) and value.endswith(".toml"):
        value = Path(value).stem
    return _SLUG.sub("_", str(value)).strip("_") or "_"


def point_name(values: dict, identity: dict) -> str:
    """The point's folder name: its grid values, then 8 hex digits of its identity (two
    robot paths with one file name stay apart)."""
    parts = [f"{k}-{_slug(v)}" for k, v in sorted(values.items())]
    return "__".join(parts + [_digest(identity).hex()[:8]])


def read_spec(path, sweep_dir: Path) -> Sweep:
    """Read and check the spec file ``path``; the points' jobs refer to ``sweep_dir``."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"SPEC: no file {path}")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not TOML: {exc}") from None
    return parse_spec(data, sweep_dir, str(path))


def parse_spec(data: dict, sweep_dir: Path, source: str = "spec") -> Sweep:
    """The spec ``data`` (as read from TOML) checked, with its points; errors name
    ``source`` and the key."""
    def where(table: str | None, key: str) -> str:
        return f"{source}: {table + '.' if table else ''}{key}"

    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise ValueError(f"{where(None, unknown[0])}: unknown key; the keys are "
                         f"{', '.join(_TOP_KEYS)}")
    for key in ("experiment", "grid"):
        if key not in data:
            raise ValueError(f"{where(None, key)} is required")
    adapter = registry.get(data["experiment"], where(None, "experiment"))
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"{where(None, 'seed')} (the sweep seed) must be an integer >= 0, "
                         f"got {seed!r}")
    fixed, grid = data.get("fixed", {}), data["grid"]
    for key, table in (("fixed", fixed), ("grid", grid)):
        if not isinstance(table, dict):
            raise ValueError(f"{where(None, key)} must be a table ([{key}])")
    if not grid:
        raise ValueError(f"{where(None, 'grid')} must name at least one key to sweep")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"{where('grid', key)} must be a non-empty list, got {values!r}")
        seen = [json.dumps(v, sort_keys=True) for v in values]
        if len(set(seen)) != len(seen):
            raise ValueError(f"{where('grid', key)} holds a value twice: {values!r}")
    replicates = grid.get(REPLICATE, [0])
    for i, label in enumerate(replicates):
        if isinstance(label, bool) or not isinstance(label, int) or label < 0:
            raise ValueError(f"{where('grid', REPLICATE)}[{i}] (a replicate label, from "
                             f"which the run seed is derived) must be an integer >= 0, got "
                             f"{label!r}")
    if REPLICATE in fixed:
        raise ValueError(f"{where('fixed', REPLICATE)}: every point's run seed is derived "
                         f"from the sweep seed (the top-level key seed) and the point; give "
                         f"replicates as grid.{REPLICATE} = [0, 1, ...]")
    adapter.check(fixed, {k: v for k, v in grid.items() if k != REPLICATE}, where)

    sweep = Sweep(data["experiment"], seed, fixed, grid)
    points, names = [], set()
    keys = list(grid)
    for combo in itertools.product(*(grid[k] for k in keys)):
        values = dict(zip(keys, combo))
        identity = {"experiment": sweep.experiment, "sweep_seed": seed, "fixed": fixed,
                    "values": values}
        rs = run_seed(seed, identity)
        setting_values = {k: v for k, v in values.items() if k != REPLICATE}
        job = adapter.point_job(fixed, setting_values, rs, Path(sweep_dir), where)
        name = point_name(values, identity)
        if name in names:
            raise ValueError(f"{where(None, 'grid')}: two points share the folder {name}")
        names.add(name)
        points.append(Point(name, values, rs, job))
    return Sweep(sweep.experiment, seed, fixed, grid, points)
