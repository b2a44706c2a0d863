"""Atomic file writes: a failure never leaves a half-written or damaged file behind."""

import io
import os
import pathlib
import tempfile
from pathlib import Path

import cv2
import numpy as np

from sp_drake.errors import ImageError

_UMASK = os.umask(0)
os.umask(_UMASK)


def cache_root() -> pathlib.Path:
    """The per-user cache folder of the project (not created): ``$SP_DRAKE_CACHE``, else
    ``$XDG_CACHE_HOME/sp_drake``, else ``~/.cache/sp_drake``."""
    if os.environ.get("SP_DRAKE_CACHE"):
        return pathlib.Path(os.environ["SP_DRAKE_CACHE"]).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = pathlib.Path(xdg).expanduser() if xdg else pathlib.Path.home() / ".cache"
    return base / "sp_drake"


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write `data` to `path` through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_png(path, image: np.ndarray) -> Path:
    """Write an RGB uint8 (H, W, 3), a uint8/uint16 (H, W) or a bool mask as PNG, atomically."""
    image = np.asarray(image)
    if image.dtype == bool:
        image = image.astype(np.uint8) * 255
    if image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    elif not (image.ndim == 2 and image.dtype in (np.uint8, np.uint16)):
        raise ImageError(
            f"cannot write {path} as PNG: got {image.dtype} array of shape {image.shape}, "
            "expected HxWx3 uint8 RGB or HxW uint8/uint16")
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ImageError(f"PNG encoding failed for {path}")
    return atomic_write_bytes(path, buf.tobytes())


def write_npy(path, array: np.ndarray) -> Path:
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return atomic_write_bytes(path, buf.getvalue())
