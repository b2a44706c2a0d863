"""The eSP top-down maps on synthetic, analytically ray-cast depth images."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from sp_drake.errors import ConfigError, ImageError
from sp_drake.perception.grid import GridSpec
from sp_drake.perception.semantic_map import MapConfig, SemanticMap
from sp_drake.sim.render.cameras import Intrinsics, look_from

# The optical axis passes exactly through pixel (160, 120); stride 2 keeps that pixel.
K = Intrinsics(width=320, height=240, fx=200.0, fy=200.0, cx=160.0, cy=120.0)
# Centred off the origin so that x = 1.3, 2.0 and y = 0 fall inside cells, not on edges.
GRID = GridSpec.around((0.012, 0.012), size=10.0, resolution=0.05)


def _rays_W(X_WC):
    u, v = np.meshgrid(np.arange(K.width), np.arange(K.height))
    rays_C = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones(u.shape)], -1)
    return rays_C @ X_WC.rotation().matrix().T  # unit optical-axis component: t is depth


def _cast(X_WC, floor=True, wall_x=None, box=None):
    """Depth (inf = no return) of a floor z = 0, a wall x = wall_x and an axis-aligned
    box ((lo), (hi)) seen from X_WC."""
    d, p = _rays_W(X_WC), X_WC.translation()
    t = np.full(d.shape[:2], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        if floor:
            t = np.minimum(t, np.where(d[..., 2] < 0, -p[2] / d[..., 2], np.inf))
        if wall_x is not None:
            t = np.minimum(t, np.where(d[..., 0] > 0, (wall_x - p[0]) / d[..., 0], np.inf))
        if box is not None:
            lo, hi = (np.asarray(b, float) for b in box)
            t1, t2 = (lo - p) / d, (hi - p) / d
            near = np.nanmax(np.minimum(t1, t2), axis=-1)
            far = np.nanmin(np.maximum(t1, t2), axis=-1)
            t = np.minimum(t, np.where((near <= far) & (near > 0), near, np.inf))
    return t.astype(np.float32)


def _looking_down(height):
    """Camera `height` m above the origin looking straight down, image x along world +x."""
    R = RotationMatrix(np.column_stack([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]]))
    return RigidTransform(R, [0.0, 0.0, height])


def test_image_centre_lands_where_the_optical_axis_meets_the_floor():
    X_WC = look_from(0.0, 0.0, 1.3, 0.0, -45.0)  # axis meets the floor at x = 1.3 / tan 45
    depth = _cast(X_WC)
    sp = np.zeros(depth.shape, np.float32)
    sp[120, 160] = 1.0
    m = SemanticMap(GRID, MapConfig(min_sp_cells=1))
    m.integrate(depth, sp, K, X_WC)
    i, j = GRID.cells([1.3 / math.tan(math.radians(45.0)), 0.0])
    sp_map = m.sp_map()
    assert sp_map[i, j] == 1.0
    assert sp_map.sum() == 1.0
    assert sp_map.dtype == np.float32


def test_sp_map_sums_the_sp_voxels_over_height():
    X_WC = look_from(0.0, 0.0, 1.0, 0.0, 0.0)
    depth = np.full((K.height, K.width), 2.0, np.float32)  # a fronto-parallel wall at x = 2
    z = 1.0 - (np.arange(K.height) - K.cy) * 2.0 / K.fy
    sp = np.zeros(depth.shape, np.float32)
    sp[(z > 0.505) & (z < 0.995), :] = 0.9  # SP from 0.5 to 1.0 m: voxel layers 10..19
    m = SemanticMap(GRID, MapConfig())
    m.integrate(depth, sp, K, X_WC)
    j = GRID.cells([2.0, 0.0])[1]
    rows = np.unique(GRID.cells(np.stack([np.full(50, 2.0), np.linspace(-1.5, 1.5, 50)], -1))[:, 0])
    sp_map = m.sp_map()
    assert np.all(sp_map[rows, j] == 10.0)
    assert sp_map.sum() == 10.0 * np.count_nonzero(sp_map)
    assert np.all(m.sp_map(min_height=0.75)[rows, j] == 5.0)
    # A second view of the same wall adds no height.
    m.integrate(depth, sp, K, X_WC)
    assert np.array_equal(m.sp_map(), sp_map)


def test_occupancy_marks_the_box_and_not_the_floor():
    X_WC = look_from(0.0, 0.0, 1.3, 0.0, -45.0)
    box = ((1.0, -0.2, 0.0), (1.4, 0.2, 0.5))
    depth = _cast(X_WC, box=box)
    m = SemanticMap(GRID, MapConfig())
    m.integrate(depth, np.zeros(depth.shape, np.float32), K, X_WC)
    occupied = m.occupied()
    xy = GRID.centres(np.argwhere(occupied))
    assert len(xy) >= 0.8 * (0.4 / 0.05) ** 2
    assert np.all((xy[:, 0] > 1.0 - 0.05) & (xy[:, 0] < 1.4 + 0.05))
    assert np.all(np.abs(xy[:, 1]) < 0.2 + 0.05)
    floor_cell = tuple(GRID.cells([2.0, 0.6]))
    assert m.explored()[floor_cell] and not occupied[floor_cell] and m.free()[floor_cell]


def test_free_space_is_carved_between_the_camera_and_a_wall():
    X_WC = look_from(0.0, 0.0, 1.0, 0.0, 0.0)  # floor first seen at 1 / 0.6 = 1.67 m
    depth = _cast(X_WC, wall_x=2.0)
    m = SemanticMap(GRID, MapConfig())
    m.integrate(depth, np.zeros(depth.shape, np.float32), K, X_WC)
    between, wall, behind = (tuple(GRID.cells(p)) for p in ([1.0, 0.0], [2.0, 0.0], [2.5, 0.0]))
    assert m.free()[between]
    assert m.occupied()[wall] and not m.free()[wall]
    assert not m.explored()[behind]
    assert 0.0 < m.coverage() < 0.2
    area = np.zeros(GRID.shape, bool)
    area[between] = True
    assert m.coverage(area) == 1.0


def test_largest_sp_instance_picks_the_bigger_blob():
    X_WC = _looking_down(2.0)  # 1 cm per pixel on the floor
    depth = np.full((K.height, K.width), 2.0, np.float32)
    sp = np.zeros(depth.shape, np.float32)
    sp[20:60, 20:60] = 1.0  # 0.4 m square around (-1.2, 0.8)
    sp[100:200, 200:300] = 1.0  # 1 m square around (0.9, -0.3)
    sp[230, 10] = 1.0  # a one-cell speck, below min_sp_cells
    m = SemanticMap(GRID, MapConfig())
    assert m.largest_sp_instance() is None
    m.integrate(depth, sp, K, X_WC)
    assert m.sp_instances().max() == 2
    largest = m.largest_sp_instance()
    assert largest[tuple(GRID.cells([0.9, -0.3]))]
    assert not largest[tuple(GRID.cells([-1.2, 0.8]))]
    assert 300 < largest.sum() < 500
    assert m.largest_sp_instance(min_height=0.1) is None  # all on the floor


def test_the_map_keeps_each_voxels_peak_probability_for_a_lower_threshold():
    X_WC = _looking_down(2.0)  # 1 cm per pixel on the floor
    depth = np.full((K.height, K.width), 2.0, np.float32)
    sp = np.zeros(depth.shape, np.float32)
    sp[20:60, 20:60] = 0.3  # a likely place, under the SP threshold
    sp[100:200, 200:300] = 0.7
    m = SemanticMap(GRID, MapConfig())
    m.integrate(depth, sp, K, X_WC)
    m.integrate(depth, np.zeros(depth.shape, np.float32), K, X_WC)  # a later miss keeps it
    assert m.sp_instances().max() == 1
    assert m.sp_instances(threshold=0.25).max() == 2
    assert m.sp_instances(threshold=0.8).max() == 0
    weak = m.sp_instances(threshold=0.25) > 0
    weak &= ~(m.sp_instances() > 0)
    points = m.sp_points(weak, threshold=0.25)
    assert 60 <= len(points) <= 90  # a 0.4 m square of 5 cm cells
    assert np.allclose(points[:, 2], 0.025)  # the floor layer's centre
    assert np.all(np.abs(points[:, :2] - [-1.2, 0.8]).max(axis=1) < 0.25)
    assert len(m.sp_points(weak)) == 0  # nothing there over 0.5
    assert len(m.sp_points(weak, min_height=0.1, threshold=0.25)) == 0


def test_goal_order_ranks_regions_by_area_or_by_how_consistently_views_marked_them():
    X_WC = _looking_down(2.0)  # 1 cm per pixel on the floor
    depth = np.full((K.height, K.width), 2.0, np.float32)
    both = np.zeros(depth.shape, np.float32)
    both[20:60, 20:60] = 0.9  # small, marked by both views, around (-1.2, 0.8)
    first = both.copy()
    first[100:200, 200:300] = 0.9  # large, marked by the first view only, around (0.9, -0.3)
    small, large = tuple(GRID.cells([-1.2, 0.8])), tuple(GRID.cells([0.9, -0.3]))
    best = {}
    for order in ("area", "consistency", "evidence"):
        m = SemanticMap(GRID, MapConfig(goal_order=order))
        m.integrate(depth, first, K, X_WC)
        m.integrate(depth, both, K, X_WC)
        ranked = m.ranked_sp_instances()
        assert len(ranked) == 2
        best[order] = ranked[0]
    assert best["area"][0][large] and not best["area"][0][small]
    assert best["consistency"][0][small] and not best["consistency"][0][large]
    assert best["evidence"][0][large]  # 400 cells at 0.45 outweigh 64 at 0.9
    stats = best["area"][1]
    assert 300 < stats["cells"] < 500 and stats["peak"] == pytest.approx(0.9, abs=0.01)
    assert stats["consistency"] == pytest.approx(0.45, abs=0.03)  # 0.9 in one view of two
    assert stats["evidence"] == pytest.approx(stats["consistency"] * stats["cells"], rel=0.01)
    assert best["consistency"][1]["consistency"] > 0.75  # its edge cells are partly off it
    assert np.allclose(stats["centre_xy"], [0.9, -0.3], atol=0.1)
    with pytest.raises(ConfigError, match="goal_order"):
        MapConfig(goal_order="nearest").check()


def test_a_fallback_threshold_over_the_sp_threshold_is_refused():
    with pytest.raises(ConfigError, match="fallback_sp_threshold"):
        MapConfig(sp_threshold=0.5, fallback_sp_threshold=0.6).check()


def test_copy_is_independent():
    X_WC = _looking_down(2.0)
    depth = np.full((K.height, K.width), 2.0, np.float32)
    m = SemanticMap(GRID, MapConfig())
    snapshot = m.copy()
    m.integrate(depth, np.ones(depth.shape, np.float32), K, X_WC)
    assert m.explored().any() and m.sp_map().any()
    assert not snapshot.explored().any() and not snapshot.sp_map().any()


def test_far_returns_are_ignored():
    X_WC = _looking_down(2.0)
    depth = np.full((K.height, K.width), 2.0, np.float32)
    m = SemanticMap(GRID, MapConfig(max_range=1.5))
    m.integrate(depth, np.ones(depth.shape, np.float32), K, X_WC)
    assert not m.explored().any() and not m.sp_map().any()


def test_nan_depth_raises():
    X_WC = _looking_down(2.0)
    depth = np.full((K.height, K.width), 2.0, np.float32)
    depth[7, 3] = np.nan  # off the stride-2 lattice: still caught
    with pytest.raises(ImageError, match="NaN"):
        SemanticMap(GRID).integrate(depth, np.zeros(depth.shape, np.float32), K, X_WC)


def test_wrong_shape_sp_prob_raises():
    depth = np.full((K.height, K.width), 2.0, np.float32)
    with pytest.raises(ImageError, match="sp_prob"):
        SemanticMap(GRID).integrate(depth, np.zeros((10, 10), np.float32), K, _looking_down(2))


def test_bad_config_raises():
    with pytest.raises(ConfigError, match="pixel_stride"):
        SemanticMap(GRID, MapConfig(pixel_stride=0))
    with pytest.raises(ConfigError, match="resolution"):
        SemanticMap(GRID, MapConfig(resolution=0.1))
