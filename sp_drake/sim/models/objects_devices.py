"""Shape variants of the household devices: alarm clocks, laptops, toasters, trash cans.

Each builder fills the box (sx, sy, sz) from z = 0, front toward -y (see `objects_kit`).
"""

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.models.objects_kit import ALONG_X, ALONG_Y, CHROME, DARK, LED, SCREEN

# Lit segments (a..g: top, top right, bottom right, bottom, bottom left, top left, middle)
# of the digits a digital clock shows, "10:30".
_DIGITS = ("bc", "abcdef", "abcdg", "abcdef")
# Segment -> (x0, x1, z0, z1) in a unit digit cell, 0..1 wide and 0..1 tall.
_SEGMENTS = {"a": (0.1, 0.9, 0.9, 1.0), "b": (0.8, 0.9, 0.5, 1.0), "c": (0.8, 0.9, 0.0, 0.5),
             "d": (0.1, 0.9, 0.0, 0.1), "e": (0.1, 0.2, 0.0, 0.5), "f": (0.1, 0.2, 0.5, 1.0),
             "g": (0.1, 0.9, 0.45, 0.55)}


def _hands(y_front, zc, r):
    """Hour and minute hands, 3 mm thick from `y_front`, on a face of radius `r` at z = zc."""
    y1 = y_front + 0.003
    return [DARK.box((-0.01 * r, y_front, zc - 0.02 * r), (0.55 * r, y1, zc + 0.02 * r),
                     collision=False),
            DARK.box((-0.02 * r, y_front, zc), (0.02 * r, y1, zc + 0.8 * r), collision=False)]


def clock_twin_bell(sx, sy, sz, main, trim):
    """A round body lying on its side (axis along y) on two feet, a face and hands at
    the front, and two bells on top."""
    bell_r = min(0.15 * sz, 0.25 * sx)
    r = min(0.45 * sx, (0.9 * sz - bell_r) / 2)
    foot_h = sz - 2 * r - bell_r  # a tenth of the height, more where the width holds r back
    length = 0.8 * sy
    zc = foot_h + r
    bell_x = 0.55 * r
    bell_z = min(sz - bell_r, zc + 0.835 * r + 0.3 * bell_r)  # half sunk into the body
    parts = [
        main.part("cylinder", (r, length), (0, 0.4 * sy - length / 2, zc), ALONG_Y),
        trim.part("cylinder", (0.85 * r, 0.05 * sy), (0, -0.425 * sy, zc), ALONG_Y,
                  collision=False),
        DARK.box((-0.01 * sx, -0.5 * sy, zc - 0.01 * sz), (0.45 * r, -0.45 * sy, zc + 0.01 * sz),
                 collision=False),
        DARK.box((-0.01 * sx, -0.5 * sy, zc), (0.01 * sx, -0.45 * sy, zc + 0.65 * r),
                 collision=False),
    ]
    for side in (-1, 1):
        parts.append(trim.box((side * 0.5 * r - 0.125 * r, -0.3 * length, 0.0),
                              (side * 0.5 * r + 0.125 * r, 0.3 * length, foot_h + 0.2 * r)))
        parts.append(trim.sphere(bell_r, (side * bell_x, 0.0, bell_z), collision=False))
    return parts


def clock_round(sx, sy, sz, main, trim):
    """A round disc clock standing in a low cradle, a broad face with hands at the front
    and a button on top."""
    r = min(0.5 * sx, 0.42 * sz)
    zc = sz - 1.06 * r
    cradle_top = zc - 0.75 * r
    y0 = -sy / 2 + 0.006
    depth = 0.8 * sy - 0.006
    return [
        trim.box((-0.75 * r, -0.4 * sy, 0.0), (0.75 * r, 0.4 * sy, cradle_top)),
        main.part("cylinder", (r, depth), (0, y0 + depth / 2, zc), ALONG_Y),
        trim.part("cylinder", (0.88 * r, 0.003), (0, y0 - 0.0015, zc), ALONG_Y, collision=False),
        main.box((-0.12 * r, -0.1 * sy, zc + 0.98 * r), (0.12 * r, 0.1 * sy, sz),
                 collision=False),
    ] + _hands(-sy / 2, zc, 0.85 * r)


def clock_digital(sx, sy, sz, main, trim):
    """A box clock with a dark display of lit digits across its front and a snooze bar."""
    bar = min(0.008, 0.08 * sz)
    front = -sy / 2 + 0.003
    parts = [
        main.box((-sx / 2, front, 0.0), (sx / 2, sy / 2, sz - bar)),
        SCREEN.box((-0.42 * sx, -sy / 2 + 0.001, 0.25 * sz), (0.42 * sx, front, 0.8 * sz),
                   collision=False),
        trim.box((-0.3 * sx, -0.2 * sy, sz - bar), (0.3 * sx, 0.2 * sy, sz), collision=False),
    ]
    cell_w, cell_h = 0.17 * sx, 0.4 * sz
    x_cells = (-0.38 * sx, -0.2 * sx, 0.03 * sx, 0.21 * sx)
    for x0, lit in zip(x_cells, _DIGITS):
        for seg in lit:
            u0, u1, v0, v1 = _SEGMENTS[seg]
            parts.append(LED.box((x0 + u0 * cell_w, -sy / 2, 0.32 * sz + v0 * cell_h),
                                 (x0 + u1 * cell_w, -sy / 2 + 0.001, 0.32 * sz + v1 * cell_h),
                                 collision=False))
    for z in (0.42 * sz, 0.6 * sz):  # the colon
        parts.append(LED.box((-0.005 * sx, -sy / 2, z),
                             (0.015 * sx, -sy / 2 + 0.001, z + 0.04 * sz), collision=False))
    return parts


def _laptop_open(sx, sy, sz, main, trim, tilt):
    """A base slab with a keyboard and the screen hinged at the base's back edge, tilted
    `tilt` rad back toward +y from upright (negative: leaning forward over the keys)."""
    base_t, screen_t = min(0.02, 0.15 * sz), min(0.007, 0.05 * sz)
    c, s = np.cos(tilt), np.sin(tilt)
    screen_h = (sz - base_t - screen_t / 2 * abs(s)) / c
    if tilt >= 0:
        hinge_y = sy / 2 - screen_t / 2 * c - screen_h * s
    else:
        hinge_y = sy / 2 - screen_t / 2 * (c + abs(s))
    if min(hinge_y, hinge_y + screen_h * s) - screen_t / 2 * c < -sy / 2:
        raise SceneError(f"laptop size {(sx, sy, sz)} is too shallow for its screen")
    base_back = hinge_y + screen_t / 2 if tilt >= 0 else sy / 2
    centre = (0.0, hinge_y + screen_h / 2 * s, base_t + screen_h / 2 * c)
    lift = screen_t / 2 + 0.001  # the display sits just in front of the screen's face
    display_centre = (0.0, centre[1] - lift * c, centre[2] + lift * s)
    return [
        main.box((-sx / 2, -sy / 2, 0.0), (sx / 2, base_back, base_t)),
        DARK.box((-0.42 * sx, -sy / 2 + 0.3 * (base_back + sy / 2), base_t),
                 (0.42 * sx, base_back - 0.03 * sy, base_t + 0.001), collision=False),
        main.part("box", (sx, screen_t, screen_h), centre, (-tilt, 0.0, 0.0)),
        trim.part("box", (0.92 * sx, 0.002, 0.88 * screen_h), display_centre, (-tilt, 0.0, 0.0),
                  collision=False),
    ]


def laptop_open(sx, sy, sz, main, trim):
    """Open at about 105 degrees (less if the box is shallow)."""
    base_t = min(0.02, 0.15 * sz)
    return _laptop_open(sx, sy, sz, main, trim,
                        min(np.radians(15.0), np.arctan(0.4 * sy / (sz - base_t))))


def laptop_wide_open(sx, sy, sz, main, trim):
    """Pushed open to about 130 degrees (less if the box is shallow)."""
    base_t = min(0.02, 0.15 * sz)
    return _laptop_open(sx, sy, sz, main, trim,
                        min(np.radians(40.0), np.arctan(0.45 * sy / (sz - base_t))))


def laptop_half_closed(sx, sy, sz, main, trim):
    """The lid, as long as the base is deep, half closed: the angle follows the height."""
    base_t = min(0.02, 0.15 * sz)
    lid = 0.92 * sy
    return _laptop_open(sx, sy, sz, main, trim,
                        -np.arccos(np.clip((sz - base_t) / lid, 0.0, 1.0)))


def laptop_closed(sx, sy, sz, main, trim):
    """Lid shut on the base: one slab with a dark seam around it and a logo on the lid."""
    logo = min(0.02, 0.1 * sx)
    return [
        main.box((-sx / 2, -sy / 2, 0.0), (sx / 2, sy / 2, 0.45 * sz)),
        DARK.box((-0.49 * sx, -0.49 * sy, 0.45 * sz), (0.49 * sx, 0.49 * sy, 0.55 * sz)),
        main.box((-sx / 2, -sy / 2, 0.55 * sz), (sx / 2, sy / 2, sz - 0.001)),
        trim.ellipsoid((logo, logo, 0.0005), (0.0, 0.05 * sy, sz - 0.0005), collision=False),
    ]


def _toaster_body(sx, sy, sz, main, trim, slots, front=0.0):
    """A box body (set back `front` from -y, x up to the lever side), dark bread slots
    `(x0, x1, y0, y1)` in the top and a lever on the right."""
    lever = min(0.02, 0.1 * sx)
    top = sz - 0.002
    parts = [main.box((-sx / 2, -sy / 2 + front, 0.0), (sx / 2 - lever, sy / 2, top))]
    parts += [DARK.box((x0, y0, top - 0.01), (x1, y1, sz), collision=False)
              for x0, x1, y0, y1 in slots]
    parts.append(trim.box((sx / 2 - lever, -0.1 * sy, 0.55 * sz), (sx / 2, 0.1 * sy, 0.65 * sz),
                          collision=False))
    return parts


def toaster_two_slot(sx, sy, sz, main, trim):
    """A box body with two long bread slots on top and a lever on its right side."""
    return _toaster_body(sx, sy, sz, main, trim,
                         [(-0.38 * sx, 0.3 * sx, y - 0.06 * sy, y + 0.06 * sy)
                          for y in (-0.2 * sy, 0.2 * sy)])


def toaster_four_slot(sx, sy, sz, main, trim):
    """A wide body with two pairs of slots side by side and a second lever and a browning
    knob on the front."""
    slots = [(x0, x1, y - 0.06 * sy, y + 0.06 * sy)
             for x0, x1 in ((-0.44 * sx, -0.06 * sx), (0.02 * sx, 0.38 * sx))
             for y in (-0.2 * sy, 0.2 * sy)]
    knob = 0.012  # the front controls stand this far out of the body
    parts = _toaster_body(sx, sy, sz, main, trim, slots, front=knob)
    parts.append(trim.box((-0.3 * sx, -sy / 2, 0.5 * sz), (-0.18 * sx, -sy / 2 + knob, 0.58 * sz),
                          collision=False))
    parts.append(trim.part("cylinder", (0.06 * sz, knob), (0.15 * sx, -sy / 2 + knob / 2, 0.3 * sz),
                           ALONG_Y, collision=False))
    return parts


def toaster_retro(sx, sy, sz, main, trim):
    """A rounded-top body on a dark plinth, chrome bands along it, two slots, and a
    lever on the right."""
    lever = min(0.02, 0.1 * sx)
    x1 = sx / 2 - lever
    rho = min(0.3 * sy, 0.35 * sz)
    top, plinth = sz - 0.002, 0.06 * sz
    hy = sy / 2 - 0.003  # the chrome band stands proud of the body's front by 3 mm
    length = x1 + sx / 2
    xc = (x1 - sx / 2) / 2
    parts = [
        DARK.box((-sx / 2, -hy, 0.0), (x1, hy, plinth)),
        main.box((-sx / 2, -hy, plinth), (x1, hy, top - rho)),
        main.box((-sx / 2, -hy + rho, top - rho), (x1, hy - rho, top)),
    ]
    for s in (-1, 1):
        parts.append(main.part("cylinder", (rho, length), (xc, s * (hy - rho), top - rho),
                               ALONG_X))
    parts.append(CHROME.box((-sx / 2, -sy / 2, 0.35 * sz), (x1, -hy + 0.001, 0.4 * sz),
                            collision=False))
    parts += [DARK.box((-0.36 * sx, y - 0.055 * sy, top - 0.01), (0.28 * sx, y + 0.055 * sy, sz),
                       collision=False) for y in (-0.17 * sy, 0.17 * sy)]
    parts.append(trim.box((x1, -0.1 * sy, 0.55 * sz), (sx / 2, 0.1 * sy, 0.65 * sz),
                          collision=False))
    return parts


def bin_round(sx, sy, sz, main, trim):
    """A cylindrical bin in a base band; a dark disc inside the top rim reads as open."""
    r = 0.5 * min(sx, sy)
    return [
        trim.cylinder(0.0, 0.05 * sz, r, collision=False),
        main.cylinder(0.0, sz - 0.002, 0.97 * r),
        DARK.cylinder(sz - 0.004, sz, 0.9 * r, collision=False),
    ]


def bin_square(sx, sy, sz, main, trim):
    """A square bin on a base band with a rim band at the top, open."""
    return [
        trim.box((-sx / 2, -sy / 2, 0.0), (sx / 2, sy / 2, 0.05 * sz)),
        main.box((-0.48 * sx, -0.48 * sy, 0.05 * sz), (0.48 * sx, 0.48 * sy, 0.94 * sz)),
        trim.box((-sx / 2, -sy / 2, 0.94 * sz), (sx / 2, sy / 2, sz - 0.002)),
        DARK.box((-0.44 * sx, -0.44 * sy, sz - 0.004), (0.44 * sx, 0.44 * sy, sz),
                 collision=False),
    ]


def bin_pedal(sx, sy, sz, main, trim):
    """A round pedal bin: closed domed lid with a hinge at the back, and a foot pedal at
    the front."""
    pedal = 0.04
    r = min(0.5 * sx, 0.5 * sy - pedal)
    lid_z = 0.9 * sz
    return [
        main.cylinder(0.0, lid_z, r),
        trim.cylinder(lid_z, 0.95 * sz, 1.0 * r),
        trim.ellipsoid((0.92 * r, 0.92 * r, 0.05 * sz), (0.0, 0.0, 0.95 * sz), collision=False),
        DARK.box((-0.2 * r, r - 0.02, lid_z - 0.02), (0.2 * r, min(r + 0.01, sy / 2), lid_z + 0.01),
                 collision=False),
        trim.box((-0.35 * r, -r - pedal, 0.01), (0.35 * r, -r + 0.02, 0.035), collision=False),
    ]


DEVICE_BUILDERS = {
    "alarm clock": {"twin bell": clock_twin_bell, "round": clock_round,
                    "digital": clock_digital},
    "laptop": {"open": laptop_open, "wide open": laptop_wide_open,
               "half closed": laptop_half_closed, "closed": laptop_closed},
    "toaster": {"two slot": toaster_two_slot, "four slot": toaster_four_slot,
                "retro": toaster_retro},
    "trash can": {"round": bin_round, "square": bin_square, "pedal bin": bin_pedal},
}
