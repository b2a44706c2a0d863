"""Ground-truth functions on synthetic depth and labels (no diagram)."""

import numpy as np
import pytest

from sp_drake.errors import CategoryError, ImageError
from sp_drake.sim.render.cameras import CameraSpec, Intrinsics, camera_info, look_from
from sp_drake.sim.truth.ground_truth import (backproject, ground_truth, receptacle_surface_regions,
                                       surface_normals, upward_mask)
from sp_drake.sim.truth.labels import encode_label

K = Intrinsics.from_camera_info(camera_info(CameraSpec(width=64, height=48, fov_y_deg=60)))
X_WC = look_from(0.0, 0.0, 1.5, 0.0, -30.0)
COUCH, TABLE, VASE = encode_label("couch", 1), encode_label("table", 1), encode_label("vase", 1)


def _floor_and_wall_depth():
    """Depth of a floor z = 0 and a wall x = 3 seen from X_WC; True where the wall is seen."""
    u, v = np.meshgrid(np.arange(K.width), np.arange(K.height))
    rays_C = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones_like(u, float)], -1)
    rays_W = rays_C @ X_WC.rotation().matrix().T
    p = X_WC.translation()
    with np.errstate(divide="ignore"):
        t_floor = np.where(rays_W[..., 2] < 0, -p[2] / rays_W[..., 2], np.inf)
        t_wall = np.where(rays_W[..., 0] > 0, (3.0 - p[0]) / rays_W[..., 0], np.inf)
    wall = t_wall < t_floor
    return np.minimum(t_floor, t_wall).astype(np.float32), wall


def test_backprojection_recovers_the_planes():
    depth, wall = _floor_and_wall_depth()
    points = backproject(depth, K, X_WC)
    assert np.allclose(points[~wall][..., 2], 0.0, atol=1e-6)
    assert np.allclose(points[wall][..., 0], 3.0, atol=1e-6)


def test_normals_are_up_on_the_floor_and_sideways_on_the_wall():
    depth, wall = _floor_and_wall_depth()
    normals = surface_normals(backproject(depth, K, X_WC), depth)
    up = upward_mask(normals)
    interior = np.zeros_like(wall)
    interior[2:-2, 2:-2] = True
    floor_px = ~wall & interior
    floor_px[1:-1] &= ~wall[:-2] & ~wall[2:]  # away from the wall's edge
    assert up[floor_px].mean() > 0.98
    assert not up[wall & interior].any()


def test_surfaces_keep_only_upward_pixels_of_valid_receptacles():
    depth, wall = _floor_and_wall_depth()
    labels = np.full(depth.shape, COUCH, np.int32)
    labels[:, K.width // 2:] = TABLE
    surfaces = receptacle_surface_regions(labels, depth, K, X_WC, "cushion")
    assert set(np.unique(surfaces)) <= {0, COUCH}  # a table is no place for a cushion
    assert (surfaces[~wall & (labels == COUCH)] == COUCH).mean() > 0.9
    assert not surfaces[wall].any()
    assert not receptacle_surface_regions(labels, depth, K, X_WC, "trash can").any()


def test_ground_truth_targets_come_from_the_with_object_labels():
    depth, _ = _floor_and_wall_depth()
    free = np.full(depth.shape, COUCH, np.int32)
    with_obj = free.copy()
    with_obj[10:20, 10:20] = VASE
    gt = ground_truth("vase", with_obj, free, depth, K, X_WC)
    assert gt.target.dtype == np.int32 and (gt.target == VASE).sum() == 100
    assert gt.receptacles.sum() == 0  # a couch is not a vase receptacle
    gt = ground_truth("cushion", with_obj, free, depth, K, X_WC)
    assert gt.target.sum() == 0 and (gt.receptacles == COUCH).all()


def test_bad_inputs_raise():
    depth, _ = _floor_and_wall_depth()
    labels = np.zeros(depth.shape, np.int32)
    with pytest.raises(ImageError, match="NaN"):
        backproject(np.full_like(depth, np.nan), K, X_WC)
    with pytest.raises(ImageError, match="depth"):
        backproject(depth[:10], K, X_WC)
    with pytest.raises(ImageError, match="label image"):
        ground_truth("vase", labels.astype(float), labels, depth, K, X_WC)
    with pytest.raises(CategoryError):
        ground_truth("unicorn", labels, labels, depth, K, X_WC)
