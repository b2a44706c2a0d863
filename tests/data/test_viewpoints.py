import math

import numpy as np

from sp_drake.data.config import ViewpointConfig
from sp_drake.data.viewpoints import (camera_position_ok, centroid, coverage, object_candidates,
                                      random_viewpoints)
from sp_drake.sim.scene.free_space import free_spots
from sp_drake.sim.scene.sampler import sample_scene

SCENE = sample_scene(7, "living_room")
CONFIG = ViewpointConfig()


def test_camera_position_filter_known_cases():
    couch = next(f for f in SCENE.furniture if f.kind == "couch")
    assert not camera_position_ok(SCENE, couch.xy[0], couch.xy[1], CONFIG)  # inside it
    assert not camera_position_ok(SCENE, -0.5, 1.0, CONFIG)  # outside the room
    assert not camera_position_ok(SCENE, 0.05, 1.0, CONFIG)  # against the wall
    x, y = free_spots(SCENE, clearance=0.3)[0]
    assert camera_position_ok(SCENE, x, y, CONFIG)


def test_object_candidates_ring_the_object_and_look_at_it():
    rng = np.random.default_rng(0)
    obj = SCENE.objects[0]
    c = centroid(obj)
    views = object_candidates(SCENE, obj, CONFIG, rng)
    assert views and all(v.kind == "object" and v.looked_at == obj.name for v in views)
    for v in views:
        p = v.X_WC.translation()
        r = math.hypot(p[0] - c[0], p[1] - c[1])
        assert min(abs(r - radius) for radius in CONFIG.radii) < 1e-9
        assert abs(p[2] - CONFIG.head_height) <= CONFIG.height_jitter + 1e-9
        axis = v.X_WC.rotation().matrix()[:, 2]
        to_obj = (c - p) / np.linalg.norm(c - p)
        assert axis @ to_obj > 0.9999  # optical axis through the centroid
        assert camera_position_ok(SCENE, p[0], p[1], CONFIG)
    assert len(views) < len(CONFIG.radii) * 36  # some were filtered out


def test_random_viewpoints_are_free_and_tilted():
    rng = np.random.default_rng(1)
    views = random_viewpoints(SCENE, CONFIG, 20, rng)
    assert len(views) == 20
    for v in views:
        p = v.X_WC.translation()
        assert camera_position_ok(SCENE, p[0], p[1], CONFIG)
        pitch = math.degrees(math.asin(v.X_WC.rotation().matrix()[2, 2]))
        assert CONFIG.random_tilt_deg[0] - 1e-6 <= pitch <= CONFIG.random_tilt_deg[1] + 1e-6


def test_coverage():
    labels = np.zeros((10, 10), np.int32)
    labels[:5, :2] = 7
    assert coverage(labels, 7) == 0.1 and coverage(labels, 8) == 0.0
