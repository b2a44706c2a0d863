"""Receptacles with one top: dining and coffee tables (rectangular or round), desks and
bedside tables, each in a few styles. Every builder takes (w, d, h, main, trim) with
`Finish`es and returns (parts, surfaces); the surface is always "top"."""

import numpy as np

from sp_drake.sim.models.furniture_common import (
    BLACK_METAL,
    DARK_WOOD,
    FRONT_T,
    KNOB_DEPTH,
    box,
    drawer_fronts,
    post,
    span_surface,
    square_legs,
    top_surface,
)


def _rounded_top(w, d, z0, z1, finish):
    """A top with round ends: a disc when w == d, else a box between two half-discs along
    the long side, so it still spans the full footprint. Returns the parts, the largest
    rectangle inside it as "top", a map from (along, across) offsets to (x, y), the end
    radius and the half-distance between the end centres."""
    r, c = min(w, d) / 2, abs(w - d) / 2
    to_xy = (lambda u, v: (u, v)) if w >= d else (lambda u, v: (v, u))
    # Corner at angle t on an end disc: area (c + r cos t) * r sin t is largest here.
    cos_t = (-c + np.sqrt(c * c + 8 * r * r)) / (4 * r)
    half_long, half_short = c + r * cos_t, r * np.sqrt(1 - cos_t * cos_t)
    parts = [post(*to_xy(u, 0.0), z0, z1, r, finish) for u in ((-c, c) if c > 1e-6 else (0.0,))]
    if c > 1e-6:
        lo, hi = to_xy(-c, -r), to_xy(c, r)
        parts.append(box((lo[0], lo[1], z0), (hi[0], hi[1], z1), finish))
    hx, hy = to_xy(half_long, half_short)
    return parts, span_surface("top", -hx, hx, -hy, hy, z1), to_xy, r, c


def _four_legs(w, d, h, main, trim, *, top_t, leg, apron=0.0):
    """Rectangular top on four square legs, with an apron rail under the top if asked."""
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    parts = [top] + square_legs(x0 + 0.03, x1 - 0.03, y0 + 0.03, y1 - 0.03, h - top_t, leg, trim)
    if apron:
        z0, z1, a, t = h - top_t - apron, h - top_t, 0.03 + leg / 2, 0.02
        parts += [
            box((x0 + a, y0 + a - t / 2, z0), (x1 - a, y0 + a + t / 2, z1), main),
            box((x0 + a, y1 - a - t / 2, z0), (x1 - a, y1 - a + t / 2, z1), main),
            box((x0 + a - t / 2, y0 + a, z0), (x0 + a + t / 2, y1 - a, z1), main),
            box((x1 - a - t / 2, y0 + a, z0), (x1 - a + t / 2, y1 - a, z1), main),
        ]
    return parts, [top_surface("top", top)]


def _round_pedestal(w, d, h, main, trim, *, top_t, column_r, base_frac):
    """Round-ended top on one central column (two for a long oval), each on a base disc."""
    parts, surface, to_xy, r, c = _rounded_top(w, d, h - top_t, h, main)
    base_r, base_t = min(0.32, base_frac * r), 0.03
    for u in ((0.0,) if c < 0.15 else (-c, c)):
        x, y = to_xy(u, 0.0)
        parts += [post(x, y, 0.0, base_t, base_r, trim),
                  post(x, y, base_t, h - top_t, column_r, trim)]
    return parts, [surface]


def _table_four_legs(w, d, h, main, trim):
    """Dining table: a top and four legs joined by an apron."""
    return _four_legs(w, d, h, main, trim, top_t=0.035, leg=0.06, apron=0.08)


def _table_round(w, d, h, main, trim):
    """Round or oval dining table on a pedestal."""
    return _round_pedestal(w, d, h, main, trim, top_t=0.035, column_r=0.05, base_frac=0.7)


def _table_panel_legs(w, d, h, main, trim):
    """Modern table: a thick top on two slab legs at the ends joined by a low stretcher."""
    top_t, slab_t = 0.045, 0.05
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    ya, yb = -0.4 * d, 0.4 * d
    xa, xb = x0 + 0.05, x1 - 0.05
    return [
        top,
        box((xa, ya, 0.0), (xa + slab_t, yb, h - top_t), trim),
        box((xb - slab_t, ya, 0.0), (xb, yb, h - top_t), trim),
        box((xa + slab_t, -0.02, 0.12), (xb - slab_t, 0.02, 0.2), trim),
    ], [top_surface("top", top)]


def _coffee_four_legs(w, d, h, main, trim):
    """Low table: a thick top and four legs."""
    return _four_legs(w, d, h, main, trim, top_t=0.04, leg=0.05)


def _coffee_round(w, d, h, main, trim):
    """Round or oval low table on four round legs set in under the curved edge."""
    top_t = 0.04
    parts, surface, to_xy, r, c = _rounded_top(w, d, h - top_t, h, main)
    parts += [post(*to_xy(su * (c + 0.4 * r), sv * 0.6 * r), 0.0, h - top_t, 0.022, trim)
              for su in (-1, 1) for sv in (-1, 1)]
    return parts, [surface]


def _coffee_two_tier(w, d, h, main, trim):
    """Top and an open lower shelf between four square legs."""
    parts, surfaces = _four_legs(w, d, h, main, trim, top_t=0.045, leg=0.045)
    parts.append(box((-w / 2 + 0.03, -d / 2 + 0.03, 0.08), (w / 2 - 0.03, d / 2 - 0.03, 0.1), main))
    return parts, surfaces


def _desk_pedestal(w, d, h, main, trim):
    """Top, a side panel on the left, a drawer pedestal on the right and a modesty panel
    at the back."""
    top_t, panel_t = 0.03, 0.03
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    ped_w = min(0.42, 0.35 * w)
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    parts = [
        top,
        box((x0, y0, 0.0), (x0 + panel_t, y1, h - top_t), main),
        box((x1 - ped_w, y0 + KNOB_DEPTH + FRONT_T, 0.0), (x1, y1, h - top_t), main),
        box((x0 + panel_t, y1 - 0.02, 0.4 * h), (x1 - ped_w, y1, h - top_t), main),
    ] + drawer_fronts(x1 - ped_w, x1, y0, 0.02, h - top_t - 0.01, (1, 1, 1), trim)
    return parts, [top_surface("top", top)]


def _desk_legs(w, d, h, main, trim):
    """Writing desk: a top on four square legs with a rail at the back and sides."""
    return _four_legs(w, d, h, main, trim, top_t=0.03, leg=0.045, apron=0.07)


def _desk_frame(w, d, h, main, trim):
    """A top on two black steel sled frames with a modesty panel (accent) between them."""
    top_t, bar = 0.025, 0.035
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    parts = [top, box((x0 + 0.06, y1 - 0.07, 0.35 * h), (x1 - 0.06, y1 - 0.05, h - top_t), trim)]
    for xa in (x0 + 0.03, x1 - 0.03 - bar):
        xb = xa + bar
        parts += [
            box((xa, y0 + 0.03, 0.0), (xb, y1 - 0.03, 0.02), BLACK_METAL),
            box((xa, y0 + 0.05, 0.02), (xb, y0 + 0.05 + bar, h - top_t - bar), BLACK_METAL),
            box((xa, y1 - 0.05 - bar, 0.02), (xb, y1 - 0.05, h - top_t - bar), BLACK_METAL),
            box((xa, y0 + 0.03, h - top_t - bar), (xb, y1 - 0.03, h - top_t), BLACK_METAL),
        ]
    return parts, [top_surface("top", top)]


def _bedside_drawer(w, d, h, main, trim):
    """Short legs, a small carcass with one drawer at the top, and a top slab."""
    top_t, leg_h = 0.025, min(0.1, 0.2 * h)
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    body_y0 = y0 + KNOB_DEPTH + FRONT_T
    drawer_z0 = leg_h + 0.55 * (h - top_t - leg_h)
    parts = [top] + square_legs(x0 + 0.01, x1 - 0.01, body_y0, y1 - 0.01, leg_h, 0.04, main) + [
        box((x0, body_y0, leg_h), (x1, y1, h - top_t), main),
    ] + drawer_fronts(x0 + 0.02, x1 - 0.02, y0, drawer_z0, h - top_t - 0.01, (1,), trim)
    return parts, [top_surface("top", top)]


def _bedside_open(w, d, h, main, trim):
    """Four slim legs, a top with a rail under it and an open shelf low down."""
    top_t, leg = 0.025, 0.035
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    parts = [top] + square_legs(x0 + 0.01, x1 - 0.01, y0 + 0.01, y1 - 0.01, h - top_t, leg, main)
    zr = h - top_t - 0.06
    parts += [
        box((x0 + 0.01 + leg, y1 - 0.03, zr), (x1 - 0.01 - leg, y1 - 0.01, h - top_t), main),
        box((x0 + 0.01, y0 + 0.01 + leg, zr), (x0 + 0.03, y1 - 0.01 - leg, h - top_t), main),
        box((x1 - 0.03, y0 + 0.01 + leg, zr), (x1 - 0.01, y1 - 0.01 - leg, h - top_t), main),
        box((x0 + 0.01, y0 + 0.01, 0.3 * h - 0.02), (x1 - 0.01, y1 - 0.01, 0.3 * h), trim),
    ]
    return parts, [top_surface("top", top)]


def _bedside_two_drawers(w, d, h, main, trim):
    """A closed drawer unit on a recessed plinth: two drawers with round knobs."""
    top_t, plinth = 0.025, 0.05
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    top = box((x0, y0, h - top_t), (x1, y1, h), main)
    body_y0 = y0 + KNOB_DEPTH + FRONT_T
    parts = [
        top,
        box((x0 + 0.03, body_y0 + 0.03, 0.0), (x1 - 0.03, y1 - 0.02, plinth), DARK_WOOD),
        box((x0, body_y0, plinth), (x1, y1, h - top_t), main),
    ] + drawer_fronts(x0 + 0.015, x1 - 0.015, y0, plinth + 0.01, h - top_t - 0.01, (1, 1), trim,
                      "knob")
    return parts, [top_surface("top", top)]


TABLE_VARIANTS = {
    "four_legs": _table_four_legs,
    "round": _table_round,
    "panel_legs": _table_panel_legs,
}
COFFEE_TABLE_VARIANTS = {
    "four_legs": _coffee_four_legs,
    "round": _coffee_round,
    "two_tier": _coffee_two_tier,
}
DESK_VARIANTS = {
    "pedestal": _desk_pedestal,
    "legs": _desk_legs,
    "frame": _desk_frame,
}
BEDSIDE_VARIANTS = {
    "drawer": _bedside_drawer,
    "open_shelf": _bedside_open,
    "two_drawers": _bedside_two_drawers,
}
