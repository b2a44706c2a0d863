"""Where on a seen surface to put the object: the centre of the largest flat slab of the
SP point cloud, the place heuristic of HomeRobot's place policy.

Points are (N, 3) metres in the robot base frame (z up). A point's score is the number of
points in the box +-xy_radius in x and y and +-z_tol in z around it: high on wide flat
surfaces, low on slopes, edges and clutter.
"""

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sp_drake.errors import ConfigError, ImageError


@dataclass
class SlabPoint:
    """The placement point (3,), the seed point's score, and the slab's point count."""

    point: np.ndarray
    score: int
    slab_size: int


def _check_points(points) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ImageError(f"points: expected an (N, 3) array of x, y, z metres, got shape "
                         f"{points.shape}")
    return points


def height_filter(points, min_z: float, max_z: float) -> np.ndarray:
    """The points with min_z <= z <= max_z (non-finite points never pass)."""
    points = _check_points(points)
    return points[(points[:, 2] >= min_z) & (points[:, 2] <= max_z)]


def _box_pairs(xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """All ordered index pairs (a, b), a itself included, with |dx|, |dy| <= radius."""
    neighbours = cKDTree(xy).query_ball_point(xy, r=radius, p=np.inf)
    counts = np.fromiter((len(n) for n in neighbours), dtype=np.int64, count=len(xy))
    a = np.repeat(np.arange(len(xy)), counts)
    b = np.fromiter((k for n in neighbours for k in n), dtype=np.int64, count=int(counts.sum()))
    return a, b


def _slab(points: np.ndarray, seed: int, xy_radius: float, z_tol: float) -> np.ndarray:
    """Indices of the slab grown from `seed`: points within z_tol of the median height of
    its box neighbours, linked to it through steps under xy_radius / 2 in x and y."""
    z = points[:, 2]
    box = (np.abs(points[:, :2] - points[seed, :2]).max(axis=1) <= xy_radius) & (
        np.abs(z - z[seed]) <= z_tol)
    height = np.median(z[box])
    band = np.flatnonzero(np.abs(z - height) <= z_tol)
    band = np.union1d(band, [seed])
    a, b = _box_pairs(points[band, :2], xy_radius / 2)
    graph = coo_matrix((np.ones(a.size, dtype=np.int8), (a, b)), shape=(band.size,) * 2)
    _, component = connected_components(graph, directed=False)
    return band[component == component[np.searchsorted(band, seed)]]


def largest_slab_point(points, *, xy_radius: float = 0.20, z_tol: float = 0.015,
                       max_points: int = 2000, seed: int = 0,
                       tie_fraction: float = 0.1) -> SlabPoint | None:
    """Centre of the largest flat slab of `points`, or None when there are none.

    The cloud is subsampled to `max_points` (seeded). Every surface wider than the scoring
    box saturates the score, so all points within `tie_fraction` of the best score seed a
    slab, and the slab with the most points wins. The result is the slab's mean (x, y) at
    its median z; if that mean is off the slab (a non-convex surface), the slab point
    nearest it in x and y."""
    if xy_radius <= 0 or z_tol <= 0 or max_points < 1 or not 0 <= tie_fraction < 1:
        raise ConfigError(f"largest_slab_point: need xy_radius > 0, z_tol > 0, max_points "
                          f">= 1 and 0 <= tie_fraction < 1, got {xy_radius}, {z_tol}, "
                          f"{max_points}, {tie_fraction}")
    points = _check_points(points)
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) == 0:
        return None
    if len(points) > max_points:
        rng = np.random.default_rng(seed)
        points = points[np.sort(rng.choice(len(points), size=max_points, replace=False))]
    a, b = _box_pairs(points[:, :2], xy_radius)
    flat = np.abs(points[a, 2] - points[b, 2]) <= z_tol
    scores = np.bincount(a[flat], minlength=len(points))
    candidates = np.flatnonzero(scores >= (1.0 - tie_fraction) * scores.max())
    candidates = candidates[np.argsort(-scores[candidates], kind="stable")]
    claimed = np.zeros(len(points), dtype=bool)
    best_seed, best_slab = None, np.empty(0, dtype=np.int64)
    for candidate in candidates:
        if claimed[candidate]:
            continue
        slab = _slab(points, candidate, xy_radius, z_tol)
        claimed[slab] = True
        if slab.size > best_slab.size:
            best_seed, best_slab = candidate, slab
    slab_points = points[best_slab]
    centre = slab_points[:, :2].mean(axis=0)
    gap = np.abs(slab_points[:, :2] - centre).max(axis=1)
    if gap.min() > xy_radius / 2:
        centre = slab_points[np.argmin(gap), :2]
    point = np.array([centre[0], centre[1], np.median(slab_points[:, 2])])
    return SlabPoint(point=point, score=int(scores[best_seed]), slab_size=int(best_slab.size))
