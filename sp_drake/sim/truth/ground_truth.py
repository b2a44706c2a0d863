"""Ground truth for a view and an object category, from label and depth images alone.

Pure functions (no diagram): given the with-object render's labels, and the object-free
render's labels and depth with the camera, they give the paper's masks:
- target placement regions: where the instances of the category were, as seen;
- the receptacle instance map: the receptacles valid for the category;
- the receptacle-surface instance map: only their upward-facing pixels (normal within
  `max_tilt_deg` of world up), the "placeable" surfaces of RSP / RSR.
Instance maps are int32 H x W with 0 = background; an instance keeps its render label.
Depth is float32 metres with `inf` where there is no return.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from sp_drake.errors import ImageError
from sp_drake.sim.render.cameras import Intrinsics
from sp_drake.sim.truth.labels import category_mask
from sp_drake.vocabulary import check_object_category, valid_receptacles

UPWARD_TILT_DEG = 25.0


def _check_labels(labels: np.ndarray, what: str) -> np.ndarray:
    labels = np.asarray(labels)
    if labels.ndim != 2 or not np.issubdtype(labels.dtype, np.integer):
        raise ImageError(f"{what}: expected an H x W integer label image, got "
                         f"{labels.dtype} {labels.shape}")
    return labels


def check_depth(depth: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """`depth` if it is a float image of the camera's size without NaN, else ImageError."""
    depth = np.asarray(depth)
    if depth.shape != (intrinsics.height, intrinsics.width) or not np.issubdtype(
            depth.dtype, np.floating):
        raise ImageError(f"depth: expected float {intrinsics.height}x{intrinsics.width} "
                         f"metres, got {depth.dtype} {depth.shape}")
    if np.isnan(depth).any():
        raise ImageError("depth contains NaN; use inf for pixels with no return")
    return depth


def instance_map(labels: np.ndarray, categories) -> np.ndarray:
    """int32 map keeping the labels of pixels whose category is in `categories`."""
    labels = _check_labels(labels, "labels")
    keep = category_mask(labels, list(categories))
    return np.where(keep, labels, 0).astype(np.int32)


def target_regions(labels_with_objects: np.ndarray, category: str) -> np.ndarray:
    """Where the instances of `category` are visible in the with-object render."""
    return instance_map(labels_with_objects, [check_object_category(category)])


def receptacle_regions(labels: np.ndarray, category: str) -> np.ndarray:
    """The receptacles valid for `category` (evaluation table) in a render."""
    return instance_map(labels, valid_receptacles(category))


def backproject(depth: np.ndarray, intrinsics: Intrinsics, X_WC: RigidTransform) -> np.ndarray:
    """World points (H, W, 3) of every pixel; NaN where the depth has no return."""
    depth = check_depth(depth, intrinsics)
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    z = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan).astype(np.float64)
    p_C = np.stack([(u - intrinsics.cx) * z / intrinsics.fx,
                    (v - intrinsics.cy) * z / intrinsics.fy, z], axis=-1)
    R = X_WC.rotation().matrix()
    return p_C @ R.T + X_WC.translation()


def _tangent(points: np.ndarray, depth: np.ndarray, axis: int, max_jump: float) -> np.ndarray:
    """Difference to the neighbour (along `axis`) on the same surface: of the forward and
    backward neighbours, the one nearer in depth, if within `max_jump` of the depth."""
    fwd = np.full_like(points, np.nan)
    bwd = np.full_like(points, np.nan)
    jf = np.full(depth.shape, np.inf)
    jb = np.full(depth.shape, np.inf)
    lo = [slice(None)] * 2
    hi = [slice(None)] * 2
    lo[axis], hi[axis] = slice(None, -1), slice(1, None)
    lo, hi = tuple(lo), tuple(hi)
    fwd[lo] = points[hi] - points[lo]
    bwd[hi] = points[hi] - points[lo]
    with np.errstate(invalid="ignore"):
        jf[lo] = np.abs(depth[hi] - depth[lo])
        jb[hi] = np.abs(depth[hi] - depth[lo])
    jf, jb = np.nan_to_num(jf, nan=np.inf), np.nan_to_num(jb, nan=np.inf)
    t = np.where((jf <= jb)[..., None], fwd, bwd)
    with np.errstate(invalid="ignore"):
        too_far = ~(np.minimum(jf, jb) <= max_jump * depth)
    t[too_far] = np.nan
    return t


def surface_normals(points_W: np.ndarray, depth: np.ndarray,
                    max_relative_jump: float = 0.05) -> np.ndarray:
    """Unit normals (H, W, 3) from neighbouring world points, oriented towards the camera
    (a floor gives +z). Each pixel pairs with the neighbour on its own surface (depth step
    within `max_relative_jump` of its depth), so edges keep their normals; NaN where no
    neighbour qualifies."""
    z = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan).astype(np.float64)
    right = _tangent(points_W, z, 1, max_relative_jump)
    down = _tangent(points_W, z, 0, max_relative_jump)
    n = np.cross(down, right)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / norm


def upward_mask(normals: np.ndarray, max_tilt_deg: float = UPWARD_TILT_DEG) -> np.ndarray:
    """Pixels whose normal is within `max_tilt_deg` of world up."""
    nz = np.nan_to_num(normals[..., 2], nan=-1.0)
    return nz >= np.cos(np.radians(max_tilt_deg))


def receptacle_surface_regions(labels: np.ndarray, depth: np.ndarray, intrinsics: Intrinsics,
                               X_WC: RigidTransform, category: str,
                               max_tilt_deg: float = UPWARD_TILT_DEG) -> np.ndarray:
    """Upward-facing pixels of the receptacles valid for `category`."""
    receptacles = receptacle_regions(labels, category)
    if receptacles.shape != np.shape(depth):
        raise ImageError(f"labels {receptacles.shape} and depth {np.shape(depth)} differ in size")
    points = backproject(depth, intrinsics, X_WC)
    up = upward_mask(surface_normals(points, depth), max_tilt_deg)
    return np.where(up, receptacles, 0).astype(np.int32)


@dataclass
class GroundTruth:
    """The masks of one (view, category) sample."""

    category: str
    target: np.ndarray  # int32 instance map
    receptacles: np.ndarray  # int32 instance map
    surfaces: np.ndarray  # int32 instance map


def ground_truth(category: str, labels_with_objects: np.ndarray, labels_free: np.ndarray,
                 depth_free: np.ndarray, intrinsics: Intrinsics,
                 X_WC: RigidTransform) -> GroundTruth:
    """All masks for `category`: targets from the with-object render, receptacles and their
    surfaces from the object-free render (the model's input)."""
    return GroundTruth(
        category=check_object_category(category),
        target=target_regions(labels_with_objects, category),
        receptacles=receptacle_regions(labels_free, category),
        surfaces=receptacle_surface_regions(labels_free, depth_free, intrinsics, X_WC, category),
    )
