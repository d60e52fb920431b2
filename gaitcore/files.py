"""Writing results safely: atomic replacement and output folders that are checked first."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_output", "atomic_write_bytes", "atomic_write_text", "atomic_write_json", "ensure_out_dir"]


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, suffix: str = ".tmp"):
    """Yield a temporary path beside ``path`` to write to; on success it is renamed over
    ``path`` (atomic on POSIX file systems) with the permissions of an ordinary new file,
    on an error it is removed and ``path`` is left as it was.  For writers that open the
    file themselves (a video writer); close them inside the ``with``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        # mkstemp makes the file private (0600); results are for everyone to read.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` so that a reader sees the old file or the new one, whole:
    the bytes go to a temporary file in the same folder, are flushed to disk, then renamed
    over ``path`` (:func:`atomic_output`)."""
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def ensure_out_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """Create the output folder ``path`` if needed and check that it can be written.

    Raises ``ValueError`` naming the parameter ``what`` when it cannot.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what}: {path} exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-", delete=True)
        probe.close()
    except OSError as exc:
        raise ValueError(f"{what}: cannot write to folder {path}: {exc.strerror}") from None
    return path
