"""SE2 path planning for the Stretch's base on an occupancy grid (OMPL), and the base poses
from which a map region can be reached and faced."""

import math
import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from scipy import ndimage

from sp_drake.errors import ConfigError
from sp_drake.perception.grid import GridSpec

# metres: how far an invalid start may be moved to free space (a base that stopped against
# a doorway's jamb stands this deep in the inflated fringe)
START_SNAP_DISTANCE = 0.3
PLANNERS = ("rrtconnect", "prm")


@dataclass
class PlannerConfig:
    """`robot_radius` is the footprint circle: `inflate(occupied, grid, robot_radius)` gives
    the cells the base centre must avoid. RRTConnect stops after `iterations` of its search
    (counted by its termination checks, about 7000 a second on one of these cores), never on
    the clock, so with `seed` a plan is the same on any machine under any load. PRM grows
    its roadmap while another thread looks for a solution, so it stops on `time_limit` and
    its result depends on timing."""

    robot_radius: float = 0.28  # metres
    planner: str = "rrtconnect"  # or "prm"
    iterations: int = 7000  # RRTConnect's budget
    time_limit: float = 1.0  # seconds of PRM planning, at most
    simplify: bool = True
    seed: int = 0

    def check(self) -> "PlannerConfig":
        if not self.robot_radius >= 0:
            raise ConfigError(f"robot_radius must be >= 0 m, got {self.robot_radius}")
        if self.planner not in PLANNERS:
            raise ConfigError(f"planner must be one of {PLANNERS}, got {self.planner!r}")
        if not isinstance(self.iterations, int) or self.iterations < 1:
            raise ConfigError(f"iterations must be an integer >= 1, got {self.iterations!r}")
        if not self.time_limit > 0:
            raise ConfigError(f"time_limit must be > 0 s, got {self.time_limit}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed!r}")
        return self


@dataclass(frozen=True)
class PlanResult:
    """`path` is (N, 3) SE2 waypoints, start first and a goal last, or None; `reason` says
    why: "ok", "start_invalid", "no_valid_goal" or "no_path"."""

    path: np.ndarray | None
    reason: str
    planning_time: float  # seconds


def _bool_map(a, grid: GridSpec, name: str) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype != bool or a.shape != tuple(grid.shape):
        raise ConfigError(f"{name} must be a bool map of the grid's shape {tuple(grid.shape)}, "
                          f"got dtype {a.dtype} and shape {a.shape}")
    return a


def _poses(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or not np.isfinite(a).all():
        raise ConfigError(f"{name} must be finite (K, 3) poses (x, y, theta), got shape {a.shape}")
    return a


def inflate(occupied, grid: GridSpec, radius: float) -> np.ndarray:
    """Cells whose centre lies within `radius` metres of an occupied cell's centre: where a
    circular footprint's centre would touch an obstacle."""
    occupied = _bool_map(occupied, grid, "occupied")
    if not radius >= 0:
        raise ConfigError(f"inflation radius must be >= 0 m, got {radius}")
    if not occupied.any():
        return np.zeros_like(occupied)
    distance = ndimage.distance_transform_edt(~occupied, sampling=grid.resolution)
    return distance <= radius + 1e-9


def goal_poses(region, valid, grid: GridSpec, *, max_distance: float, max_goals: int = 50,
               robot_xy=None) -> np.ndarray:
    """(K, 3) base poses on `valid` cells within `max_distance` of `region`, each facing its
    nearest region cell (cells on the region itself have nothing to face and are left out).
    With `robot_xy`, the nearest to the robot come first; without, the goals are spread over
    all candidates so that some stay reachable when one side of the region is blocked."""
    region = _bool_map(region, grid, "region")
    valid = _bool_map(valid, grid, "valid")
    if not max_distance > 0:
        raise ConfigError(f"max_distance must be > 0 m, got {max_distance}")
    if not isinstance(max_goals, int) or max_goals < 1:
        raise ConfigError(f"max_goals must be an integer >= 1, got {max_goals!r}")
    if not region.any():
        return np.zeros((0, 3))
    distance, nearest = ndimage.distance_transform_edt(
        ~region, sampling=grid.resolution, return_indices=True)
    cells = np.argwhere(valid & (distance > 0) & (distance <= max_distance + 1e-9))
    if len(cells) == 0:
        return np.zeros((0, 3))
    xy = grid.centres(cells)
    target = grid.centres(nearest[:, cells[:, 0], cells[:, 1]].T)
    theta = np.arctan2(target[:, 1] - xy[:, 1], target[:, 0] - xy[:, 0])
    poses = np.column_stack([xy, theta])
    if robot_xy is not None:
        robot_xy = np.asarray(robot_xy, dtype=np.float64)
        if robot_xy.shape != (2,) or not np.isfinite(robot_xy).all():
            raise ConfigError(f"robot_xy must be a finite (x, y), got {robot_xy!r}")
        order = np.argsort(np.linalg.norm(xy - robot_xy, axis=1), kind="stable")
        return poses[order[:max_goals]]
    if len(poses) > max_goals:
        poses = poses[np.linspace(0, len(poses) - 1, max_goals).round().astype(int)]
    return poses


def _start_cell_xy(valid: np.ndarray, grid: GridSpec, xy: np.ndarray) -> np.ndarray | None:
    """The start itself when its cell is valid, else the nearest valid cell centre within
    START_SNAP_DISTANCE (the robot may stand on the inflated fringe of an obstacle)."""
    cell = grid.cells(xy)
    if grid.inside(cell) and valid[cell[0], cell[1]]:
        return xy
    reach = int(math.ceil(START_SNAP_DISTANCE / grid.resolution)) + 1
    lo = np.maximum(cell - reach, 0)
    hi = np.minimum(cell + reach + 1, grid.shape)
    if np.any(lo >= hi):
        return None
    window = np.argwhere(valid[lo[0]:hi[0], lo[1]:hi[1]]) + lo
    if len(window) == 0:
        return None
    centres = grid.centres(window)
    d = np.linalg.norm(centres - xy, axis=1)
    best = int(np.argmin(d))
    return centres[best] if d[best] <= START_SNAP_DISTANCE + 1e-9 else None


def _state(space, pose):
    s = space.allocState()
    s.setX(float(pose[0]))
    s.setY(float(pose[1]))
    s.setYaw(float(pose[2]))
    return s


class _GridMotionValidator(ob.MotionValidator):
    """Checks every cell a straight segment passes through, not samples along it: sampled
    checks let shortcuts clip the corners of invalid cells."""

    def __init__(self, si, valid: np.ndarray, grid: GridSpec):
        super().__init__(si)
        self._valid, self._grid = valid, grid

    def checkMotion(self, s1, s2, *_) -> bool:
        a = np.array([s1.getX(), s1.getY()])
        b = np.array([s2.getX(), s2.getY()])
        return _segment_clear(self._valid, self._grid, a, b)


def _segment_clear(valid: np.ndarray, grid: GridSpec, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether every cell the segment a -> b enters is on the grid and valid: between two
    consecutive grid-line crossings the segment stays in one cell, so one midpoint each."""
    t = [np.array([0.0, 1.0])]
    for axis in (0, 1):
        lo, hi = sorted((a[axis], b[axis]))
        if hi > lo:
            lines = grid.origin[axis] + grid.resolution * np.arange(
                math.ceil((lo - grid.origin[axis]) / grid.resolution),
                math.floor((hi - grid.origin[axis]) / grid.resolution) + 1)
            t.append((lines - a[axis]) / (b[axis] - a[axis]))
    t = np.unique(np.clip(np.concatenate(t), 0.0, 1.0))
    s = np.append(0.5 * (t[:-1] + t[1:]), 1.0)
    cells = grid.cells(a + s[:, None] * (b - a))
    return bool(grid.inside(cells).all() and valid[cells[:, 0], cells[:, 1]].all())


def _setup(valid: np.ndarray, grid: GridSpec, start):
    """A SimpleSetup over the grid's extent: states are valid on valid cells, motions when
    every cell they cross is valid."""
    space = ob.SE2StateSpace()
    x0, x1, y0, y1 = grid.extent()
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x1)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y1)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    rows, cols = grid.shape
    ox, oy, res = grid.origin[0], grid.origin[1], grid.resolution

    def is_valid(state) -> bool:
        j = math.floor((state.getX() - ox) / res)
        i = math.floor((state.getY() - oy) / res)
        return 0 <= i < rows and 0 <= j < cols and bool(valid[i, j])

    ss.setStateValidityChecker(is_valid)
    si = ss.getSpaceInformation()
    # Half a cell for what OMPL still interpolates itself; motions are checked exactly.
    si.setStateValidityCheckingResolution(0.5 * res / si.getMaximumExtent())
    motion = _GridMotionValidator(si, valid, grid)
    si.setMotionValidator(motion)
    ss.setStartState(_state(space, start))
    return ss, space, si, motion


def _solve_rrtconnect(ss, space, si, goals, config) -> bool:
    goal = ob.GoalStates(si)
    for pose in goals:
        goal.addState(_state(space, pose))
    ss.setGoal(goal)
    ss.setPlanner(og.RRTConnect(si))
    checks = 0

    def spent() -> bool:
        nonlocal checks
        checks += 1
        return checks > config.iterations

    ss.solve(ob.PlannerTerminationCondition(spent))
    return ss.haveExactSolutionPath()


def _solve_prm(ss, space, si, goals, config) -> bool:
    """One goal per query on one growing roadmap: PRM's solution thread would otherwise draw
    further goal states through the Python validity checker while the caller holds the GIL."""
    planner = og.PRM(si)
    ss.setPlanner(planner)
    deadline = time.perf_counter() + config.time_limit
    for k, pose in enumerate(goals):
        left = deadline - time.perf_counter()
        if left <= 0:
            return False
        planner.clearQuery()
        ss.setGoalState(_state(space, pose))
        ss.solve(left / (len(goals) - k))
        if ss.haveExactSolutionPath():
            return True
    return False


def _headings(path: np.ndarray) -> np.ndarray:
    """Each waypoint after the start takes the direction of the segment leading to it (the
    base turns in place, then drives straight); the last keeps its goal heading."""
    keep = np.ones(len(path), dtype=bool)
    keep[1:-1] = np.linalg.norm(np.diff(path[:-1, :2], axis=0), axis=1) > 1e-9
    path = path[keep]
    if len(path) > 2 and np.linalg.norm(path[-1, :2] - path[-2, :2]) <= 1e-9:
        path = np.delete(path, -2, axis=0)
    step = np.diff(path[:, :2], axis=0)
    path[1:-1, 2] = np.arctan2(step[:-1, 1], step[:-1, 0])
    return path


def plan_path(valid, grid: GridSpec, start, goals, config: PlannerConfig | None = None
              ) -> PlanResult:
    """A collision-free SE2 path from `start` (x, y, theta) to one of `goals` (K, 3) whose
    every point lies on a `valid` cell. Only exact solutions count. A start on an invalid cell
    moves to the nearest valid cell within 0.15 m; the path then begins with the true start,
    so its first short segment may cross that fringe."""
    t0 = time.perf_counter()
    config = (config or PlannerConfig()).check()
    valid = _bool_map(valid, grid, "valid")
    start = _poses(np.reshape(np.asarray(start, dtype=np.float64), (1, -1)), "start")[0]
    goals = _poses(goals, "goals")

    def result(path, reason):
        return PlanResult(path=path, reason=reason, planning_time=time.perf_counter() - t0)

    start_xy = _start_cell_xy(valid, grid, start[:2])
    if start_xy is None:
        return result(None, "start_invalid")
    cells = grid.cells(goals[:, :2])
    inside = grid.inside(cells)
    ok = np.zeros(len(goals), dtype=bool)
    ok[inside] = valid[cells[inside, 0], cells[inside, 1]]
    goals = goals[ok]
    if len(goals) == 0:
        return result(None, "no_valid_goal")

    ou.noOutputHandler()
    try:
        ou.RNG.setSeed(config.seed + 1)  # OMPL rejects seed 0
        # `motion` must outlive the search: OMPL holds it without owning the Python object.
        ss, space, si, motion = _setup(valid, grid, (*start_xy, start[2]))
        solve = _solve_prm if config.planner == "prm" else _solve_rrtconnect
        if not solve(ss, space, si, goals, config):
            return result(None, "no_path")
        if config.simplify:
            ss.simplifySolution()
        states = ss.getSolutionPath().getStates()
        path = np.array([(s.getX(), s.getY(), s.getYaw()) for s in states])
    finally:
        ou.restorePreviousOutputHandler()
    turn = np.abs(np.angle(np.exp(1j * (goals[:, 2] - path[-1, 2]))))
    path[-1] = goals[np.argmin(np.linalg.norm(goals[:, :2] - path[-1, :2], axis=1) + turn)]
    if np.linalg.norm(start_xy - start[:2]) > 0:
        path = np.vstack([start, path])
    path[0] = start
    return result(_headings(path), "ok")
