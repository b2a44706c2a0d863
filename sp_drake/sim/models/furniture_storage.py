"""Storage receptacles: chests of drawers, shelves and kitchen base cabinets, each in a few
styles. Every builder takes (w, d, h, main, trim) with `Finish`es and returns
(parts, surfaces)."""

from functools import partial

from sp_drake.errors import SceneError
from sp_drake.sim.models.furniture_common import (
    DARK_WOOD,
    FRONT_T,
    KNOB_DEPTH,
    METAL,
    TOE_KICK,
    box,
    drawer_fronts,
    handle,
    square_legs,
    top_surface,
)


def _chest(w, d, h, main, trim, *, legs: bool, split_top: bool, style: str):
    """Carcass (on a plinth line or raised on legs), a top slab and drawer rows of about
    20 cm; `split_top` puts two or three small drawers side by side in the top row."""
    top_t = 0.03
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    base = min(0.18, 0.16 * h) if legs else 0.0
    drawer_z0 = base + (0.015 if legs else 0.05)
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    rows = max(2, min(6, round((h - top_t - drawer_z0) / (0.22 if legs else 0.2))))
    layout = (1,) * (rows - 1) + ((3 if w > 1.0 else 2) if split_top else 1,)
    body_y0 = y0 + KNOB_DEPTH + FRONT_T
    parts = [top, box((x0, body_y0, base), (x1, y1, h - top_t), main)]
    if legs:
        parts += square_legs(x0 + 0.02, x1 - 0.02, body_y0 + 0.01, y1 - 0.02, base, 0.045, main)
    parts += drawer_fronts(x0 + 0.02, x1 - 0.02, y0, drawer_z0, h - top_t - 0.01, layout, trim,
                           style)
    return parts, [top_surface("top", top)]


def _chest_plinth(w, d, h, main, trim):
    """Carcass down to the floor, equal drawer rows with bar handles."""
    return _chest(w, d, h, main, trim, legs=False, split_top=False, style="bar")


def _chest_legs(w, d, h, main, trim):
    """Mid-century: the carcass raised on legs, fewer and deeper drawers with round knobs."""
    return _chest(w, d, h, main, trim, legs=True, split_top=False, style="knob")


def _chest_split(w, d, h, main, trim):
    """Small drawers side by side in the top row over full-width ones, with long rail pulls."""
    return _chest(w, d, h, main, trim, legs=False, split_top=True, style="rail")


def _shelves(w, d, h, main, trim, *, back: bool, base: str):
    """Bookcase: two sides, a top cap and evenly spaced boards about every 35 cm, with or
    without a back panel at +y, standing on a plinth block, on a raised bottom board or on
    legs. shelf_0 is the bottom board; each shelf's clearance is the free height up to the
    next board."""
    side_t, back_t, board_t, cap_t = 0.02, 0.01, 0.02, 0.02
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    leg_h = 0.15 if base == "legs" else 0.0
    bottom = {"plinth": 0.08, "raised": 0.06, "legs": leg_h + board_t}[base]
    inner = (h - cap_t) - bottom
    gaps = max(2, round(inner / 0.35))
    clearance = (inner - (gaps - 1) * board_t) / gaps
    if clearance <= 0:
        raise SceneError(f"shelves of height {h:.3f} m leave no room between boards")
    board_y1 = y1 - back_t if back else y1
    cap = box((x0, y0, h - cap_t), (x1, y1, h), main)
    sides = main if back else trim  # an open unit shows a two-tone frame instead of a back
    parts = [
        cap,
        box((x0, y0, leg_h), (x0 + side_t, y1, h - cap_t), sides),
        box((x1 - side_t, y0, leg_h), (x1, y1, h - cap_t), sides),
    ]
    if back:
        parts.append(box((x0 + side_t, y1 - back_t, leg_h), (x1 - side_t, y1, h - cap_t), trim))
    if base == "legs":
        parts += square_legs(x0, x1, y0, y1, leg_h, 0.04, DARK_WOOD)
    surfaces = []
    for i in range(gaps):
        z_top = bottom + i * (clearance + board_t)
        z_bottom = z_top - (bottom if i == 0 and base == "plinth" else board_t)
        board = box((x0 + side_t, y0, z_bottom), (x1 - side_t, board_y1, z_top), main)
        parts.append(board)
        surfaces.append(top_surface(f"shelf_{i}", board, clearance))
    surfaces.append(top_surface("top", cap))
    return parts, surfaces


def _shelves_backed(w, d, h, main, trim):
    """Closed-back bookcase on a plinth."""
    return _shelves(w, d, h, main, trim, back=True, base="plinth")


def _shelves_open(w, d, h, main, trim):
    """Open-backed shelf unit, its bottom board raised off the floor between the sides."""
    return _shelves(w, d, h, main, trim, back=False, base="raised")


def _shelves_legs(w, d, h, main, trim):
    """Closed-back bookcase raised on short dark legs."""
    return _shelves(w, d, h, main, trim, back=True, base="legs")


def _counter(w, d, h, main, trim, *, style: str):
    """Base cabinets: a toe kick, a carcass with fronts, a worktop slab and a backsplash
    panel standing on it at +y; the top surface is the slab in front of the backsplash.
    Fronts: flat doors with tall bar pulls ("slab"), framed doors with knobs ("shaker"),
    or a drawer line over doors beside a drawer stack ("drawers")."""
    splash_h, splash_t, slab_t, plinth = 0.15 * h, 0.02, 0.04, 0.1
    overhang = KNOB_DEPTH + 0.01
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    slab_top = h - splash_h
    slab = box((x0, y0, slab_top - slab_t), (x1, y1, slab_top), trim)
    door_y0 = y0 + overhang
    pull_y = door_y0 - KNOB_DEPTH
    z0, z1 = plinth + 0.003, slab_top - slab_t - 0.003
    parts = [
        slab,
        box((x0, y1 - splash_t, slab_top), (x1, y1, h), trim),
        box((x0, door_y0 + FRONT_T + 0.05, 0.0), (x1, y1, plinth), TOE_KICK),
        box((x0, door_y0 + FRONT_T, plinth), (x1, y1, slab_top - slab_t), main),
    ]
    sections = max(1, round(w / 0.6))
    pitch = w / sections
    for i in range(sections):
        dx0, dx1 = x0 + i * pitch + 0.003, x0 + (i + 1) * pitch - 0.003
        hinge_left = i % 2 == 1
        if style == "drawers" and i == 0:
            parts += drawer_fronts(dx0, dx1, pull_y, z0, z1, (1, 1, 1), main)
            continue
        z_door_top = z1
        if style == "drawers":
            z_door_top = z1 - 0.16
            parts += drawer_fronts(dx0, dx1, pull_y, z_door_top + 0.003, z1, (1,), main)
        parts.append(box((dx0, door_y0, z0), (dx1, door_y0 + FRONT_T, z_door_top), main))
        if style == "shaker":
            rail = 0.06
            fy0 = door_y0 - 0.008
            parts += [box((a, fy0, z0), (b, door_y0, z_door_top), main, collision=False)
                      for a, b in ((dx0, dx0 + rail), (dx1 - rail, dx1))]
            parts += [box((dx0 + rail, fy0, a), (dx1 - rail, door_y0, b), main, collision=False)
                      for a, b in ((z0, z0 + rail), (z_door_top - rail, z_door_top))]
            knob_x = dx0 + 0.035 if hinge_left else dx1 - 0.035
            parts += handle("knob", knob_x, z_door_top - 0.09, 0.0, pull_y)
        elif style == "drawers":
            parts += handle("bar", (dx0 + dx1) / 2, z_door_top - 0.06, 0.0, pull_y)
        else:
            hx = dx0 + 0.03 if hinge_left else dx1 - 0.05
            parts.append(box((hx, pull_y, z_door_top - 0.2),
                             (hx + 0.02, door_y0, z_door_top - 0.05), METAL, collision=False))
    return parts, [top_surface("top", slab, y_max=y1 - splash_t)]


CHEST_VARIANTS = {
    "plinth": _chest_plinth,
    "legs": _chest_legs,
    "split_top": _chest_split,
}
SHELVES_VARIANTS = {
    "backed": _shelves_backed,
    "open": _shelves_open,
    "backed_legs": _shelves_legs,
}
COUNTER_VARIANTS = {
    "slab_doors": partial(_counter, style="slab"),
    "shaker": partial(_counter, style="shaker"),
    "drawers": partial(_counter, style="drawers"),
}
