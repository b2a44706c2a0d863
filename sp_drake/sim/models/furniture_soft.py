"""Upholstered receptacles: couches and armchairs (one builder, the width decides the
cushion count) and beds, each in a few styles. Every builder takes (w, d, h, main, trim)
with `Finish`es and returns (parts, surfaces) inside the box described in `furniture`."""

import numpy as np

from sp_drake.sim.models.furniture_common import (
    BLACK_METAL,
    DARK_WOOD,
    PILLOW,
    SHEET,
    box,
    post,
    rod,
    span_surface,
    square_legs,
)
from sp_drake.sim.models.parts import Part

CUSHION_GAP = 0.01  # seam between neighbouring seat cushions; flat things bridge it


def _cushion_count(inner_w: float) -> int:
    return 1 if inner_w < 1.0 else 2 if inner_w < 1.5 else 3


def _back_cushion(x0, x1, y_back, z0, z1, depth, tilt_deg, finish) -> Part:
    """A box leaning back by `tilt_deg` whose bounding box is exactly
    [x0, x1] x [y_back - depth, y_back] x [z0, z1], so the seat can stop at its front."""
    t = np.radians(tilt_deg)
    c, s = np.cos(t), np.sin(t)
    height = z1 - z0
    thick = (c * depth - s * height) / (c * c - s * s)
    if thick < 0.5 * depth:  # too tall and thin to lean without leaving its box
        t, c, s, thick = 0.0, 1.0, 0.0, depth
    tall = (c * height - s * depth) / (c * c - s * s)
    return Part("box", (x1 - x0, thick, tall), ((x0 + x1) / 2, y_back - depth / 2, (z0 + z1) / 2),
                (-t, 0.0, 0.0), rgba=finish.rgba, material=finish.material)


def _cushions(xa, xb, n_seat, n_back, y0, y_back, z0, z_top, back_top, back_depth, tilt, trim):
    """`n_seat` seat cushions across [xa, xb] (under the back cushions as far as y_back) and
    `n_back` back cushions leaning on the backrest; the seat surface spans the seat cushion
    tops in front of the back cushions."""
    parts = []
    for n, lo_z, hi_z, back in ((n_seat, z0, z_top, False), (n_back, z_top, back_top, True)):
        pitch = (xb - xa) / n
        for i in range(n):
            cx0 = xa + i * pitch + (CUSHION_GAP / 2 if i else 0.0)
            cx1 = xa + (i + 1) * pitch - (CUSHION_GAP / 2 if i < n - 1 else 0.0)
            if back:
                parts.append(_back_cushion(cx0, cx1, y_back, lo_z, hi_z, back_depth, tilt, trim))
            else:
                parts.append(box((cx0, y0, lo_z), (cx1, y_back, hi_z), trim))
    return parts, span_surface("seat", xa, xb, y0, y_back - back_depth, z_top)


def _seating_classic(w, d, h, main, trim):
    """Square arms and backrest on short dark legs, 1-3 seat cushions and as many back
    cushions."""
    leg_h, seat_top = min(0.1, 0.12 * h), 0.5 * h
    cushion_t = min(0.14, 0.5 * (seat_top - leg_h))
    arm_top, arm_w = 0.72 * h, min(0.2, 0.15 * w)
    back_t = 0.2 * d
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    n = _cushion_count(w - 2 * arm_w)
    cushions, seat = _cushions(x0 + arm_w, x1 - arm_w, n, n, y0, y1 - back_t,
                               seat_top - cushion_t, seat_top, seat_top + 0.78 * (h - seat_top),
                               0.13 * d, 6.0, trim)
    parts = square_legs(x0 + 0.03, x1 - 0.03, y0 + 0.03, y1 - 0.03, leg_h, 0.05, DARK_WOOD) + [
        box((x0, y0, leg_h), (x1, y1, seat_top - cushion_t), main),  # base
        box((x0, y1 - back_t, leg_h), (x1, y1, h), main),  # backrest
        box((x0, y0, leg_h), (x0 + arm_w, y1 - back_t, arm_top), main),
        box((x1 - arm_w, y0, leg_h), (x1, y1 - back_t, arm_top), main),
    ] + cushions
    return parts, [seat]


def _seating_rolled(w, d, h, main, trim):
    """Rolled arms and a rounded backrest on turned feet, with a skirt-deep base: the
    traditional look."""
    leg_h, seat_top = min(0.07, 0.09 * h), 0.52 * h
    cushion_t = min(0.15, 0.5 * (seat_top - leg_h))
    arm_w = min(0.22, 0.17 * w)
    arm_top, arm_r = 0.68 * h, arm_w / 2
    back_t = 0.2 * d
    back_r = back_t / 2
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    n = _cushion_count(w - 2 * arm_w)
    cushions, seat = _cushions(x0 + arm_w, x1 - arm_w, n, n, y0, y1 - back_t,
                               seat_top - cushion_t, seat_top, seat_top + 0.8 * (h - seat_top),
                               0.15 * d, 10.0, trim)
    arm_len = y1 - back_t - y0
    parts = [post(x, y, 0.0, leg_h, 0.035, DARK_WOOD)
             for x in (x0 + 0.06, x1 - 0.06) for y in (y0 + 0.06, y1 - 0.06)] + [
        box((x0, y0, leg_h), (x1, y1, seat_top - cushion_t), main),
        box((x0, y1 - back_t, leg_h), (x1, y1, h - back_r), main),
        rod("x", (0.0, y1 - back_r, h - back_r), w, back_r, main),
    ]
    for xc in (x0 + arm_r, x1 - arm_r):
        parts += [
            box((xc - 0.8 * arm_r, y0, leg_h), (xc + 0.8 * arm_r, y1 - back_t, arm_top - arm_r),
                main),
            rod("y", (xc, y0 + arm_len / 2, arm_top - arm_r), arm_len, arm_r, main),
        ]
    return parts + cushions, [seat]


def _seating_modern(w, d, h, main, trim):
    """Thin slab arms, a low back frame with tall loose cushions, one long bench seat
    cushion, on slim black metal legs."""
    leg_h, seat_top = min(0.16, 0.2 * h), 0.52 * h
    cushion_t = min(0.12, 0.5 * (seat_top - leg_h))
    arm_w, arm_top = min(0.06, 0.08 * w), seat_top + 0.1 * h
    back_t = min(0.1, 0.12 * d)
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    n_back = _cushion_count(w - 2 * arm_w)
    cushions, seat = _cushions(x0 + arm_w, x1 - arm_w, 1, n_back, y0, y1 - back_t,
                               seat_top - cushion_t, seat_top, h, 0.17 * d, 5.0, trim)
    base_z0 = seat_top - cushion_t - 0.08
    parts = [post(x, y, 0.0, base_z0, 0.014, BLACK_METAL)
             for x in (x0 + 0.08, x1 - 0.08) for y in (y0 + 0.08, y1 - 0.08)] + [
        box((x0, y0, base_z0), (x1, y1, seat_top - cushion_t), main),
        box((x0 + arm_w, y1 - back_t, seat_top - cushion_t), (x1 - arm_w, y1, 0.8 * h), main),
        box((x0, y0, base_z0), (x0 + arm_w, y1, arm_top), main),
        box((x1 - arm_w, y0, base_z0), (x1, y1, arm_top), main),
    ]
    return parts + cushions, [seat]


def _bedding(x0, x1, y_foot, y_head, z0, top, trim, *, foot_drape: bool) -> tuple[list, list]:
    """Mattress in a sheet, a duvet over it hanging down the sides (and the foot when
    nothing is in the way), folded back in a roll in front of the pillows. The mattress
    surface is the duvet top from the foot to the fold."""
    cover_t, hang, fold_r = 0.02, 0.015, 0.035
    drape = 0.55 * (top - z0)
    n_pillows = 2 if x1 - x0 > 1.2 else 1
    pillow_d = min(0.4, 0.2 * (y_head - y_foot))
    pillow_gap = 0.02
    y_fold = y_head - pillow_gap - pillow_d - 0.03 - fold_r
    cover_y0 = y_foot
    mattress_y0 = y_foot + (hang if foot_drape else 0.0)
    parts = [
        box((x0 + hang, mattress_y0, z0), (x1 - hang, y_head, top - cover_t), SHEET),
        box((x0, cover_y0, top - cover_t), (x1, y_fold, top), trim),
        box((x0, cover_y0, top - drape), (x0 + hang, y_fold, top - cover_t), trim,
            collision=False),
        box((x1 - hang, cover_y0, top - drape), (x1, y_fold, top - cover_t), trim,
            collision=False),
        rod("x", ((x0 + x1) / 2, y_fold, top - 0.012), x1 - x0, fold_r, trim),
    ]
    if foot_drape:
        parts.append(box((x0 + hang, cover_y0, top - drape), (x1 - hang, cover_y0 + hang,
                                                            top - cover_t), trim, collision=False))
    pitch = (x1 - x0) / n_pillows
    pillow_y = y_head - pillow_gap - pillow_d / 2
    parts += [Part("ellipsoid", (pitch / 2 - 0.05, pillow_d / 2, 0.065),
                   (x0 + (i + 0.5) * pitch, pillow_y, top - cover_t + 0.05),
                   rgba=PILLOW.rgba, collision=False, material=PILLOW.material)
              for i in range(n_pillows)]
    return parts, [span_surface("mattress", x0, x1, cover_y0, y_fold - fold_r, top)]


def _bed_headboard(w, d, h, main, trim):
    """Panel headboard, a frame on low legs and no footboard: the duvet hangs over the foot."""
    frame_top, top, head_t = 0.25 * h, 0.5 * h, 0.06
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    bedding, surfaces = _bedding(x0 + 0.01, x1 - 0.01, y0 + 0.01, y1 - head_t - 0.01, frame_top,
                                 top, trim, foot_drape=True)
    parts = square_legs(x0, x1, y0, y1 - head_t, 0.08, 0.06, main) + [
        box((x0, y0, 0.08), (x1, y1 - head_t, frame_top), main),
        box((x0, y1 - head_t, 0.0), (x1, y1, h), main),
    ]
    return parts + bedding, surfaces


def _bed_footboard(w, d, h, main, trim):
    """Four-post frame with side rails, a tall headboard and a low footboard the duvet
    tucks in behind."""
    post_w, head_t, foot_t = 0.07, 0.05, 0.05
    rail_z0, rail_top, top = 0.15 * h, 0.28 * h, 0.5 * h
    foot_top = min(h, top + 0.14)
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    bedding, surfaces = _bedding(x0 + post_w, x1 - post_w, y0 + foot_t, y1 - head_t, rail_top,
                                 top, trim, foot_drape=False)
    parts = [
        box((x0, y1 - post_w, 0.0), (x0 + post_w, y1, h), main),
        box((x1 - post_w, y1 - post_w, 0.0), (x1, y1, h), main),
        box((x0, y0, 0.0), (x0 + post_w, y0 + post_w, foot_top), main),
        box((x1 - post_w, y0, 0.0), (x1, y0 + post_w, foot_top), main),
        box((x0 + post_w, y1 - head_t, rail_z0), (x1 - post_w, y1, 0.9 * h), main),
        box((x0 + post_w, y0, rail_z0), (x1 - post_w, y0 + foot_t, foot_top - 0.03), main),
        box((x0, y0 + post_w, rail_z0), (x0 + post_w, y1 - post_w, rail_top), main),
        box((x1 - post_w, y0 + post_w, rail_z0), (x1, y1 - post_w, rail_top), main),
        box((x0 + post_w, y0 + foot_t, rail_z0), (x1 - post_w, y1 - head_t, rail_top), main),
    ]
    return parts + bedding, surfaces


def _bed_upholstered(w, d, h, main, trim):
    """Platform base on a recessed plinth, a thick padded headboard with a rounded top
    and channel tufting."""
    plinth, base_top, top = 0.06, 0.28 * h, 0.52 * h
    head_t, channel_t = 0.1, 0.012
    head_r = head_t / 2
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    y_head = y1 - head_t - channel_t
    bedding, surfaces = _bedding(x0 + 0.02, x1 - 0.02, y0 + 0.02, y_head, base_top, top, trim,
                                 foot_drape=True)
    parts = [
        box((x0 + 0.06, y0 + 0.06, 0.0), (x1 - 0.06, y1 - head_t, plinth), DARK_WOOD),
        box((x0, y0, plinth), (x1, y1 - head_t, base_top), main),
        box((x0, y1 - head_t, 0.0), (x1, y1, h - head_r), main),
        rod("x", (0.0, y1 - head_r, h - head_r), w, head_r, main),
    ]
    n_channels = max(3, round(w / 0.3))
    pitch = (w - 0.04) / n_channels
    parts += [box((x0 + 0.02 + i * pitch + 0.008, y_head, base_top + 0.05),
                  (x0 + 0.02 + (i + 1) * pitch - 0.008, y1 - head_t, h - 2 * head_r), main,
                  collision=False) for i in range(n_channels)]
    return parts + bedding, surfaces


SEATING_VARIANTS = {
    "classic": _seating_classic,
    "rolled_arms": _seating_rolled,
    "modern": _seating_modern,
}
BED_VARIANTS = {
    "headboard": _bed_headboard,
    "footboard": _bed_footboard,
    "upholstered": _bed_upholstered,
}
