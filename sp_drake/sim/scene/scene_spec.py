"""The typed, human-editable scene description: a room, its furniture and its objects.

Scenes are dataclasses read and written with Drake's `yaml_load_typed` / `yaml_dump_typed`.
World frame: the room's floor spans [0, width] x [0, depth] at z = 0, z up.
Appearance is data too: every surface names its material (`materials.MATERIALS`) and a
texture seed, furniture and objects a shape `variant`, and `lighting` the room's lights.
Version 1 files (flat colours, one shape per kind, sun + headlight) still load: the fields
they lack take defaults that give the old look. Version 3 adds houses (`house_spec`): rooms
and walls with doors; a scene without rooms is a house of one room.
Furniture stands on the floor at (x, y) with a yaw; its model's front faces local -y.
An object's `xyz` is the world position of its model origin (the centre of its bottom).
"""

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from sp_drake.errors import SceneError
from sp_drake.files import atomic_write_text
from sp_drake.sim.models.furniture import RECEPTACLE_VARIANTS
from sp_drake.sim.models.materials import FLAT, MATERIALS
from sp_drake.sim.models.objects import OBJECT_VARIANTS
from sp_drake.sim.scene.house_spec import HALL, HOUSE, RoomRegion, WallSpec, validate_house
from sp_drake.sim.scene.lighting import LightingSpec, validate_lighting
from sp_drake.typed_yaml import SCHEMA_ERRORS
from sp_drake.vocabulary import OBJECT_CATEGORIES, RECEPTACLE_CATEGORIES, canonical_receptacle

SCENE_FORMAT_VERSION = 3
READABLE_VERSIONS = (1, 2, 3)
ROOM_TYPES = ("living_room", "bedroom", "kitchen", "office")
HOUSE_ROOM_TYPES = ROOM_TYPES + (HALL,)  # the rooms a house is made of
FLOOR = "floor"


@dataclass
class RoomSpec:
    width: float = 5.0  # along world x, metres
    depth: float = 4.0  # along world y
    height: float = 2.6
    wall_thickness: float = 0.1
    floor_color: list[float] = field(default_factory=lambda: [0.62, 0.52, 0.42])
    wall_color: list[float] = field(default_factory=lambda: [0.9, 0.88, 0.84])
    floor_material: str = FLAT
    wall_material: str = FLAT
    texture_seed: int = 0


@dataclass
class FurnitureSpec:
    name: str = ""
    kind: str = "table"
    xy: list[float] = field(default_factory=lambda: [0.0, 0.0])
    yaw: float = 0.0  # radians
    size: list[float] = field(default_factory=lambda: [1.2, 0.8, 0.75])  # width, depth, height
    color: list[float] = field(default_factory=lambda: [0.5, 0.35, 0.2])
    accent: list[float] = field(default_factory=lambda: [0.3, 0.2, 0.1])
    variant: str = ""  # "" = the kind's first variant
    material: str = FLAT  # of the parts in `color`
    accent_material: str = FLAT  # of the parts in `accent`
    texture_seed: int = 0


@dataclass
class ObjectSpec:
    name: str = ""
    category: str = "vase"
    xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    yaw: float = 0.0  # radians
    size: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.25])
    color: list[float] = field(default_factory=lambda: [0.2, 0.4, 0.7])
    accent: list[float] = field(default_factory=lambda: [0.9, 0.9, 0.9])
    variant: str = ""  # "" = the category's first variant
    material: str = FLAT
    accent_material: str = FLAT
    texture_seed: int = 0
    support: str = FLOOR  # name of the furniture it stands on, or "floor"
    surface: str = ""  # name of the support's surface ("" on the floor)


@dataclass
class SceneSpec:
    version: int = SCENE_FORMAT_VERSION
    seed: int = 0
    room_type: str = "living_room"
    room: RoomSpec = field(default_factory=RoomSpec)
    furniture: list[FurnitureSpec] = field(default_factory=list)
    objects: list[ObjectSpec] = field(default_factory=list)
    lighting: LightingSpec = field(default_factory=LightingSpec)
    rooms: list[RoomRegion] = field(default_factory=list)  # empty: one room, `room` itself
    walls: list[WallSpec] = field(default_factory=list)  # with rooms: every wall that stands

    def furniture_by_name(self) -> dict[str, FurnitureSpec]:
        return {f.name: f for f in self.furniture}

    @property
    def is_house(self) -> bool:
        return bool(self.rooms)


def scene_rooms(spec: SceneSpec) -> list[RoomRegion]:
    """The rooms of a scene: its own, or the one room a plain scene is."""
    if spec.rooms:
        return list(spec.rooms)
    room = spec.room
    return [RoomRegion(name=spec.room_type, room_type=spec.room_type,
                       bounds=[0.0, 0.0, room.width, room.depth], floor_color=room.floor_color,
                       floor_material=room.floor_material, texture_seed=room.texture_seed)]


def _vector(value, n: int, what: str, *, positive: bool = False) -> None:
    if len(value) != n or not all(math.isfinite(float(v)) for v in value):
        raise SceneError(f"{what} must be {n} finite numbers, got {list(value)}")
    if positive and any(float(v) <= 0 for v in value):
        raise SceneError(f"{what} must be positive, got {list(value)}")


def _color(value, what: str) -> None:
    _vector(value, 3, what)
    if any(not 0.0 <= float(v) <= 1.0 for v in value):
        raise SceneError(f"{what} must be RGB in [0, 1], got {list(value)}")


def _material(value, what: str) -> None:
    if value not in MATERIALS:
        raise SceneError(f"{what}: unknown material {value!r}; expected one of "
                         f"{', '.join(MATERIALS)}")


def _variant(value, known: tuple[str, ...], what: str) -> None:
    if value and value not in known:
        raise SceneError(f"{what}: unknown variant {value!r}; expected one of "
                         f"{', '.join(known)} (or empty for {known[0]!r})")


def validate_scene(spec: SceneSpec) -> SceneSpec:
    """Check a scene for everything a builder relies on; raise SceneError naming the field."""
    if spec.version not in READABLE_VERSIONS:
        raise SceneError(f"scene version {spec.version} is not supported "
                         f"(this build reads versions {READABLE_VERSIONS})")
    room = spec.room
    if spec.rooms:
        if spec.room_type != HOUSE:
            raise SceneError(f"a scene with rooms has room_type {HOUSE!r}, got "
                             f"{spec.room_type!r}")
        validate_house(spec.rooms, spec.walls, room.width, room.depth, HOUSE_ROOM_TYPES)
    elif spec.room_type not in ROOM_TYPES:
        raise SceneError(f"unknown room_type {spec.room_type!r}; expected one of {ROOM_TYPES}"
                         f" (or {HOUSE!r} with a list of rooms)")
    elif spec.walls:
        raise SceneError("walls are listed only with rooms (a one-room scene has its four)")
    _vector([room.width, room.depth, room.height, room.wall_thickness], 4,
            "room width/depth/height/wall_thickness", positive=True)
    _color(room.floor_color, "room.floor_color")
    _color(room.wall_color, "room.wall_color")
    _material(room.floor_material, "room.floor_material")
    _material(room.wall_material, "room.wall_material")
    names: set[str] = set()
    for i, f in enumerate(spec.furniture):
        what = f"furniture[{i}] ({f.name or 'unnamed'})"
        if not f.name or f.name in names or f.name == FLOOR:
            raise SceneError(f"{what}: name must be unique, non-empty and not 'floor'")
        names.add(f.name)
        if f.kind not in RECEPTACLE_CATEGORIES:
            raise SceneError(f"{what}: unknown kind {f.kind!r}; expected one of "
                             f"{', '.join(RECEPTACLE_CATEGORIES)}")
        _vector(f.xy, 2, f"{what}.xy")
        _vector([f.yaw], 1, f"{what}.yaw")
        _vector(f.size, 3, f"{what}.size", positive=True)
        _color(f.color, f"{what}.color")
        _color(f.accent, f"{what}.accent")
        _material(f.material, f"{what}.material")
        _material(f.accent_material, f"{what}.accent_material")
        _variant(f.variant, RECEPTACLE_VARIANTS[canonical_receptacle(f.kind)], f"{what}.variant")
        if not (0 <= f.xy[0] <= room.width and 0 <= f.xy[1] <= room.depth):
            raise SceneError(f"{what}: xy {list(f.xy)} lies outside the room "
                             f"[0, {room.width}] x [0, {room.depth}]")
    for i, o in enumerate(spec.objects):
        what = f"objects[{i}] ({o.name or 'unnamed'})"
        if not o.name or o.name in names or o.name == FLOOR:
            raise SceneError(f"{what}: name must be unique, non-empty and not 'floor'")
        names.add(o.name)
        if o.category not in OBJECT_CATEGORIES:
            raise SceneError(f"{what}: unknown category {o.category!r}; expected one of "
                             f"{', '.join(OBJECT_CATEGORIES)}")
        _vector(o.xyz, 3, f"{what}.xyz")
        _vector([o.yaw], 1, f"{what}.yaw")
        _vector(o.size, 3, f"{what}.size", positive=True)
        _color(o.color, f"{what}.color")
        _color(o.accent, f"{what}.accent")
        _material(o.material, f"{what}.material")
        _material(o.accent_material, f"{what}.accent_material")
        _variant(o.variant, OBJECT_VARIANTS[o.category], f"{what}.variant")
        if o.support != FLOOR and o.support not in spec.furniture_by_name():
            raise SceneError(f"{what}: support {o.support!r} is neither 'floor' nor a "
                             "furniture name in this scene")
        if not (0 <= o.xyz[0] <= room.width and 0 <= o.xyz[1] <= room.depth
                and 0 <= o.xyz[2] <= room.height):
            raise SceneError(f"{what}: xyz {list(o.xyz)} lies outside the room")
    validate_lighting(spec.lighting, room)
    return spec


def check_inside_room(spec: SceneSpec, xyz, what: str) -> None:
    """A point (e.g. a camera) strictly inside a room's walls, below its ceiling; a
    camera outside would render the back of a wall or nothing at all."""
    room = spec.room
    x, y, z = (float(v) for v in xyz)
    inside = any(r.bounds[0] < x < r.bounds[2] and r.bounds[1] < y < r.bounds[3]
                 for r in scene_rooms(spec))
    if not (inside and 0 < z < room.height):
        rooms = "; ".join(f"{r.name} [{r.bounds[0]:g}, {r.bounds[2]:g}] x "
                          f"[{r.bounds[1]:g}, {r.bounds[3]:g}]" for r in scene_rooms(spec))
        raise SceneError(f"{what} ({x:g}, {y:g}, {z:g}) lies outside the room: expected "
                         f"inside {rooms}, 0 < z < {room.height:g} m")


def scene_from_yaml(text: str, *, source: str = "<string>") -> SceneSpec:
    """Parse and validate a scene; any problem becomes a SceneError naming `source`."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise SceneError(f"{source}: not valid YAML ({e.__class__.__name__}: "
                         f"{str(e).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise SceneError(f"{source}: expected a YAML mapping with room/furniture/objects, "
                         f"got {type(data).__name__}")
    try:
        spec = yaml_load_typed(schema=SceneSpec, data=text)
    except SCHEMA_ERRORS as e:
        raise SceneError(f"{source}: does not match the scene schema: {e}") from None
    try:
        return validate_scene(spec)
    except SceneError as e:
        raise SceneError(f"{source}: {e}") from None


def load_scene(path) -> SceneSpec:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(f"cannot read scene file {path}: {e}") from None
    return scene_from_yaml(text, source=str(path))


def scene_to_yaml(spec: SceneSpec) -> str:
    """The scene as YAML, written as the current version (a version 1 scene read in is
    saved as version 2 with the same look)."""
    spec = validate_scene(spec)
    if spec.version != SCENE_FORMAT_VERSION:
        spec = replace(spec, version=SCENE_FORMAT_VERSION)
    return yaml_dump_typed(spec)


def save_scene(spec: SceneSpec, path) -> Path:
    """Validate, then write atomically (an existing file is replaced only on success)."""
    return atomic_write_text(path, scene_to_yaml(spec))
