"""Figures: matplotlib on the Agg backend, and PNGs written atomically."""

from __future__ import annotations

import io
from pathlib import Path

from gaitcore.files import atomic_write_bytes

__all__ = ["pyplot", "save_png"]


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed).

    matplotlib is the optional ``plots`` extra and slow to import, so it is imported here
    on the first figure, not with the modules that draw.
    """
    import matplotlib  # the optional plots extra, imported on the first figure

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # after use("Agg"): no display needed

    return plt


def save_png(fig, path, dpi: int = 110, **kwargs) -> Path:
    """Write ``fig`` to ``path`` as PNG atomically and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **kwargs)
    pyplot().close(fig)
    return atomic_write_bytes(path, buf.getvalue())
