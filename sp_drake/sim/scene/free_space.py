"""Free floor spots of a scene: where a camera or the robot can stand."""

import numpy as np

from sp_drake.sim.scene.footprints import Rect, overlaps
from sp_drake.sim.scene.scene_spec import SceneSpec, scene_rooms


def free_spots(scene: SceneSpec, *, clearance: float = 0.35, step: float = 0.2,
               include_objects: bool = True, room: str = "") -> list[tuple[float, float]]:
    """Grid points at least `clearance` from the walls, furniture and (floor) objects, in
    every room (or in the room named `room`); each room's grid starts at its corner."""
    rects = [Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]) for f in scene.furniture]
    if include_objects:
        rects += [Rect(o.xyz[0], o.xyz[1], o.yaw, o.size[0], o.size[1])
                  for o in scene.objects if o.support == "floor"]
    spots = []
    for region in scene_rooms(scene):
        if room and region.name != room:
            continue
        x0, y0, x1, y1 = region.bounds
        for x in np.arange(x0 + clearance, x1 - clearance + 1e-9, step):
            for y in np.arange(y0 + clearance, y1 - clearance + 1e-9, step):
                probe = Rect(float(x), float(y), 0.0, 1e-3, 1e-3)
                if not any(overlaps(probe, r, 2 * clearance) for r in rects):
                    spots.append((float(x), float(y)))
    return spots
