"""A closed-loop job's result as one NPZ file: JSON-able figures beside named arrays.

The result of a job is a dict: ``rows`` (per-episode figures) and ``wall_s``, the final
table ``q``, and lists of arrays per episode (``actions``, ``goals``, ``paths``).  The
cocotb side writes it (the simulator runs in its own process), the launcher reads it back.
"""

from __future__ import annotations

import io
import json

import numpy as np

from gaitcore.files import atomic_write_bytes

__all__ = ["save_result", "load_result"]


def save_result(path, result: dict) -> None:
    """Write ``result`` atomically: arrays and lists of arrays as arrays, the rest as JSON."""
    buf = io.BytesIO()
    arrays, meta, counts = {}, {}, {}
    for key, value in result.items():
        if isinstance(value, np.ndarray):
            arrays[key] = value
        elif isinstance(value, list) and value and all(isinstance(a, np.ndarray)
                                                       for a in value):
            counts[key] = len(value)
            for k, a in enumerate(value):
                arrays[f"{key}_{k}"] = a
        else:
            meta[key] = value
    np.savez(buf, meta=np.array(json.dumps({"values": meta, "counts": counts})), **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_result(path) -> dict:
    """Read what :func:`save_result` wrote."""
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        out = dict(meta["values"])
        listed = {f"{key}_{k}" for key, n in meta["counts"].items() for k in range(n)}
        for key, n in meta["counts"].items():
            out[key] = [z[f"{key}_{k}"] for k in range(n)]
        for key in z.files:
            if key != "meta" and key not in listed:
                out[key] = z[key]
    return out
