"""The largest-flat-slab placement point on synthetic base-frame point clouds."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError, ImageError
from sp_drake.planning.placement_point import height_filter, largest_slab_point


def _rect(rng, n, centre, size, z, noise=0.003):
    xy = np.asarray(centre) + (rng.random((n, 2)) - 0.5) * np.asarray(size)
    return np.column_stack([xy, z + rng.normal(0.0, noise, n)])


def _table_scene(rng):
    table = _rect(rng, 3000, (1.0, 0.2), (1.0, 0.6), 0.75)
    floor = _rect(rng, 800, (1.0, 0.0), (3.0, 3.0), 0.0)
    wall = np.column_stack([np.full(400, 2.2), np.full(400, -0.8), rng.uniform(0, 2, 400)])
    clutter = rng.uniform((-1, -1, 0), (3, 2, 2), (200, 3))
    return np.vstack([table, floor, wall, clutter])


def test_point_is_the_table_top_centre():
    points = height_filter(_table_scene(np.random.default_rng(1)), 0.1, 1.5)
    assert points[:, 2].min() >= 0.1
    found = largest_slab_point(points)
    assert np.linalg.norm(found.point[:2] - [1.0, 0.2]) < 0.05
    assert found.point[2] == pytest.approx(0.75, abs=0.01)
    assert found.slab_size > 1000


def test_the_bigger_of_two_surfaces_wins():
    rng = np.random.default_rng(2)
    small = _rect(rng, 300, (0.0, 0.0), (0.3, 0.3), 0.45)
    big = _rect(rng, 1200, (1.5, 0.0), (1.0, 0.6), 0.80)
    found = largest_slab_point(np.vstack([small, big]))
    assert np.linalg.norm(found.point[:2] - [1.5, 0.0]) < 0.05
    assert found.point[2] == pytest.approx(0.80, abs=0.01)


def test_near_ties_in_score_go_to_the_bigger_surface():
    # Both fill the scoring box; the small one is a little denser, so it has the top score.
    rng = np.random.default_rng(0)
    small = _rect(rng, 280, (0.0, 0.0), (0.45, 0.45), 0.45)
    big = _rect(rng, 1200, (1.5, 0.0), (1.0, 1.0), 0.80)
    cloud = np.vstack([small, big])
    assert largest_slab_point(cloud, tie_fraction=0.0).point[2] == pytest.approx(0.45, abs=0.01)
    found = largest_slab_point(cloud)
    assert found.point[2] == pytest.approx(0.80, abs=0.01)
    assert found.slab_size > 1000
    subsampled = [largest_slab_point(cloud, max_points=500, seed=3).point for _ in range(2)]
    assert np.array_equal(*subsampled)


def test_a_ramp_scores_lower_than_a_flat_surface_of_the_same_area():
    rng = np.random.default_rng(3)
    flat = _rect(rng, 1500, (0.0, 0.0), (0.8, 0.8), 0.6)
    ramp = _rect(rng, 1500, (2.0, 0.0), (0.8, 0.8), 0.0)
    ramp[:, 2] = 0.4 + 0.5 * (ramp[:, 0] - 2.0)  # 27 degrees
    ramp_only = largest_slab_point(ramp)
    flat_only = largest_slab_point(flat)
    assert ramp_only.score < 0.3 * flat_only.score
    both = largest_slab_point(np.vstack([flat, ramp]))
    assert both.point[2] == pytest.approx(0.6, abs=0.01)
    assert np.linalg.norm(both.point[:2]) < 0.05


def test_a_ring_shaped_slab_gives_a_point_on_the_slab():
    rng = np.random.default_rng(4)
    angle, radius = rng.uniform(0, 2 * np.pi, 2000), rng.uniform(0.5, 0.7, 2000)
    ring = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.full(2000, 0.5)])
    found = largest_slab_point(ring)
    assert 0.45 < np.linalg.norm(found.point[:2]) < 0.75


def test_empty_clouds_give_none():
    assert largest_slab_point(np.zeros((0, 3))) is None
    assert largest_slab_point(np.full((5, 3), np.nan)) is None
    assert largest_slab_point(height_filter(np.array([[0.0, 0.0, 0.0]]), 0.1, 1.0)) is None


def test_bad_input_raises():
    with pytest.raises(ImageError, match=r"\(N, 3\)"):
        largest_slab_point(np.zeros((4, 2)))
    with pytest.raises(ImageError, match="points"):
        height_filter(np.zeros(3), 0.0, 1.0)
    with pytest.raises(ConfigError, match="xy_radius"):
        largest_slab_point(np.zeros((4, 3)), xy_radius=0.0)
