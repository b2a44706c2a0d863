"""What every object builder shares: a `Paint` (colour + material) that makes parts, the
fixed paints of details that never take the object's colours, and a stepped frustum.

A builder is `f(sx, sy, sz, main, trim) -> list[Part]`: `main` paints the parts in the
object's colour, `trim` its accent parts, and the fixed paints below the rest.
"""

from dataclasses import dataclass, replace

import numpy as np

from sp_drake.sim.models.materials import FLAT
from sp_drake.sim.models.parts import Part, box_between, cylinder_between, rgba_tuple


@dataclass(frozen=True)
class Paint:
    """A colour and the material it is painted in: every part made from it wears both."""

    rgba: tuple[float, float, float, float]
    material: str = FLAT

    def part(self, shape, size, xyz, rpy=(0.0, 0.0, 0.0), *, collision=True,
             density=1.0) -> Part:
        return Part(shape, tuple(float(v) for v in size), tuple(float(v) for v in xyz),
                    tuple(float(v) for v in rpy), rgba=self.rgba, collision=collision,
                    density=density, material=self.material)

    def box(self, lo, hi, *, collision=True, density=1.0) -> Part:
        return replace(box_between(lo, hi, self.rgba, collision, self.material),
                       density=density)

    def cylinder(self, z0, z1, radius, *, x=0.0, y=0.0, collision=True, density=1.0) -> Part:
        return replace(cylinder_between(x, y, z0, z1, radius, self.rgba, collision,
                                        self.material), density=density)

    def ellipsoid(self, semi, xyz, rpy=(0.0, 0.0, 0.0), **kw) -> Part:
        return self.part("ellipsoid", semi, xyz, rpy, **kw)

    def sphere(self, radius, xyz, **kw) -> Part:
        return self.part("sphere", (radius,), xyz, **kw)

    def tinted(self, rgb, t: float) -> "Paint":
        """This paint's colour moved a fraction `t` toward `rgb`, same material."""
        c = (1 - t) * np.asarray(self.rgba[:3]) + t * np.asarray(rgb, float)
        return Paint(rgba_tuple(tuple(float(v) for v in c)), self.material)


DARK = Paint(rgba_tuple((0.08, 0.08, 0.08)), "plastic")  # slots, keyboards, clock hands
SCREEN = Paint(rgba_tuple((0.04, 0.05, 0.07)), FLAT)  # an unlit display
LED = Paint(rgba_tuple((1.0, 0.32, 0.22)), FLAT)  # digits of a digital clock
SOIL = Paint(rgba_tuple((0.25, 0.17, 0.10)), FLAT)
TRUNK = Paint(rgba_tuple((0.35, 0.24, 0.14)), "wood")
GILT = Paint(rgba_tuple((0.80, 0.65, 0.30)), "metal")  # bands on a leather spine
CHROME = Paint(rgba_tuple((0.78, 0.78, 0.80)), "metal")
ALONG_X = (0.0, np.pi / 2, 0.0)  # rpy turning a part's z axis onto x
ALONG_Y = (np.pi / 2, 0.0, 0.0)  # ... onto y


def frustum(paint: Paint, z0: float, z1: float, r0: float, r1: float, steps: int,
            **kw) -> list[Part]:
    """A cone frustum from radius r0 at z0 to r1 at z1 as `steps` stacked cylinders, each
    with the radius of its middle (there is no cone primitive)."""
    zs = np.linspace(z0, z1, steps + 1)
    rs = np.linspace(r0, r1, 2 * steps + 1)[1::2]
    return [paint.cylinder(a, b, r, **kw) for a, b, r in zip(zs[:-1], zs[1:], rs)]


def strut(paint: Paint, p0, p1, radius: float, **kw) -> Part:
    """A cylinder of `radius` from point `p0` to point `p1` (handles, legs, bars)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    pitch = np.arctan2(np.hypot(d[0], d[1]), d[2])
    yaw = np.arctan2(d[1], d[0])
    return paint.part("cylinder", (radius, length), (p0 + p1) / 2, (0.0, pitch, yaw), **kw)
