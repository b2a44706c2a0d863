"""OBJ meshes of the part shapes with normals and texture coordinates in physical units.

Drake's primitives stretch one texture copy over each face, and its VTK engine clamps
texture coordinates to [0, 1] (no repeat). So every surface here is cut along the lines
where the texture repeats (every `tile_m` metres), each cell carrying coordinates
(metres - tile start) / `tile_m`: a texture covers the same area on a 3 m wall as on a
0.3 m box. Box faces map their two in-plane coordinates (u along the longer side);
cylinders map (arc length, height) on the side and (x, y) on the caps; spheres and
ellipsoids map (longitude, latitude) arc lengths. Files are cached under
``cache_root() / "uv_meshes"``, named by shape, size (rounded to 0.1 mm) and tile size.
"""

import hashlib
import logging
import math
from pathlib import Path

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.files import atomic_write_text, cache_root

logger = logging.getLogger(__name__)

MESH_REVISION = 1  # bump when the tessellation changes
CHORD_M = 0.03  # curved surfaces: longest edge along a circle (metres)
MIN_SEGMENTS, MAX_SEGMENTS = 24, 64  # around a full circle
_MEMO: dict[tuple, Path] = {}


class _Builder:
    """Triangles with per-vertex positions, normals and uvs (vertices not shared, so
    each cell keeps its own texture coordinates)."""

    def __init__(self):
        self.positions, self.normals, self.uvs, self.faces = [], [], [], []

    def polygon(self, points, normals, uvs) -> None:
        """A convex planar polygon, given counter-clockwise seen from outside."""
        start = len(self.positions)
        self.positions += [tuple(p) for p in points]
        self.normals += [tuple(n) for n in normals]
        self.uvs += [tuple(t) for t in uvs]
        for k in range(1, len(points) - 1):
            self.faces.append((start, start + k, start + k + 1))

    def obj_text(self) -> str:
        lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in self.positions]
        for n in self.normals:
            n = np.asarray(n, float) / np.linalg.norm(n)
            lines.append(f"vn {n[0]:.6f} {n[1]:.6f} {n[2]:.6f}")
        lines += [f"vt {u:.6f} {v:.6f}" for u, v in self.uvs]
        lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in face)
                  for face in self.faces]
        return "\n".join(lines) + "\n"


def _cuts(length: float, tile: float, extra=()) -> np.ndarray:
    """Sorted cut positions on [0, length]: the ends, every tile boundary, `extra`."""
    cuts = np.concatenate([[0.0, length], np.arange(1, math.ceil(length / tile)) * tile,
                           np.asarray(list(extra), float)])
    cuts = np.unique(np.clip(cuts, 0.0, length))
    return cuts[np.concatenate([[True], np.diff(cuts) > 1e-7])]


def _tile_uv(s: float, t: float, s_mid: float, t_mid: float, tile: float) -> tuple:
    """Texture coordinates of (s, t) metres in the tile that holds the cell centre."""
    return (s / tile - math.floor(s_mid / tile), t / tile - math.floor(t_mid / tile))


def _grid(builder: _Builder, s_len: float, t_len: float, tile: float, point, normal,
          s_extra=(), t_extra=()) -> None:
    """A surface parametrised by arc lengths (s, t) metres, cut into tile cells (and at
    `s_extra`/`t_extra` for tessellation); `point(s, t)`, `normal(s, t)` give 3D."""
    ss, ts = _cuts(s_len, tile, s_extra), _cuts(t_len, tile, t_extra)
    for s0, s1 in zip(ss[:-1], ss[1:]):
        for t0, t1 in zip(ts[:-1], ts[1:]):
            sm, tm = (s0 + s1) / 2, (t0 + t1) / 2
            corners = [(s0, t0), (s1, t0), (s1, t1), (s0, t1)]
            builder.polygon([point(s, t) for s, t in corners],
                            [normal(s, t) for s, t in corners],
                            [_tile_uv(s, t, sm, tm, tile) for s, t in corners])


def _box(builder: _Builder, size, tile: float) -> None:
    half = np.asarray(size, float) / 2
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        if size[b] > size[a]:
            a, b = b, a  # u along the longer side (wood grain follows it)
        for sign in (1.0, -1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            # (a, b, normal) right-handed keeps the winding counter-clockwise outside.
            flip = np.dot(np.cross(np.eye(3)[a], np.eye(3)[b]), normal) < 0

            def point(s, t, a=a, b=b, axis=axis, sign=sign, flip=flip):
                p = np.empty(3)
                p[axis] = sign * half[axis]
                p[a] = (half[a] - s) if flip else (s - half[a])
                p[b] = t - half[b]
                return p

            _grid(builder, size[a], size[b], tile, point, lambda s, t, n=normal: n)


def _segments(radius: float) -> int:
    """Vertices around a circle of `radius`: a multiple of 4, so the extremes along x and
    y are vertices and the mesh spans the part's full size."""
    n = np.clip(math.ceil(2 * math.pi * radius / CHORD_M), MIN_SEGMENTS, MAX_SEGMENTS)
    return int(4 * math.ceil(n / 4))


def _disk(builder: _Builder, radius: float, z: float, up: bool, tile: float,
          segments: int) -> None:
    """A cap: the polygon of `segments` vertices clipped into tile cells of (x, y)."""
    angles = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    ring = [np.array([radius * math.cos(a), radius * math.sin(a)]) for a in angles]
    cells = np.arange(math.floor(-radius / tile), math.ceil(radius / tile))
    normal = (0.0, 0.0, 1.0 if up else -1.0)
    for i in cells:
        for j in cells:
            poly = _clip(ring, 0, i * tile, True)
            poly = _clip(poly, 0, (i + 1) * tile, False)
            poly = _clip(poly, 1, j * tile, True)
            poly = _clip(poly, 1, (j + 1) * tile, False)
            if len(poly) < 3:
                continue
            if not up:
                poly = poly[::-1]
            builder.polygon([(p[0], p[1], z) for p in poly], [normal] * len(poly),
                            [(p[0] / tile - i, p[1] / tile - j) for p in poly])


def _clip(poly, axis: int, value: float, keep_above: bool) -> list:
    """Sutherland-Hodgman: the part of a convex polygon on one side of a grid line; cut
    points lie exactly on the line so neighbouring cells share them bit for bit."""
    inside = (lambda p: p[axis] >= value) if keep_above else (lambda p: p[axis] <= value)
    out = []
    for k, p in enumerate(poly):
        q = poly[(k + 1) % len(poly)]
        if inside(p):
            out.append(p)
        if inside(p) != inside(q):
            w = (value - p[axis]) / (q[axis] - p[axis])
            cut = p + w * (q - p)
            cut[axis] = value
            out.append(cut)
    return out


def _cylinder(builder: _Builder, radius: float, length: float, tile: float) -> None:
    n = _segments(radius)
    circumference = 2 * math.pi * radius
    ring = np.arange(1, n) * circumference / n

    def point(s, t):
        a = s / radius
        return np.array([radius * math.cos(a), radius * math.sin(a), t - length / 2])

    def normal(s, t):
        a = s / radius
        return np.array([math.cos(a), math.sin(a), 0.0])

    _grid(builder, circumference, length, tile, point, normal, s_extra=ring)
    _disk(builder, radius, length / 2, True, tile, n)
    _disk(builder, radius, -length / 2, False, tile, n)


def _ellipsoid(builder: _Builder, a: float, b: float, c: float, tile: float) -> None:
    """Longitude s and latitude t as arc lengths on a sphere of the mean radii."""
    n = _segments(max(a, b))
    r_eq, r_mer = (a + b) / 2, c
    s_len, t_len = 2 * math.pi * r_eq, math.pi * r_mer
    rows = n // 2  # even: the equator is a vertex row

    def angles(s, t):
        return s / r_eq, math.pi - t / r_mer  # longitude, polar angle from +z

    def point(s, t):
        lon, polar = angles(s, t)
        return np.array([a * math.sin(polar) * math.cos(lon), b * math.sin(polar) * math.sin(lon),
                         c * math.cos(polar)])

    def normal(s, t):
        p = point(s, t)
        g = np.array([p[0] / a**2, p[1] / b**2, p[2] / c**2])
        if np.linalg.norm(g) < 1e-12:
            return np.array([0.0, 0.0, 1.0])
        return g

    _grid(builder, s_len, t_len, tile, point, normal,
          s_extra=np.arange(1, n) * s_len / n, t_extra=np.arange(1, rows) * t_len / rows)


def _checked(shape: str, size, tile_m: float) -> tuple[tuple[float, ...], float]:
    counts = {"box": 3, "cylinder": 2, "sphere": 1, "ellipsoid": 3}
    if shape not in counts:
        raise SceneError(f"no textured mesh for shape {shape!r}; expected one of "
                         f"{sorted(counts)}")
    try:
        values = tuple(round(float(v), 4) for v in size)
    except (TypeError, ValueError):
        raise SceneError(f"{shape} size {size!r} must be {counts[shape]} numbers in metres")
    if len(values) != counts[shape] or not all(np.isfinite(v) and v > 0 for v in values):
        raise SceneError(f"{shape} size {size!r} must be {counts[shape]} positive metres "
                         "(at least 0.1 mm)")
    if not (np.isfinite(tile_m) and tile_m > 0):
        raise SceneError(f"texture tile {tile_m!r} must be a positive number of metres")
    return values, float(tile_m)


def mesh_obj_text(shape: str, size, tile_m: float) -> str:
    """The OBJ text (positions, normals, uvs; no material) of a part shape centred at the
    origin, the cylinder along z, the size rounded to 0.1 mm."""
    size, tile = _checked(shape, size, tile_m)
    builder = _Builder()
    if shape == "box":
        _box(builder, size, tile)
    elif shape == "cylinder":
        _cylinder(builder, size[0], size[1], tile)
    elif shape == "sphere":
        _ellipsoid(builder, size[0], size[0], size[0], tile)
    else:
        _ellipsoid(builder, *size, tile)
    return builder.obj_text()


def uv_mesh_path(shape: str, size, tile_m: float) -> Path:
    """The cached OBJ of `mesh_obj_text(shape, size, tile_m)`, written atomically if
    missing (two processes writing it at once both leave one whole file)."""
    size, tile = _checked(shape, size, tile_m)
    key = (MESH_REVISION, shape, size, round(tile, 6))
    cached = _MEMO.get(key)
    if cached is not None:
        return cached
    digest = hashlib.sha256(repr(key).encode()).hexdigest()[:20]
    path = cache_root() / "uv_meshes" / f"{shape}-{digest}.obj"
    if not path.is_file():
        atomic_write_text(path, mesh_obj_text(shape, size, tile))
        logger.debug("made mesh %s", path.name)
    _MEMO[key] = path
    return path
