"""Pictures a person can look at: instance maps and masks blended over an RGB image."""

import cv2
import numpy as np

from sp_drake.errors import ImageError


def instance_colors(instance_map: np.ndarray) -> np.ndarray:
    """A distinct, stable colour (H, W, 3 uint8) per instance id; black background."""
    ids = np.asarray(instance_map).astype(np.int64)
    h = (ids * 2654435761) % (1 << 32)
    colors = np.stack([(h >> 8) & 255, (h >> 16) & 255, (h >> 24) & 255], axis=-1)
    colors = 80 + (colors * 175) // 255
    colors[ids == 0] = 0
    return colors.astype(np.uint8)


def overlay(rgb: np.ndarray, instance_map: np.ndarray, *, alpha: float = 0.55,
            color: tuple[int, int, int] | None = None) -> np.ndarray:
    """`rgb` with the instances of `instance_map` (or a bool mask) tinted and outlined."""
    rgb = np.asarray(rgb)
    ids = np.asarray(instance_map)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ImageError(f"overlay: expected H x W x 3 uint8 RGB, got {rgb.dtype} {rgb.shape}")
    if ids.shape != rgb.shape[:2]:
        raise ImageError(f"overlay: mask {ids.shape} and image {rgb.shape[:2]} differ in size")
    ids = ids.astype(np.int64)
    tint = (np.broadcast_to(np.array(color, np.uint8), rgb.shape) if color is not None
            else instance_colors(ids))
    fg = ids > 0
    out = rgb.astype(np.float32)
    out[fg] = (1 - alpha) * out[fg] + alpha * tint[fg]
    out = out.astype(np.uint8)
    edges = cv2.morphologyEx(fg.astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8))
    out[edges > 0] = (255, 255, 255) if color is None else color
    return out


def captioned(rgb: np.ndarray, text: str) -> np.ndarray:
    """A copy of `rgb` with `text` in white on a black band at its top-left corner."""
    rgb = np.array(rgb, copy=True)
    cv2.rectangle(rgb, (0, 0), (8 + 7 * len(text), 18), (0, 0, 0), -1)
    cv2.putText(rgb, text, (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                cv2.LINE_AA)
    return rgb


def side_by_side(images: list[np.ndarray], gap: int = 4) -> np.ndarray:
    """Images of equal height in one row, separated by white gaps."""
    h = images[0].shape[0]
    spacer = np.full((h, gap, 3), 255, np.uint8)
    row = []
    for i, im in enumerate(images):
        if i:
            row.append(spacer)
        row.append(im)
    return np.concatenate(row, axis=1)
