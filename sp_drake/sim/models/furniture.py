"""Parametric receptacles (couch, bed, tables, shelves, ...) built from primitives, each
kind in a few shape variants so rooms look varied.

Every builder takes the overall size (width along x, depth along y, height) and returns a
`Model` whose parts stay inside [-w/2, w/2] x [-d/2, d/2] x [0, h], with its origin at
the centre of the footprint on the floor and its front toward -y (backrests, headboards,
backsplashes and back panels at +y). `Model.surfaces` are the placeable rectangles, named
the same in every variant of a kind; each lies on the top faces of colliding parts at that
height (one slab, a row of seat cushions, or the rectangle inside a round top).
The builders live by job in `furniture_soft`, `furniture_tables` and `furniture_storage`.
"""

from sp_drake.errors import SceneError
from sp_drake.sim.models.furniture_common import Finish
from sp_drake.sim.models.furniture_soft import BED_VARIANTS, SEATING_VARIANTS
from sp_drake.sim.models.furniture_storage import CHEST_VARIANTS, COUNTER_VARIANTS, SHELVES_VARIANTS
from sp_drake.sim.models.furniture_tables import (
    BEDSIDE_VARIANTS,
    COFFEE_TABLE_VARIANTS,
    DESK_VARIANTS,
    TABLE_VARIANTS,
)
from sp_drake.sim.models.materials import FLAT, MATERIALS
from sp_drake.sim.models.parts import Model, check_color, check_size, rgba_tuple
from sp_drake.vocabulary import canonical_receptacle

# (width, depth, height) ranges in metres, from typical catalogue furniture.
RECEPTACLE_SIZE_RANGES: dict[str, tuple[tuple[float, float], ...]] = {
    "couch": ((1.6, 2.3), (0.8, 1.0), (0.75, 0.95)),
    "armchair": ((0.7, 0.95), (0.75, 0.95), (0.75, 1.0)),
    "bed": ((0.9, 1.9), (1.95, 2.2), (0.9, 1.2)),
    "coffee table": ((0.8, 1.3), (0.45, 0.7), (0.38, 0.48)),
    "table": ((0.9, 1.8), (0.75, 1.0), (0.72, 0.78)),
    "desk": ((1.0, 1.6), (0.55, 0.8), (0.72, 0.78)),
    "chest of drawers": ((0.7, 1.2), (0.4, 0.55), (0.7, 1.2)),
    "shelves": ((0.6, 1.2), (0.28, 0.4), (0.9, 2.0)),
    "kitchen counter": ((1.2, 2.4), (0.6, 0.68), (1.02, 1.12)),
    "bedside table": ((0.4, 0.6), (0.35, 0.45), (0.45, 0.65)),
}

# (main colour, accent colour) pairs a sampler can draw from.
_WOODS = [
    ((0.55, 0.38, 0.22), (0.35, 0.23, 0.13)),  # oak / walnut trim
    ((0.78, 0.64, 0.45), (0.55, 0.40, 0.25)),  # light pine
    ((0.30, 0.20, 0.13), (0.15, 0.10, 0.07)),  # dark walnut
    ((0.92, 0.91, 0.88), (0.60, 0.60, 0.60)),  # white lacquer / grey
]
_FABRICS = [
    ((0.45, 0.48, 0.52), (0.62, 0.64, 0.68)),  # grey
    ((0.20, 0.28, 0.45), (0.35, 0.44, 0.62)),  # navy
    ((0.62, 0.52, 0.40), (0.78, 0.70, 0.58)),  # beige
    ((0.40, 0.22, 0.18), (0.58, 0.36, 0.30)),  # rust leather
    ((0.25, 0.40, 0.30), (0.42, 0.56, 0.45)),  # green velvet
]
RECEPTACLE_PALETTES: dict[str, list[tuple[tuple[float, float, float], ...]]] = {
    "couch": _FABRICS,
    "armchair": _FABRICS,
    "bed": [  # frame, bedding
        ((0.55, 0.38, 0.22), (0.92, 0.92, 0.90)),
        ((0.30, 0.20, 0.13), (0.70, 0.78, 0.86)),
        ((0.85, 0.84, 0.80), (0.60, 0.66, 0.58)),
        ((0.35, 0.35, 0.38), (0.85, 0.80, 0.70)),
    ],
    "coffee table": _WOODS,
    "table": _WOODS,
    "desk": _WOODS,
    "chest of drawers": _WOODS,
    "shelves": _WOODS,
    "kitchen counter": [  # cabinets, worktop
        ((0.92, 0.92, 0.90), (0.30, 0.30, 0.32)),
        ((0.25, 0.33, 0.40), (0.88, 0.87, 0.84)),
        ((0.55, 0.38, 0.22), (0.15, 0.15, 0.16)),
        ((0.60, 0.66, 0.58), (0.80, 0.75, 0.68)),
    ],
    "bedside table": _WOODS,
}

# Effective density of the bounding box (kg/m^3), so a mid-size couch weighs ~50 kg,
# a table ~30 kg, a chest of drawers ~50 kg, a kitchen counter run ~120 kg.
_BULK_DENSITY = {
    "couch": 33.0, "armchair": 41.0, "bed": 26.0, "coffee table": 58.0, "table": 34.0,
    "desk": 54.0, "chest of drawers": 118.0, "shelves": 79.0, "kitchen counter": 97.0,
    "bedside table": 109.0,
}

_BUILDERS = {
    "couch": SEATING_VARIANTS,
    "armchair": SEATING_VARIANTS,
    "bed": BED_VARIANTS,
    "coffee table": COFFEE_TABLE_VARIANTS,
    "table": TABLE_VARIANTS,
    "desk": DESK_VARIANTS,
    "chest of drawers": CHEST_VARIANTS,
    "shelves": SHELVES_VARIANTS,
    "kitchen counter": COUNTER_VARIANTS,
    "bedside table": BEDSIDE_VARIANTS,
}

# Shape variants per kind; the first is the default (variant="").
RECEPTACLE_VARIANTS: dict[str, tuple[str, ...]] = {
    kind: tuple(variants) for kind, variants in _BUILDERS.items()}

# (main, accent) materials that look right on each kind: what the parts in the main
# colour and in the accent colour may be made of.
_WOODEN = (("wood",), ("wood", "plastic"))
RECEPTACLE_MATERIALS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "couch": (("fabric", "leather"), ("fabric", "leather")),
    "armchair": (("fabric", "leather"), ("fabric", "leather")),
    "bed": (("wood", "fabric"), ("fabric",)),  # frame, bedding
    "coffee table": (("wood", "stone"), ("wood", "metal")),
    "table": (("wood",), ("wood", "metal")),
    "desk": (("wood", "plastic"), ("wood", "metal", "plastic")),
    "chest of drawers": _WOODEN,
    "shelves": _WOODEN,
    "kitchen counter": (("wood", "plastic"), ("stone", "tiles")),  # cabinets, worktop
    "bedside table": _WOODEN,
}


def build_receptacle(kind: str, size, color, accent, *, variant: str = "",
                     material: str = FLAT, accent_material: str = FLAT) -> Model:
    """A receptacle of `kind` (a vocabulary name or synonym) and shape `variant` ("" = the
    kind's first) with overall `size` (width, depth, height) in metres, main `color` and
    `accent` colour (RGB in [0, 1]) worn with `material` and `accent_material`."""
    kind = canonical_receptacle(kind)
    w, d, h = check_size(kind, size)
    variants = _BUILDERS[kind]
    name = variant or next(iter(variants))
    if name not in variants:
        raise SceneError(f"{kind}: unknown variant {variant!r}; expected one of "
                         f"{', '.join(variants)}")
    for value in (material, accent_material):
        if value not in MATERIALS:
            raise SceneError(f"{kind}: unknown material {value!r}; expected one of "
                             f"{', '.join(MATERIALS)}")
    main = Finish(rgba_tuple(check_color(kind, color)), material)
    trim = Finish(rgba_tuple(check_color(kind, accent)), accent_material)
    parts, surfaces = variants[name](w, d, h, main, trim)
    return Model(parts, (w, d), h, surfaces, mass=_BULK_DENSITY[kind] * w * d * h)
