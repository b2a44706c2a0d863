"""Oriented rectangles on the floor plane: the 2D geometry a layout sampler needs."""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rect:
    """A rectangle of size (w, d) centred at (x, y), its w axis rotated by `yaw`."""

    x: float
    y: float
    yaw: float
    w: float
    d: float

    def axes(self) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, s], [-s, c]])  # rows: the w axis and the d axis

    def corners(self) -> np.ndarray:
        ax = self.axes()
        half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [self.w / 2, self.d / 2]
        return np.array([self.x, self.y]) + half @ ax

    def grown(self, margin: float) -> "Rect":
        return Rect(self.x, self.y, self.yaw, self.w + 2 * margin, self.d + 2 * margin)


def overlaps(a: Rect, b: Rect, margin: float = 0.0) -> bool:
    """True when the rectangles come closer than `margin` (separating-axis test). Pairs
    whose circumscribed circles are apart by more than float noise are answered without
    it: the free-space grid and the layout sampler ask mostly about far pairs."""
    reach = (math.hypot(a.w + margin, a.d + margin) + math.hypot(b.w + margin, b.d + margin)) / 2
    if math.hypot(a.x - b.x, a.y - b.y) > reach + 1e-6:
        return False
    a, b = a.grown(margin / 2), b.grown(margin / 2)
    ca, cb = a.corners(), b.corners()
    for axis in np.vstack([a.axes(), b.axes()]):
        pa, pb = ca @ axis, cb @ axis
        if pa.max() <= pb.min() or pb.max() <= pa.min():
            return False
    return True


def inside(rect: Rect, xmin: float, ymin: float, xmax: float, ymax: float) -> bool:
    c = rect.corners()
    return bool((c[:, 0] >= xmin - 1e-9).all() and (c[:, 0] <= xmax + 1e-9).all()
                and (c[:, 1] >= ymin - 1e-9).all() and (c[:, 1] <= ymax + 1e-9).all())


def to_world(x: float, y: float, yaw: float, local_xy) -> tuple[float, float]:
    """A point given in a frame at (x, y, yaw) expressed in the world."""
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = local_xy
    return x + c * lx - s * ly, y + s * lx + c * ly


def extent_after_yaw(w: float, d: float, yaw: float) -> tuple[float, float]:
    """Axis-aligned extent of a w x d rectangle rotated by `yaw`."""
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    return c * w + s * d, s * w + c * d
