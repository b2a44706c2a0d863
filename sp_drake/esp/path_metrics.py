"""Ground-truth figures of an embodied episode: the shortest collision-free path from the
start to a valid placement pose (for SPL, success weighted by path length), which cells of
a map lie inside the house (for coverage), and which render labels are valid receptacles
(for the time to first sight of one).

The shortest path runs on the true floor (`house_grid.floor_grid`, obstacles inflated by
the planner's robot radius) over 8-connected cells; a placement pose is a free cell whose
footprint edge is within the navigation margin of a valid receptacle, as the policy's goal
poses are.
"""

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from sp_drake.perception.surface_oracle import placeable_kinds
from sp_drake.sim.scene.footprints import Rect
from sp_drake.sim.scene.house_grid import in_rect, floor_grid
from sp_drake.sim.scene.scene_builder import scene_labels
from sp_drake.sim.scene.scene_spec import SceneSpec, scene_rooms
from sp_drake.sim.truth.labels import encode_label

_STEPS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def shortest_placement_path(scene: SceneSpec, category: str, start_xy, *,
                            robot_radius: float, margin: float) -> float:
    """Metres from `start_xy` to the nearest valid placement pose for `category` (0 for a
    floor object, whose placement pose is anywhere; inf when none can be reached)."""
    kinds = set(placeable_kinds(category))
    if "floor" in kinds:
        return 0.0
    grid = floor_grid(scene, radius=robot_radius)
    x, y = grid.centres()
    receptacles = np.zeros(grid.free.shape, bool)
    for f in scene.furniture:
        if f.kind in kinds:
            receptacles |= in_rect(x, y, Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]))
    if not receptacles.any():
        return math.inf
    distance = ndimage.distance_transform_edt(~receptacles) * grid.resolution
    goals = grid.free & (distance <= robot_radius + margin + grid.resolution)
    start = _nearest_free(grid, start_xy)
    if start is None or not goals.any():
        return math.inf
    return float(_geodesic(grid.free, start, grid.resolution)[goals].min())


def _nearest_free(grid, xy):
    free = np.argwhere(grid.free)
    if len(free) == 0:
        return None
    i, j = grid.cell(xy)
    k = int(np.argmin((free[:, 0] - i) ** 2 + (free[:, 1] - j) ** 2))
    return tuple(free[k])


def _geodesic(free: np.ndarray, start, resolution: float) -> np.ndarray:
    """Metres from `start` to every cell over free 8-neighbours (inf where unreachable)."""
    rows, cols = free.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    src, dst, weight = [], [], []
    for di, dj in _STEPS:
        a = free[max(0, -di):rows - max(0, di), max(0, -dj):cols - max(0, dj)]
        b = free[max(0, di):rows - max(0, -di), max(0, dj):cols - max(0, -dj)]
        ok = a & b
        ia = index[max(0, -di):rows - max(0, di), max(0, -dj):cols - max(0, dj)][ok]
        ib = index[max(0, di):rows - max(0, -di), max(0, dj):cols - max(0, -dj)][ok]
        src.append(ia)
        dst.append(ib)
        weight.append(np.full(len(ia), math.hypot(di, dj) * resolution))
    graph = coo_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
                       shape=(rows * cols, rows * cols)).tocsr()
    return dijkstra(graph, indices=index[start], directed=True).reshape(rows, cols)


def spl(success: bool, shortest: float, taken: float) -> float:
    """Success weighted by path length: S * l / max(p, l) (1 for a success from where the
    robot could already place; 0 for a failure)."""
    if not success or not math.isfinite(shortest):
        return 0.0
    return 1.0 if max(taken, shortest) <= 0 else shortest / max(taken, shortest)


def inside_rooms(scene: SceneSpec, centres: np.ndarray) -> np.ndarray:
    """Which of the (..., 2) points lie on some room's floor."""
    inside = np.zeros(centres.shape[:-1], bool)
    for r in scene_rooms(scene):
        x0, y0, x1, y1 = r.bounds
        inside |= ((centres[..., 0] > x0) & (centres[..., 0] < x1)
                   & (centres[..., 1] > y0) & (centres[..., 1] < y1))
    return inside


def receptacle_labels(scene: SceneSpec, category: str) -> np.ndarray:
    """Render labels of what `category` may be placed on in `scene` (the floor for floor
    objects)."""
    kinds = set(placeable_kinds(category))
    labels = scene_labels(scene)
    out = [labels[f.name] for f in scene.furniture if f.kind in kinds]
    if "floor" in kinds:
        out.append(encode_label("floor", 1))
    return np.asarray(out, dtype=np.int32)
