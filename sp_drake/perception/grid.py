"""A 2D grid over the floor: the shared geometry of every top-down map (SP, occupancy,
explored) and of the base planner. Cell (i, j) is row i along world y, column j along x."""

from dataclasses import dataclass

import numpy as np

from sp_drake.errors import ConfigError


@dataclass(frozen=True)
class GridSpec:
    """`shape` = (rows, cols) cells of `resolution` metres; cell (0, 0) has its lower-left
    corner at `origin` = (x, y) in the world."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    def __post_init__(self):
        if self.resolution <= 0 or min(self.shape) < 1:
            raise ConfigError(f"grid needs resolution > 0 and at least one cell, got "
                              f"resolution={self.resolution}, shape={self.shape}")

    @staticmethod
    def around(centre_xy, *, size: float, resolution: float = 0.05) -> "GridSpec":
        """A square grid `size` metres wide centred on `centre_xy`."""
        n = int(np.ceil(size / resolution))
        origin = (float(centre_xy[0]) - n * resolution / 2, float(centre_xy[1]) - n * resolution / 2)
        return GridSpec(origin=origin, resolution=float(resolution), shape=(n, n))

    def cells(self, xy) -> np.ndarray:
        """Integer (i, j) cells of world points `xy` (..., 2); may fall outside the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        j = np.floor((xy[..., 0] - self.origin[0]) / self.resolution)
        i = np.floor((xy[..., 1] - self.origin[1]) / self.resolution)
        return np.stack([i, j], axis=-1).astype(np.int64)

    def inside(self, cells) -> np.ndarray:
        """Which of the integer `cells` (..., 2) lie on the grid."""
        cells = np.asarray(cells)
        return ((cells[..., 0] >= 0) & (cells[..., 0] < self.shape[0])
                & (cells[..., 1] >= 0) & (cells[..., 1] < self.shape[1]))

    def centres(self, cells) -> np.ndarray:
        """World (x, y) of the centres of `cells` (..., 2)."""
        cells = np.asarray(cells, dtype=np.float64)
        x = self.origin[0] + (cells[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (cells[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in metres, for plotting."""
        x0, y0 = self.origin
        return (x0, x0 + self.shape[1] * self.resolution, y0, y0 + self.shape[0] * self.resolution)
