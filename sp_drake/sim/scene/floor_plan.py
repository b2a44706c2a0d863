"""Floor plans of houses: a room program, rooms laid out in rows, doors, and the walls.

In the spirit of ProcTHOR's pipeline (room program -> floor plan -> doors -> furniture):
a house of n rooms takes its rooms from `ROOM_PROGRAMS`, lays them out in rows (bottom row,
an optional hall running the whole width, top row), each room sized from its type's range in
`room_layouts`, a narrower row set at a random offset (so houses are not all rectangles).
Rooms that share a wall long enough get a door candidate; the doors are a random spanning
tree of the candidates (every room opens onto the hall when there is one) plus a few extra
ones, so every room can be reached. Walls are the rooms' outlines, merged where two rooms
share one, cut at the doors.
"""

from dataclasses import dataclass

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.scene.footprints import Rect
from sp_drake.sim.scene.house_spec import HALL, RoomRegion, WallSpec
from sp_drake.sim.scene.room_layouts import ROOM_LAYOUTS

# Rows of room types, bottom to top; a row [HALL] runs the whole width of the house.
ROOM_PROGRAMS: dict[int, tuple[tuple[str, ...], ...]] = {
    1: (("living_room",),),
    2: (("living_room", "kitchen"),),
    3: (("living_room", "kitchen"), ("bedroom",)),
    4: (("living_room", "kitchen"), ("bedroom", "office")),
    5: (("living_room", "kitchen"), (HALL,), ("bedroom", "office")),
    6: (("living_room", "kitchen", "office"), (HALL,), ("bedroom", "bedroom")),
}
DOOR_WIDTH = (0.9, 1.1)  # m
DOOR_MARGIN = 0.3  # m of wall kept between a door and a corner
EXTRA_DOOR_CHANCE = 0.3  # of a candidate door left out of the spanning tree
KEEP_OUT_DEPTH = 1.0  # m of floor kept free of furniture in front of a door, each side
KEEP_OUT_SIDE = 0.25  # ... and this much wider than the door on each side


@dataclass
class Door:
    rooms: tuple[int, int]  # indices into the plan's rooms
    along_x: bool  # the wall it is in runs along x
    line: float  # the wall's centre line (y for a wall along x, else x)
    span: tuple[float, float]  # along the wall, world coordinates


@dataclass
class FloorPlan:
    rooms: list[RoomRegion]
    doors: list[Door]
    walls: list[WallSpec]
    width: float
    depth: float

    def keep_out(self, index: int) -> tuple[Rect, ...]:
        """Floor of room `index` (in its own frame) to keep free in front of its doors."""
        x0, y0, x1, y1 = self.rooms[index].bounds
        zones = []
        for door in self.doors:
            if index not in door.rooms:
                continue
            a, b = door.span
            w = b - a + 2 * KEEP_OUT_SIDE
            if door.along_x:
                y = y0 if abs(door.line - y0) < abs(door.line - y1) else y1
                zones.append(Rect((a + b) / 2 - x0, y - y0, 0.0, w, 2 * KEEP_OUT_DEPTH))
            else:
                x = x0 if abs(door.line - x0) < abs(door.line - x1) else x1
                zones.append(Rect(x - x0, (a + b) / 2 - y0, 0.0, 2 * KEEP_OUT_DEPTH, w))
        return tuple(zones)


def _row_depth(rng, types) -> float:
    lo = max(ROOM_LAYOUTS[t].depth[0] for t in types)
    hi = min(ROOM_LAYOUTS[t].depth[1] for t in types)
    if lo > hi:
        lo = hi = float(np.mean([ROOM_LAYOUTS[t].depth[0] for t in types]))
    return round(float(rng.uniform(lo, hi)), 3)


def _layout_rows(rng, program, t: float) -> tuple[list[tuple[str, list[float]]], float, float]:
    """(room type, bounds) of every room, and the house's width and depth."""
    rows = [list(row) for row in program]
    for row in rows:
        rng.shuffle(row)
    if len(rows) > 1 and rng.random() < 0.5:
        rows.reverse()
    widths = [[round(float(rng.uniform(*ROOM_LAYOUTS[r].width)), 3) for r in row]
              if row != [HALL] else None for row in rows]
    house_width = max(sum(w) + t * (len(w) - 1) for w in widths if w is not None)
    placed, y = [], 0.0
    for row, row_widths in zip(rows, widths):
        depth = _row_depth(rng, row)
        if row_widths is None:
            placed.append((HALL, [0.0, y, house_width, y + depth]))
        else:
            x = float(rng.uniform(0.0, house_width - (sum(row_widths) + t * (len(row) - 1))))
            for room_type, w in zip(row, row_widths):
                placed.append((room_type, [round(x, 3), y, round(x + w, 3), y + depth]))
                x += w + t
        y = round(y + depth + t, 3)
    return placed, round(house_width, 3), round(y - t, 3)


def _shared_wall(a, b, t: float):
    """(along_x, line, (lo, hi)) of the wall rooms a and b share, or None."""
    ax0, ay0, ax1, ay1 = a
    bx0, by0, bx1, by1 = b
    for first, second in ((a, b), (b, a)):
        if abs(second[0] - (first[2] + t)) < 1e-6:  # second right of first
            lo, hi = max(ay0, by0), min(ay1, by1)
            return False, first[2] + t / 2, (lo, hi)
        if abs(second[1] - (first[3] + t)) < 1e-6:  # second above first
            lo, hi = max(ax0, bx0), min(ax1, bx1)
            return True, first[3] + t / 2, (lo, hi)
    return None


def _candidates(bounds, t: float) -> list[tuple[int, int, bool, float, tuple]]:
    out = []
    need = DOOR_WIDTH[1] + 2 * DOOR_MARGIN
    for i in range(len(bounds)):
        for j in range(i + 1, len(bounds)):
            shared = _shared_wall(bounds[i], bounds[j], t)
            if shared is not None and shared[2][1] - shared[2][0] >= need:
                out.append((i, j, *shared))
    return out


def _choose_doors(rng, types, candidates) -> list[tuple]:
    """A spanning tree of the candidates (through the hall when there is one) + extras."""
    parent = list(range(len(types)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    order = [candidates[k] for k in rng.permutation(len(candidates))]
    order.sort(key=lambda c: not (types[c[0]] == HALL or types[c[1]] == HALL))
    chosen, rest = [], []
    for c in order:
        a, b = root(c[0]), root(c[1])
        if a != b:
            parent[a] = b
            chosen.append(c)
        else:
            rest.append(c)
    if len({root(i) for i in range(len(types))}) > 1:
        raise SceneError("floor plan: some rooms share no wall long enough for a door")
    chosen += [c for c in rest if rng.random() < EXTRA_DOOR_CHANCE]
    return chosen


def _walls(bounds, doors: list[Door], t: float) -> list[WallSpec]:
    """The union of the rooms' outlines on each wall line, as segments, with the doors."""
    lines: dict[tuple[bool, float], list[tuple[float, float]]] = {}
    for x0, y0, x1, y1 in bounds:
        h = t / 2
        for along_x, line, lo, hi in ((True, y0 - h, x0 - h, x1 + h), (True, y1 + h, x0 - h, x1 + h),
                                      (False, x0 - h, y0 - h, y1 + h), (False, x1 + h, y0 - h, y1 + h)):
            lines.setdefault((along_x, round(line, 6)), []).append((lo, hi))
    walls = []
    for (along_x, line), spans in sorted(lines.items()):
        spans.sort()
        merged = [list(spans[0])]
        for lo, hi in spans[1:]:
            if lo <= merged[-1][1] + 1e-6:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        for lo, hi in merged:
            openings = sorted([round(d.span[0] - lo, 4), round(d.span[1] - lo, 4)]
                              for d in doors if d.along_x == along_x
                              and abs(d.line - line) < 1e-6 and lo <= d.span[0] < hi)
            start = [round(lo, 4), round(line, 4)] if along_x else [round(line, 4), round(lo, 4)]
            end = [round(hi, 4), round(line, 4)] if along_x else [round(line, 4), round(hi, 4)]
            walls.append(WallSpec(start=start, end=end, doors=openings))
    return walls


def draw_floor_plan(rng, rooms: int, wall_thickness: float) -> FloorPlan:
    """A floor plan of `rooms` rooms (1..6), see the module docstring."""
    if rooms not in ROOM_PROGRAMS:
        raise SceneError(f"a house has 1 to {max(ROOM_PROGRAMS)} rooms, got {rooms}")
    t = wall_thickness
    placed, width, depth = _layout_rows(rng, ROOM_PROGRAMS[rooms], t)
    types = [room_type for room_type, _ in placed]
    bounds = [b for _, b in placed]
    counts: dict[str, int] = {}
    regions = []
    for room_type, b in placed:
        counts[room_type] = counts.get(room_type, 0) + 1
        regions.append(RoomRegion(name=f"{room_type}_{counts[room_type]}", room_type=room_type,
                                  bounds=b))
    doors = []
    for i, j, along_x, line, (lo, hi) in _choose_doors(rng, types, _candidates(bounds, t)):
        w = float(rng.uniform(*DOOR_WIDTH))
        centre = float(rng.uniform(lo + DOOR_MARGIN + w / 2, hi - DOOR_MARGIN - w / 2))
        doors.append(Door((i, j), along_x, line,
                          (round(centre - w / 2, 4), round(centre + w / 2, 4))))
    return FloorPlan(regions, doors, _walls(bounds, doors, t), width, depth)
