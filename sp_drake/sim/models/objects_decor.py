"""Shape variants of the soft furnishings and decor: cushions, potted plants, vases, lamps.

Each builder fills the box (sx, sy, sz) from z = 0 (see `objects_kit` for the signature);
the parts that touch z = 0 collide, foliage and small trim do not.
"""

import numpy as np

from sp_drake.sim.models.objects_kit import (
    ALONG_X,
    ALONG_Y,
    CHROME,
    DARK,
    SOIL,
    TRUNK,
    frustum,
    strut,
)

LEAF_DENSITY = 0.1  # foliage relative to a pot full of soil
SHADE_DENSITY = 0.02  # a hollow fabric shade relative to a solid base
PIPE = 0.1  # radius of a cushion's rounded edge, in heights


def _button(sz, z_top, trim, x=0.0):
    """A small flattened button at `x` whose top sits at `z_top` (never above `sz`)."""
    b = min(0.02, 0.1 * sz)
    return trim.ellipsoid((b, b, b / 2), (x, 0.0, min(z_top, sz) - b / 2), collision=False)


def cushion_oval(sx, sy, sz, main, trim):
    """A flattened ellipsoid (stable: its curvature centre is far above its centre of
    mass) with a button on top."""
    return [main.ellipsoid((sx / 2, sy / 2, sz / 2), (0, 0, sz / 2)), _button(sz, sz, trim)]


def _puffed(sx, sy, sz, main):
    """A pillow: a slab with tube-rounded edges at mid height and a dome above and below;
    the lower dome is what it rests on."""
    t, zc = PIPE * sz, sz / 2
    ex, ey = sx / 2 - t, sy / 2 - t
    parts = [main.box((-ex, -ey, zc - t), (ex, ey, zc + t)),
             main.ellipsoid((sx / 2 - 0.25 * t, sy / 2 - 0.25 * t, sz / 2), (0, 0, zc))]
    for s in (-1, 1):
        parts.append(main.part("cylinder", (t, 2 * ex), (0, s * ey, zc), ALONG_X))
        parts.append(main.part("cylinder", (t, 2 * ey), (s * ex, 0, zc), ALONG_Y))
        parts += [main.sphere(t, (s * ex, u * ey, zc), collision=False) for u in (-1, 1)]
    return parts


def cushion_square(sx, sy, sz, main, trim):
    """A puffed square pillow, buttoned at the centre."""
    return _puffed(sx, sy, sz, main) + [_button(sz, sz, trim)]


def cushion_lumbar(sx, sy, sz, main, trim):
    """A long puffed pillow with two buttons along its length."""
    parts = _puffed(sx, sy, sz, main)
    ex = sx / 2 - 0.25 * PIPE * sz
    for u in (-0.25 * sx, 0.25 * sx):
        top = sz / 2 * (1 + np.sqrt(max(0.0, 1 - (u / ex) ** 2)))
        parts.append(_button(sz, top, trim, u))
    return parts


def cushion_round(sx, sy, sz, main, trim):
    """A round pillow: a soft-edged disc with a dome above and below, piped around its
    middle and buttoned at the centre."""
    r = 0.5 * min(sx, sy)
    return [
        main.ellipsoid((0.98 * r, 0.98 * r, 0.22 * sz), (0, 0, sz / 2)),
        main.ellipsoid((0.94 * r, 0.94 * r, sz / 2), (0, 0, sz / 2)),
        trim.cylinder(0.475 * sz, 0.525 * sz, r, collision=False),
        _button(sz, sz, trim),
    ]


def _pot(r, h, main, *, bottom):
    """A round pot tapering from `bottom` x `r` at its foot to `r`, its rim and the soil.
    It collides as the cylinder of its foot, hidden inside the visible steps."""
    return ([main.cylinder(0.0, h, bottom * r)]
            + frustum(main, 0.0, h, bottom * r, r, 4, collision=False)
            + [main.cylinder(0.94 * h, h, 1.1 * r, collision=False),
               SOIL.cylinder(h, h + 0.005, 0.95 * r, collision=False)])


def plant_bush(sx, sy, sz, main, trim):
    """A cylindrical pot with a rim and soil, and a crown of foliage ellipsoids."""
    r = 0.35 * min(sx, sy)
    pot_h = 0.35 * sz
    leaf_h = sz - pot_h
    parts = [main.cylinder(0.0, pot_h, r),
             main.cylinder(pot_h - 0.02 * sz, pot_h, 1.1 * r, collision=False),
             SOIL.cylinder(pot_h, pot_h + 0.005, 0.95 * r, collision=False),
             trim.ellipsoid((0.3 * sx, 0.3 * sy, 0.35 * leaf_h), (0, 0, pot_h + 0.6 * leaf_h),
                            collision=False, density=LEAF_DENSITY)]
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        parts.append(trim.ellipsoid((0.25 * sx, 0.25 * sy, 0.25 * leaf_h),
                                    (0.24 * sx * dx, 0.24 * sy * dy, pot_h + 0.4 * leaf_h),
                                    collision=False, density=LEAF_DENSITY))
    return parts


_BLADE_LENGTH = (1.0, 0.78, 0.9, 0.7, 0.95, 0.82, 0.74, 0.88, 0.8)
_BLADE_LEAN_DEG = (6, 20, 12, 26, 9, 17, 24, 14, 20)


def plant_tall_leaves(sx, sy, sz, main, trim):
    """A tapering pot with long flat blades fanning up out of the soil (a snake plant)."""
    half = 0.5 * min(sx, sy)
    r, pot_h = 0.68 * half, 0.3 * sz
    parts = _pot(r, pot_h, main, bottom=0.75)
    w, th, rho = 0.2 * half, 0.04 * half, 0.25 * r
    for i, (k, lean) in enumerate(zip(_BLADE_LENGTH, np.radians(_BLADE_LEAN_DEG))):
        length = k * (sz - pot_h - th)
        lean = min(lean, np.arcsin(np.clip((half - rho - w - th) / length, 0.0, 1.0)))
        phi = 2 * np.pi * i / len(_BLADE_LENGTH) + 0.3
        axis = np.array([np.sin(lean) * np.cos(phi), np.sin(lean) * np.sin(phi), np.cos(lean)])
        centre = np.array([rho * np.cos(phi), rho * np.sin(phi), pot_h]) + axis * length / 2
        parts.append(trim.ellipsoid((th, w, length / 2), centre, (0.0, lean, phi),
                                    collision=False, density=LEAF_DENSITY))
    return parts


def _rosette(n, rise_deg, rho, half, z0, top, w, th, trim, turn):
    """`n` fleshy leaves from radius `rho` at height z0, rising at least `rise_deg` above
    the horizontal (more in a narrow box, so they reach its top), as long as the box
    (half-width `half`, top `top`) allows."""
    rise = max(np.radians(rise_deg), np.arctan2(top - z0 - th, half - rho - w - th))
    length = min((half - rho - w - th) / np.cos(rise), (top - z0 - th) / np.sin(rise))
    parts = []
    for i in range(n):
        phi = 2 * np.pi * i / n + turn
        axis = np.array([np.cos(rise) * np.cos(phi), np.cos(rise) * np.sin(phi), np.sin(rise)])
        centre = np.array([rho * np.cos(phi), rho * np.sin(phi), z0]) + axis * length / 2
        parts.append(trim.ellipsoid((length / 2, w, th), centre, (0.0, -rise, phi),
                                    collision=False, density=LEAF_DENSITY))
    return parts


def plant_succulent(sx, sy, sz, main, trim):
    """A low wide bowl and a rosette of fleshy leaves, flat outside, upright inside."""
    half = 0.5 * min(sx, sy)
    pot_h = 0.45 * sz
    parts = _pot(0.85 * half, pot_h, main, bottom=0.7)
    w, th = 0.12 * half, 0.06 * half
    parts += _rosette(8, 18, 0.15 * half, half, pot_h, 0.8 * sz, w, th, trim, 0.0)
    parts += _rosette(6, 55, 0.08 * half, half, pot_h, sz, w, th, trim, np.pi / 6)
    return parts


def plant_topiary(sx, sy, sz, main, trim):
    """A square pot, a bare trunk and a clipped ball of foliage on top."""
    half = 0.5 * min(sx, sy)
    a, pot_h = 0.6 * half, 0.3 * sz
    ball = min(0.95 * half, 0.33 * sz)
    zc = sz - ball
    return [
        main.box((-a, -a, 0.0), (a, a, pot_h)),
        main.box((-1.1 * a, -1.1 * a, 0.94 * pot_h), (1.1 * a, 1.1 * a, pot_h), collision=False),
        SOIL.box((-0.95 * a, -0.95 * a, pot_h), (0.95 * a, 0.95 * a, pot_h + 0.005),
                 collision=False),
        TRUNK.cylinder(pot_h, zc, max(0.006, 0.06 * half), collision=False),
        trim.sphere(ball, (0.0, 0.0, zc), collision=False, density=LEAF_DENSITY),
    ]


def vase_bottle(sx, sy, sz, main, trim):
    """A cylindrical body, a domed shoulder, a narrow neck and a lip."""
    r = 0.5 * min(sx, sy)
    body_h = 0.55 * sz
    return [
        main.cylinder(0.0, body_h, r),
        main.ellipsoid((r, r, 0.15 * sz), (0, 0, body_h), collision=False),
        main.cylinder(body_h, 0.95 * sz, 0.4 * r),
        trim.cylinder(0.95 * sz, sz, 0.55 * r, collision=False),
    ]


def vase_bowl(sx, sy, sz, main, trim):
    """A squat round body on a small foot, with a wide short mouth."""
    r = 0.5 * min(sx, sy)
    foot, c = 0.14 * sz, 0.4 * sz
    zc = foot + 0.85 * c
    mouth = zc + 0.8 * c
    return [
        main.cylinder(0.0, foot, 0.4 * r),
        main.ellipsoid((r, r, c), (0, 0, zc)),
        main.cylinder(mouth - 0.05 * sz, 0.97 * sz, 0.6 * r),
        trim.cylinder(0.97 * sz, sz - 0.002, 0.63 * r, collision=False),
        DARK.cylinder(sz - 0.004, sz, 0.5 * r, collision=False),
    ]


def vase_cylinder(sx, sy, sz, main, trim):
    """A tall straight tube with a band and a lip in the accent colour, open at the top."""
    r = 0.5 * min(sx, sy)
    return [
        main.cylinder(0.0, sz - 0.003, 0.96 * r),
        trim.cylinder(0.62 * sz, 0.7 * sz, r, collision=False),
        trim.cylinder(sz - 0.012, sz - 0.002, r, collision=False),
        DARK.cylinder(sz - 0.004, sz, 0.85 * r, collision=False),
    ]


def vase_amphora(sx, sy, sz, main, trim):
    """Stacked: a foot, an egg-shaped body with a banded belly, a narrow neck, a flared
    lip and two loop handles from neck to shoulder."""
    r = 0.5 * min(sx, sy)
    foot, c = 0.1 * sz, 0.29 * sz
    zc = foot + 0.93 * c
    neck = 0.32 * r
    parts = [
        main.cylinder(0.0, foot, 0.5 * r),
        main.ellipsoid((0.95 * r, 0.95 * r, c), (0, 0, zc)),
        trim.cylinder(zc - 0.015 * sz, zc + 0.015 * sz, r, collision=False),
        main.cylinder(zc + 0.8 * c, 0.9 * sz, neck),
        trim.cylinder(0.9 * sz, sz, 0.5 * r, collision=False),
    ]
    shoulder_z = zc + 0.7 * c
    shoulder_x = 0.95 * r * np.sqrt(1 - 0.7**2)
    for s in (-1, 1):
        top = (s * neck * 0.9, 0.0, 0.84 * sz)
        out = (s * 0.8 * r, 0.0, 0.82 * sz)
        low = (s * shoulder_x, 0.0, shoulder_z)
        parts += [strut(main, top, out, 0.05 * r, collision=False),
                  strut(main, out, low, 0.05 * r, collision=False)]
    return parts


def lamp_drum(sx, sy, sz, main, trim):
    """A heavy round base, a thin stem and a light two-tier (slightly tapered) shade."""
    r = 0.5 * min(sx, sy)
    return [
        main.cylinder(0.0, max(0.03, 0.06 * sz), 0.6 * r),
        main.cylinder(max(0.03, 0.06 * sz), 0.65 * sz, min(0.012, 0.1 * r)),
        trim.cylinder(0.6 * sz, 0.8 * sz, r, density=SHADE_DENSITY),
        trim.cylinder(0.8 * sz, sz, 0.85 * r, density=SHADE_DENSITY),
    ]


def lamp_cone(sx, sy, sz, main, trim):
    """A gourd-shaped base on a foot, a short stem and a cone shade, wide at the bottom."""
    r = 0.5 * min(sx, sy)
    foot = 0.07 * sz
    c = 0.15 * sz
    zc = foot + 0.9 * c
    return [
        main.cylinder(0.0, foot, 0.5 * r),
        main.ellipsoid((0.55 * r, 0.55 * r, c), (0, 0, zc)),
        CHROME.cylinder(zc + 0.9 * c, 0.62 * sz, min(0.01, 0.08 * r)),
    ] + frustum(trim, 0.55 * sz, sz, r, 0.45 * r, 14, density=SHADE_DENSITY)


def lamp_globe(sx, sy, sz, main, trim):
    """A square block base, a stem and a round globe shade."""
    half = 0.5 * min(sx, sy)
    a, base_h = 0.6 * half, 0.08 * sz
    globe = min(half, 0.38 * sz)
    zc = sz - globe
    return [
        main.box((-a, -a, 0.0), (a, a, base_h)),
        main.cylinder(base_h, zc - 0.8 * globe, min(0.014, 0.12 * half)),
        CHROME.cylinder(zc - 0.98 * globe, zc - 0.8 * globe, 0.3 * globe, collision=False),
        trim.sphere(globe, (0.0, 0.0, zc), density=2.5 * SHADE_DENSITY),
    ]


def lamp_column(sx, sy, sz, main, trim):
    """A square plinth and column under a square box shade that follows the footprint."""
    half = 0.5 * min(sx, sy)
    a, col = 0.6 * half, 0.15 * half
    return [
        main.box((-a, -a, 0.0), (a, a, 0.05 * sz)),
        main.box((-col, -col, 0.05 * sz), (col, col, 0.62 * sz)),
        trim.box((-0.48 * sx, -0.48 * sy, 0.58 * sz), (0.48 * sx, 0.48 * sy, sz),
                 density=SHADE_DENSITY),
    ]


DECOR_BUILDERS = {
    "cushion": {"oval": cushion_oval, "square": cushion_square, "lumbar": cushion_lumbar,
                "round": cushion_round},
    "potted plant": {"bush": plant_bush, "tall leaves": plant_tall_leaves,
                     "succulent": plant_succulent, "topiary": plant_topiary},
    "vase": {"bottle": vase_bottle, "bowl": vase_bowl, "cylinder": vase_cylinder,
             "amphora": vase_amphora},
    "table lamp": {"drum": lamp_drum, "cone": lamp_cone, "globe": lamp_globe,
                   "column": lamp_column},
}
