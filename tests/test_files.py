"""Atomic writes: complete files with the usual permissions, nothing left on failure."""

import os
import stat

import numpy as np
import pytest

from sp_drake.errors import ImageError
from sp_drake.files import atomic_write_text, write_png


def test_atomic_write_replaces_and_uses_the_umask(tmp_path):
    path = atomic_write_text(tmp_path / "a" / "b.txt", "one")
    atomic_write_text(path, "two")
    assert path.read_text() == "two"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    assert [p.name for p in path.parent.iterdir()] == ["b.txt"]


def test_bad_image_leaves_existing_file(tmp_path):
    path = write_png(tmp_path / "x.png", np.zeros((4, 4, 3), np.uint8))
    before = path.read_bytes()
    with pytest.raises(ImageError):
        write_png(path, np.zeros((4, 4), np.float32))
    assert path.read_bytes() == before
