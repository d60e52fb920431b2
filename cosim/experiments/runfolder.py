"""The run folder every experiment writes: settings, checkpoints, per-episode figures.

A run folder holds everything a run is: ``settings.json`` (what was asked for; a resume
with other settings is refused), the checkpoint ``checkpoint.npz`` (one file: the arrays and,
as JSON in its ``meta`` entry, the rest; written atomically after every episode, so a kill
leaves the last checkpoint or the one before, never a mix), the per-episode figures
(``episodes.json`` and ``episodes.csv``) and whatever the experiment adds (plots, tables,
``report.md``).  Every file is written atomically (:mod:`gaitcore.files`), so a killed run
leaves complete files only.  A folder from before the one-file checkpoint (its meta in
``checkpoint.json`` beside the arrays) still resumes; its next checkpoint is one file.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from gaitcore.files import atomic_write_bytes, atomic_write_json, atomic_write_text, ensure_out_dir

__all__ = ["SETTINGS_FILE", "prepare", "save_checkpoint", "load_checkpoint",
           "has_checkpoint", "write_rows", "write_csv", "CHECKPOINT_FILE"]

SETTINGS_FILE = "settings.json"


def prepare(out: Path, settings: dict, resume: bool, defaults: dict | None = None) -> bool:
    """Check the run folder ``out`` (``--out``) against ``settings``; return True if a
    checkpoint is to be resumed.

    A new folder gets ``settings.json``.  A folder that holds a run must hold the same
    settings (``defaults`` fills keys its settings predate) and needs ``resume``.
    """
    out = Path(out)
    ensure_out_dir(out, "--out")
    sfile = out / SETTINGS_FILE
    if sfile.exists():
        old = {**(defaults or {}), **json.loads(sfile.read_text())}
        if old != settings:
            diff = {k: (old.get(k), settings.get(k)) for k in set(old) | set(settings)
                    if old.get(k) != settings.get(k)}
            raise ValueError(f"--out {out} holds a run with other settings "
                             f"(was, now: {diff}); choose another folder")
        if not resume:
            raise ValueError(f"--out {out} already holds this run; pass --resume to go on "
                             f"with it, or choose another folder")
        return has_checkpoint(out)
    if resume:
        raise ValueError(f"--resume: {out} holds no run to resume")
    atomic_write_json(sfile, settings)
    return False


CHECKPOINT_FILE = "checkpoint.npz"
#: The meta of a checkpoint written before the one-file form (read, never written).
LEGACY_META_FILE = "checkpoint.json"


def has_checkpoint(out: Path) -> bool:
    return (Path(out) / CHECKPOINT_FILE).exists()


def save_checkpoint(out: Path, meta: dict, arrays: dict) -> None:
    """Write the checkpoint, one file replaced atomically: ``arrays`` (NumPy, object arrays
    allowed) and ``meta`` (JSON-able)."""
    if "meta" in arrays:
        raise ValueError("save_checkpoint: 'meta' is the checkpoint's own entry")
    out = Path(out)
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=True, meta=np.array(json.dumps(meta)), **arrays)
    atomic_write_bytes(out / CHECKPOINT_FILE, buf.getvalue())
    (out / LEGACY_META_FILE).unlink(missing_ok=True)


def load_checkpoint(out: Path) -> tuple[dict, dict]:
    """The checkpoint's ``(meta, arrays)``."""
    out = Path(out)
    with np.load(out / CHECKPOINT_FILE, allow_pickle=True) as z:
        arrays = {k: z[k] for k in z.files if k != "meta"}
        if "meta" in z.files:
            meta = json.loads(str(z["meta"]))
        else:
            meta = json.loads((out / LEGACY_META_FILE).read_text())
    return meta, arrays


def write_rows(out: Path, rows: list[dict], keys, stem: str = "episodes") -> None:
    """``<stem>.json`` (every figure of every row) and ``<stem>.csv`` (the columns ``keys``)."""
    out = Path(out)
    atomic_write_json(out / f"{stem}.json", rows)
    write_csv(out / f"{stem}.csv", rows, keys)


def write_csv(path: Path, rows: list[dict], keys) -> None:
    """``rows`` as CSV with the columns ``keys``, written atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(keys), extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())
