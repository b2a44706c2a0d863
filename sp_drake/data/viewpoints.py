"""Camera viewpoints for the dataset, as the paper samples them.

*Looking at object*: for each object instance, candidate positions on circles of the
configured radii around it every `angle_step_deg`, at head height (jittered), the optical
axis through the object's centroid. A candidate is admissible when the camera is inside the
room and clear of furniture and floor objects; it is *kept* when, rendered, the object
covers at least `min_coverage` of the frame. *Random*: free-space positions with random
headings and head tilts, not filtered, so some views hold no valid placement.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from sp_drake.data.config import ViewpointConfig
from sp_drake.sim.render.cameras import look_at, look_from
from sp_drake.sim.scene.footprints import Rect, overlaps
from sp_drake.sim.scene.free_space import free_spots
from sp_drake.sim.scene.house_spec import RoomRegion, room_at
from sp_drake.sim.scene.scene_spec import FLOOR, ObjectSpec, SceneSpec, scene_rooms


@dataclass(frozen=True)
class Viewpoint:
    kind: str  # "object" or "random"
    X_WC: RigidTransform
    looked_at: str = ""  # the object a "looking at object" view centres on


def _obstacles(scene: SceneSpec) -> list[Rect]:
    rects = [Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]) for f in scene.furniture]
    rects += [Rect(o.xyz[0], o.xyz[1], o.yaw, o.size[0], o.size[1])
              for o in scene.objects if o.support == FLOOR]
    return rects


def camera_position_ok(scene: SceneSpec, x: float, y: float, config: ViewpointConfig,
                       obstacles: list[Rect] | None = None, room: RoomRegion | None = None
                       ) -> bool:
    """Inside a room (the room `room` when given), clear of its walls, and not inside or
    against any obstacle."""
    m = config.wall_clearance
    rooms = [room] if room is not None else scene_rooms(scene)
    if not any(r.contains(x, y, margin=m) for r in rooms):
        return False
    probe = Rect(x, y, 0.0, 1e-3, 1e-3)
    obstacles = _obstacles(scene) if obstacles is None else obstacles
    return not any(overlaps(probe, r, 2 * config.furniture_clearance) for r in obstacles)


def centroid(obj: ObjectSpec) -> np.ndarray:
    return np.array([obj.xyz[0], obj.xyz[1], obj.xyz[2] + obj.size[2] / 2])


def object_candidates(scene: SceneSpec, obj: ObjectSpec, config: ViewpointConfig,
                      rng: np.random.Generator) -> list[Viewpoint]:
    """Admissible "looking at object" candidates for `obj`, in a random order."""
    target = centroid(obj)
    obstacles = _obstacles(scene)
    room = room_at(scene_rooms(scene), target[0], target[1])  # views stay in its room
    out = []
    for r in config.radii:
        for a in np.arange(0.0, 360.0, config.angle_step_deg):
            x = target[0] + r * math.cos(math.radians(a))
            y = target[1] + r * math.sin(math.radians(a))
            if not camera_position_ok(scene, x, y, config, obstacles, room):
                continue
            z = config.head_height + rng.uniform(-config.height_jitter, config.height_jitter)
            if math.hypot(r, z - target[2]) < 0.2 or abs(z - target[2]) > 0.98 * math.hypot(
                    r, z - target[2]):
                continue  # too close, or looking (almost) straight down
            out.append(Viewpoint("object", look_at([x, y, z], target), obj.name))
    order = rng.permutation(len(out))
    return [out[i] for i in order]


def random_viewpoints(scene: SceneSpec, config: ViewpointConfig, n: int,
                      rng: np.random.Generator) -> list[Viewpoint]:
    """`n` views from free floor spots with random heading and head tilt."""
    spots = free_spots(scene, clearance=max(config.wall_clearance, config.furniture_clearance),
                       step=0.1)
    if not spots:
        return []
    views = []
    lo, hi = config.random_tilt_deg
    for _ in range(n):
        x, y = spots[int(rng.integers(len(spots)))]
        z = config.head_height + rng.uniform(-config.height_jitter, config.height_jitter)
        views.append(Viewpoint("random", look_from(x, y, z, rng.uniform(-180.0, 180.0),
                                                   rng.uniform(lo, hi))))
    return views


def coverage(labels: np.ndarray, label: int) -> float:
    """Fraction of the frame showing the instance with render label `label`."""
    return float((np.asarray(labels) == label).mean())
