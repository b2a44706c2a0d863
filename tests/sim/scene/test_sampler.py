"""The sampler's scenes: deterministic, inside the room, objects resting on valid surfaces."""

import math

import numpy as np
import pytest

from sp_drake.errors import SPError
from sp_drake.sim.scene.footprints import Rect, inside, overlaps
from sp_drake.sim.models.furniture import build_receptacle
from sp_drake.sim.scene.spec_models import receptacle_model
from sp_drake.sim.scene.sampler import populate, sample_scene
from sp_drake.sim.scene.scene_spec import FLOOR, FurnitureSpec, SceneSpec, scene_to_yaml
from sp_drake.vocabulary import valid_receptacles

SEEDS = [(seed, room) for room in ("living_room", "bedroom", "kitchen", "office")
         for seed in range(12)]


def _local(f: FurnitureSpec, xyz):
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    dx, dy = xyz[0] - f.xy[0], xyz[1] - f.xy[1]
    return c * dx + s * dy, -s * dx + c * dy


def test_same_seed_same_scene():
    assert scene_to_yaml(sample_scene(3, "bedroom")) == scene_to_yaml(sample_scene(3, "bedroom"))
    assert scene_to_yaml(sample_scene(3, "bedroom")) != scene_to_yaml(sample_scene(4, "bedroom"))
    assert sample_scene(5).room_type == sample_scene(5).room_type


@pytest.mark.parametrize("seed, room", SEEDS)
def test_objects_rest_on_valid_receptacles(seed, room):
    scene = sample_scene(seed, room)
    assert scene.objects
    furniture = scene.furniture_by_name()
    rects = [Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]) for f in scene.furniture]
    for i, a in enumerate(rects):
        assert inside(a, 0, 0, scene.room.width, scene.room.depth)
        assert not any(overlaps(a, b) for b in rects[i + 1:])
    by_surface = {}
    for o in scene.objects:
        if o.support == FLOOR:
            assert o.category == "trash can" and o.xyz[2] == 0.0
            r = Rect(o.xyz[0], o.xyz[1], o.yaw, o.size[0], o.size[1])
            assert inside(r, 0, 0, scene.room.width, scene.room.depth)
            assert not any(overlaps(r, b) for b in rects)
            continue
        f = furniture[o.support]
        assert f.kind in valid_receptacles(o.category)
        surface = {s.name: s for s in receptacle_model(f).surfaces}[o.surface]
        assert o.xyz[2] == pytest.approx(surface.center[2], abs=1e-4)
        assert o.size[2] <= surface.clearance
        lx, ly = _local(f, o.xyz)
        rect = Rect(lx, ly, o.yaw - f.yaw, o.size[0], o.size[1])
        sw, sd = surface.size
        assert inside(rect, surface.center[0] - sw / 2, surface.center[1] - sd / 2,
                      surface.center[0] + sw / 2, surface.center[1] + sd / 2), o.name
        for other in by_surface.setdefault((f.name, o.surface), []):
            assert not overlaps(rect, other), o.name
        by_surface[(f.name, o.surface)].append(rect)


def test_cushions_follow_context_on_a_couch():
    couch = FurnitureSpec(name="couch_1", kind="couch", xy=[2.5, 3.4], size=[2.2, 0.9, 0.85])
    scene = populate(SceneSpec(furniture=[couch]), {"cushion": 3}, seed=1)
    seat = next(s for s in build_receptacle("couch", (2.2, 0.9, 0.85), (0.5,) * 3,
                                            (0.5,) * 3).surfaces if s.name == "seat")
    us = [(_local(couch, o.xyz)[0] - seat.center[0]) / (seat.size[0] / 2) for o in scene.objects]
    back = seat.center[1] + seat.size[1] / 2
    gaps = [back - (_local(couch, o.xyz)[1] + o.size[1] / 2) for o in scene.objects]
    assert len(us) == 3
    assert us[0] < -0.5 and us[1] > 0.5 and abs(us[2]) < 0.2  # arms first, then the middle
    assert all(g < 0.08 for g in gaps)  # against the backrest


def test_books_stand_in_a_row_on_shelves():
    shelves = FurnitureSpec(name="shelves_1", kind="shelves", xy=[2.0, 3.6],
                            size=[1.0, 0.35, 1.6])
    scene = populate(SceneSpec(furniture=[shelves]), {"book": 4}, seed=2)
    assert len(scene.objects) == 4
    assert len({o.surface for o in scene.objects}) == 1
    xs = sorted(_local(shelves, o.xyz)[0] for o in scene.objects)
    gaps = np.diff(xs)
    assert (gaps < 0.08).all()  # side by side
    assert all(o.size[0] < o.size[2] for o in scene.objects)  # upright: thin, tall


def test_bad_requests_raise():
    with pytest.raises(SPError, match="unknown room type"):
        sample_scene(0, "garage")
    with pytest.raises(SPError, match="unknown object category"):
        populate(SceneSpec(), {"unicorn": 1}, seed=0)
    for seed in (-1, 1.5, "3", True):
        with pytest.raises(SPError, match="non-negative integer"):
            sample_scene(seed)
        with pytest.raises(SPError, match="non-negative integer"):
            populate(sample_scene(0), {"book": 1}, seed=seed)
    assert sample_scene(np.int64(0)) == sample_scene(0)
