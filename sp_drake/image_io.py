"""Reading user images: any size, PNG/JPEG/..., returned as H x W x 3 uint8 RGB."""

from pathlib import Path

import cv2
import numpy as np

from sp_drake.errors import ImageError


def read_rgb(path) -> np.ndarray:
    """The image at `path` as RGB uint8; ImageError when it is missing or not an image."""
    path = Path(path)
    if not path.is_file():
        raise ImageError(f"image {path}: no such file")
    data = np.fromfile(str(path), dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if image is None:
        raise ImageError(f"image {path}: not a readable image (expected PNG, JPEG, ...)")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
