"""Frontier extraction and selection on small hand-made maps."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError, ImageError
from sp_drake.perception.grid import GridSpec
from sp_drake.planning.frontiers import (Frontier, choose_frontier, frontier_clusters,
                                         frontier_mask, goal_near_frontier)

GRID = GridSpec(origin=(0.0, 0.0), resolution=0.1, shape=(20, 30))  # 3 m x 2 m


def _half_explored():
    explored = np.zeros(GRID.shape, bool)
    explored[:, :15] = True
    return explored, explored.copy()


def test_boundary_of_explored_free_space_is_a_frontier_column():
    explored, free = _half_explored()
    mask = frontier_mask(explored, free)
    expected = np.zeros(GRID.shape, bool)
    expected[:, 14] = True
    assert np.array_equal(mask, expected)
    clusters = frontier_clusters(mask, GRID)
    assert len(clusters) == 1 and clusters[0].size == 20
    assert np.allclose(clusters[0].centroid_xy, [1.45, 1.0])


def test_obstacles_are_not_frontiers():
    explored, free = _half_explored()
    free[5:10, 14] = False  # an obstacle on the boundary, explored but not free
    mask = frontier_mask(explored, free)
    assert not mask[5:10, 14].any()
    assert mask[:5, 14].all() and mask[10:, 14].all()
    assert not mask[5:10, 13].any()  # behind the obstacle all neighbours are explored
    clusters = frontier_clusters(mask, GRID)
    assert sorted(c.size for c in clusters) == [5, 10]


def test_map_edge_is_not_a_frontier():
    everything = np.ones(GRID.shape, bool)
    assert not frontier_mask(everything, everything).any()


def test_clusters_are_eight_connected_and_small_ones_dropped():
    mask = np.zeros(GRID.shape, bool)
    mask[2, 2], mask[3, 3], mask[4, 4] = True, True, True  # a diagonal: one cluster
    mask[10, 20:22] = True  # two cells: below min_size
    clusters = frontier_clusters(mask, GRID, min_size=3)
    assert len(clusters) == 1 and clusters[0].size == 3
    assert len(frontier_clusters(mask, GRID, min_size=2)) == 2


def _frontier(x, y, size):
    return Frontier(cells=GRID.cells(np.array([[x, y]] * size)), centroid_xy=np.array([x, y]),
                    size=size)


def test_choose_trades_size_against_distance():
    robot = (0.0, 0.0)
    near_small = _frontier(1.0, 0.0, 4)  # utility 4 / 2 = 2
    far_big = _frontier(2.0, 0.0, 12)  # utility 12 / 3 = 4
    far_small = _frontier(2.0, 1.0, 5)
    assert choose_frontier([near_small, far_big, far_small], robot) is far_big
    near_bigger = _frontier(1.0, 0.0, 9)  # utility 4.5
    assert choose_frontier([far_big, near_bigger], robot) is near_bigger


def test_choose_skips_frontiers_at_the_robot_and_unreachable_ones():
    at_robot = _frontier(0.2, 0.0, 50)
    other = _frontier(2.0, 1.0, 3)
    assert choose_frontier([at_robot, other], (0.0, 0.0)) is other
    assert choose_frontier([at_robot], (0.0, 0.0)) is None
    reachable = np.zeros(GRID.shape, bool)
    assert choose_frontier([other], (0.0, 0.0), reachable=reachable, grid=GRID) is None
    reachable[tuple(other.cells[0])] = True
    assert choose_frontier([other], (0.0, 0.0), reachable=reachable, grid=GRID) is other
    with pytest.raises(ConfigError, match="grid"):
        choose_frontier([other], (0.0, 0.0), reachable=reachable)


def test_goal_is_the_valid_cell_nearest_the_centroid():
    frontier = _frontier(1.45, 1.05, 5)
    valid = np.zeros(GRID.shape, bool)
    valid[:, :12] = True  # the robot centre may stand only left of x = 1.2
    goal = goal_near_frontier(frontier, valid, GRID, (0.0, 0.0))
    assert goal == pytest.approx((1.15, 1.05))
    assert goal_near_frontier(frontier, valid, GRID, (0.0, 0.0), max_distance=0.2) is None
    assert goal_near_frontier(frontier, np.zeros(GRID.shape, bool), GRID, (0.0, 0.0)) is None


def test_bad_maps_raise():
    explored, free = _half_explored()
    with pytest.raises(ImageError, match="free"):
        frontier_mask(explored, free[:, :10])
    with pytest.raises(ImageError, match="explored"):
        frontier_mask(explored.astype(np.uint8), free)
    with pytest.raises(ImageError, match="frontier mask"):
        frontier_clusters(np.zeros((3, 3), bool), GRID)
