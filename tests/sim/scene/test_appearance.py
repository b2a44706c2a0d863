from dataclasses import replace

import numpy as np

from sp_drake.sim.models.furniture import RECEPTACLE_VARIANTS
from sp_drake.sim.models.materials import FLAT, MATERIALS
from sp_drake.sim.models.objects import OBJECT_VARIANTS
from sp_drake.sim.render.cameras import CameraSpec, look_at
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.appearance import classic_look
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_spec import SCENE_FORMAT_VERSION, scene_from_yaml, scene_to_yaml
from sp_drake.vocabulary import canonical_receptacle

V1_SCENE = """version: 1
seed: 3
room_type: office
room: {width: 3.0, depth: 3.0}
furniture:
- {name: desk_1, kind: desk, xy: [1.5, 2.5], size: [1.2, 0.6, 0.75]}
objects:
- {name: laptop_1, category: laptop, xyz: [1.5, 2.4, 0.75], size: [0.32, 0.24, 0.2],
   support: desk_1, surface: top}
"""


def test_sampled_scenes_wear_materials_variants_and_lights():
    for seed, room in ((0, "living_room"), (1, "bedroom"), (2, "kitchen"), (3, "office")):
        scene = sample_scene(seed, room)
        assert scene.room.floor_material != FLAT and scene.room.wall_material == "plaster"
        assert 1 <= len(scene.lighting.lights) <= 4
        for f in scene.furniture:
            assert f.material in MATERIALS and f.material != FLAT
            assert f.variant in RECEPTACLE_VARIANTS[canonical_receptacle(f.kind)]
        for o in scene.objects:
            assert o.material in MATERIALS and o.variant in OBJECT_VARIANTS[o.category]


def test_the_next_seed_looks_different():
    scenes = [sample_scene(seed, "living_room") for seed in range(6)]
    looks = {(s.room.floor_material, tuple(s.room.floor_color), tuple(s.room.wall_color),
              s.lighting.lights[0].color[2]) for s in scenes}
    assert len(looks) == 6
    couches = {next(f.variant for f in s.furniture if f.kind == "couch") for s in scenes}
    assert len(couches) >= 2
    assert sample_scene(4, "living_room") == scenes[4]  # and the same seed the same look


def test_classic_look_keeps_the_layout_and_drops_the_appearance():
    scene = sample_scene(5, "kitchen")
    old = classic_look(scene)
    assert old.lighting.lights == [] and old.room.floor_material == FLAT
    assert all(p.material == p.accent_material == FLAT for p in old.furniture + old.objects)
    assert [p.variant for p in old.furniture] == [p.variant for p in scene.furniture]
    SceneRenderer(old, camera=CameraSpec(width=16, height=12))  # still a resting scene
    assert [(f.xy, f.size) for f in old.furniture] == [(f.xy, f.size) for f in scene.furniture]
    assert [(o.xyz, o.size) for o in old.objects] == [(o.xyz, o.size) for o in scene.objects]


def test_version_1_files_load_with_the_old_look_and_save_as_the_current_version():
    scene = scene_from_yaml(V1_SCENE)
    assert scene.version == 1 and scene.lighting.lights == []
    assert all(p.material == FLAT for p in scene.furniture + scene.objects)
    saved = scene_from_yaml(scene_to_yaml(scene))
    assert saved.version == SCENE_FORMAT_VERSION == 3 and replace(saved, version=1) == scene


def test_an_edited_material_changes_the_image_but_not_the_labels():
    base = scene_from_yaml(V1_SCENE)
    camera = CameraSpec(width=64, height=48)
    X_WC = look_at([0.5, 0.5, 1.3], [1.5, 2.2, 0.4])
    frames = []
    for floor in ("wood", "tiles"):
        scene = replace(base, room=replace(base.room, floor_material=floor))
        frames.append(SceneRenderer(scene, camera=camera).render(X_WC))
    assert np.array_equal(frames[0].labels, frames[1].labels)
    assert np.abs(frames[0].rgb.astype(int) - frames[1].rgb.astype(int)).mean() > 2

