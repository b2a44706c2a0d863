"""One view of a scene with the ground truth of every object category present.

For each category c in view: the object-free image (the same view re-rendered with every
instance of c hidden; the model's input) and its masks (`ground_truth`).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform

from sp_drake.sim.render.cameras import look_at
from sp_drake.sim.scene.free_space import free_spots
from sp_drake.sim.truth.ground_truth import GroundTruth, ground_truth
from sp_drake.sim.render.renderer import Frame, SceneRenderer
from sp_drake.sim.scene.house_spec import room_at
from sp_drake.sim.scene.scene_spec import SceneSpec, scene_rooms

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
    """A head-height view of the largest receptacle from the free spot whose distance to
    it is nearest `distance` (the room centre when nothing is free)."""
    rooms = scene_rooms(scene)
    if scene.furniture:
        target_f = max(scene.furniture, key=lambda f: f.size[0] * f.size[1])
        target = np.array([target_f.xy[0], target_f.xy[1], 0.6 * target_f.size[2]])
        room = room_at(rooms, *target_f.xy) or rooms[0]
    else:
        room = rooms[0]
        target = np.array([(room.bounds[0] + room.bounds[2]) / 2,
                           (room.bounds[1] + room.bounds[3]) / 2, 0.5])
    spots = free_spots(scene, room=room.name)  # in the target's room: no wall between
    if spots:
        x, y = min(spots, key=lambda p: abs(math.hypot(p[0] - target[0], p[1] - target[1])
                                            - distance))
    else:
        x, y = (room.bounds[0] + room.bounds[2]) / 2, (room.bounds[1] + room.bounds[3]) / 2
    return look_at([x, y, height], target)
