"""The procedural house sampler: a seed and a number of rooms give a furnished house.

The floor plan comes from `floor_plan`; each room is then furnished by the room sampler
with its own tables and conventions (`sampler.furnish_room`), the floor in front of its
doors kept free, and lit by its own ceiling lamps. Names are prefixed with the room's
(``kitchen_1.toaster_1``). A plan whose furniture leaves some room unreachable for the
Stretch is drawn again. One room is the room sampler's living room, unchanged.
"""

import logging
from dataclasses import replace

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.scene.appearance import draw_room_look
from sp_drake.sim.scene.floor_plan import ROOM_PROGRAMS, draw_floor_plan
from sp_drake.sim.scene.house_spec import HOUSE
from sp_drake.sim.scene.lighting import LightingSpec, sample_lighting
from sp_drake.sim.scene.sampler import (LIGHT_STREAM, LOOK_STREAM, MAX_ATTEMPTS, _check_seed,
                                        furnish_room, sample_scene)
from sp_drake.sim.scene.scene_checks import check_scene_geometry
from sp_drake.sim.scene.scene_spec import FLOOR, RoomSpec, SceneSpec, validate_scene

logger = logging.getLogger(__name__)

HOUSE_STREAM = 3  # the plan's and the furniture's stream of the seed
MAX_ROOMS = max(ROOM_PROGRAMS)


def _r(v: float) -> float:
    return round(float(v), 4)


def sample_house(seed: int, rooms: int) -> SceneSpec:
    """A house of `rooms` rooms (1..6) for `seed`; the same pair gives the same house."""
    _check_seed(seed)
    if isinstance(rooms, bool) or not isinstance(rooms, (int, np.integer)) or not (
            1 <= rooms <= MAX_ROOMS):
        raise SceneError(f"a house has 1 to {MAX_ROOMS} rooms, got {rooms!r}")
    if rooms == 1:
        return sample_scene(seed, "living_room")
    streams = [np.random.default_rng(np.random.SeedSequence([seed, s, int(rooms)]))
               for s in (HOUSE_STREAM, LOOK_STREAM, LIGHT_STREAM)]
    problems = []
    for attempt in range(MAX_ATTEMPTS):
        try:
            return _attempt(*streams, seed=int(seed), rooms=int(rooms))
        except SceneError as e:
            problems.append(str(e))
            logger.debug("house seed %d attempt %d: %s", seed, attempt, e)
    raise SceneError(f"could not lay out a {rooms}-room house for seed {seed} in "
                     f"{MAX_ATTEMPTS} attempts; last problem: {problems[-1]}")


def _attempt(rng, look, light_rng, *, seed: int, rooms: int) -> SceneSpec:
    house_look = draw_room_look(look, "living_room")
    plan = draw_floor_plan(rng, rooms, RoomSpec().wall_thickness)
    furniture, objects, lights, fills = [], [], [], []
    for k, region in enumerate(plan.rooms):
        room_look = draw_room_look(look, region.room_type)
        region.floor_color = room_look["floor_color"]
        region.floor_material = room_look["floor_material"]
        region.texture_seed = room_look["texture_seed"]
        room = RoomSpec(width=_r(region.width), depth=_r(region.depth),
                        **{**room_look, "wall_color": house_look["wall_color"]})
        local_furniture, local_objects = furnish_room(rng, look, region.room_type, room,
                                                      plan.keep_out(k))
        x0, y0 = region.bounds[0], region.bounds[1]
        names = {f.name: f"{region.name}.{f.name}" for f in local_furniture}
        furniture += [replace(f, name=names[f.name], xy=[_r(f.xy[0] + x0), _r(f.xy[1] + y0)])
                      for f in local_furniture]
        objects += [replace(o, name=f"{region.name}.{o.name}",
                            xyz=[_r(o.xyz[0] + x0), _r(o.xyz[1] + y0), o.xyz[2]],
                            support=o.support if o.support == FLOOR else names[o.support])
                    for o in local_objects]
        lighting = sample_lighting(light_rng, room, local_furniture)
        lights += [replace(light, position=[_r(light.position[0] + x0),
                                            _r(light.position[1] + y0), light.position[2]])
                   for light in lighting.lights]
        fills.append(lighting.fill)
    house = RoomSpec(width=plan.width, depth=plan.depth, **house_look)
    spec = SceneSpec(seed=seed, room_type=HOUSE, room=house, furniture=furniture,
                     objects=objects, rooms=plan.rooms, walls=plan.walls,
                     lighting=LightingSpec(lights=lights, fill=round(float(np.mean(fills)), 3)))
    return check_scene_geometry(validate_scene(spec))
