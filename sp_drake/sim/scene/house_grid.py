"""The true floor of a house on a 5 cm grid: where the Stretch's base centre can be, and
whether every room can be reached from every other through the doors.

Occupied are cells outside every room (walls, beyond the house) except door openings,
and cells under furniture or floor objects; the free space is what stays clear of them
by the robot's radius. Cell (i, j) is row i along world y, column j along x, as the maps
of the embodied task lay them out.
"""

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from sp_drake.errors import SceneError
from sp_drake.sim.scene.footprints import Rect
from sp_drake.sim.scene.scene_spec import FLOOR, SceneSpec, scene_rooms

RESOLUTION = 0.05
STRETCH_RADIUS = 0.28  # m, the footprint circle the base planner inflates obstacles by


@dataclass(frozen=True)
class FloorGrid:
    """`free` cells the base centre may occupy; `room_index` the room (0..) each cell's
    centre lies in, -1 in walls and doors; cell (0, 0)'s lower-left corner at `origin`."""

    free: np.ndarray
    room_index: np.ndarray
    origin: tuple[float, float]
    resolution: float

    def cell(self, xy) -> tuple[int, int]:
        j = int(np.floor((xy[0] - self.origin[0]) / self.resolution))
        i = int(np.floor((xy[1] - self.origin[1]) / self.resolution))
        return i, j

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """World x and y of every cell centre, each of the grid's shape."""
        rows, cols = self.free.shape
        x = self.origin[0] + (np.arange(cols) + 0.5) * self.resolution
        y = self.origin[1] + (np.arange(rows) + 0.5) * self.resolution
        return np.meshgrid(x, y)


def in_rect(x, y, rect: Rect) -> np.ndarray:
    """Which points (arrays x, y) lie inside `rect`."""
    axes = rect.axes()
    dx, dy = x - rect.x, y - rect.y
    u = dx * axes[0, 0] + dy * axes[0, 1]
    v = dx * axes[1, 0] + dy * axes[1, 1]
    return (np.abs(u) <= rect.w / 2) & (np.abs(v) <= rect.d / 2)


def door_rects(scene: SceneSpec) -> list[Rect]:
    """Each door opening as a rectangle through its wall (a little deeper than the wall)."""
    t = scene.room.wall_thickness
    rects = []
    for wall in scene.walls:
        direction = (np.asarray(wall.end, float) - wall.start) / wall.length
        for a, b in wall.doors:
            cx, cy = np.asarray(wall.start, float) + direction * (a + b) / 2
            w, d = (b - a, 1.5 * t) if wall.along_x else (1.5 * t, b - a)
            rects.append(Rect(float(cx), float(cy), 0.0, float(w), float(d)))
    return rects


def floor_grid(scene: SceneSpec, *, radius: float = STRETCH_RADIUS,
               resolution: float = RESOLUTION) -> FloorGrid:
    """The house's floor, obstacles inflated by `radius` (see the module docstring)."""
    t = scene.room.wall_thickness
    origin = (-t - resolution, -t - resolution)
    cols = int(np.ceil((scene.room.width + 2 * t) / resolution)) + 3
    rows = int(np.ceil((scene.room.depth + 2 * t) / resolution)) + 3
    grid = FloorGrid(np.zeros((rows, cols), bool), np.full((rows, cols), -1), origin,
                     resolution)
    x, y = grid.centres()
    room_index = grid.room_index
    for k, room in enumerate(scene_rooms(scene)):
        x0, y0, x1, y1 = room.bounds
        room_index[(x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)] = k
    open_floor = room_index >= 0
    for rect in door_rects(scene):
        open_floor |= in_rect(x, y, rect)
    obstacles = [Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]) for f in scene.furniture]
    obstacles += [Rect(o.xyz[0], o.xyz[1], o.yaw, o.size[0], o.size[1])
                  for o in scene.objects if o.support == FLOOR]
    for rect in obstacles:
        open_floor &= ~in_rect(x, y, rect)
    clearance = ndimage.distance_transform_edt(open_floor) * resolution
    grid.free[:] = clearance > radius
    return grid


def unreachable_rooms(scene: SceneSpec, *, radius: float = STRETCH_RADIUS) -> list[str]:
    """Names of the rooms the Stretch cannot reach from the best connected one (no free
    floor, or none joined to it through a door); empty when the house is connected."""
    grid = floor_grid(scene, radius=radius)
    labels, _ = ndimage.label(grid.free)
    rooms = scene_rooms(scene)
    components = [set(np.unique(labels[(grid.room_index == k) & grid.free]))
                  for k in range(len(rooms))]
    counts = {}
    for comps in components:
        for c in comps:
            counts[c] = counts.get(c, 0) + 1
    if not counts:
        return [r.name for r in rooms]
    main = max(counts, key=counts.get)
    return [r.name for r, comps in zip(rooms, components) if main not in comps]


def check_house_connected(scene: SceneSpec, *, radius: float = STRETCH_RADIUS) -> None:
    """Raise SceneError when some room cannot be reached by the robot's footprint."""
    lost = unreachable_rooms(scene, radius=radius)
    if lost:
        raise SceneError(f"the Stretch ({radius} m footprint radius) cannot reach room(s) "
                         f"{', '.join(lost)} from the rest of the house: a door is missing, "
                         "too narrow, or blocked by furniture")
