"""The experiments a sweep can run: every experiment folder that holds a ``sweep.py``.

An experiment joins the sweeps by adding ``cosim/experiments/<name>/sweep.py``; the module
is the experiment's sweep adapter and provides:

- ``FIGURES``: the final-stage figures of a point, ``{key: label}``, in table order;
- ``GOALS``: ``{figure key: (">=" or "<=", bound)}``, the goals a point meets or not;
- ``check(fixed, grid, where)``: the spec's ``fixed`` table and ``grid`` lists typed and
  checked (errors name ``where(table, key)``);
- ``point_job(fixed, values, run_seed, sweep_dir, where)``: the JSON-able job of one point
  (its settings, checked);
- ``setup(sweep_dir, jobs)``: files the points need, written before any runs;
- ``run(job, folder)``: run (or resume) the point into its run folder;
- ``figures(folder)``: the finished point's ``FIGURES``;
- optionally ``upgrade_job(job)``: a point's job as an older version wrote it in
  ``sweep.json``, as this version would write it (so ``--resume`` accepts a sweep started
  before a setting was added).
- optionally ``relocate_job(job, sweep_dir)``: a point's job as recorded where the sweep's
  folder was before it was copied or moved, with paths into that folder made
  ``sweep_dir``'s (so ``--resume`` accepts a sweep folder carried to another machine).
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
from types import ModuleType

from gaitcore.cosim import experiments

__all__ = ["names", "get"]

_PACKAGE = experiments.__name__


def names() -> list[str]:
    """The experiments with a sweep adapter, sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(experiments.__path__)
                  if m.ispkg and importlib.util.find_spec(f"{_PACKAGE}.{m.name}.sweep"))


def get(name: str, where: str = "experiment") -> ModuleType:
    """The sweep adapter of experiment ``name``; an unknown name is an error naming
    ``where`` and the choices."""
    if not isinstance(name, str) or name not in names():
        raise ValueError(f"{where} must be one of {', '.join(names())}, got {name!r}")
    return importlib.import_module(f"{_PACKAGE}.{name}.sweep")
