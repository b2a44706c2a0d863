"""The typed parts of a house: its rooms (interior floor rectangles) and its walls (straight,
axis-aligned segments with door openings), and the checks a hand-edited house must pass.

A scene with an empty `rooms` list is a house of one room: the floor [0, width] x [0, depth]
walled on its four sides, as scenes always were. With rooms, the scene's `room` is the
house's bounding box and only the listed walls stand. A room's bounds are its free floor;
the walls between rooms lie in the gap of one wall thickness that separates their bounds.
"""

import math
from dataclasses import dataclass, field

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT, MATERIALS

HOUSE = "house"  # the room_type of a scene with several rooms
HALL = "hall"
DOOR_MIN_WIDTH = 0.8  # m: the Stretch's base is 0.34 m wide and turns in 0.56 m
DOOR_HEIGHT = 2.05  # m, the lintel's underside
_EPS = 1e-6


@dataclass
class RoomRegion:
    name: str = ""
    room_type: str = "living_room"
    bounds: list[float] = field(default_factory=lambda: [0.0, 0.0, 5.0, 4.0])  # x0 y0 x1 y1
    floor_color: list[float] = field(default_factory=lambda: [0.62, 0.52, 0.42])
    floor_material: str = FLAT
    texture_seed: int = 0

    @property
    def width(self) -> float:
        return self.bounds[2] - self.bounds[0]

    @property
    def depth(self) -> float:
        return self.bounds[3] - self.bounds[1]

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        x0, y0, x1, y1 = self.bounds
        return x0 + margin <= x <= x1 - margin and y0 + margin <= y <= y1 - margin


@dataclass
class WallSpec:
    """A wall's centre line from `start` to `end` (one coordinate shared: axis-aligned),
    with `doors` as [from, to] distances along it from `start`."""

    start: list[float] = field(default_factory=lambda: [0.0, 0.0])
    end: list[float] = field(default_factory=lambda: [1.0, 0.0])
    doors: list[list[float]] = field(default_factory=list)

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def along_x(self) -> bool:
        return abs(self.start[1] - self.end[1]) < _EPS


def _finite(values, n: int, what: str) -> None:
    if len(values) != n or not all(math.isfinite(float(v)) for v in values):
        raise SceneError(f"{what} must be {n} finite numbers, got {list(values)}")


def validate_house(rooms: list[RoomRegion], walls: list[WallSpec], width: float,
                   depth: float, room_types: tuple[str, ...]) -> None:
    """Rooms inside the bounding box and apart, walls axis-aligned inside it, doors on their
    wall, apart and at least DOOR_MIN_WIDTH wide; raise SceneError naming the part."""
    names = set()
    for i, r in enumerate(rooms):
        what = f"rooms[{i}] ({r.name or 'unnamed'})"
        if not r.name or r.name in names:
            raise SceneError(f"{what}: name must be unique and non-empty")
        names.add(r.name)
        if r.room_type not in room_types:
            raise SceneError(f"{what}: unknown room_type {r.room_type!r}; expected one of "
                             f"{', '.join(room_types)}")
        _finite(r.bounds, 4, f"{what}.bounds")
        x0, y0, x1, y1 = r.bounds
        if not (x1 - x0 > 0.5 and y1 - y0 > 0.5):
            raise SceneError(f"{what}: bounds {list(r.bounds)} must be [x0, y0, x1, y1] with "
                             "x1 > x0 and y1 > y0 (at least 0.5 m)")
        if x0 < -_EPS or y0 < -_EPS or x1 > width + _EPS or y1 > depth + _EPS:
            raise SceneError(f"{what}: bounds {list(r.bounds)} leave the house's "
                             f"{width} x {depth} m box")
        if r.floor_material not in MATERIALS:
            raise SceneError(f"{what}: unknown floor_material {r.floor_material!r}")
        for other in rooms[:i]:
            ox0, oy0, ox1, oy1 = other.bounds
            if min(x1, ox1) - max(x0, ox0) > _EPS and min(y1, oy1) - max(y0, oy0) > _EPS:
                raise SceneError(f"{what} overlaps room {other.name!r}")
    for i, w in enumerate(walls):
        what = f"walls[{i}]"
        _finite(w.start, 2, f"{what}.start")
        _finite(w.end, 2, f"{what}.end")
        if not (w.along_x or abs(w.start[0] - w.end[0]) < _EPS) or w.length < _EPS:
            raise SceneError(f"{what}: {list(w.start)} -> {list(w.end)} must be a non-empty "
                             "segment along x or along y")
        for p in (w.start, w.end):
            if not (-1.0 <= p[0] <= width + 1.0 and -1.0 <= p[1] <= depth + 1.0):
                raise SceneError(f"{what}: end {list(p)} lies far outside the house")
        spans = []
        for k, door in enumerate(w.doors):
            _finite(door, 2, f"{what}.doors[{k}]")
            a, b = float(door[0]), float(door[1])
            if not (0 <= a < b <= w.length + _EPS):
                raise SceneError(f"{what}.doors[{k}]: [{a}, {b}] must lie along the wall, "
                                 f"0 <= from < to <= {w.length:.3f} m")
            if b - a < DOOR_MIN_WIDTH - _EPS:
                raise SceneError(f"{what}.doors[{k}]: {b - a:.2f} m wide; a door must be at "
                                 f"least {DOOR_MIN_WIDTH} m for the Stretch to pass")
            if any(a < sb and sa < b for sa, sb in spans):
                raise SceneError(f"{what}.doors[{k}] overlaps another door of the wall")
            spans.append((a, b))


def room_at(rooms: list[RoomRegion], x: float, y: float) -> RoomRegion | None:
    """The room whose floor holds (x, y), or None (a wall, a doorway, outside)."""
    return next((r for r in rooms if r.contains(x, y)), None)
