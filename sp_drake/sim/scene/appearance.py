"""How a sampled scene looks: floor and wall finishes, and each piece's materials, shape
variant and texture seed, drawn per room type from a generator of their own.

The looks come from a generator of their own, so drawing them takes no draws from the
layout's generator.
"""

from dataclasses import dataclass, replace

from sp_drake.sim.models.materials import FLAT
from sp_drake.sim.models.furniture import RECEPTACLE_MATERIALS, RECEPTACLE_VARIANTS
from sp_drake.sim.models.objects import OBJECT_MATERIALS, OBJECT_VARIANTS
from sp_drake.sim.scene.lighting import LightingSpec

# Floor finishes per room type: (material, base colours it comes in).
_OAK, _WALNUT, _ASH, _CHERRY = (0.62, 0.46, 0.30), (0.38, 0.26, 0.17), (0.78, 0.68, 0.54), (0.55, 0.32, 0.22)
_FLOORS = {
    "wood": [_OAK, _WALNUT, _ASH, _CHERRY, (0.50, 0.42, 0.34)],
    "carpet": [(0.55, 0.52, 0.48), (0.36, 0.38, 0.42), (0.62, 0.56, 0.46), (0.42, 0.30, 0.28)],
    "tiles": [(0.85, 0.84, 0.80), (0.62, 0.62, 0.60), (0.72, 0.62, 0.50), (0.30, 0.30, 0.32)],
}
FLOOR_FINISHES: dict[str, tuple[str, ...]] = {
    "living_room": ("wood", "wood", "carpet", "tiles"),
    "bedroom": ("wood", "carpet", "carpet"),
    "kitchen": ("tiles", "tiles", "wood"),
    "office": ("wood", "carpet"),
    "hall": ("wood", "tiles"),
}
LACQUER_LEVEL = 0.8  # a main colour with every channel above this is painted, not bare wood
# Painted walls: off-whites, greiges, soft colours.
WALL_PAINTS = [
    (0.93, 0.92, 0.88), (0.90, 0.87, 0.80), (0.86, 0.86, 0.84), (0.82, 0.80, 0.74),
    (0.78, 0.84, 0.86), (0.80, 0.86, 0.78), (0.92, 0.84, 0.74), (0.74, 0.74, 0.76),
    (0.88, 0.80, 0.78),
]


@dataclass(frozen=True)
class Look:
    """The appearance fields of one scene entry (see `scene_spec`)."""

    variant: str
    material: str
    accent_material: str
    texture_seed: int


def _pick(rng, options):
    return options[int(rng.integers(len(options)))]


def _seed(rng) -> int:
    return int(rng.integers(2**31 - 1))


def _jitter(rng, color, amount: float = 0.03) -> list[float]:
    return [round(min(1.0, max(0.0, c + float(rng.uniform(-amount, amount)))), 4) for c in color]


def draw_room_look(rng, room_type: str) -> dict:
    """RoomSpec fields: floor material and colour, painted wall colour, texture seed."""
    floor = _pick(rng, FLOOR_FINISHES[room_type])
    return {"floor_material": floor, "floor_color": _jitter(rng, _pick(rng, _FLOORS[floor])),
            "wall_material": "plaster", "wall_color": _jitter(rng, _pick(rng, WALL_PAINTS), 0.02),
            "texture_seed": _seed(rng)}


def draw_furniture_look(rng, kind: str, color) -> Look:
    """A variant and materials for a piece of `kind` in main colour `color`: white or pale
    grey "wood" is lacquered, so it becomes plastic (grain on white reads as scratches)."""
    mains, accents = RECEPTACLE_MATERIALS[kind]
    main = _pick(rng, mains)
    if main == "wood" and min(color) > LACQUER_LEVEL:
        main = "plastic"
    return Look(_pick(rng, RECEPTACLE_VARIANTS[kind]), main, _pick(rng, accents), _seed(rng))


def draw_object_look(rng, category: str) -> Look:
    mains, accents = OBJECT_MATERIALS[category]
    return Look(_pick(rng, OBJECT_VARIANTS[category]), _pick(rng, mains), _pick(rng, accents),
                _seed(rng))


def classic_look(spec):
    """A copy of scene `spec` with the look of version 1 scenes: flat colours and the sun +
    headlight (for comparisons of cost and of what a model sees). Shapes, sizes and poses
    are kept (objects rest on their variant's surfaces), so the layout is the same."""
    flat = {"material": FLAT, "accent_material": FLAT}
    return replace(
        spec,
        room=replace(spec.room, floor_material=FLAT, wall_material=FLAT),
        furniture=[replace(f, **flat) for f in spec.furniture],
        objects=[replace(o, **flat) for o in spec.objects],
        lighting=LightingSpec())
