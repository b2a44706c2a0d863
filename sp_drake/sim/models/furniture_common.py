"""Pieces every receptacle builder shares: finishes, legs, rods, drawer fronts and handles,
and surfaces read off the top faces of parts."""

from dataclasses import dataclass

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT
from sp_drake.sim.models.parts import Part, Surface, box_between, cylinder_between, rgba_tuple

KNOB_DEPTH = 0.02  # handles stand this far in front of the drawer and door fronts
FRONT_T = 0.02  # thickness of a drawer or door front


@dataclass(frozen=True)
class Finish:
    """A colour and the material painted with it, so a builder hands both on at once."""

    rgba: tuple[float, float, float, float]
    material: str = FLAT


DARK_WOOD = Finish(rgba_tuple((0.12, 0.10, 0.08)), "wood")
METAL = Finish(rgba_tuple((0.70, 0.70, 0.72)), "metal")
BLACK_METAL = Finish(rgba_tuple((0.10, 0.10, 0.11)), "metal")
TOE_KICK = Finish(rgba_tuple((0.12, 0.10, 0.08)), "plastic")
PILLOW = Finish(rgba_tuple((0.96, 0.96, 0.94)), "fabric")
SHEET = Finish(rgba_tuple((0.93, 0.91, 0.86)), "fabric")

_ALONG = {"x": (0.0, np.pi / 2, 0.0), "y": (np.pi / 2, 0.0, 0.0)}


def box(lo, hi, finish: Finish, collision: bool = True) -> Part:
    return box_between(lo, hi, finish.rgba, collision, finish.material)


def post(x, y, z0, z1, radius, finish: Finish, collision: bool = True) -> Part:
    """An upright cylinder: a round leg, a pedestal column or base, a bun foot."""
    return cylinder_between(x, y, z0, z1, radius, finish.rgba, collision, finish.material)


def rod(axis: str, center, length, radius, finish: Finish, collision: bool = True) -> Part:
    """A horizontal cylinder along model `axis` ("x" or "y"): a rolled arm, a duvet fold."""
    return Part("cylinder", (radius, length), tuple(float(c) for c in center), _ALONG[axis],
                rgba=finish.rgba, collision=collision, material=finish.material)


def top_surface(name: str, part: Part, clearance: float = float("inf"), *,
                y_max: float | None = None) -> Surface:
    """The top face of box `part` as a surface, optionally cut at `y_max` toward the back."""
    lo, hi = part.bounds()
    return span_surface(name, lo[0], hi[0], lo[1], hi[1] if y_max is None else min(hi[1], y_max),
                        hi[2], clearance)


def span_surface(name, x0, x1, y0, y1, z, clearance: float = float("inf")) -> Surface:
    """The rectangle [x0, x1] x [y0, y1] at height z (e.g. across several seat cushions)."""
    if y1 <= y0 or x1 <= x0:
        raise SceneError(f"surface {name!r} has no area left ({x1 - x0:.3f} x {y1 - y0:.3f} m)")
    return Surface(name, ((x0 + x1) / 2, (y0 + y1) / 2, z), (x1 - x0, y1 - y0), clearance)


def square_legs(x0, x1, y0, y1, z1, side, finish: Finish, z0: float = 0.0) -> list[Part]:
    """Four square legs of width `side` in the corners of [x0, x1] x [y0, y1], z0..z1."""
    return [box((x, y, z0), (x + side, y + side, z1), finish)
            for x in (x0, x1 - side) for y in (y0, y1 - side)]


def round_legs(x0, x1, y0, y1, z1, radius, finish: Finish) -> list[Part]:
    """Four round legs touching the corners of [x0, x1] x [y0, y1] from the inside."""
    return [post(x, y, 0.0, z1, radius, finish)
            for x in (x0 + radius, x1 - radius) for y in (y0 + radius, y1 - radius)]


def handle(style: str, xc, zc, span, y_front) -> list[Part]:
    """Decorative pulls standing in y_front .. y_front + KNOB_DEPTH, centred at (xc, zc) on a
    front `span` wide: one bar, two knobs or a long rail (no collision: fingers-sized)."""
    y1 = y_front + KNOB_DEPTH
    if style == "bar":
        return [box((xc - 0.045, y_front, zc - 0.006), (xc + 0.045, y1, zc + 0.006), METAL,
                    collision=False)]
    if style == "knob":
        xs = [xc] if span < 0.5 else [xc - span / 4, xc + span / 4]
        return [rod("y", (x, y_front + KNOB_DEPTH / 2, zc), KNOB_DEPTH, 0.013, METAL,
                    collision=False) for x in xs]
    if style == "rail":
        half = 0.35 * span
        return [box((xc - half, y_front + KNOB_DEPTH / 2, zc - 0.008), (xc + half, y1, zc + 0.008),
                    METAL, collision=False)]
    raise ValueError(f"unknown handle style {style!r}")


def drawer_fronts(x0, x1, y_front, z0, z1, layout, finish: Finish, style: str = "bar"
                  ) -> list[Part]:
    """Drawer fronts filling [x0, x1] x [z0, z1], their faces at y_front + KNOB_DEPTH;
    `layout` gives the drawers side by side in each row, bottom row first, and the rows
    shrink toward the top as real chests do (the top row is 0.8 of the bottom)."""
    gap = 0.006
    rows = len(layout)
    weights = np.linspace(1.0, 0.8, rows) if rows > 1 else np.ones(1)
    edges = z0 + (z1 - z0) * np.concatenate([[0.0], np.cumsum(weights) / weights.sum()])
    parts = []
    for i, cols in enumerate(layout):
        lo_z, hi_z = edges[i] + gap / 2, edges[i + 1] - gap / 2
        pitch = (x1 - x0) / cols
        for j in range(cols):
            dx0, dx1 = x0 + j * pitch + gap / 2, x0 + (j + 1) * pitch - gap / 2
            parts.append(box((dx0, y_front + KNOB_DEPTH, lo_z),
                             (dx1, y_front + KNOB_DEPTH + FRONT_T, hi_z), finish))
            zc = hi_z - 0.3 * (hi_z - lo_z) if style == "rail" else (lo_z + hi_z) / 2
            parts += handle(style, (dx0 + dx1) / 2, zc, dx1 - dx0, y_front)
    return parts
