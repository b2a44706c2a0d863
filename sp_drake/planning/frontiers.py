"""Frontier-based exploration: where explored free space meets the unknown, and which of
those boundaries to drive to next so that coverage grows fastest."""

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from sp_drake.errors import ConfigError, ImageError
from sp_drake.perception.grid import GridSpec

_EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)


def _check_map(name: str, value, shape=None) -> np.ndarray:
    value = np.asarray(value)
    if value.ndim != 2 or value.dtype != bool or (shape is not None and value.shape != shape):
        expected = f"{shape[0]}x{shape[1]} " if shape is not None else ""
        raise ImageError(f"{name}: expected a {expected}bool map, got {value.dtype} "
                         f"{value.shape}")
    return value


def frontier_mask(explored: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Explored free cells with an unexplored 4-neighbour. Beyond the map edge counts as
    explored: the robot cannot map it, so the edge is no frontier."""
    explored = _check_map("explored", explored)
    free = _check_map("free", free, explored.shape)
    unknown = np.pad(~explored, 1, constant_values=False)
    near_unknown = (unknown[:-2, 1:-1] | unknown[2:, 1:-1]
                    | unknown[1:-1, :-2] | unknown[1:-1, 2:])
    return explored & free & near_unknown


@dataclass
class Frontier:
    """One 8-connected frontier: its (i, j) cells, their mean world (x, y), their count."""

    cells: np.ndarray
    centroid_xy: np.ndarray
    size: int


def frontier_clusters(mask: np.ndarray, grid: GridSpec, min_size: int = 3) -> list[Frontier]:
    """The 8-connected frontiers of `mask` with at least `min_size` cells, in label order
    (row-major by first cell)."""
    mask = _check_map("frontier mask", mask, grid.shape)
    labels, count = ndimage.label(mask, structure=_EIGHT_CONNECTED)
    if count == 0:
        return []
    cells = np.argwhere(labels)
    cell_labels = labels[cells[:, 0], cells[:, 1]]
    order = np.argsort(cell_labels, kind="stable")
    cells, cell_labels = cells[order], cell_labels[order]
    bounds = np.searchsorted(cell_labels, np.arange(1, count + 2))
    clusters = []
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        if hi - lo >= min_size:
            members = cells[lo:hi]
            clusters.append(Frontier(cells=members,
                                     centroid_xy=grid.centres(members).mean(axis=0),
                                     size=int(hi - lo)))
    return clusters


def choose_frontier(clusters: list[Frontier], robot_xy, *, reachable: np.ndarray | None = None,
                    grid: GridSpec | None = None, min_distance: float = 0.5) -> Frontier | None:
    """The frontier of highest utility size / (1 + d), d the straight-line distance (m)
    from the robot to its centroid: big frontiers reveal more, near ones cost less to
    reach. Frontiers with d < `min_distance` are skipped (the robot already stands at
    them, so going there reveals nothing new). With `reachable` (a bool map on `grid`),
    only frontiers with at least one reachable cell count. Ties go to the earlier one;
    None when none qualifies."""
    if reachable is not None:
        if grid is None:
            raise ConfigError("choose_frontier: a reachable map needs the grid it lies on")
        reachable = _check_map("reachable", reachable, grid.shape)
    robot_xy = np.asarray(robot_xy, dtype=np.float64)
    best, best_utility = None, -np.inf
    for frontier in clusters:
        d = float(np.linalg.norm(frontier.centroid_xy - robot_xy))
        if d < min_distance:
            continue
        if reachable is not None and not reachable[frontier.cells[:, 0],
                                                    frontier.cells[:, 1]].any():
            continue
        utility = frontier.size / (1.0 + d)
        if utility > best_utility:
            best, best_utility = frontier, utility
    return best


def goal_near_frontier(frontier: Frontier, free_valid: np.ndarray, grid: GridSpec, robot_xy,
                       max_distance: float = 1.0) -> tuple[float, float] | None:
    """Where to send the robot's centre for `frontier`: the cell of `free_valid` (cells the
    centre may occupy) nearest the frontier centroid, within `max_distance` metres; ties
    go to the cell nearer the robot. None when no valid cell is that close."""
    free_valid = _check_map("free_valid", free_valid, grid.shape)
    reach = int(np.ceil(max_distance / grid.resolution))
    ci, cj = grid.cells(frontier.centroid_xy)
    i0, j0 = max(ci - reach, 0), max(cj - reach, 0)
    window = free_valid[i0:ci + reach + 1, j0:cj + reach + 1]
    cells = np.argwhere(window) + (i0, j0)
    if cells.size == 0:
        return None
    xy = grid.centres(cells)
    to_goal = np.linalg.norm(xy - frontier.centroid_xy, axis=1)
    to_robot = np.linalg.norm(xy - np.asarray(robot_xy, dtype=np.float64), axis=1)
    close = to_goal <= max_distance
    if not close.any():
        return None
    xy, to_goal, to_robot = xy[close], to_goal[close], to_robot[close]
    best = np.lexsort((to_robot, to_goal))[0]
    return float(xy[best, 0]), float(xy[best, 1])
