"""Top-down maps an eSP agent accumulates from head-camera frames: a 3D SP voxel grid of
the highest SP probability seen in each voxel (thresholded and summed over height into the
2D SP map) and of the mean probability over every point seen in it (how consistently the
views marked it), obstacle hits and explored cells.

Depth is float metres with `inf` for no return (as the renderer gives it). The map is a
plain object of numpy arrays so that Drake abstract state can clone it (`copy`).
"""

import copy
import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from scipy import ndimage

from sp_drake.errors import ConfigError, ImageError
from sp_drake.perception.grid import GridSpec
from sp_drake.sim.render.cameras import Intrinsics
from sp_drake.sim.truth.ground_truth import backproject, check_depth

_EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)
# Ranking keys of an SP region's statistics (`SemanticMap.ranked_sp_instances`).
GOAL_ORDERS = {"area": lambda s: s["cells"], "consistency": lambda s: s["consistency"],
               "evidence": lambda s: s["evidence"]}


@dataclass
class MapConfig:
    """Map geometry and thresholds; heights are metres above the floor (z = 0)."""

    resolution: float = 0.05
    size: float = 10.0  # square map side, centred on the robot's start
    voxel_height: float = 0.05
    max_height: float = 2.0
    obstacle_min_height: float = 0.10
    obstacle_max_height: float = 1.40  # the robot's height: higher things do not block it
    max_range: float = 4.0  # returns farther from the camera are too noisy to map
    pixel_stride: int = 2
    min_obstacle_hits: int = 2
    sp_threshold: float = 0.5
    # With nothing above sp_threshold after exploring, the agent goes for the likeliest
    # place it saw instead: regions above this lower threshold (0: it gives up).
    fallback_sp_threshold: float = 0.25
    min_sp_cells: int = 5
    # How SP regions are ranked as goals (see GOAL_ORDERS): by their map area, by how
    # consistently the views that saw them marked them (`consistency`), or by both (their
    # area weighted by it: `evidence`).
    goal_order: str = "evidence"

    def check(self) -> "MapConfig":
        positive = {"resolution": self.resolution, "size": self.size,
                    "voxel_height": self.voxel_height, "max_height": self.max_height,
                    "max_range": self.max_range}
        for name, value in positive.items():
            if not value > 0:
                raise ConfigError(f"map config {name}={value}: expected a positive number")
        if not 0 <= self.obstacle_min_height < self.obstacle_max_height:
            raise ConfigError(f"map config obstacle heights {self.obstacle_min_height}.."
                              f"{self.obstacle_max_height}: expected 0 <= min < max")
        for name in ("pixel_stride", "min_obstacle_hits", "min_sp_cells"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ConfigError(f"map config {name}={value!r}: expected an integer >= 1")
        if not 0 <= self.sp_threshold < 1:
            raise ConfigError(f"map config sp_threshold={self.sp_threshold}: expected 0..1")
        if not 0 <= self.fallback_sp_threshold <= self.sp_threshold:
            raise ConfigError(f"map config fallback_sp_threshold={self.fallback_sp_threshold}"
                              f": expected 0..sp_threshold ({self.sp_threshold})")
        if self.goal_order not in GOAL_ORDERS:
            raise ConfigError(f"map config goal_order={self.goal_order!r}: expected one of "
                              f"{', '.join(GOAL_ORDERS)}")
        return self

    @property
    def levels(self) -> int:
        """Number of voxel layers up to `max_height`."""
        return int(math.ceil(self.max_height / self.voxel_height - 1e-9))


def _stride_intrinsics(intrinsics: Intrinsics, shape, stride: int) -> Intrinsics:
    """Intrinsics of the image subsampled as `image[::stride, ::stride]`."""
    return Intrinsics(width=shape[1], height=shape[0], fx=intrinsics.fx / stride,
                      fy=intrinsics.fy / stride, cx=intrinsics.cx / stride,
                      cy=intrinsics.cy / stride)


def _accumulate(counts: np.ndarray, flat_index: np.ndarray) -> None:
    """Add one to `counts` at each flat index (repeats add up); touches only hit entries."""
    index, hits = np.unique(flat_index, return_counts=True)
    counts.flat[index] += hits.astype(counts.dtype)


class SemanticMap:
    """The agent's maps on `grid`: the peak and the mean SP probability per voxel (rows,
    cols, levels; float16) with the number of points seen in it, obstacle hit counts and
    explored cells, updated frame by frame with `integrate`."""

    def __init__(self, grid: GridSpec, config: MapConfig | None = None):
        config = (config or MapConfig()).check()
        if not math.isclose(grid.resolution, config.resolution):
            raise ConfigError(f"grid resolution {grid.resolution} differs from map config "
                              f"resolution {config.resolution}")
        self.grid = grid
        self.config = config
        rows, cols = grid.shape
        self.sp_peak = np.zeros((rows, cols, config.levels), dtype=np.float16)
        self.sp_mean = np.zeros((rows, cols, config.levels), dtype=np.float16)
        self.sp_seen = np.zeros((rows, cols, config.levels), dtype=np.uint16)
        self.obstacle_hits = np.zeros((rows, cols), dtype=np.int32)
        self.explored_cells = np.zeros((rows, cols), dtype=bool)
        self.last_frame = -1  # index of the last SP frame folded in (see SPMapping)
        self.integrate_s = 0.0  # wall time spent integrating, for profiling

    @staticmethod
    def centred(start_xy, config: MapConfig | None = None) -> "SemanticMap":
        """A map of `config.size` metres centred on the robot's start."""
        config = (config or MapConfig()).check()
        return SemanticMap(GridSpec.around(start_xy, size=config.size,
                                           resolution=config.resolution), config)

    def copy(self) -> "SemanticMap":
        return copy.deepcopy(self)

    def integrate(self, depth: np.ndarray, sp_prob: np.ndarray, intrinsics: Intrinsics,
                  X_WC: RigidTransform) -> None:
        """Add one frame: `depth` (H, W) metres (inf = no return), `sp_prob` (H, W) the
        per-pixel SP probability, camera pose `X_WC` (Drake camera convention)."""
        depth = check_depth(depth, intrinsics)
        sp_prob = np.asarray(sp_prob)
        if sp_prob.shape != depth.shape or not (np.issubdtype(sp_prob.dtype, np.floating)
                                                 or sp_prob.dtype == bool):
            raise ImageError(f"sp_prob: expected a float or bool {depth.shape} map like the "
                             f"depth, got {sp_prob.dtype} {sp_prob.shape}")
        s = self.config.pixel_stride
        depth_s = depth[::s, ::s]
        points = backproject(depth_s, _stride_intrinsics(intrinsics, depth_s.shape, s), X_WC)
        points = points.reshape(-1, 3)
        prob = np.asarray(sp_prob[::s, ::s], dtype=np.float32).reshape(-1)
        eye = X_WC.translation()
        with np.errstate(invalid="ignore"):
            keep = np.linalg.norm(points - eye, axis=1) <= self.config.max_range
        points, prob = points[keep], prob[keep]
        cells = self.grid.cells(points[:, :2])
        on_grid = self.grid.inside(cells)
        points, prob, cells = points[on_grid], prob[on_grid], cells[on_grid]
        self._add_sp(points, cells, prob)
        self._add_obstacles(points, cells)
        self._carve(eye, points, cells)

    def _flat(self, cells: np.ndarray) -> np.ndarray:
        return cells[:, 0] * self.grid.shape[1] + cells[:, 1]

    def _add_sp(self, points: np.ndarray, cells: np.ndarray, prob: np.ndarray) -> None:
        """Raise each voxel's peak to the highest probability of the points in it and fold
        them into its mean; points just below the floor (noise) go to layer 0."""
        vh = self.config.voxel_height
        z = points[:, 2]
        ok = (z >= -vh) & (z < self.config.levels * vh)
        level = np.floor(np.maximum(z[ok], 0.0) / vh).astype(np.int64)
        voxel = self._flat(cells[ok]) * self.config.levels + level
        prob = prob[ok]
        some = prob > 0
        np.maximum.at(self.sp_peak.reshape(-1), voxel[some], prob[some].astype(np.float16))
        index, inverse, hits = np.unique(voxel, return_inverse=True, return_counts=True)
        seen = self.sp_seen.reshape(-1)[index].astype(np.float64)
        total = self.sp_mean.reshape(-1)[index] * seen + np.bincount(inverse, weights=prob)
        seen += hits
        self.sp_mean.reshape(-1)[index] = (total / seen).astype(np.float16)
        self.sp_seen.reshape(-1)[index] = np.minimum(seen, np.iinfo(np.uint16).max)

    def _add_obstacles(self, points: np.ndarray, cells: np.ndarray) -> None:
        z = points[:, 2]
        ok = (z >= self.config.obstacle_min_height) & (z <= self.config.obstacle_max_height)
        _accumulate(self.obstacle_hits, self._flat(cells[ok]))

    def _carve(self, eye: np.ndarray, points: np.ndarray, cells: np.ndarray) -> None:
        """Mark hit cells explored, and the cells on the 2D line from the camera to each of
        them (free-space carving), sampling each ray every half cell.

        Rays go to the centres of the distinct hit cells (at most half a cell off the
        points). Within an angular sector whose arc is half a cell at `max_range`, only the
        farthest hit's ray is cast: it passes within half a cell of the nearer ones."""
        hit = np.unique(self._flat(cells[points[:, 2] <= self.config.max_height]))
        self.explored_cells.flat[hit] = True
        if hit.size == 0:
            return
        rows, cols = self.grid.shape
        # Work in cell units: a sample's cell is then just its floor.
        start = (eye[:2] - self.grid.origin) / self.grid.resolution
        di = hit // cols + 0.5 - start[1]
        dj = hit % cols + 0.5 - start[0]
        dist = np.hypot(di, dj)
        sector_rad = 0.5 / (self.config.max_range / self.grid.resolution)
        sector = np.floor(np.arctan2(di, dj) / sector_rad).astype(np.int64)
        order = np.lexsort((-dist, sector))
        firsts = np.r_[True, sector[order][1:] != sector[order][:-1]]
        keep = order[firsts]
        di, dj = di[keep].astype(np.float32), dj[keep].astype(np.float32)
        n = np.ceil(2.0 * dist[keep]).astype(np.int64) + 1
        ray = np.repeat(np.arange(keep.size), n)
        t = (np.arange(ray.size) - np.repeat(np.cumsum(n) - n, n)).astype(np.float32)
        t /= np.repeat(np.maximum(n - 1, 1).astype(np.float32), n)
        i = np.floor(start[1] + di[ray] * t).astype(np.int64)
        j = np.floor(start[0] + dj[ray] * t).astype(np.int64)
        ok = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        self.explored_cells.flat[i[ok] * cols + j[ok]] = True

    def _first_level(self, min_height: float | None) -> int:
        if min_height is None:
            return 0
        return max(0, int(math.ceil(min_height / self.config.voxel_height - 1e-9)))

    def _sp_voxels(self, min_height: float | None, threshold: float | None) -> np.ndarray:
        """Bool (rows, cols, levels - first): the voxels whose peak is over `threshold`
        (default `sp_threshold`), from the first layer at or above `min_height`."""
        threshold = self.config.sp_threshold if threshold is None else threshold
        return self.sp_peak[:, :, self._first_level(min_height):] > threshold

    def sp_map(self, min_height: float | None = None,
               threshold: float | None = None) -> np.ndarray:
        """2D SP map (float32): the SP voxels above each cell summed over height, i.e. the
        height of SP evidence in voxels, which does not grow with repeated or nearer views.
        A voxel is SP when its peak probability is over `threshold` (default the map's
        `sp_threshold`). With `min_height`, only voxels whose bottom is at or above it (to
        leave out the floor)."""
        return self._sp_voxels(min_height, threshold).sum(axis=2).astype(np.float32)

    def sp_points(self, cells: np.ndarray, min_height: float | None = None,
                  threshold: float | None = None) -> np.ndarray:
        """World points (N, 3), the centres of the SP voxels over the map cells of the bool
        mask `cells` (a region of `sp_instances`): where the map saw SP there."""
        voxels = self._sp_voxels(min_height, threshold) & np.asarray(cells, bool)[..., None]
        i, j, level = np.nonzero(voxels)
        xy = self.grid.centres(np.stack([i, j], axis=1))
        z = (level + self._first_level(min_height) + 0.5) * self.config.voxel_height
        return np.column_stack([xy, z]).reshape(-1, 3)

    def occupied(self) -> np.ndarray:
        return self.obstacle_hits >= self.config.min_obstacle_hits

    def explored(self) -> np.ndarray:
        return self.explored_cells.copy()

    def free(self) -> np.ndarray:
        return self.explored_cells & ~self.occupied()

    def coverage(self, area_mask: np.ndarray | None = None) -> float:
        """Fraction of the map (or of the cells of `area_mask`, e.g. the house) explored."""
        if area_mask is None:
            return float(self.explored_cells.mean())
        area_mask = np.asarray(area_mask)
        if area_mask.shape != self.grid.shape or area_mask.dtype != bool:
            raise ImageError(f"area_mask: expected a bool {self.grid.shape} map, got "
                             f"{area_mask.dtype} {area_mask.shape}")
        if not area_mask.any():
            raise ImageError("area_mask has no cells; coverage of an empty area is undefined")
        return float(self.explored_cells[area_mask].mean())

    def sp_instances(self, min_height: float | None = None,
                     threshold: float | None = None) -> np.ndarray:
        """int32 map of the 8-connected SP regions (at `threshold`, default `sp_threshold`)
        with at least `min_sp_cells` cells, numbered 1..K (0 = none)."""
        labels, count = ndimage.label(self.sp_map(min_height, threshold) > 0,
                                      structure=_EIGHT_CONNECTED)
        sizes = np.bincount(labels.reshape(-1), minlength=count + 1)
        keep = sizes >= self.config.min_sp_cells
        keep[0] = False
        renumber = np.zeros(count + 1, dtype=np.int32)
        renumber[keep] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
        return renumber[labels]

    def sp_consistency_map(self, min_height: float | None = None,
                           threshold: float | None = None) -> np.ndarray:
        """2D float32 map: over each cell's SP voxels (as `sp_map` counts them), the highest
        mean probability, i.e. the share of the views that saw it that marked it; 0 where
        the column has no SP voxel."""
        first = self._first_level(min_height)
        means = np.where(self._sp_voxels(min_height, threshold), self.sp_mean[:, :, first:], 0)
        return means.max(axis=2).astype(np.float32)

    def ranked_sp_instances(self, min_height: float | None = None,
                            threshold: float | None = None) -> list[tuple[np.ndarray, dict]]:
        """The SP regions of `sp_instances` as (bool cell mask, statistics), best first by
        the map's `goal_order`. Statistics: `cells` (map area in cells), `peak` (its
        highest probability), `consistency` (the mean over its cells of
        `sp_consistency_map`), `evidence` (their sum), `centre_xy`."""
        instances = self.sp_instances(min_height, threshold)
        ids = np.arange(1, int(instances.max()) + 1)
        if not len(ids):
            return []
        first = self._first_level(min_height)
        peaks = self.sp_peak[:, :, first:].max(axis=2).astype(np.float32)
        support = self.sp_consistency_map(min_height, threshold)
        cells = ndimage.sum_labels(np.ones_like(peaks), instances, ids)
        evidence = ndimage.sum_labels(support, instances, ids)
        peak = ndimage.maximum(peaks, instances, ids)
        centres = ndimage.center_of_mass(np.ones_like(peaks), instances, ids)
        stats = [{"cells": int(c), "peak": round(float(p), 3),
                  "consistency": round(float(e / c), 3), "evidence": round(float(e), 3),
                  "centre_xy": [round(float(v), 3) for v in self.grid.centres(np.array(ij))]}
                 for c, e, p, ij in zip(cells, evidence, peak, centres)]
        key = GOAL_ORDERS[self.config.goal_order]
        order = np.argsort(-np.array([key(s) for s in stats], dtype=np.float64))
        return [(instances == ids[k], stats[k]) for k in order]

    def largest_sp_instance(self, min_height: float | None = None) -> np.ndarray | None:
        """The SP region with the largest map area, or None."""
        instances = self.sp_instances(min_height)
        sizes = np.bincount(instances.reshape(-1))
        if sizes.size < 2:
            return None
        return instances == int(np.argmax(sizes[1:])) + 1
