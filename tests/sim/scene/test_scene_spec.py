import pytest

from sp_drake.errors import SceneError
from sp_drake.sim.scene.scene_spec import (FurnitureSpec, ObjectSpec, SceneSpec, load_scene, validate_scene,
                                     save_scene, scene_from_yaml, scene_to_yaml)


def _scene() -> SceneSpec:
    return SceneSpec(
        furniture=[FurnitureSpec(name="table_1", kind="table", xy=[2.0, 2.0])],
        objects=[ObjectSpec(name="vase_1", category="vase", xyz=[2.0, 2.0, 0.75],
                            support="table_1", surface="top")])


def test_round_trip(tmp_path):
    path = save_scene(_scene(), tmp_path / "s.yaml")
    assert load_scene(path) == _scene()


@pytest.mark.parametrize("text, message", [
    ("room: [1, 2", "not valid YAML"),
    ("- 1\n- 2\n", "expected a YAML mapping"),
    ("cellar: {}\n", "does not match the scene schema"),
    ("room_type: house\n", "unknown room_type 'house'.*with a list of rooms"),
    ("walls: [{start: [0, 0], end: [1, 0]}]\n", "walls are listed only with rooms"),
    ("rooms: [{name: a, bounds: [0, 0, 2, 2]}]\n", "a scene with rooms has room_type 'house'"),
    ("room_type: house\nrooms: [{name: a, bounds: [0, 0, 9, 2]}]\n", "leave the house"),
    ("room_type: house\nrooms: [{name: a, room_type: garage, bounds: [0, 0, 2, 2]}]\n",
     "unknown room_type 'garage'"),
    ("room_type: house\nrooms: [{name: a, bounds: [0, 0, 3, 3]}, {name: b, bounds: [2, 0, 5, 3]}]\n",
     "rooms\\[1\\] \\(b\\) overlaps room 'a'"),
    ("room_type: house\nrooms: [{name: a, bounds: [0, 0, 2, 3]}]\n"
     "walls: [{start: [2.05, 0], end: [2.05, 3], doors: [[1, 1.5]]}]\n", "at least 0.8 m"),
    ("room_type: house\nrooms: [{name: a, bounds: [0, 0, 2, 3]}]\n"
     "walls: [{start: [0, 0], end: [2, 3]}]\n", "along x or along y"),
    ("room_type: house\nrooms: [{name: a, bounds: [0, 0, 2, 3]}]\n"
     "walls: [{start: [2.05, 0], end: [2.05, 3], doors: [[0.5, 1.5], [1.2, 2.5]]}]\n",
     "overlaps another door"),
    ("room: {width: wide}\n", "does not match the scene schema"),
    ("room: {width: -1}\n", "must be positive"),
    ("room_type: garage\n", "unknown room_type"),
    ("furniture: [{name: a, kind: throne, xy: [1, 1]}]\n", "unknown kind 'throne'"),
    ("furniture: [{name: a, kind: table, xy: [9, 1]}]\n", "outside the room"),
    ("furniture: [{name: a, kind: table, xy: [1, 1]}, {name: a, kind: bed, xy: [2, 2]}]\n",
     "name must be unique"),
    ("objects: [{name: o, category: unicorn}]\n", "unknown category 'unicorn'"),
    ("objects: [{name: o, category: vase, xyz: [1, 1, 0], support: table_9}]\n",
     "support 'table_9'"),
    ("objects: [{name: o, category: vase, xyz: [1, 1, .nan]}]\n", "finite"),
    ("version: 7\n", "version 7 is not supported"),
    ("room: {floor_material: velvet}\n", "room.floor_material: unknown material 'velvet'"),
    ("furniture: [{name: a, kind: table, xy: [1, 1], material: jade}]\n",
     "unknown material 'jade'"),
    ("furniture: [{name: a, kind: table, xy: [1, 1], variant: hexagonal}]\n",
     "unknown variant 'hexagonal'"),
    ("objects: [{name: o, category: vase, xyz: [1, 1, 0], variant: urn}]\n",
     "unknown variant 'urn'"),
    ("lighting: {lights: [{type: laser}]}\n", "lights\\[0\\].type"),
])
def test_bad_yaml_is_rejected_clearly(text, message):
    with pytest.raises(SceneError, match=message):
        scene_from_yaml(text, source="bad.yaml")


def test_missing_file_and_failed_save_keep_existing(tmp_path):
    with pytest.raises(SceneError, match="cannot read scene file"):
        load_scene(tmp_path / "nope.yaml")
    path = save_scene(_scene(), tmp_path / "s.yaml")
    before = path.read_text()
    broken = _scene()
    broken.furniture[0].kind = "throne"
    with pytest.raises(SceneError):
        save_scene(broken, path)
    assert path.read_text() == before
    assert scene_to_yaml(_scene()) == before


def _sampled():
    from sp_drake.sim.scene.sampler import sample_scene

    return sample_scene(2, "living_room")


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.furniture[0].xy.__setitem__(0, 0.05), "sticks out of the"),
    (lambda s: s.furniture[1].xy.__setitem__(slice(None), list(s.furniture[0].xy)), "overlaps"),
    (lambda s: s.objects[0].xyz.__setitem__(2, s.objects[0].xyz[2] + 0.3), "does not rest on"),
    (lambda s: setattr(s.objects[0], "surface", "roof"), "has no surface 'roof'"),
    (lambda s: s.objects[0].xyz.__setitem__(0, s.objects[0].xyz[0] + 3.0), "hangs off|outside"),
])
def test_impossible_scenes_are_rejected_when_built(edit, message):
    from sp_drake.sim.scene.scene_checks import check_scene_geometry

    scene = _sampled()
    check_scene_geometry(scene)
    edit(scene)
    with pytest.raises(SceneError, match=message):
        check_scene_geometry(validate_scene(scene))
