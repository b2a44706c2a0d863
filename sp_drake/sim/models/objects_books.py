"""Shape variants of a book: hardcover, paperback, thick tome, and a lying stack of books.

A single book's thinnest axis is its thickness, so one builder serves a book lying flat
(thin in z) and one standing on a shelf (thin in x, spine toward -y). A stack always lies.
"""

import numpy as np

from sp_drake.sim.models.objects_kit import GILT, Paint

# Cover colours of the other books in a stack (the bottom one wears the object's colour).
_STACK_COVERS = ((0.55, 0.12, 0.12), (0.12, 0.24, 0.48), (0.16, 0.38, 0.22), (0.85, 0.66, 0.2),
                 (0.28, 0.28, 0.32), (0.82, 0.78, 0.70))
_STACK_THICKNESS = (1.0, 0.8, 1.15, 0.9)  # relative thickness of books 1..4, bottom up
_STACK_FOOTPRINT = ((1.0, 1.0), (0.9, 0.94), (0.95, 0.85), (0.84, 0.9))  # fraction of x, y
_STACK_SHIFT = ((0.0, 0.0), (0.7, -0.5), (-0.6, 0.4), (0.3, 0.8))  # of the free x, y room


class _Slabs:
    """Axis-aligned slabs of a book's box `lo`..`hi`, named by thickness / spine / edge axes."""

    def __init__(self, lo, hi):
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        size = self.hi - self.lo
        self.thin = int(np.argmin(size))
        self.spine = 1 if self.thin == 0 else 0
        self.edge = 3 - self.thin - self.spine
        self.size = size

    def slab(self, paint: Paint, spans: dict, **kw):
        a, b = self.lo.copy(), self.hi.copy()
        for axis, (u, v) in spans.items():
            a[axis], b[axis] = u, v
        return paint.box(a, b, **kw)


def _book_parts(lo, hi, cover: Paint, pages: Paint, *, board, inset, spine_bands=False):
    """Two covers of thickness `board` and a spine around a page block set back `inset`
    from the cover edges; `spine_bands` adds two gilt bands across the spine."""
    s = _Slabs(lo, hi)
    t, sp, e = s.thin, s.spine, s.edge
    lo, hi = s.lo, s.hi
    inner = (lo[t] + board, hi[t] - board)
    parts = [s.slab(cover, {t: (lo[t], lo[t] + board)}),
             s.slab(cover, {t: (hi[t] - board, hi[t])}),
             s.slab(pages, {t: inner, sp: (lo[sp] + board, hi[sp] - inset),
                            e: (lo[e] + inset, hi[e] - inset)})]
    spine = {t: inner, sp: (lo[sp], lo[sp] + board)}
    if not spine_bands:
        return parts + [s.slab(cover, spine)]
    cuts = lo[e] + s.size[e] * np.array([0.0, 0.1, 0.14, 0.86, 0.9, 1.0])
    for i, (u, v) in enumerate(zip(cuts[:-1], cuts[1:])):
        parts.append(s.slab(GILT if i % 2 else cover, {**spine, e: (u, v)}))
    return parts


def book_hardcover(sx, sy, sz, main, trim):
    """Two covers and a spine (`main`) around a lighter page block (`accent`), set back a
    few millimetres. The spine faces -y for an upright book (thin in x), -x otherwise."""
    size = np.array([sx, sy, sz])
    lo = np.array([-sx / 2, -sy / 2, 0.0])
    thin = np.sort(size)
    return _book_parts(lo, lo + size, main, trim, board=min(0.003, 0.15 * thin[0]),
                       inset=min(0.004, 0.05 * thin[1]))


def book_paperback(sx, sy, sz, main, trim):
    """A soft cover wrapped flush around the pages, with a pale title panel let into the
    front cover (the +thin side: on top when lying, at the side when upright)."""
    size = np.array([sx, sy, sz])
    lo = np.array([-sx / 2, -sy / 2, 0.0])
    s = _Slabs(lo, lo + size)
    t, sp, e = s.thin, s.spine, s.edge
    board = min(0.0012, 0.1 * size.min())
    face = s.hi[t] - 0.3 * board
    parts = _book_parts(s.lo, s.hi, main, trim, board=board, inset=0.0)
    parts[1] = s.slab(main, {t: (s.hi[t] - board, face)})
    parts.append(s.slab(main.tinted((1.0, 1.0, 1.0), 0.6),
                        {t: (face, s.hi[t]),
                         sp: (lo[sp] + 0.2 * size[sp], s.hi[sp] - 0.15 * size[sp]),
                         e: (lo[e] + 0.55 * size[e], s.hi[e] - 0.15 * size[e])},
                        collision=False))
    return parts


def book_tome(sx, sy, sz, main, trim):
    """A thick hardback with boards overhanging the pages and gilt bands on its spine."""
    size = np.array([sx, sy, sz])
    lo = np.array([-sx / 2, -sy / 2, 0.0])
    thin = np.sort(size)
    return _book_parts(lo, lo + size, main, trim, board=min(0.004, 0.1 * thin[0]),
                       inset=min(0.007, 0.06 * thin[1]), spine_bands=True)


def book_stack(sx, sy, sz, main, trim):
    """Two to four books lying on each other (as many as the height holds at about 3.5 cm
    each), of slightly different sizes and colours, loosely squared up."""
    n = int(np.clip(round(sz / 0.035), 2, 4))
    thickness = np.array(_STACK_THICKNESS[:n]) / sum(_STACK_THICKNESS[:n]) * sz
    first = int(round(1000 * sum(main.rgba[:3]))) % len(_STACK_COVERS)
    parts, z = [], 0.0
    for i, t in enumerate(thickness):
        fx, fy = _STACK_FOOTPRINT[i]
        w, d = fx * sx, fy * sy
        ux, uy = _STACK_SHIFT[i]
        cx, cy = ux * (sx - w) / 2, uy * (sy - d) / 2
        other = _STACK_COVERS[(first + i) % len(_STACK_COVERS)]
        cover = main if i == 0 else main.tinted(other, 1.0)
        lo, hi = (cx - w / 2, cy - d / 2, z), (cx + w / 2, cy + d / 2, z + t)
        parts += _book_parts(lo, hi, cover, trim.tinted((0.8, 0.75, 0.6), 0.15 * i),
                             board=min(0.003, 0.12 * t), inset=min(0.004, 0.05 * min(w, d)))
        z += t
    return parts


BOOK_BUILDERS = {"hardcover": book_hardcover, "paperback": book_paperback, "tome": book_tome,
                 "stack": book_stack}
