"""The nine placeable objects, each a few primitives sized to a bounding box.

`build_object(category, (sx, sy, sz), color, accent)` returns a `Model` with its origin at
the centre of the footprint at the object's lowest point (z = 0), front toward -y, and
every part inside [-sx/2, sx/2] x [-sy/2, sy/2] x [0, sz]. Parts that touch z = 0 collide,
so each object rests upright on a flat surface; small decorations do not collide.
"""

from dataclasses import replace

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT
from sp_drake.sim.models.parts import (
    Model,
    Part,
    box_between,
    check_color,
    check_size,
    cylinder_between,
    rgba_tuple,
)
from sp_drake.vocabulary import check_object_category

# (sx, sy, sz) ranges in metres as the object usually rests. A book's range is for a book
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

_DARK = rgba_tuple((0.08, 0.08, 0.08))
LEAF_DENSITY = 0.1  # foliage relative to a pot full of soil
_SOIL = rgba_tuple((0.25, 0.17, 0.10))


def build_object(category: str, size, color, accent, *, variant: str = "",
                 material: str = FLAT, accent_material: str = FLAT) -> Model:
    """An object of `category` filling the box `size` = (sx, sy, sz) metres as it rests,
    coloured `color` with `accent` details (RGB in [0, 1])."""
    category = check_object_category(category)
    sx, sy, sz = check_size(category, size)
    main, trim = rgba_tuple(check_color(category, color)), rgba_tuple(check_color(category, accent))
    parts = _BUILDERS[category](sx, sy, sz, main, trim)
    return Model(parts, (sx, sy), sz, [], mass=_BULK_DENSITY[category] * sx * sy * sz)


def _cushion(sx, sy, sz, main, trim):
    """A flattened ellipsoid (stable: its curvature centre is far above its centre of
    mass) with a button on top."""
    button = min(0.02, 0.1 * sz)
    return [
        Part("ellipsoid", (sx / 2, sy / 2, sz / 2), (0, 0, sz / 2), rgba=main),
        Part("ellipsoid", (button, button, button / 2), (0, 0, sz - button / 2), rgba=trim,
             collision=False),
    ]


def _potted_plant(sx, sy, sz, main, trim):
    """A cylindrical pot with a rim and soil, and a crown of foliage ellipsoids."""
    r = 0.35 * min(sx, sy)
    pot_h = 0.35 * sz
    leaf_h = sz - pot_h
    parts = [
        cylinder_between(0, 0, 0.0, pot_h, r, main),
        cylinder_between(0, 0, pot_h - 0.02 * sz, pot_h, 1.1 * r, main, collision=False),
        cylinder_between(0, 0, pot_h, pot_h + 0.005, 0.95 * r, _SOIL, collision=False),
        Part("ellipsoid", (0.3 * sx, 0.3 * sy, 0.35 * leaf_h), (0, 0, pot_h + 0.6 * leaf_h),
             rgba=trim, collision=False, density=LEAF_DENSITY),
    ]
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        parts.append(Part("ellipsoid", (0.25 * sx, 0.25 * sy, 0.25 * leaf_h),
                          (0.24 * sx * dx, 0.24 * sy * dy, pot_h + 0.4 * leaf_h), rgba=trim,
                          collision=False, density=LEAF_DENSITY))
    return parts


def _book(sx, sy, sz, main, trim):
    """Two covers and a spine (`main`) around a lighter page block (`accent`). The thinnest
    axis is the thickness; the spine faces -y for an upright book (thin in x), -x otherwise."""
    size = np.array([sx, sy, sz])
    lo = np.array([-sx / 2, -sy / 2, 0.0])
    hi = lo + size
    thin = int(np.argmin(size))
    spine = 1 if thin == 0 else 0
    edge = 3 - thin - spine
    cover = min(0.003, 0.15 * size[thin])
    inset = min(0.004, 0.05 * min(size[spine], size[edge]))

    def slab(spans, rgba):
        a, b = lo.copy(), hi.copy()
        for axis, (u, v) in spans.items():
            a[axis], b[axis] = u, v
        return box_between(a, b, rgba)

    inner = (lo[thin] + cover, hi[thin] - cover)
    return [
        slab({thin: (lo[thin], lo[thin] + cover)}, main),
        slab({thin: (hi[thin] - cover, hi[thin])}, main),
        slab({thin: inner, spine: (lo[spine], lo[spine] + cover)}, main),
        slab({thin: inner, spine: (lo[spine] + cover, hi[spine] - inset),
              edge: (lo[edge] + inset, hi[edge] - inset)}, trim),
    ]


def _vase(sx, sy, sz, main, trim):
    """A cylindrical body, a domed shoulder, a narrow neck and a lip."""
    r = 0.5 * min(sx, sy)
    body_h = 0.55 * sz
    return [
        cylinder_between(0, 0, 0.0, body_h, r, main),
        Part("ellipsoid", (r, r, 0.15 * sz), (0, 0, body_h), rgba=main, collision=False),
        cylinder_between(0, 0, body_h, 0.95 * sz, 0.4 * r, main),
        cylinder_between(0, 0, 0.95 * sz, sz, 0.55 * r, trim, collision=False),
    ]


def _alarm_clock(sx, sy, sz, main, trim):
    """A round body lying on its side (axis along y) on two feet, a face and hands at
    the front, and two bells on top."""
    foot_h, bell_r = 0.1 * sz, 0.15 * sz
    r = min(0.45 * sx, (sz - foot_h - bell_r) / 2)
    length = 0.8 * sy
    zc = foot_h + r
    bell_x = 0.55 * r
    bell_z = min(sz - bell_r, zc + 0.835 * r + 0.3 * bell_r)  # half sunk into the body
    along_y = (np.pi / 2, 0.0, 0.0)
    parts = [
        Part("cylinder", (r, length), (0, 0.4 * sy - length / 2, zc), along_y, rgba=main),
        Part("cylinder", (0.85 * r, 0.05 * sy), (0, -0.425 * sy, zc), along_y, rgba=trim,
             collision=False),
        box_between((-0.01 * sx, -0.5 * sy, zc - 0.01 * sz), (0.45 * r, -0.45 * sy, zc + 0.01 * sz),
                    _DARK, collision=False),
        box_between((-0.01 * sx, -0.5 * sy, zc), (0.01 * sx, -0.45 * sy, zc + 0.65 * r),
                    _DARK, collision=False),
    ]
    for side in (-1, 1):
        parts.append(box_between((side * 0.5 * r - 0.125 * r, -0.3 * length, 0.0),
                                 (side * 0.5 * r + 0.125 * r, 0.3 * length, foot_h + 0.2 * r),
                                 trim))
        parts.append(Part("sphere", (bell_r,), (side * bell_x, 0.0, bell_z), rgba=trim,
                          collision=False))
    return parts


def _laptop(sx, sy, sz, main, trim):
    """A base slab with a keyboard, and the screen hinged at the base's back edge, open
    and tilted back toward +y (about 105 degrees, less if the box is shallow)."""
    base_t, screen_t = min(0.02, 0.15 * sz), min(0.007, 0.05 * sz)
    tilt = min(np.radians(15.0), np.arctan(0.4 * sy / (sz - base_t)))
    c, s = np.cos(tilt), np.sin(tilt)
    screen_h = (sz - base_t - screen_t / 2 * s) / c
    hinge_y = sy / 2 - screen_t / 2 * c - screen_h * s
    if hinge_y - screen_t / 2 * c < -sy / 2:
        raise SceneError(f"laptop size {(sx, sy, sz)} is too shallow for its screen")
    base_back = hinge_y + screen_t / 2
    centre = (0.0, hinge_y + screen_h / 2 * s, base_t + screen_h / 2 * c)
    lift = screen_t / 2 + 0.001  # the display sits just in front of the screen's face
    display_centre = (0.0, centre[1] - lift * c, centre[2] + lift * s)
    return [
        box_between((-sx / 2, -sy / 2, 0.0), (sx / 2, base_back, base_t), main),
        box_between((-0.42 * sx, -sy / 2 + 0.3 * (base_back + sy / 2), base_t),
                    (0.42 * sx, base_back - 0.03 * sy, base_t + 0.001), _DARK, collision=False),
        Part("box", (sx, screen_t, screen_h), centre, (-tilt, 0.0, 0.0), rgba=main),
        Part("box", (0.92 * sx, 0.002, 0.88 * screen_h), display_centre, (-tilt, 0.0, 0.0),
             rgba=trim, collision=False),
    ]


def _table_lamp(sx, sy, sz, main, trim):
    """A heavy round base, a thin stem and a light two-tier (slightly tapered) shade."""
    r = 0.5 * min(sx, sy)
    base_h = max(0.02, 0.05 * sz)
    shade = [cylinder_between(0, 0, 0.6 * sz, 0.8 * sz, r, trim),
             cylinder_between(0, 0, 0.8 * sz, sz, 0.85 * r, trim)]
    return [
        cylinder_between(0, 0, 0.0, base_h, 0.6 * r, main),
        cylinder_between(0, 0, base_h, 0.65 * sz, min(0.012, 0.1 * r), main),
    ] + [replace(part, density=0.02) for part in shade]  # a hollow shade is light


def _toaster(sx, sy, sz, main, trim):
    """A box body with two bread slots on top and a lever on its right side."""
    lever = min(0.02, 0.1 * sx)
    body_top = sz - 0.002
    parts = [box_between((-sx / 2, -sy / 2, 0.0), (sx / 2 - lever, sy / 2, body_top), main)]
    for y in (-0.2 * sy, 0.2 * sy):
        parts.append(box_between((-0.38 * sx, y - 0.06 * sy, body_top - 0.01),
                                 (0.3 * sx, y + 0.06 * sy, sz), _DARK, collision=False))
    parts.append(box_between((sx / 2 - lever, -0.1 * sy, 0.55 * sz), (sx / 2, 0.1 * sy, 0.65 * sz),
                             trim, collision=False))
    return parts


def _trash_can(sx, sy, sz, main, trim):
    """A cylindrical bin on a base band; a dark disc inside the top rim reads as open."""
    r = 0.5 * min(sx, sy)
    band = 0.05 * sz
    return [
        cylinder_between(0, 0, 0.0, band, r, trim),
        cylinder_between(0, 0, band, sz - 0.002, 0.97 * r, main),
        cylinder_between(0, 0, sz - 0.004, sz, 0.9 * r, _DARK, collision=False),
    ]


_BUILDERS = {
    "cushion": _cushion,
    "potted plant": _potted_plant,
    "book": _book,
    "vase": _vase,
    "alarm clock": _alarm_clock,
    "laptop": _laptop,
    "table lamp": _table_lamp,
    "toaster": _toaster,
    "trash can": _trash_can,
}
