"""Physical consistency of a scene: the checks a hand-edited YAML must pass to be built.

`validate_scene` checks the file's fields; this checks the world they describe: furniture
inside the room and apart, every object resting on a surface its support really has (at
that surface's height, inside it, under its clearance), floor objects on the floor, and no
two objects in one another.
"""

import math

from sp_drake.errors import SceneError
from sp_drake.sim.scene.footprints import Rect, inside, overlaps
from sp_drake.sim.scene.house_grid import check_house_connected
from sp_drake.sim.scene.spec_models import receptacle_model
from sp_drake.sim.scene.scene_spec import FLOOR, SceneSpec, scene_rooms

HEIGHT_TOLERANCE = 0.01  # m an object may float above / sink into its surface
EDGE_TOLERANCE = 0.02  # m an object's footprint may overhang its surface


def _rect(xy, yaw, size) -> Rect:
    return Rect(float(xy[0]), float(xy[1]), float(yaw), float(size[0]), float(size[1]))


def _local(f, xyz) -> tuple[float, float]:
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    dx, dy = xyz[0] - f.xy[0], xyz[1] - f.xy[1]
    return c * dx + s * dy, -s * dx + c * dy


def check_scene_geometry(scene: SceneSpec) -> SceneSpec:
    """Raise SceneError naming the first piece that cannot stand where the scene puts it."""
    furniture = scene.furniture_by_name()
    rooms = scene_rooms(scene)
    rects = {}
    for f in scene.furniture:
        r = _rect(f.xy, f.yaw, f.size)
        if not any(inside(r, *room.bounds) for room in rooms):
            raise SceneError(f"furniture {f.name!r} sticks out of "
                             + _rooms_text(scene, rooms))
        for other, ro in rects.items():
            if overlaps(r, ro):
                raise SceneError(f"furniture {f.name!r} overlaps {other!r}")
        rects[f.name] = r
    placed: dict[str, list[tuple[str, Rect]]] = {}
    for o in scene.objects:
        if o.support == FLOOR:
            r = _rect(o.xyz, o.yaw, o.size)
            if abs(o.xyz[2]) > HEIGHT_TOLERANCE:
                raise SceneError(f"object {o.name!r} is on the floor but at z = {o.xyz[2]}")
            if not any(inside(r, *room.bounds) for room in rooms):
                raise SceneError(f"object {o.name!r} sticks out of " + _rooms_text(scene, rooms))
            hit = next((n for n, rf in rects.items() if overlaps(r, rf)), None)
            if hit:
                raise SceneError(f"object {o.name!r} on the floor stands inside {hit!r}")
        else:
            f = furniture[o.support]
            model = receptacle_model(f)
            surfaces = {s.name: s for s in model.surfaces}
            if o.surface not in surfaces:
                raise SceneError(f"object {o.name!r}: {f.kind} {f.name!r} has no surface "
                                 f"{o.surface!r}; it has {sorted(surfaces)}")
            s = surfaces[o.surface]
            if abs(o.xyz[2] - s.center[2]) > HEIGHT_TOLERANCE:
                raise SceneError(f"object {o.name!r} at z = {o.xyz[2]} does not rest on "
                                 f"{f.name!r}/{s.name} (height {s.center[2]:.3f} m)")
            if o.size[2] > s.clearance:
                raise SceneError(f"object {o.name!r} is {o.size[2]} m tall; {f.name!r}/"
                                 f"{s.name} has {s.clearance:.3f} m of clearance")
            r = _rect(_local(f, o.xyz), o.yaw - f.yaw, o.size)
            e = EDGE_TOLERANCE
            if not inside(r, s.center[0] - s.size[0] / 2 - e, s.center[1] - s.size[1] / 2 - e,
                          s.center[0] + s.size[0] / 2 + e, s.center[1] + s.size[1] / 2 + e):
                raise SceneError(f"object {o.name!r} hangs off {f.name!r}/{s.name}")
        key = o.support if o.support == FLOOR else f"{o.support}/{o.surface}"
        for other, ro in placed.get(key, []):
            if overlaps(r, ro):
                raise SceneError(f"object {o.name!r} overlaps {other!r}")
        placed.setdefault(key, []).append((o.name, r))
    if scene.is_house:
        check_house_connected(scene)
    return scene


def _rooms_text(scene: SceneSpec, rooms) -> str:
    if not scene.is_house:
        return f"the {scene.room.width} x {scene.room.depth} m room"
    return "every room of the house (it must stand inside one room's bounds)"
