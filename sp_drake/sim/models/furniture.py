"""Parametric receptacles (couch, bed, tables, shelves, ...) built from boxes.

Every builder takes the overall size (width along x, depth along y, height) and returns a
`Model` whose parts stay inside [-w/2, w/2] x [-d/2, d/2] x [0, h], with its origin at
the centre of the footprint on the floor and its front toward -y (backrests, headboards,
backsplashes and back panels at +y). `Model.surfaces` are the placeable rectangles; each
lies on the top face of one part, at that face's height.
"""

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT
from sp_drake.sim.models.parts import (
    Model,
    Part,
    Surface,
    box_between,
    check_color,
    check_size,
    rgba_tuple,
)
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

_DARK = rgba_tuple((0.12, 0.10, 0.08))
_METAL = rgba_tuple((0.70, 0.70, 0.72))
KNOB_DEPTH = 0.02  # handles stand this far in front of the drawer fronts


def build_receptacle(kind: str, size, color, accent, *, variant: str = "",
                     material: str = FLAT, accent_material: str = FLAT) -> Model:
    """A receptacle of `kind` (a vocabulary name or synonym) with overall `size`
    (width, depth, height) in metres, main `color` and `accent` colour (RGB in [0, 1])."""
    kind = canonical_receptacle(kind)
    w, d, h = check_size(kind, size)
    main, trim = rgba_tuple(check_color(kind, color)), rgba_tuple(check_color(kind, accent))
    parts, surfaces = _BUILDERS[kind](w, d, h, main, trim)
    return Model(parts, (w, d), h, surfaces, mass=_BULK_DENSITY[kind] * w * d * h)


def _top_surface(name: str, part: Part, clearance: float = float("inf"), *,
                 y_max: float | None = None) -> Surface:
    """The top face of box `part` as a surface, optionally cut at `y_max` toward the back."""
    lo, hi = part.bounds()
    y1 = hi[1] if y_max is None else min(hi[1], y_max)
    if y1 <= lo[1]:
        raise SceneError(f"surface {name!r} has no depth left in front of y={y_max:.3f}")
    return Surface(name, ((lo[0] + hi[0]) / 2, (lo[1] + y1) / 2, hi[2]),
                   (hi[0] - lo[0], y1 - lo[1]), clearance)


def _legs(x0, x1, y0, y1, z1, side, rgba) -> list[Part]:
    """Four square legs of width `side` in the corners of [x0, x1] x [y0, y1], 0..z1."""
    return [box_between((x, y, 0.0), (x + side, y + side, z1), rgba)
            for x in (x0, x1 - side) for y in (y0, y1 - side)]


def _drawers(x0, x1, y_front, z0, z1, rows, trim) -> list[Part]:
    """`rows` drawer fronts stacked in [x0, x1] x [z0, z1], their faces at y_front +
    KNOB_DEPTH, each with one or two knobs in front (decorative, no collision)."""
    gap = 0.006
    parts = []
    pitch = (z1 - z0) / rows
    knob_xs = [(x0 + x1) / 2] if x1 - x0 < 0.6 else [x0 + (x1 - x0) / 4, x1 - (x1 - x0) / 4]
    for i in range(rows):
        lo_z, hi_z = z0 + i * pitch + gap / 2, z0 + (i + 1) * pitch - gap / 2
        parts.append(box_between((x0 + gap, y_front + KNOB_DEPTH, lo_z),
                                 (x1 - gap, y_front + KNOB_DEPTH + 0.02, hi_z), trim))
        zc = (lo_z + hi_z) / 2
        for xc in knob_xs:
            parts.append(box_between((xc - 0.04, y_front, zc - 0.006),
                                     (xc + 0.04, y_front + KNOB_DEPTH, zc + 0.006),
                                     _METAL, collision=False))
    return parts


def _seating(w, d, h, main, trim):
    """Couch or armchair: legs, base, seat cushion between two arms, backrest at +y and
    back cushions; the seat surface is the cushion top in front of the back cushions."""
    leg_h = min(0.1, 0.12 * h)
    seat_top = 0.5 * h
    cushion_t = min(0.14, 0.5 * (seat_top - leg_h))
    arm_top = 0.72 * h
    arm_w = min(0.2, 0.15 * w)
    back_t = 0.2 * d
    back_cushion_t = 0.12 * d
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    seat = box_between((x0 + arm_w, y0, seat_top - cushion_t), (x1 - arm_w, y1 - back_t, seat_top),
                       trim)
    parts = _legs(x0 + 0.03, x1 - 0.03, y0 + 0.03, y1 - 0.03, leg_h, 0.05, _DARK) + [
        box_between((x0, y0, leg_h), (x1, y1, seat_top - cushion_t), main),  # base
        seat,
        box_between((x0, y1 - back_t, leg_h), (x1, y1, h), main),  # backrest
        box_between((x0, y0, leg_h), (x0 + arm_w, y1 - back_t, arm_top), main),
        box_between((x1 - arm_w, y0, leg_h), (x1, y1 - back_t, arm_top), main),
        box_between((x0 + arm_w, y1 - back_t - back_cushion_t, seat_top),
                    (x1 - arm_w, y1 - back_t, seat_top + 0.75 * (h - seat_top)), trim),
    ]
    return parts, [_top_surface("seat", seat, y_max=y1 - back_t - back_cushion_t)]


def _bed(w, d, h, main, trim):
    """Frame, mattress, headboard at +y and pillows (decorative); the mattress surface
    stops in front of the pillows."""
    frame_top, mattress_top = 0.25 * h, 0.5 * h
    head_t, inset = 0.06, 0.02
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    mattress = box_between((x0 + inset, y0 + inset, frame_top),
                           (x1 - inset, y1 - head_t - inset, mattress_top), trim)
    pillow_d = min(0.4, 0.2 * d)
    pillow_y = y1 - head_t - inset - pillow_d / 2 - 0.02
    n_pillows = 2 if w > 1.2 else 1
    pillow_w = (w - 2 * inset) / n_pillows - 0.08
    pillows = [
        Part("ellipsoid", (pillow_w / 2, pillow_d / 2, 0.06),
             (x0 + inset + (i + 0.5) * (w - 2 * inset) / n_pillows, pillow_y, mattress_top + 0.03),
             rgba=rgba_tuple((0.96, 0.96, 0.94)), collision=False)
        for i in range(n_pillows)
    ]
    parts = _legs(x0, x1, y0, y1 - head_t, 0.08, 0.06, main) + [
        box_between((x0, y0, 0.08), (x1, y1 - head_t, frame_top), main),  # frame
        mattress,
        box_between((x0, y1 - head_t, 0.0), (x1, y1, h), main),  # headboard
    ] + pillows
    return parts, [_top_surface("mattress", mattress, y_max=pillow_y - pillow_d / 2)]


def _four_leg_table(w, d, h, main, trim, top_t=0.035, leg=0.05):
    top = box_between((-w / 2, -d / 2, h - top_t), (w / 2, d / 2, h), main)
    legs = _legs(-w / 2 + 0.03, w / 2 - 0.03, -d / 2 + 0.03, d / 2 - 0.03, h - top_t, leg, trim)
    return [top] + legs, [_top_surface("top", top)]


def _coffee_table(w, d, h, main, trim):
    """Low table: a thick top and four legs."""
    return _four_leg_table(w, d, h, main, trim, top_t=0.04, leg=0.05)


def _table(w, d, h, main, trim):
    """Dining table: top and four legs."""
    return _four_leg_table(w, d, h, main, trim, top_t=0.035, leg=0.06)


def _desk(w, d, h, main, trim):
    """Top, a side panel on the left, a drawer pedestal on the right and a modesty panel
    at the back."""
    top_t, panel_t = 0.03, 0.03
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    ped_w = min(0.42, 0.35 * w)
    top = box_between((x0, y0, h - top_t), (x1, y1, h), main)
    parts = [
        top,
        box_between((x0, y0, 0.0), (x0 + panel_t, y1, h - top_t), main),  # side panel
        box_between((x1 - ped_w, y0 + KNOB_DEPTH + 0.02, 0.0), (x1, y1, h - top_t), main),
        box_between((x0 + panel_t, y1 - 0.02, 0.4 * h), (x1 - ped_w, y1, h - top_t), main),
    ] + _drawers(x1 - ped_w, x1, y0, 0.02, h - top_t - 0.01, 3, trim)
    return parts, [_top_surface("top", top)]


def _chest_of_drawers(w, d, h, main, trim):
    """Carcass, a top slab, drawer fronts (one per ~20 cm of height) with knobs."""
    top_t, plinth = 0.03, 0.05
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box_between((x0, y0, h - top_t), (x1, y1, h), main)
    rows = max(2, min(6, round((h - top_t - plinth) / 0.2)))
    parts = [
        top,
        box_between((x0, y0 + KNOB_DEPTH + 0.02, 0.0), (x1, y1, h - top_t), main),  # carcass
    ] + _drawers(x0 + 0.02, x1 - 0.02, y0, plinth, h - top_t - 0.01, rows, trim)
    return parts, [_top_surface("top", top)]


def _bedside_table(w, d, h, main, trim):
    """Short legs, a small carcass with one drawer front, and a top slab."""
    top_t, leg_h = 0.025, min(0.1, 0.2 * h)
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box_between((x0, y0, h - top_t), (x1, y1, h), main)
    body_y0 = y0 + KNOB_DEPTH + 0.02
    drawer_z0 = leg_h + 0.55 * (h - top_t - leg_h)
    parts = [top] + _legs(x0 + 0.01, x1 - 0.01, body_y0, y1 - 0.01, leg_h, 0.04, main) + [
        box_between((x0, body_y0, leg_h), (x1, y1, h - top_t), main),
    ] + _drawers(x0 + 0.02, x1 - 0.02, y0, drawer_z0, h - top_t - 0.01, 1, trim)
    return parts, [_top_surface("top", top)]


def _shelves(w, d, h, main, trim):
    """Open bookcase: two sides, a back panel at +y, a plinth board, a top cap and evenly
    spaced boards about every 35 cm. shelf_0 is the bottom board; each shelf's clearance
    is the free height up to the next board."""
    side_t, back_t, board_t, cap_t, plinth = 0.02, 0.01, 0.02, 0.02, 0.08
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    inner = (h - cap_t) - plinth
    gaps = max(1, round(inner / 0.35))
    clearance = (inner - (gaps - 1) * board_t) / gaps
    if clearance <= 0:
        raise SceneError(f"shelves of height {h:.3f} m leave no room between boards")
    cap = box_between((x0, y0, h - cap_t), (x1, y1, h), main)
    parts = [
        cap,
        box_between((x0, y0, 0.0), (x0 + side_t, y1, h - cap_t), main),
        box_between((x1 - side_t, y0, 0.0), (x1, y1, h - cap_t), main),
        box_between((x0 + side_t, y1 - back_t, 0.0), (x1 - side_t, y1, h - cap_t), trim),
    ]
    surfaces = []
    for i in range(gaps):
        z_top = plinth + i * (clearance + board_t)
        board = box_between((x0 + side_t, y0, z_top - (plinth if i == 0 else board_t)),
                            (x1 - side_t, y1 - back_t, z_top), main)
        parts.append(board)
        surfaces.append(_top_surface(f"shelf_{i}", board, clearance))
    surfaces.append(_top_surface("top", cap))
    return parts, surfaces


def _kitchen_counter(w, d, h, main, trim):
    """Plinth, cabinet carcass with doors and handles, a worktop slab and a backsplash
    panel standing on the worktop at +y; the top surface is the slab in front of it."""
    splash_h, splash_t, slab_t, plinth = 0.15 * h, 0.02, 0.04, 0.1
    overhang = KNOB_DEPTH + 0.01
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    slab_top = h - splash_h
    slab = box_between((x0, y0, slab_top - slab_t), (x1, y1, slab_top), trim)
    door_y0 = y0 + overhang
    parts = [
        slab,
        box_between((x0, y1 - splash_t, slab_top), (x1, y1, h), trim),  # backsplash
        box_between((x0, door_y0 + 0.02 + 0.05, 0.0), (x1, y1, plinth), _DARK),  # toe kick
        box_between((x0, door_y0 + 0.02, plinth), (x1, y1, slab_top - slab_t), main),
    ]
    doors = max(1, round(w / 0.6))
    pitch = w / doors
    for i in range(doors):
        dx0, dx1 = x0 + i * pitch + 0.003, x0 + (i + 1) * pitch - 0.003
        parts.append(box_between((dx0, door_y0, plinth + 0.003),
                                 (dx1, door_y0 + 0.02, slab_top - slab_t - 0.003), main))
        handle_x = dx1 - 0.05 if i % 2 == 0 else dx0 + 0.03
        parts.append(box_between((handle_x, door_y0 - KNOB_DEPTH, slab_top - slab_t - 0.2),
                                 (handle_x + 0.02, door_y0, slab_top - slab_t - 0.05),
                                 _METAL, collision=False))
    return parts, [_top_surface("top", slab, y_max=y1 - splash_t)]


_BUILDERS = {
    "couch": _seating,
    "armchair": _seating,
    "bed": _bed,
    "coffee table": _coffee_table,
    "table": _table,
    "desk": _desk,
    "chest of drawers": _chest_of_drawers,
    "shelves": _shelves,
    "kitchen counter": _kitchen_counter,
    "bedside table": _bedside_table,
}
