"""gaitcore.files: results replace their old version whole, or not at all."""

import os

import pytest

from gaitcore.files import atomic_output, atomic_write_text


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def test_atomic_output_replaces_on_success_with_ordinary_permissions(tmp_path):
    out = tmp_path / "film.mp4"
    out.write_bytes(b"old")
    with atomic_output(out, ".mp4") as tmp:
        assert os.path.dirname(tmp) == str(tmp_path) and tmp != str(out)
        with open(tmp, "wb") as f:
            f.write(b"new")
        assert out.read_bytes() == b"old"          # nothing seen before the end
    assert out.read_bytes() == b"new"
    assert out.stat().st_mode & 0o777 == 0o666 & ~_umask()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["film.mp4"]


def test_atomic_output_keeps_the_old_file_and_no_temporary_on_an_error(tmp_path):
    out = tmp_path / "film.mp4"
    out.write_bytes(b"old")
    with pytest.raises(RuntimeError, match="writer broke"):
        with atomic_output(out, ".mp4") as tmp:
            with open(tmp, "wb") as f:
                f.write(b"half")
            raise RuntimeError("writer broke")
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["film.mp4"]


def test_atomic_write_text_goes_through_it(tmp_path):
    out = tmp_path / "sub" / "a.json"
    atomic_write_text(out, "{}\n")
    assert out.read_text() == "{}\n"
    assert out.stat().st_mode & 0o777 == 0o666 & ~_umask()
