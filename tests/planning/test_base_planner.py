import threading

import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.perception.grid import GridSpec
from sp_drake.planning.base_planner import (PlannerConfig, goal_poses, inflate, plan_path)

GRID = GridSpec(origin=(0.0, 0.0), resolution=0.05, shape=(120, 120))  # 6 x 6 m
RADIUS = 0.28


def room_with_gap_wall():
    """Outer walls, plus a wall along y = 3 m with a 1.2 m gap at x in [4, 5.2]."""
    occupied = np.zeros(GRID.shape, dtype=bool)
    occupied[[0, -1], :] = True
    occupied[:, [0, -1]] = True
    occupied[59:61, :] = True
    occupied[59:61, 80:104] = False
    return occupied


def free(occupied):
    return ~inflate(occupied, GRID, RADIUS)


def on_valid(valid, xy):
    cells = GRID.cells(xy)
    return GRID.inside(cells).all() and valid[cells[:, 0], cells[:, 1]].all()


def dense(path, step=0.005):
    points = [path[0, :2]]
    for a, b in zip(path[:-1, :2], path[1:, :2]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        points.append(a + np.linspace(0, 1, n + 1)[1:, None] * (b - a))
    return np.vstack(points)


def test_inflate_grows_one_cell_to_a_disk_of_the_radius():
    occupied = np.zeros(GRID.shape, dtype=bool)
    occupied[60, 40] = True
    grown = inflate(occupied, GRID, 0.2)
    d = np.linalg.norm(GRID.centres(np.argwhere(np.ones(GRID.shape))) - GRID.centres([60, 40]),
                       axis=1).reshape(GRID.shape)
    np.testing.assert_array_equal(grown, d <= 0.2 + 1e-9)
    assert grown[60, 44] and not grown[60, 45] and grown[64, 40] and not grown[63, 43]
    assert not inflate(np.zeros(GRID.shape, dtype=bool), GRID, 0.2).any()


def test_path_through_the_gap_stays_on_valid_cells():
    valid = free(room_with_gap_wall())
    start, goal = (1.0, 1.0, 0.0), np.array([[1.0, 5.0, np.pi / 2]])
    result = plan_path(valid, GRID, start, goal, PlannerConfig())
    assert result.reason == "ok", result
    path = result.path
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal[0])
    assert on_valid(valid, path[:, :2]) and on_valid(valid, dense(path))
    # the wall is crossed through the gap
    crossing = dense(path)[np.abs(dense(path)[:, 1] - 3.0) < 0.01]
    assert len(crossing) and ((crossing[:, 0] > 4.0) & (crossing[:, 0] < 5.2)).all()
    # intermediate headings are the direction of travel; the last keeps its goal heading
    step = np.diff(path[:, :2], axis=0)
    np.testing.assert_allclose(path[1:-1, 2], np.arctan2(step[:-1, 1], step[:-1, 0]))
    assert 0 < result.planning_time < 1.0


def test_same_seed_same_path_and_prm_also_plans():
    valid = free(room_with_gap_wall())
    start, goals = (1.0, 1.0, 0.0), np.array([[1.0, 5.0, 0.0], [5.0, 5.0, 0.0]])
    a = plan_path(valid, GRID, start, goals, PlannerConfig(seed=3)).path
    b = plan_path(valid, GRID, start, goals, PlannerConfig(seed=3)).path
    np.testing.assert_array_equal(a, b)
    prm = plan_path(valid, GRID, start, goals, PlannerConfig(planner="prm"))
    assert prm.reason == "ok" and on_valid(valid, dense(prm.path))


def test_enclosed_start_has_no_path():
    occupied = room_with_gap_wall()
    occupied[20:22, 10:40] = occupied[38:40, 10:40] = True
    occupied[20:40, 10:12] = occupied[20:40, 38:40] = True
    result = plan_path(free(occupied), GRID, (1.25, 1.5, 0.0), [[5.0, 5.0, 0.0]],
                       PlannerConfig(iterations=2000))
    assert result.path is None and result.reason == "no_path"


def test_invalid_start_and_goals_are_reported():
    valid = free(room_with_gap_wall())
    far = plan_path(valid, GRID, (3.0, 3.0, 0.0), [[1.0, 5.0, 0.0]])
    assert far.path is None and far.reason == "start_invalid"
    blocked = plan_path(valid, GRID, (1.0, 1.0, 0.0), [[3.0, 3.0, 0.0], [9.0, 1.0, 0.0]])
    assert blocked.reason == "no_valid_goal"


def test_start_on_the_inflated_fringe_moves_to_free_space():
    valid = free(room_with_gap_wall())
    start = (1.0, 3.0 + 0.05 + RADIUS - 0.1, 0.0)  # 0.1 m inside the inflated wall
    assert not on_valid(valid, np.array([start[:2]]))
    result = plan_path(valid, GRID, start, [[1.0, 5.0, 0.0]])
    assert result.reason == "ok"
    np.testing.assert_allclose(result.path[0], start)
    assert np.linalg.norm(result.path[1, :2] - start[:2]) <= 0.15
    assert on_valid(valid, dense(result.path[1:]))


def test_goal_poses_face_the_region_within_reach():
    occupied = room_with_gap_wall()
    region = np.zeros(GRID.shape, dtype=bool)
    region[80:90, 30:50] = True  # a 1 x 0.5 m couch
    occupied |= region
    valid = free(occupied)
    poses = goal_poses(region, valid, GRID, max_distance=0.5, robot_xy=(1.0, 5.5))
    assert 0 < len(poses) <= 50
    assert on_valid(valid, poses[:, :2])
    region_xy = GRID.centres(np.argwhere(region))
    to_region = np.linalg.norm(poses[:, None, :2] - region_xy[None], axis=2).min(axis=1)
    assert (to_region <= 0.5 + 1e-9).all() and (to_region > RADIUS).all()
    ahead = poses[:, :2] + to_region[:, None] * np.column_stack(
        [np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    hit = np.linalg.norm(ahead[:, None] - region_xy[None], axis=2).min(axis=1)
    assert (hit <= 0.05).all()
    robot = np.linalg.norm(poses[:, :2] - (1.0, 5.5), axis=1)
    assert (np.diff(robot) >= -1e-12).all()
    spread = goal_poses(region, valid, GRID, max_distance=0.5, max_goals=8)
    assert len(spread) == 8 and np.ptp(spread[:, 1]) > 0.5
    assert goal_poses(region, valid, GRID, max_distance=0.2).shape == (0, 3)


def test_bad_input_raises_config_error():
    valid = free(room_with_gap_wall())
    with pytest.raises(ConfigError, match="valid"):
        plan_path(valid.astype(np.uint8), GRID, (1, 1, 0), [[1, 5, 0]])
    with pytest.raises(ConfigError, match="planner"):
        plan_path(valid, GRID, (1, 1, 0), [[1, 5, 0]], PlannerConfig(planner="rrt*"))
    with pytest.raises(ConfigError, match="goals"):
        plan_path(valid, GRID, (1, 1, 0), [[1, 5]])
    with pytest.raises(ConfigError, match="iterations"):
        plan_path(valid, GRID, (1, 1, 0), [[1, 5, 0]], PlannerConfig(iterations=0))
    with pytest.raises(ConfigError, match="radius"):
        inflate(~valid, GRID, -1.0)


def test_the_search_stops_on_its_iteration_budget_not_the_clock():
    valid = free(room_with_gap_wall())
    start, goals = (1.0, 1.0, 0.0), np.array([[5.0, 5.0, 0.0]])
    assert plan_path(valid, GRID, start, goals, PlannerConfig(iterations=2)).reason == "no_path"
    idle = plan_path(valid, GRID, start, goals, PlannerConfig(simplify=False))
    busy = threading.Event()

    def hog():  # competes for the interpreter the validity checks run in
        while not busy.is_set():
            sum(range(1000))

    threads = [threading.Thread(target=hog) for _ in range(2)]
    for t in threads:
        t.start()
    try:
        loaded = plan_path(valid, GRID, start, goals, PlannerConfig(simplify=False))
    finally:
        busy.set()
        for t in threads:
            t.join()
    assert idle.reason == loaded.reason == "ok"
    np.testing.assert_array_equal(idle.path, loaded.path)
