"""One view of a scene with the ground truth of every object category present.

For each category c in view: the object-free image (the same view re-rendered with every
instance of c hidden; the model's input) and its masks (`ground_truth`).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform

from sp_drake.sim.cameras import look_at
from sp_drake.sim.footprints import Rect, overlaps
from sp_drake.sim.ground_truth import GroundTruth, ground_truth
from sp_drake.sim.renderer import Frame, SceneRenderer
from sp_drake.sim.scene_spec import SceneSpec

HEAD_HEIGHT = 1.29  # Stretch head camera above the floor at lift-independent head pose (m)


@dataclass
class CategoryView:
    frame_free: Frame
    truth: GroundTruth


@dataclass
class ViewGroundTruth:
    frame: Frame  # with every object
    categories: dict[str, CategoryView] = field(default_factory=dict)


def categories_in_scene(scene: SceneSpec) -> list[str]:
    return sorted({o.category for o in scene.objects})


def render_with_ground_truth(renderer: SceneRenderer, X_WC: RigidTransform,
                             categories=None) -> ViewGroundTruth:
    """Render the view, then per category the object-free view and its masks."""
    scene = renderer.station.scene
    frame = renderer.render(X_WC)
    result = ViewGroundTruth(frame=frame)
    wanted = categories if categories is not None else sorted(set(
        scene.categories[n] for n in scene.object_names))
    for category in wanted:
        hidden = [n for n in scene.object_names if scene.categories[n] == category]
        free = renderer.render(X_WC, hidden=hidden)
        truth = ground_truth(category, frame.labels, free.labels, free.depth,
                             free.intrinsics, X_WC)
        result.categories[category] = CategoryView(frame_free=free, truth=truth)
    return result


def default_camera_pose(scene: SceneSpec, *, height: float = HEAD_HEIGHT,
                        distance: float = 2.6) -> RigidTransform:
    """A head-height view of the largest receptacle from a free spot about `distance` away.

    Candidate spots lie on a 0.2 m grid at least 0.35 m from walls and furniture; the spot
    whose distance to the target is nearest `distance` (then farthest from clutter) wins."""
    if scene.furniture:
        target_f = max(scene.furniture, key=lambda f: f.size[0] * f.size[1])
        target = np.array([target_f.xy[0], target_f.xy[1], 0.6 * target_f.size[2]])
    else:
        target = np.array([scene.room.width / 2, scene.room.depth / 2, 0.5])
    rects = [Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]) for f in scene.furniture]
    margin = 0.35
    best, best_key = None, None
    for x in np.arange(margin, scene.room.width - margin + 1e-9, 0.2):
        for y in np.arange(margin, scene.room.depth - margin + 1e-9, 0.2):
            spot = Rect(float(x), float(y), 0.0, 0.01, 0.01)
            if any(overlaps(spot, r, 2 * margin) for r in rects):
                continue
            key = abs(math.hypot(x - target[0], y - target[1]) - distance)
            if best_key is None or key < best_key:
                best, best_key = (float(x), float(y)), key
    if best is None:
        best = (scene.room.width / 2, scene.room.depth / 2)
    return look_at([best[0], best[1], height], target)
