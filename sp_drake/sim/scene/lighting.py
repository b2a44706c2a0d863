"""The lights of a scene, as typed data in the scene YAML, and their per-scene sampling.

An empty `lights` list is the look of version 1 scenes: a sun-like directional light from
above and a headlight (`sp_drake.sim.render.lights` turns either form into VTK lights).
With lights, the room is lit by them (ceiling bulbs and downlights in world coordinates)
plus a weak `fill` from above on every side and from the floor below, so no wall facing
away from the lamps and no shelf's underside renders black.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.scene.footprints import Rect, overlaps

LIGHT_TYPES = ("point", "spot")
WARMEST_K, COOLEST_K = 2700.0, 5000.0  # the colour temperatures `sample_lighting` draws from
CEILING_GAP = 0.1  # a sampled lamp hangs this far below the ceiling (m)
LAMP_CLEARANCE = 0.4  # ... and at least this far above the furniture under it (m)
M2_PER_LAMP = 9.0  # floor area one sampled ceiling lamp serves
INTENSITY = (1.2, 1.9)  # per-scene lamp intensity range (with ATTENUATION)
ATTENUATION = [1.0, 0.3, 0.15]  # a lamp's falloff: half as bright ~1.9 m away
SPOT_CONE_DEG = (70.0, 90.0)  # half-angles of sampled downlights
FILL = (0.25, 0.35)  # per-scene range of `LightingSpec.fill`
_AROUND_ROOM = 1.0  # a light may sit this far outside the room's box (m), e.g. in a doorway


@dataclass
class LightSpec:
    """One light in world coordinates: "point" (bulb) or "spot" (downlight). The light
    falls off as 1 / (c + l d + q d^2) with the distance d (attenuation = [c, l, q])."""

    type: str = "point"
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 2.4])
    direction: list[float] = field(default_factory=lambda: [0.0, 0.0, -1.0])  # spot only
    cone_angle_deg: float = 60.0  # spot only: half-angle of the cone
    color: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    intensity: float = 1.0
    attenuation: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])  # c, l, q


@dataclass
class LightingSpec:
    """`fill` is the intensity of the soft light from all sides added to `lights`, standing
    in for light the room's surfaces throw back (unused when `lights` is empty, which keeps
    the version 1 look)."""

    lights: list[LightSpec] = field(default_factory=list)
    fill: float = 0.3


def kelvin_to_rgb(kelvin: float) -> list[float]:
    """The display colour (max channel 1) of a black body at `kelvin`, white at 6500 K.

    Planck's law is sampled at a red, green and blue wavelength, balanced so 6500 K is
    white, and gamma-encoded (the renderer writes light colours to pixels unconverted)."""
    if not 1000.0 <= kelvin <= 40000.0:
        raise SceneError(f"colour temperature {kelvin} K outside 1000..40000 K")

    def planck(nm: np.ndarray, t: float) -> np.ndarray:
        return nm ** -5.0 / np.expm1(1.4388e7 / (nm * t))  # second radiation constant, nm K

    nm = np.array([610.0, 550.0, 465.0])
    rgb = planck(nm, kelvin) / planck(nm, 6500.0)
    rgb = (rgb / rgb.max()) ** (1 / 2.2)
    return [round(float(c), 4) for c in rgb]


def _finite(value, n: int) -> bool:
    try:
        return len(value) == n and all(math.isfinite(float(v)) for v in value)
    except (TypeError, ValueError):
        return False


def validate_lighting(lighting: LightingSpec, room) -> None:
    """Raise SceneError naming the light and field that a renderer could not use."""
    if not (math.isfinite(float(lighting.fill)) and lighting.fill >= 0):
        raise SceneError(f"lighting.fill {lighting.fill}: expected a finite number >= 0")
    m = _AROUND_ROOM
    box = [(-m, room.width + m), (-m, room.depth + m), (-m, room.height + m)]
    for i, light in enumerate(lighting.lights):
        where = f"lighting.lights[{i}]"
        if light.type not in LIGHT_TYPES:
            raise SceneError(f"{where}.type {light.type!r}: expected point or spot")
        if not _finite(light.position, 3):
            raise SceneError(f"{where}.position {light.position}: expected 3 finite numbers")
        if any(not lo <= float(v) <= hi for v, (lo, hi) in zip(light.position, box)):
            raise SceneError(f"{where}.position {list(light.position)}: outside the room "
                             f"(within {m} m of its box)")
        if not _finite(light.color, 3) or any(not 0 <= float(c) <= 1 for c in light.color):
            raise SceneError(f"{where}.color {light.color}: expected RGB in [0, 1]")
        if not (math.isfinite(float(light.intensity)) and light.intensity >= 0):
            raise SceneError(f"{where}.intensity {light.intensity}: expected a finite "
                             f"number >= 0")
        if (not _finite(light.attenuation, 3) or any(float(a) < 0 for a in light.attenuation)
                or not any(float(a) > 0 for a in light.attenuation)):
            raise SceneError(f"{where}.attenuation {light.attenuation}: expected three "
                             f"numbers >= 0, not all zero")
        if light.type == "spot":
            if (not _finite(light.direction, 3)
                    or np.linalg.norm(np.asarray(light.direction, float)) < 1e-9):
                raise SceneError(f"{where}.direction {light.direction}: expected a "
                                 f"non-zero 3-vector")
            if not (math.isfinite(float(light.cone_angle_deg))
                    and 0 < light.cone_angle_deg <= 90):
                raise SceneError(f"{where}.cone_angle_deg {light.cone_angle_deg}: expected "
                                 f"a half-angle in (0, 90] degrees")


def lamp_count(room) -> int:
    """1 to 4 ceiling lamps, one per `M2_PER_LAMP` of floor."""
    return int(np.clip(round(room.width * room.depth / M2_PER_LAMP), 1, 4))


def _cells(room, n: int) -> list[tuple[float, float, float, float]]:
    """`n` cells (x, y, w, d) tiling the floor: a row along the longer side, or 2 x 2."""
    cols, rows = {1: (1, 1), 2: (2, 1), 3: (3, 1), 4: (2, 2)}[n]
    if room.depth > room.width:
        cols, rows = rows, cols
    w, d = room.width / cols, room.depth / rows
    return [((i + 0.5) * w, (j + 0.5) * d, w, d) for j in range(rows) for i in range(cols)]


def _clear_above(furniture, x: float, y: float, z: float) -> bool:
    probe = Rect(x, y, 0.0, 1e-3, 1e-3)
    return not any(f.size[2] > z - LAMP_CLEARANCE
                   and overlaps(probe, Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]))
                   for f in furniture)


def sample_lighting(rng: np.random.Generator, room, furniture) -> LightingSpec:
    """Ceiling lamps for a room: `lamp_count` lamps, all bulbs or all downlights, one
    colour temperature and intensity per scene (2700-5000 K), each lamp jittered within its
    cell of the ceiling and kept clear of tall furniture. Only the room and its furniture
    place lamps, never the objects, so a view re-rendered with objects removed is lit the
    same."""
    spot = bool(rng.random() < 0.5)
    color = kelvin_to_rgb(float(rng.uniform(WARMEST_K, COOLEST_K)))
    intensity = float(rng.uniform(*INTENSITY))
    cone = float(rng.uniform(*SPOT_CONE_DEG))
    z = room.height - CEILING_GAP
    lights = []
    for cx, cy, w, d in _cells(room, lamp_count(room)):
        x, y = cx, cy
        for _ in range(8):
            jx = cx + float(rng.uniform(-0.15, 0.15)) * w
            jy = cy + float(rng.uniform(-0.15, 0.15)) * d
            if _clear_above(furniture, jx, jy, z):
                x, y = jx, jy
                break
        lights.append(LightSpec(
            type="spot" if spot else "point", position=[round(x, 3), round(y, 3), round(z, 3)],
            direction=[0.0, 0.0, -1.0], cone_angle_deg=round(cone, 1) if spot else 60.0,
            color=color, intensity=round(intensity * float(rng.uniform(0.9, 1.1)), 3),
            attenuation=list(ATTENUATION)))
    return LightingSpec(lights=lights, fill=round(float(rng.uniform(*FILL)), 3))
