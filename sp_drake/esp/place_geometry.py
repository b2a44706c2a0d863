"""Geometry of the place step, as pure functions: SP points in the robot's base frame,
where to stand to place, how far the base may drive ahead on the map, what the object must
clear, and where the grasp centre must go."""

import math

import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.spatial import cKDTree

from sp_drake.perception.grid import GridSpec
from sp_drake.perception.sp_system import SPFrame
from sp_drake.sim.truth.ground_truth import backproject


def base_from_world(points_W: np.ndarray, base_pose) -> np.ndarray:
    """World points (N, 3) in the frame of a base at (x, y, theta) on the floor."""
    x, y, theta = base_pose
    c, s = np.cos(theta), np.sin(theta)
    d = np.asarray(points_W, dtype=np.float64) - [x, y, 0.0]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)


def world_from_base(points_B: np.ndarray, base_pose) -> np.ndarray:
    x, y, theta = base_pose
    c, s = np.cos(theta), np.sin(theta)
    p = np.atleast_2d(np.asarray(points_B, dtype=np.float64))
    return np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1], p[:, 2]],
                    axis=1)


def sp_points_world(frame: SPFrame, *, threshold: float = 0.5, stride: int = 2) -> np.ndarray:
    """World points (N, 3) of the frame's SP pixels that have a depth return."""
    if not frame.ready or frame.prob is None:
        return np.zeros((0, 3))
    points = backproject(frame.depth, frame.intrinsics, frame.X_WC)[::stride, ::stride]
    keep = (frame.prob[::stride, ::stride] > threshold) & np.isfinite(points[..., 2])
    return points[keep]


def scene_points_world(frame: SPFrame, *, stride: int = 4) -> np.ndarray:
    """World points (N, 3) of every pixel of the frame with a depth return."""
    if not frame.ready:
        return np.zeros((0, 3))
    points = backproject(frame.depth, frame.intrinsics, frame.X_WC)[::stride, ::stride]
    return points[np.isfinite(points[..., 2])]


def obstacle_top(points_W: np.ndarray, start_xy, end_xy, *, radius: float,
                 max_height: float = 1.4) -> float:
    """The highest point (below `max_height`) within `radius` of the segment from
    `start_xy` to `end_xy`: what the carried object must clear on its way out."""
    if not len(points_W):
        return 0.0
    a, b = np.asarray(start_xy, float), np.asarray(end_xy, float)
    ab = b - a
    t = np.clip(((points_W[:, :2] - a) @ ab) / max(float(ab @ ab), 1e-9), 0.0, 1.0)
    distance = np.linalg.norm(points_W[:, :2] - (a + t[:, None] * ab), axis=1)
    z = points_W[(distance <= radius) & (points_W[:, 2] <= max_height), 2]
    return float(z.max()) if len(z) else 0.0


def overhang_height(points_W: np.ndarray, point, *, radius: float) -> float:
    """Height of the lowest thing seen over `point` (within `radius` in x/y, 3 cm or more
    above it), such as the next shelf board; inf when nothing is."""
    if not len(points_W):
        return math.inf
    near = np.hypot(*(points_W[:, :2] - np.asarray(point[:2])).T) <= radius
    above = points_W[near & (points_W[:, 2] > float(point[2]) + 0.03), 2]
    return float(above.min()) if len(above) else math.inf


def free_run(occupied_inflated: np.ndarray, grid: GridSpec, pose, distance: float,
             step: float = 0.025) -> float:
    """How far (<= distance) the base can drive straight ahead before its centre enters an
    inflated obstacle cell."""
    x, y, theta = pose
    travelled = 0.0
    while travelled + step <= distance:
        probe = (x + np.cos(theta) * (travelled + step), y + np.sin(theta) * (travelled + step))
        cell = grid.cells(probe)
        if not grid.inside(cell) or occupied_inflated[cell[0], cell[1]]:
            break
        travelled += step
    return travelled


def free_above(points: np.ndarray, cloud: np.ndarray, *, height: float,
               radius: float) -> np.ndarray:
    """Which `points` (N, 3) have no `cloud` point within `radius` in x/y between 3 cm and
    `height` above them (room for an object that tall: not under a shelf board)."""
    if not len(points) or not len(cloud):
        return np.ones(len(points), dtype=bool)
    tree = cKDTree(cloud[:, :2])
    keep = np.ones(len(points), dtype=bool)
    for i, neighbours in enumerate(tree.query_ball_point(points[:, :2], r=radius)):
        if neighbours:
            dz = cloud[neighbours, 2] - points[i, 2]
            keep[i] = not np.any((dz > 0.03) & (dz < height))
    return keep


def with_room_beside(point, candidates: np.ndarray, cloud: np.ndarray, *, radius: float,
                     height: float, z_tol: float) -> np.ndarray:
    """`point` (3,) when nothing in `cloud` stands within `radius` of it up to `height`
    (a wall behind a shelf, a lamp on the table: what the object would be pushed into);
    else the nearest of `candidates` (N, 3) on the same surface (within `z_tol`) that has
    that room; `point` itself when none has (a cushion on an armchair's seat has its arms
    on either side wherever it goes: a preference, not a reason to give up)."""
    point = np.asarray(point, dtype=np.float64)
    if free_above(point[None], cloud, height=height, radius=radius)[0]:
        return point
    same = candidates[np.abs(candidates[:, 2] - point[2]) <= z_tol]
    roomy = same[free_above(same, cloud, height=height, radius=radius)]
    if not len(roomy):
        return point
    return roomy[np.argmin(np.hypot(*(roomy[:, :2] - point[:2]).T))]


def edge_distance(point_xy, free: np.ndarray, grid: GridSpec) -> float:
    """Metres from `point_xy` to the nearest free floor cell (0 when it is on free floor,
    inf when no free cell is known)."""
    cell = grid.cells(point_xy)
    if not free.any() or not grid.inside(cell):
        return math.inf
    return float(distance_transform_edt(~free)[cell[0], cell[1]]) * grid.resolution


def placing_poses(point_xy, free: np.ndarray, grid: GridSpec, *, distances,
                  angles_deg=(0.0, 20.0, -20.0, 40.0, -40.0)) -> np.ndarray:
    """Base poses (K, 3) from which the arm (along the base's -y) points at `point_xy`
    square to the receptacle's edge: out along the edge's normal (towards the free floor
    cell nearest the point) by each of `distances`, the normal turned by each of
    `angles_deg`, nearest-square first. Empty when no free cell is known."""
    if not free.any():
        return np.zeros((0, 3))
    _, (rows, cols) = distance_transform_edt(~free, return_indices=True)
    cell = grid.cells(point_xy)
    if not grid.inside(cell):
        return np.zeros((0, 3))
    nearest = grid.centres(np.array([rows[cell[0], cell[1]], cols[cell[0], cell[1]]]))
    normal = nearest - grid.centres(cell)  # cell to cell, so the grid adds no slant
    if np.linalg.norm(normal) < 1e-6:
        return np.zeros((0, 3))
    base_angle = math.atan2(normal[1], normal[0])
    poses = []
    for angle in angles_deg:
        a = base_angle + math.radians(angle)
        n = np.array([math.cos(a), math.sin(a)])
        for d in distances:
            x, y = np.asarray(point_xy, dtype=float) + d * n
            poses.append((x, y, math.atan2(-n[0], n[1])))
    return np.array(poses)


def grasp_target(point_B: np.ndarray, hang: float, *, release_clearance: float,
                 object_clearance: float) -> np.ndarray:
    """The grasp centre's goal above `point_B`: at least `release_clearance` above it, and
    high enough that the hanging object's bottom clears it by `object_clearance`."""
    lift = max(release_clearance, hang + object_clearance)
    return np.asarray(point_B, dtype=np.float64) + [0.0, 0.0, lift]


def snap_to_surface(points: np.ndarray, cloud: np.ndarray, *, xy_radius: float,
                    dz: float) -> np.ndarray:
    """`points` (N, 3) with each z replaced by the median z of the `cloud` points within
    `xy_radius` in x/y and `dz` in z (the surface the point stands for, measured), where
    there are any; map voxel centres are up to half a voxel off the surface."""
    points = np.array(points, dtype=np.float64).reshape(-1, 3)
    if not len(points) or not len(cloud):
        return points
    tree = cKDTree(cloud[:, :2])
    for i, neighbours in enumerate(tree.query_ball_point(points[:, :2], r=xy_radius)):
        z = cloud[neighbours, 2]
        z = z[np.abs(z - points[i, 2]) <= dz]
        if len(z):
            points[i, 2] = float(np.median(z))
    return points


def pull_in_points(point, base_xy, cloud: np.ndarray, *, distances, margin: float,
                   xy_radius: float = 0.04, z_tol: float = 0.02) -> np.ndarray:
    """Points (K, 3) on the surface of `point`, moved towards `base_xy` by each of
    `distances` (nearest first): the part of a receptacle the arm can reach when its middle
    is too far. A point is kept only where `cloud` shows the surface (within `xy_radius`
    and `z_tol` of its height) both at it and `margin` farther towards the base, so the
    object does not land on the edge."""
    point = np.asarray(point, dtype=np.float64)
    towards = np.asarray(base_xy, dtype=np.float64) - point[:2]
    length = float(np.linalg.norm(towards))
    if not len(cloud) or length < 1e-6:
        return np.zeros((0, 3))
    towards /= length
    tree = cKDTree(cloud[:, :2])

    def on_surface(xy) -> bool:
        near = tree.query_ball_point(xy, r=xy_radius)
        return bool(near) and bool(np.any(np.abs(cloud[near, 2] - point[2]) <= z_tol))

    kept = [[*(point[:2] + d * towards), point[2]] for d in sorted(distances)
            if d < length and on_surface(point[:2] + d * towards)
            and on_surface(point[:2] + (d + margin) * towards)]
    return np.array(kept, dtype=np.float64).reshape(-1, 3)
