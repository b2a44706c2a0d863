"""The nine placeable objects, each in a few shape variants of primitives sized to a box.

`build_object(category, (sx, sy, sz), color, accent, variant=...)` returns a `Model` with
its origin at the centre of the footprint at the object's lowest point (z = 0), front
toward -y, and every part inside [-sx/2, sx/2] x [-sy/2, sy/2] x [0, sz]. Parts that touch
z = 0 collide, so each object rests upright on a flat surface; small decorations do not
collide. The variants themselves live in `objects_decor`, `objects_books`, `objects_devices`.
"""

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT, MATERIALS
from sp_drake.sim.models.objects_books import BOOK_BUILDERS
from sp_drake.sim.models.objects_decor import DECOR_BUILDERS
from sp_drake.sim.models.objects_devices import DEVICE_BUILDERS
from sp_drake.sim.models.objects_kit import Paint
from sp_drake.sim.models.parts import Model, check_color, check_size, rgba_tuple
from sp_drake.vocabulary import OBJECT_CATEGORIES, check_object_category

# (sx, sy, sz) ranges in metres of each category's first variant as it usually rests
# (`object_size_ranges` has every variant's). A book's range is for a book
# lying flat; an upright book on a shelf is the same book with (thickness, width, height)
# as (sx, sy, sz): `build_object` takes the thinnest axis as the book's thickness.
OBJECT_SIZE_RANGES: dict[str, tuple[tuple[float, float], ...]] = {
    "cushion": ((0.35, 0.55), (0.35, 0.55), (0.10, 0.18)),
    "potted plant": ((0.15, 0.35), (0.15, 0.35), (0.25, 0.60)),
    "book": ((0.13, 0.25), (0.18, 0.30), (0.015, 0.06)),
    "vase": ((0.10, 0.22), (0.10, 0.22), (0.18, 0.45)),
    "alarm clock": ((0.09, 0.16), (0.05, 0.09), (0.09, 0.16)),
    "laptop": ((0.30, 0.38), (0.24, 0.30), (0.19, 0.25)),
    "table lamp": ((0.18, 0.40), (0.18, 0.40), (0.30, 0.65)),
    "toaster": ((0.25, 0.32), (0.15, 0.22), (0.17, 0.22)),
    "trash can": ((0.22, 0.40), (0.22, 0.40), (0.30, 0.65)),
}

# (main colour, accent colour) pairs a sampler can draw from.
OBJECT_PALETTES: dict[str, list[tuple[tuple[float, float, float], ...]]] = {
    "cushion": [
        ((0.8, 0.25, 0.2), (0.95, 0.85, 0.4)),
        ((0.25, 0.45, 0.7), (0.9, 0.9, 0.9)),
        ((0.9, 0.75, 0.3), (0.4, 0.3, 0.2)),
        ((0.5, 0.7, 0.5), (0.95, 0.95, 0.9)),
    ],
    "potted plant": [
        ((0.7, 0.4, 0.25), (0.2, 0.5, 0.2)),
        ((0.9, 0.9, 0.88), (0.25, 0.55, 0.25)),
        ((0.2, 0.2, 0.22), (0.35, 0.6, 0.3)),
    ],
    "book": [
        ((0.6, 0.1, 0.1), (0.95, 0.93, 0.85)),
        ((0.1, 0.25, 0.5), (0.95, 0.93, 0.85)),
        ((0.15, 0.4, 0.2), (0.92, 0.9, 0.8)),
        ((0.9, 0.7, 0.2), (0.96, 0.95, 0.9)),
    ],
    "vase": [
        ((0.2, 0.35, 0.6), (0.9, 0.85, 0.6)),
        ((0.9, 0.9, 0.88), (0.3, 0.3, 0.3)),
        ((0.7, 0.3, 0.2), (0.95, 0.8, 0.5)),
        ((0.3, 0.55, 0.5), (0.85, 0.85, 0.8)),
    ],
    "alarm clock": [
        ((0.8, 0.1, 0.1), (0.95, 0.95, 0.92)),
        ((0.15, 0.15, 0.18), (0.95, 0.95, 0.92)),
        ((0.2, 0.5, 0.75), (0.98, 0.96, 0.9)),
    ],
    "laptop": [
        ((0.65, 0.66, 0.68), (0.08, 0.1, 0.14)),
        ((0.15, 0.15, 0.16), (0.05, 0.07, 0.12)),
        ((0.85, 0.84, 0.82), (0.1, 0.12, 0.18)),
    ],
    "table lamp": [
        ((0.3, 0.3, 0.32), (0.95, 0.92, 0.8)),
        ((0.7, 0.55, 0.3), (0.96, 0.96, 0.94)),
        ((0.15, 0.15, 0.15), (0.85, 0.75, 0.55)),
    ],
    "toaster": [
        ((0.75, 0.76, 0.78), (0.15, 0.15, 0.15)),
        ((0.8, 0.15, 0.12), (0.85, 0.85, 0.85)),
        ((0.92, 0.9, 0.85), (0.3, 0.3, 0.3)),
    ],
    "trash can": [
        ((0.75, 0.76, 0.78), (0.2, 0.2, 0.2)),
        ((0.15, 0.15, 0.16), (0.4, 0.4, 0.4)),
        ((0.9, 0.9, 0.88), (0.55, 0.55, 0.55)),
    ],
}

# Effective density of the bounding box (kg/m^3), chosen so a mid-size object weighs
# what a real one does: cushion ~0.4 kg, plant ~2 kg, book ~0.6 kg, vase ~0.8 kg,
# alarm clock ~0.3 kg, laptop ~1.8 kg, lamp ~1.5 kg, toaster ~1.5 kg, trash can ~1 kg.
_BULK_DENSITY = {
    "cushion": 13.0, "potted plant": 76.0, "book": 350.0, "vase": 100.0, "alarm clock": 280.0,
    "laptop": 95.0, "table lamp": 30.0, "toaster": 150.0, "trash can": 20.0,
}
# ... where a variant's box holds much more or less than its category's first one.
_VARIANT_DENSITY = {("laptop", "closed"): 1000.0}

_BUILDERS = {**DECOR_BUILDERS, "book": BOOK_BUILDERS, **DEVICE_BUILDERS}
_BUILDERS = {category: _BUILDERS[category] for category in OBJECT_CATEGORIES}

# Category -> its shape variants; the first is the default (`variant=""`).
OBJECT_VARIANTS: dict[str, tuple[str, ...]] = {c: tuple(v) for c, v in _BUILDERS.items()}

# Ranges of the variants whose proportions differ from their category's first one.
_VARIANT_SIZE_RANGES: dict[tuple[str, str], tuple[tuple[float, float], ...]] = {
    ("cushion", "square"): ((0.35, 0.55), (0.35, 0.55), (0.12, 0.20)),
    ("cushion", "lumbar"): ((0.40, 0.60), (0.25, 0.35), (0.10, 0.16)),
    ("cushion", "round"): ((0.35, 0.50), (0.35, 0.50), (0.08, 0.15)),
    ("potted plant", "tall leaves"): ((0.15, 0.30), (0.15, 0.30), (0.40, 0.80)),
    ("potted plant", "succulent"): ((0.12, 0.25), (0.12, 0.25), (0.10, 0.22)),
    ("potted plant", "topiary"): ((0.15, 0.30), (0.15, 0.30), (0.35, 0.70)),
    ("book", "paperback"): ((0.11, 0.15), (0.17, 0.21), (0.008, 0.03)),
    ("book", "tome"): ((0.17, 0.26), (0.23, 0.32), (0.05, 0.09)),
    ("book", "stack"): ((0.15, 0.28), (0.20, 0.32), (0.05, 0.15)),
    ("vase", "bowl"): ((0.15, 0.30), (0.15, 0.30), (0.10, 0.22)),
    ("vase", "cylinder"): ((0.08, 0.15), (0.08, 0.15), (0.22, 0.45)),
    ("vase", "amphora"): ((0.12, 0.24), (0.12, 0.24), (0.25, 0.50)),
    ("alarm clock", "round"): ((0.09, 0.15), (0.05, 0.08), (0.10, 0.16)),
    ("alarm clock", "digital"): ((0.09, 0.16), (0.05, 0.09), (0.07, 0.12)),
    ("laptop", "wide open"): ((0.30, 0.38), (0.34, 0.42), (0.16, 0.21)),
    ("laptop", "half closed"): ((0.30, 0.38), (0.22, 0.28), (0.12, 0.18)),
    ("laptop", "closed"): ((0.30, 0.38), (0.21, 0.27), (0.015, 0.025)),
    ("table lamp", "cone"): ((0.18, 0.40), (0.18, 0.40), (0.35, 0.65)),
    ("table lamp", "globe"): ((0.16, 0.32), (0.16, 0.32), (0.28, 0.55)),
    ("table lamp", "column"): ((0.18, 0.36), (0.18, 0.36), (0.35, 0.65)),
    ("toaster", "four slot"): ((0.32, 0.42), (0.22, 0.30), (0.17, 0.22)),
    ("toaster", "retro"): ((0.26, 0.34), (0.16, 0.22), (0.18, 0.24)),
    ("trash can", "square"): ((0.22, 0.38), (0.22, 0.38), (0.30, 0.65)),
    ("trash can", "pedal bin"): ((0.22, 0.35), (0.25, 0.38), (0.28, 0.50)),
}

# (main, accent) materials that suit each category: the main one for the parts in the
# object's colour, the accent one for its accent parts (`build_object`'s two names).
OBJECT_MATERIALS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "cushion": (("fabric", "leather"), ("fabric",)),
    "potted plant": (("ceramic", "plastic", "stone"), ("foliage",)),
    "book": (("paper", "leather", "fabric"), ("paper",)),
    "vase": (("ceramic", "stone"), ("ceramic", "metal")),
    "alarm clock": (("plastic", "metal"), ("plastic", "flat")),
    "laptop": (("metal", "plastic"), ("flat",)),
    "table lamp": (("ceramic", "metal", "wood"), ("fabric", "paper")),
    "toaster": (("metal", "plastic"), ("plastic", "metal")),
    "trash can": (("metal", "plastic"), ("plastic", "metal")),
}


def check_variant(category: str, variant: str) -> str:
    """The variant `variant` of `category` names ("" = the first), or SceneError listing
    the known ones."""
    category = check_object_category(category)
    known = OBJECT_VARIANTS[category]
    if variant == "":
        return known[0]
    if variant not in known:
        raise SceneError(f"{category}: unknown shape variant {variant!r}; expected one of "
                         f"{list(known)}")
    return variant


def object_size_ranges(category: str, variant: str = "") -> tuple[tuple[float, float], ...]:
    """(sx, sy, sz) ranges in metres of `variant` of `category` as it usually rests."""
    category = check_object_category(category)
    variant = check_variant(category, variant)
    return _VARIANT_SIZE_RANGES.get((category, variant), OBJECT_SIZE_RANGES[category])


def _check_material(category: str, name: str) -> str:
    if name not in MATERIALS:
        raise SceneError(f"{category}: unknown material {name!r}; expected one of "
                         f"{list(MATERIALS)}")
    return name


def build_object(category: str, size, color, accent, *, variant: str = "",
                 material: str = FLAT, accent_material: str = FLAT) -> Model:
    """An object of `category` in shape `variant` filling the box `size` = (sx, sy, sz)
    metres as it rests, coloured `color` with `accent` details (RGB in [0, 1]), the parts
    of each colour made of `material` and `accent_material` (names of `MATERIALS`)."""
    category = check_object_category(category)
    variant = check_variant(category, variant)
    sx, sy, sz = check_size(category, size)
    main = Paint(rgba_tuple(check_color(category, color)), _check_material(category, material))
    trim = Paint(rgba_tuple(check_color(category, accent)),
                 _check_material(category, accent_material))
    parts = _BUILDERS[category][variant](sx, sy, sz, main, trim)
    density = _VARIANT_DENSITY.get((category, variant), _BULK_DENSITY[category])
    return Model(parts, (sx, sy), sz, [], mass=density * sx * sy * sz)
