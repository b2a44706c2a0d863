"""The procedural home sampler: a seed and a room type give a plausible, resting scene.

Furniture is laid out first (against walls, free-standing, or relative to another piece,
as `room_layouts` says), then objects are put on receptacles valid for them following the
convention table in `placement_rules`. Every pose is checked in 2D (no two footprints
overlap, everything inside the room) and in height (shelf clearance), so objects rest on
their surfaces without interpenetrating. The same seed gives the same scene: the layout
from the seed's generator, the lights and the looks (materials, colours of the room, shape
variants, texture seeds; `appearance`) from streams of their own.
"""

import logging
import math
from dataclasses import replace

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.scene.footprints import Rect, extent_after_yaw, inside, overlaps, to_world
from sp_drake.sim.models.furniture import RECEPTACLE_PALETTES, RECEPTACLE_SIZE_RANGES
from sp_drake.sim.models.objects import OBJECT_PALETTES, OBJECT_VARIANTS, object_size_ranges
from sp_drake.sim.scene.appearance import draw_furniture_look, draw_object_look, draw_room_look
from sp_drake.sim.scene.lighting import sample_lighting
from sp_drake.sim.models.parts import Surface
from sp_drake.sim.scene.placement_rules import RULES, TRASH_CAN_NEIGHBOURS, PlacementRule
from sp_drake.sim.scene.room_layouts import ROOM_LAYOUTS, FurnitureSlot
from sp_drake.sim.scene.spec_models import receptacle_model
from sp_drake.sim.scene.scene_spec import (FLOOR, ROOM_TYPES, FurnitureSpec, ObjectSpec, RoomSpec,
                                     SceneSpec, validate_scene)
from sp_drake.vocabulary import FLOOR_OBJECTS, check_object_category, valid_receptacles

logger = logging.getLogger(__name__)

FURNITURE_GAP = 0.08  # free space kept between two pieces of furniture (m)
OBJECT_GAP = 0.01  # between two objects, and between an object and a surface's edge
WALL_GAP = 0.01  # between a piece's back and the wall
MAX_ATTEMPTS = 40  # whole-layout retries before giving up
LYING_BOOKS = "stack"  # a book variant that never stands upright in a row
# Streams of the scene seed besides the layout's: lights and looks (materials, variants).
LIGHT_STREAM, LOOK_STREAM = 1, 2


class _Retry(Exception):
    """This layout attempt failed; start over with the next random draw."""


def _r(value: float) -> float:
    return round(float(value), 4)


def _draw_size(rng, ranges) -> list[float]:
    return [_r(rng.uniform(lo, hi)) for lo, hi in ranges]


def _draw_colors(rng, palette) -> tuple[list[float], list[float]]:
    color, accent = palette[int(rng.integers(len(palette)))]
    jitter = rng.uniform(-0.04, 0.04, size=3)
    color = [_r(min(1.0, max(0.0, c + j))) for c, j in zip(color, jitter)]
    return color, [_r(a) for a in accent]


def _footprint(f: FurnitureSpec) -> Rect:
    return Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1])


class _Layout:
    """One attempt at a scene: the room, the pieces placed so far and their models."""

    def __init__(self, rng, look, room_type: str, room: RoomSpec | None = None,
                 furniture: list[FurnitureSpec] = (), keep_out: tuple[Rect, ...] = ()):
        self.rng = rng
        self.look = look  # appearance draws, apart from the layout's
        self.room_type = room_type
        layout = ROOM_LAYOUTS[room_type]
        self.room = room or RoomSpec(width=_r(rng.uniform(*layout.width)),
                                     depth=_r(rng.uniform(*layout.depth)),
                                     **draw_room_look(look, room_type))
        self.furniture: list[FurnitureSpec] = list(furniture)
        self.models = {f.name: receptacle_model(f) for f in self.furniture}
        self.objects: list[ObjectSpec] = []
        self.taken: dict[tuple[str, str, str], set[int]] = {}  # (furniture, surface, cat)
        self.floor_rects: list[Rect] = []
        self.surface_rects: dict[tuple[str, str], list[Rect]] = {}
        self.keep_out = tuple(keep_out)  # floor left free, e.g. in front of a door


    # ---- furniture ----
    def fits(self, rect: Rect, *, ignore: str = "") -> bool:
        if not inside(rect, 0, 0, self.room.width, self.room.depth):
            return False
        if any(overlaps(rect, zone) for zone in self.keep_out):
            return False
        return not any(overlaps(rect, _footprint(f), FURNITURE_GAP)
                       for f in self.furniture if f.name != ignore)

    def add_furniture(self, kind: str, where: str) -> bool:
        rng = self.rng
        size = _draw_size(rng, RECEPTACLE_SIZE_RANGES[kind])
        color, accent = _draw_colors(rng, RECEPTACLE_PALETTES[kind])
        look = draw_furniture_look(self.look, kind, color)
        name = f"{kind.replace(' ', '_')}_{sum(f.kind == kind for f in self.furniture) + 1}"
        for _ in range(30):
            pose = self._furniture_pose(where, size)
            if pose is None:
                return False
            x, y, yaw = pose
            rect = Rect(x, y, yaw, size[0], size[1])
            if self.fits(rect):
                spec = FurnitureSpec(name=name, kind=kind, xy=[_r(x), _r(y)], yaw=_r(yaw),
                                     size=size, color=color, accent=accent,
                                     variant=look.variant, material=look.material,
                                     accent_material=look.accent_material,
                                     texture_seed=look.texture_seed)
                self.furniture.append(spec)
                self.models[name] = receptacle_model(spec)
                return True
        return False

    def _furniture_pose(self, where: str, size):
        rng, room = self.rng, self.room
        w, d = size[0], size[1]
        if where == "wall":
            wall = int(rng.integers(4))  # 0: y = depth (north), 1: y = 0, 2: x = width, 3: x = 0
            along = room.width if wall < 2 else room.depth
            if along < w + 0.1:
                return None
            t = rng.uniform(w / 2 + 0.05, along - w / 2 - 0.05)
            off = d / 2 + WALL_GAP
            return [(t, room.depth - off, 0.0), (t, off, math.pi),
                    (room.width - off, t, -math.pi / 2), (off, t, math.pi / 2)][wall]
        if where == "centre":
            yaw = float(rng.choice([0.0, math.pi / 2])) + rng.uniform(-0.1, 0.1)
            m = 0.9
            if room.width < 2 * m or room.depth < 2 * m:
                return None
            return rng.uniform(m, room.width - m), rng.uniform(m, room.depth - m), yaw
        relation, _, anchor_kind = where.partition(":")
        anchors = [f for f in self.furniture if f.kind == anchor_kind]
        if not anchors:
            return None
        a = anchors[int(rng.integers(len(anchors)))]
        aw, ad = a.size[0], a.size[1]
        if relation == "front_of":
            gap = rng.uniform(0.35, 0.55)
            local = (rng.uniform(-0.1, 0.1), -(ad / 2 + gap + d / 2))
            x, y = to_world(a.xy[0], a.xy[1], a.yaw, local)
            return x, y, a.yaw
        if relation == "beside":
            side = float(rng.choice([-1.0, 1.0]))
            local = (side * (aw / 2 + FURNITURE_GAP + 0.02 + w / 2), ad / 2 - d / 2)
            x, y = to_world(a.xy[0], a.xy[1], a.yaw, local)
            return x, y, a.yaw
        raise SceneError(f"unknown furniture placement {where!r} in the room layout table")

    # ---- objects ----
    def add_object(self, category: str, index: int) -> bool:
        rng = self.rng
        look = draw_object_look(self.look, category)
        color, accent = _draw_colors(rng, OBJECT_PALETTES[category])
        name = f"{category.replace(' ', '_')}_{index}"
        # A variant that fits nowhere (a stack of books where books stand in rows) gives
        # way to the category's default shape.
        for look in dict.fromkeys([look, replace(look, variant=OBJECT_VARIANTS[category][0])]):
            size = _draw_size(rng, object_size_ranges(category, look.variant))
            if category in FLOOR_OBJECTS:
                placed = self._place_on_floor(category, size)
            else:
                placed = self._place_on_receptacle(category, size, look.variant)
            if placed is not None:
                break
        else:
            return False
        xyz, yaw, support, surface, size = placed
        self.objects.append(ObjectSpec(
            name=name, category=category, xyz=[_r(v) for v in xyz], yaw=_r(yaw),
            size=size, color=color, accent=accent, support=support, surface=surface,
            variant=look.variant, material=look.material, accent_material=look.accent_material,
            texture_seed=look.texture_seed))
        return True

    def _place_on_receptacle(self, category: str, size, variant: str):
        valid = set(valid_receptacles(category))
        candidates = [f for f in self.furniture if f.kind in valid]
        order = self.rng.permutation(len(candidates))
        # Row rules (books on shelves) prefer the piece that already holds the row.
        candidates = sorted((candidates[i] for i in order),
                            key=lambda f: -self._count_on(f.name, category))
        for f in candidates:
            rule = RULES[(category, f.kind)]
            surfaces = [s for s in self.models[f.name].surfaces if rule.matches(s.name)]
            surfaces = [surfaces[i] for i in self.rng.permutation(len(surfaces))]
            if rule.row:
                surfaces.sort(key=lambda s: -len(self.taken.get((f.name, s.name, category), ())))
            if category == "book" and rule.upright_book and variant == LYING_BOOKS:
                continue
            for surface in surfaces:
                placed = self._place_on_surface(f, surface, rule, category, size)
                if placed is not None:
                    return placed
        return None

    def _count_on(self, furniture_name: str, category: str) -> int:
        return sum(o.support == furniture_name and o.category == category for o in self.objects)

    def _place_on_surface(self, f: FurnitureSpec, surface: Surface, rule: PlacementRule,
                          category: str, size):
        rng = self.rng
        size = list(size)
        if category == "book":
            size = _book_size(size, upright=rule.upright_book)
        if size[2] > surface.clearance - 0.02:
            return None
        key = (f.name, surface.name, category)
        taken = self.taken.setdefault(key, set())
        rects = self.surface_rects.setdefault((f.name, surface.name), [])
        sw, sd = surface.size
        for k, (u, v) in enumerate(rule.anchors):
            if k in taken and not rule.row:
                continue
            rel_yaw = (rng.uniform(-math.pi, math.pi) if rule.facing == "random"
                       else math.radians(rng.uniform(-rule.yaw_jitter_deg, rule.yaw_jitter_deg)))
            ex, ey = extent_after_yaw(size[0], size[1], rel_yaw)
            ru = (sw - ex) / 2 - OBJECT_GAP
            rv = (sd - ey) / 2 - OBJECT_GAP
            if ru < 0 or rv < 0:
                return None
            uu = float(np.clip(u + rng.uniform(-rule.jitter, rule.jitter), -1, 1))
            vv = float(np.clip(v + rng.uniform(-rule.jitter, rule.jitter), -1, 1))
            lx = surface.center[0] + uu * ru
            ly = surface.center[1] + vv * rv
            if rule.row and rects:
                # Stand beside the rightmost instance already in the row.
                last = max(rects, key=lambda r: r.x)
                lx = last.x + last.w / 2 + 1.2 * OBJECT_GAP + ex / 2
                if lx > surface.center[0] + ru + 1e-9:
                    return None
            rect = Rect(lx, ly, rel_yaw, size[0], size[1])
            if any(overlaps(rect, other, OBJECT_GAP) for other in rects):
                continue
            rects.append(rect)
            taken.add(k)
            x, y = to_world(f.xy[0], f.xy[1], f.yaw, (lx, ly))
            yaw = math.remainder(f.yaw + rel_yaw, 2 * math.pi)
            return (x, y, surface.center[2]), yaw, f.name, surface.name, size
        return None

    def _place_on_floor(self, category: str, size):
        rng, room = self.rng, self.room
        r = math.hypot(size[0], size[1]) / 2  # circumscribed: any yaw fits
        spots = []
        for f in self.furniture:
            if f.kind in TRASH_CAN_NEIGHBOURS:
                for side in (-1.0, 1.0):
                    local = (side * (f.size[0] / 2 + r + 0.06), f.size[1] / 2 - r)
                    spots.append(to_world(f.xy[0], f.xy[1], f.yaw, local))
        m = r + 0.05
        corners = [(m, m), (room.width - m, m), (m, room.depth - m),
                   (room.width - m, room.depth - m)]
        spots = [spots[i] for i in rng.permutation(len(spots))]
        spots += [corners[i] for i in rng.permutation(4)]
        for x, y in spots:
            rect = Rect(x, y, 0.0, 2 * r, 2 * r)
            if self.fits(rect) and not any(overlaps(rect, o, OBJECT_GAP)
                                           for o in self.floor_rects):
                self.floor_rects.append(rect)
                return (x, y, 0.0), rng.uniform(-math.pi, math.pi), FLOOR, "", list(size)
        return None


def _book_size(size, *, upright: bool) -> list[float]:
    """Book extents as it rests: sizes are drawn flat (x, y, z = thickness); an upright
    book stands on its bottom edge, spine to the front."""
    if not upright:
        return list(size)
    w, h, t = size
    return [t, w, h]


def _check_seed(seed) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"scene seed must be a non-negative integer, got {seed!r}")


def sample_scene(seed: int, room_type: str | None = None) -> SceneSpec:
    """A scene for `seed` (and a room type, drawn from the seed when None)."""
    _check_seed(seed)
    rng = np.random.default_rng(seed)
    look = np.random.default_rng(np.random.SeedSequence([seed, LOOK_STREAM]))
    if room_type is None:
        room_type = ROOM_TYPES[int(rng.integers(len(ROOM_TYPES)))]
    if room_type not in ROOM_TYPES:
        raise SceneError(f"unknown room type {room_type!r}; expected one of {ROOM_TYPES}")
    for attempt in range(MAX_ATTEMPTS):
        try:
            return _attempt(rng, look, room_type, seed)
        except _Retry as e:
            logger.debug("seed %d attempt %d: %s", seed, attempt, e)
    raise SceneError(f"could not lay out a {room_type} for seed {seed} "
                     f"in {MAX_ATTEMPTS} attempts")


def _attempt(rng, look, room_type: str, seed: int) -> SceneSpec:
    scene = _furnish(rng, look, room_type)
    lights = np.random.default_rng(np.random.SeedSequence([seed, LIGHT_STREAM]))
    spec = SceneSpec(seed=int(seed), room_type=room_type, room=scene.room,
                     furniture=scene.furniture, objects=scene.objects,
                     lighting=sample_lighting(lights, scene.room, scene.furniture))
    return validate_scene(spec)


def _furnish(rng, look, room_type: str, room: RoomSpec | None = None,
             keep_out: tuple[Rect, ...] = ()) -> _Layout:
    """One attempt at the room's furniture and objects (raises _Retry)."""
    layout = ROOM_LAYOUTS[room_type]
    scene = _Layout(rng, look, room_type, room, keep_out=keep_out)
    for slot in layout.furniture:
        _add_slot(scene, slot)
    counts = {c: int(rng.integers(lo, hi + 1)) for c, (lo, hi) in layout.objects.items()}
    _add_objects(scene, counts)
    if not scene.objects and any(lo > 0 for lo, _ in layout.objects.values()):
        raise _Retry("no object could be placed")
    return scene


def furnish_room(rng, look, room_type: str, room: RoomSpec,
                 keep_out: tuple[Rect, ...] = ()) -> tuple[list[FurnitureSpec], list[ObjectSpec]]:
    """Furniture and objects for a room of `room`'s size in its own frame (floor from
    (0, 0)), by the same tables and conventions as `sample_scene`, leaving the `keep_out`
    rectangles of floor free; a house furnishes each of its rooms this way."""
    for attempt in range(MAX_ATTEMPTS):
        try:
            scene = _furnish(rng, look, room_type, room, keep_out)
            return scene.furniture, scene.objects
        except _Retry as e:
            logger.debug("%s attempt %d: %s", room_type, attempt, e)
    raise SceneError(f"could not furnish a {room.width:.2f} x {room.depth:.2f} m {room_type} "
                     f"in {MAX_ATTEMPTS} attempts")


def _add_objects(scene: _Layout, counts: dict[str, int]) -> None:
    for category, n in counts.items():
        for i in range(n):
            if not scene.add_object(category, i + 1):
                logger.debug("no room for %s #%d", category, i + 1)
                break


def populate(scene: SceneSpec, counts: dict[str, int], seed: int) -> SceneSpec:
    """A copy of `scene` with its objects replaced by `counts` new ones on its furniture,
    placed by the same conventions (e.g. to put objects into a hand-made room)."""
    validate_scene(scene)
    _check_seed(seed)
    for category in counts:
        check_object_category(category)
    layout = _Layout(np.random.default_rng(seed),
                     np.random.default_rng(np.random.SeedSequence([seed, LOOK_STREAM])),
                     scene.room_type, scene.room, scene.furniture)
    _add_objects(layout, counts)
    return validate_scene(SceneSpec(seed=int(seed), room_type=scene.room_type,
                                    room=scene.room, furniture=list(scene.furniture),
                                    objects=layout.objects, lighting=scene.lighting))


def _add_slot(scene: _Layout, slot: FurnitureSlot) -> None:
    lo, hi = slot.count
    n = int(scene.rng.integers(lo, hi + 1))
    for i in range(n):
        if not scene.add_furniture(slot.kind, slot.where):
            if i < lo:
                raise _Retry(f"required {slot.kind} did not fit")
            return
