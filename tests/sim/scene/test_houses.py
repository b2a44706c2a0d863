"""Houses: floor plans, doors the Stretch fits through, connectivity on the true floor,
hand-edit validation, and walls that render with their doors open."""

from dataclasses import replace

import numpy as np
import pytest

from sp_drake.errors import SceneError
from sp_drake.sim.render.cameras import CameraSpec, look_at
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.house_grid import floor_grid, unreachable_rooms
from sp_drake.sim.scene.house_sampler import sample_house
from sp_drake.sim.scene.house_spec import DOOR_MIN_WIDTH, room_at
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_checks import check_scene_geometry
from sp_drake.sim.scene.scene_spec import (FurnitureSpec, scene_from_yaml, scene_rooms,
                                           scene_to_yaml)


@pytest.mark.parametrize("rooms", [2, 3, 4, 5, 6])
def test_sampled_houses_have_their_rooms_wide_doors_and_are_connected(rooms):
    for seed in range(3):
        house = sample_house(seed, rooms)
        assert house.is_house and len(house.rooms) == rooms
        doors = [b - a for w in house.walls for a, b in w.doors]
        assert len(doors) >= rooms - 1 and min(doors) >= DOOR_MIN_WIDTH
        assert unreachable_rooms(house) == []
        types = [r.room_type for r in house.rooms]
        assert "living_room" in types and "kitchen" in types
        assert ("hall" in types) == (rooms >= 5)
        for f in house.furniture:  # each piece stands in one room, named after it
            assert room_at(house.rooms, *f.xy).name == f.name.split(".")[0]


def test_same_seed_same_house_and_yaml_round_trip():
    a, b = sample_house(11, 4), sample_house(11, 4)
    assert scene_to_yaml(a) == scene_to_yaml(b)
    assert scene_to_yaml(sample_house(12, 4)) != scene_to_yaml(a)
    assert scene_from_yaml(scene_to_yaml(a)) == a


def test_a_house_of_one_room_is_the_room_sampler_s_living_room():
    one = sample_house(4, 1)
    assert not one.is_house and one == sample_scene(4, "living_room")
    assert [r.bounds for r in scene_rooms(one)] == [[0.0, 0.0, one.room.width, one.room.depth]]


def test_out_of_range_room_counts_are_refused():
    for bad in (0, 7, 2.5, True):
        with pytest.raises(SceneError, match="1 to 6 rooms"):
            sample_house(0, bad)


def _door_walls(house):
    return [(k, w) for k, w in enumerate(house.walls) if w.doors]


def test_a_house_without_its_doors_is_refused_by_name():
    house = sample_house(2, 3)
    walls = [replace(w, doors=[]) for w in house.walls]
    with pytest.raises(SceneError, match="cannot reach room"):
        check_scene_geometry(replace(house, walls=walls))


def test_furniture_in_a_doorway_disconnects_the_house():
    house = sample_house(5, 2)
    (k, wall), = _door_walls(house)
    a, b = wall.doors[0]
    direction = (np.asarray(wall.end) - wall.start) / wall.length
    centre = np.asarray(wall.start) + direction * (a + b) / 2
    room = min(house.rooms, key=lambda r: abs(r.bounds[2] - centre[0]))  # left of the door
    # A wardrobe-sized chest against the door, inside the left room.
    chest = FurnitureSpec(name="blocker", kind="chest of drawers", size=[1.2, 0.5, 1.0],
                          xy=[room.bounds[2] - 0.26, float(centre[1])], yaw=np.pi / 2)
    others = [f for f in house.furniture
              if np.hypot(f.xy[0] - chest.xy[0], f.xy[1] - chest.xy[1]) > 1.2]
    kept = {f.name for f in others}
    blocked = replace(house, furniture=others + [chest],
                      objects=[o for o in house.objects if o.support in kept | {"floor"}])
    assert unreachable_rooms(blocked)
    with pytest.raises(SceneError, match="blocked by furniture"):
        check_scene_geometry(blocked)


def test_a_piece_straddling_a_wall_is_refused():
    house = sample_house(5, 2)
    left = min(house.rooms, key=lambda r: r.bounds[0])
    y = (left.bounds[1] + left.bounds[3]) / 2
    piece = FurnitureSpec(name="straddler", kind="table", xy=[left.bounds[2], y],
                          size=[1.0, 0.8, 0.75])
    with pytest.raises(SceneError, match="must stand inside one room"):
        check_scene_geometry(replace(house, furniture=house.furniture + [piece]))


def test_the_floor_grid_keeps_the_footprint_off_walls():
    house = sample_house(3, 4)
    grid = floor_grid(house)
    x, y = grid.centres()
    # No free cell lies in a wall's gap between rooms except in a doorway.
    assert (grid.free & (grid.room_index < 0)).any()  # doorways are free
    for wall in house.walls:
        if wall.along_x:
            near = np.abs(y - wall.start[1]) < 0.2
        else:
            near = np.abs(x - wall.start[0]) < 0.2
        lo, hi = sorted([wall.start[0 if wall.along_x else 1], wall.end[0 if wall.along_x else 1]])
        along = x if wall.along_x else y
        solid = near & (along > lo) & (along < hi)
        for a, b in wall.doors:
            door_lo = min(wall.start[0 if wall.along_x else 1], wall.end[0 if wall.along_x else 1])
            solid &= ~((along > door_lo + a - 0.3) & (along < door_lo + b + 0.3))
        assert not (grid.free & solid).any()


def _door_view(house):
    """A camera 1.2 m in front of a door, looking through it, and one looking at the same
    wall 1.5 m to the side of the door (both at 1 m height, straight ahead)."""
    k, wall = _door_walls(house)[0]
    a, b = wall.doors[0]
    start = np.asarray(wall.start, float)
    direction = (np.asarray(wall.end, float) - start) / wall.length
    centre = start + direction * (a + b) / 2
    normal = np.array([-direction[1], direction[0]])
    for sign in (1, -1):
        eye = centre + sign * 1.2 * normal
        if room_at(house.rooms, *eye) is not None:
            break
    side = centre + direction * ((b - a) / 2 + 0.8)
    eye_side = side + sign * 1.2 * normal
    return (look_at([*eye, 1.0], [*centre, 1.0]), look_at([*eye_side, 1.0], [*side, 1.0]))


def test_doors_render_open_and_walls_solid():
    house = sample_house(8, 2)
    renderer = SceneRenderer(house, camera=CameraSpec(width=32, height=24))
    through, at_wall = _door_view(house)
    depth_door = renderer.render(through).depth[12, 16]
    depth_wall = renderer.render(at_wall).depth[12, 16]
    assert depth_wall == pytest.approx(1.2 - house.room.wall_thickness / 2, abs=0.05)
    assert depth_door > 2.0
