"""Place-step geometry: frames, the free run ahead, what the object must clear, overhangs,
room beside the point."""

import numpy as np
import pytest

from sp_drake.esp.place_geometry import (base_from_world, free_above, free_run, grasp_target,
                                         obstacle_top, pull_in_points, snap_to_surface,
                                         with_room_beside, world_from_base)
from sp_drake.perception.grid import GridSpec


def test_base_and_world_frames_invert():
    pose = (1.0, 2.0, 0.7)
    points = np.array([[1.5, 2.5, 0.3], [0.0, 0.0, 1.0]])
    assert np.allclose(world_from_base(base_from_world(points, pose), pose), points)
    # The base's -y axis: a point to the robot's right.
    right = world_from_base([[0.0, -1.0, 0.0]], (0.0, 0.0, 0.0))[0]
    assert np.allclose(right, [0.0, -1.0, 0.0])


def test_free_run_stops_at_an_obstacle():
    grid = GridSpec.around((0.0, 0.0), size=4.0)
    blocked = np.zeros(grid.shape, dtype=bool)
    i, j = grid.cells((1.0, 0.0))
    blocked[:, j:] = True  # a wall from x = 1.0 on
    run = free_run(blocked, grid, (0.0, 0.0, 0.0), 2.0)
    assert 0.9 <= run <= 1.0
    assert free_run(blocked, grid, (0.0, 0.0, np.pi), 1.5) == pytest.approx(1.5)


def test_obstacle_top_sees_only_near_the_way():
    cloud = np.array([[0.5, 0.0, 0.6], [0.5, 1.0, 1.2], [0.5, 0.1, 2.0]])
    assert obstacle_top(cloud, (0.0, 0.0), (1.0, 0.0), radius=0.3) == pytest.approx(0.6)


def test_free_above_rejects_points_under_a_shelf_board():
    board_low = np.array([[x, y, 0.5] for x in np.linspace(0, 0.4, 5) for y in (0.0, 0.1)])
    board_high = board_low + [0.0, 0.0, 0.3]
    top = np.array([[1.0, 0.0, 0.8]])
    cloud = np.vstack([board_low, board_high, top])
    keep = free_above(np.vstack([board_low[:1], top]), cloud, height=0.35, radius=0.08)
    assert keep.tolist() == [False, True]
    assert free_above(board_low[:1], cloud, height=0.2, radius=0.08).tolist() == [True]


def test_a_point_against_a_wall_moves_out_along_its_surface_to_where_the_object_fits():
    # A shelf top at z 0.8 from x 0 to 0.6, a wall rising behind it at x 0.6.
    top = np.array([[x, y, 0.8] for x in np.arange(0.0, 0.61, 0.02) for y in (-0.1, 0.0, 0.1)])
    wall = np.array([[0.6, y, z] for y in np.arange(-0.3, 0.31, 0.05)
                     for z in np.arange(0.8, 1.3, 0.05)])
    cloud = np.vstack([top, wall])
    kwargs = dict(radius=0.12, height=0.3, z_tol=0.015)
    moved = with_room_beside([0.55, 0.0, 0.8], top, cloud, **kwargs)
    assert 0.6 - moved[0] > 0.12 and moved[0] == pytest.approx(0.46)
    assert moved[1] == pytest.approx(0.0) and moved[2] == pytest.approx(0.8)
    clear = with_room_beside([0.2, 0.1, 0.8], top, cloud, **kwargs)
    assert clear.tolist() == [0.2, 0.1, 0.8]
    # Nowhere on the narrow top 0.12 m from the wall: the point stays where it was.
    narrow = top[top[:, 0] > 0.5]
    assert with_room_beside([0.55, 0.0, 0.8], narrow, cloud, **kwargs).tolist() == [0.55, 0.0, 0.8]


def test_grasp_target_clears_the_hanging_object():
    point = np.array([0.0, -0.5, 0.75])
    assert grasp_target(point, 0.05, release_clearance=0.15, object_clearance=0.04)[2] == \
        pytest.approx(0.90)
    assert grasp_target(point, 0.2, release_clearance=0.15, object_clearance=0.04)[2] == \
        pytest.approx(0.99)


def test_placing_poses_stand_square_to_the_nearest_edge():
    from sp_drake.esp.place_geometry import placing_poses

    grid = GridSpec.around((1.0, 1.0), size=4.0)
    centres = grid.centres(np.argwhere(np.ones(grid.shape, dtype=bool))).reshape(*grid.shape, 2)
    table = (np.abs(centres[..., 0] - 1.0) < 0.5) & (np.abs(centres[..., 1] - 1.0) < 0.3)
    point = (1.1, 1.2)  # 0.1 m inside the table's +y edge
    poses = placing_poses(point, ~table, grid, distances=(0.5,), angles_deg=(0.0,))
    assert poses.shape == (1, 3)
    x, y, theta = poses[0]
    assert x == pytest.approx(1.1, abs=0.03) and y == pytest.approx(1.7, abs=0.03)
    arm = np.array([np.sin(theta), -np.cos(theta)])  # the base's -y axis
    assert np.allclose(arm, [0.0, -1.0], atol=0.05)  # the arm points back at the table
    assert len(placing_poses(point, np.zeros(grid.shape, bool), grid, distances=(0.5,))) == 0


def test_overhang_is_the_board_above():
    from sp_drake.esp.place_geometry import overhang_height

    cloud = np.array([[0.0, 0.0, 0.5], [0.05, 0.0, 0.9], [0.0, 0.05, 1.3], [1.0, 0.0, 0.6]])
    assert overhang_height(cloud, (0.0, 0.0, 0.5), radius=0.2) == pytest.approx(0.9)
    assert overhang_height(cloud, (1.0, 0.0, 0.6), radius=0.2) == np.inf


def _table_cloud(x_range, y_range, z, spacing=0.02):
    xs, ys = np.arange(*x_range, spacing), np.arange(*y_range, spacing)
    return np.array([[x, y, z] for x in xs for y in ys])


def test_pull_in_walks_towards_the_base_on_the_same_surface_and_stops_short_of_the_edge():
    table = _table_cloud((0.0, 1.0), (0.0, 0.6), 0.75)  # edge nearest the base at y = 0
    floor = _table_cloud((0.0, 1.0), (-1.0, -0.02), 0.0)
    cloud = np.vstack([table, floor])
    point, base = np.array([0.5, 0.45, 0.75]), (0.5, -0.6)
    pulled = pull_in_points(point, base, cloud, distances=[0.3, 0.1, 0.2, 0.4], margin=0.1)
    assert pulled[:, 1].round(2).tolist() == [0.35, 0.25, 0.15]  # nearest first; 0.4 is
    assert np.allclose(pulled[:, [0, 2]], [0.5, 0.75])  # within 0.1 of the edge: refused
    # A surface at another height (a shelf board below) is not the same receptacle.
    shelf = _table_cloud((0.0, 1.0), (0.0, 0.6), 0.40)
    assert len(pull_in_points(point, base, shelf, distances=[0.1, 0.2], margin=0.1)) == 0
    assert len(pull_in_points(point, base, np.zeros((0, 3)), distances=[0.1], margin=0.1)) == 0


def test_snap_to_surface_sets_voxel_centres_on_the_measured_surface():
    cloud = _table_cloud((0.0, 1.0), (0.0, 0.6), 0.737)
    points = np.array([[0.5, 0.3, 0.725], [3.0, 3.0, 0.725], [0.5, 0.3, 0.425]])
    snapped = snap_to_surface(points, cloud, xy_radius=0.05, dz=0.05)
    assert snapped[:, 2] == pytest.approx([0.737, 0.725, 0.425])  # unseen or far: kept
    assert np.array_equal(snapped[:, :2], points[:, :2])
