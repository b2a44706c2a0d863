"""Procedural surface textures: one seamless image per (material, base colour, seed).

Every material is drawn from seeded periodic noise (numpy, OpenCV), so an image tiles
without seams and nothing is downloaded. The renderer multiplies a texture by the part's
diffuse colour, so the base colour is baked into the image (and the diffuse is white): the
pattern varies around the base colour and the image's mean stays close to it, so a blue
couch still reads as blue. Images are cached as PNG under
``cache_root() / "textures"``, named by a hash of every parameter and `GENERATOR_REVISION`.
"""

import hashlib
import logging
import zlib
from pathlib import Path

import cv2
import numpy as np

from sp_drake.errors import SceneError
from sp_drake.files import cache_root, write_png
from sp_drake.sim.models.materials import FLAT, MATERIAL_TILE_M

logger = logging.getLogger(__name__)

GENERATOR_REVISION = 1  # bump when any generator's output changes
PATTERN_SEEDS = 8  # distinct patterns per material and colour
TEXTURE_PX = 256  # one tile; at 320x240 a near floor tile covers ~200 px, a couch tile ~40
_MEMO: dict[tuple, Path] = {}


def texture_dir() -> Path:
    return cache_root() / "textures"


def _noise(rng: np.random.Generator, n: int, scale_px: float, stretch: float = 1.0) -> np.ndarray:
    """Periodic Gaussian noise (zero mean, unit std) with features ~`scale_px` across v
    and `stretch` times longer along u (image columns); it tiles seamlessly."""
    white = rng.standard_normal((n, n))
    fy = np.fft.fftfreq(n)[:, None]
    fx = np.fft.fftfreq(n)[None, :]
    sigma = 1.0 / (2.0 * np.pi * max(scale_px, 0.5))
    gain = np.exp(-0.5 * ((fy / sigma) ** 2 + (fx * stretch / sigma) ** 2))
    field = np.real(np.fft.ifft2(np.fft.fft2(white) * gain))
    return (field - field.mean()) / (field.std() + 1e-12)


def _wood(rng, n):
    planks = 5
    rows = np.arange(n)[:, None] * planks / n
    plank = np.floor(rows).astype(int)
    across = rows - plank  # 0..1 inside a plank
    warp = 1.5 * _noise(rng, n, n / 6, stretch=4.0)
    rings = np.sin(2 * np.pi * (across * (3 + rng.random(planks)[plank] * 3) + warp))
    grain = 0.10 * np.sign(rings) * np.abs(rings) ** 3 + 0.05 * _noise(rng, n, 1.0, stretch=25)
    m = 1.0 + grain + rng.uniform(-0.09, 0.09, planks)[plank]
    m = np.broadcast_to(m, (n, n)).copy()
    seam = n // planks
    for p in range(planks):
        m[p * seam: p * seam + max(1, n // 128)] *= 0.55  # dark gap between planks
        joint = int(rng.integers(n))  # one end joint per plank in each tile
        m[p * seam:(p + 1) * seam, joint: joint + max(1, n // 128)] *= 0.6
    return m


def _fabric(rng, n):
    period = 8  # weave cell in pixels: ~8 mm on a 0.25 m tile
    y, x = np.mgrid[0:n, 0:n]
    over = ((x // (period // 2) + y // (period // 2)) % 2).astype(float)
    thread_u = np.cos(np.pi * (y % (period // 2)) / (period // 2 - 0.5) - np.pi / 2)
    thread_v = np.cos(np.pi * (x % (period // 2)) / (period // 2 - 0.5) - np.pi / 2)
    weave = np.where(over > 0, thread_u, thread_v)
    heather = _noise(rng, n, 1.0, stretch=6.0)
    return 1.0 + 0.12 * (weave - 0.6) + 0.05 * heather + 0.05 * _noise(rng, n, n / 8)


def _leather(rng, n):
    pebble = np.abs(_noise(rng, n, 2.5))
    creases = np.abs(_noise(rng, n, n / 10, stretch=3.0))
    return 1.0 - 0.12 * (pebble - 0.8) - 0.10 * np.clip(0.4 - creases, 0, None) \
        + 0.06 * _noise(rng, n, n / 5)


def _carpet(rng, n):
    pile = _noise(rng, n, 0.8)
    return 1.0 + 0.16 * pile + 0.07 * _noise(rng, n, 6.0) + 0.06 * _noise(rng, n, n / 6)


def _tiles(rng, n):
    count = 2  # 2 x 2 tiles per texture repeat
    size = n // count
    y, x = np.mgrid[0:n, 0:n]
    tile = (y // size) * count + x // size
    m = 1.0 + rng.uniform(-0.05, 0.05, count * count)[tile] + 0.025 * _noise(rng, n, 3.0)
    grout = max(2, n // 64)
    edge = ((y % size) < grout // 2) | ((y % size) >= size - (grout + 1) // 2) \
        | ((x % size) < grout // 2) | ((x % size) >= size - (grout + 1) // 2)
    m[edge] = 0.62
    return m


def _stone(rng, n):
    m = 1.0 + 0.07 * _noise(rng, n, n / 12) + 0.09 * _noise(rng, n, 1.0)
    specks = rng.random((n, n))
    m[specks < 0.05] *= 0.55
    m[specks > 0.97] *= 1.3
    vein = np.abs(np.sin(2 * np.pi * (np.arange(n)[None, :] / n
                                       + 0.35 * _noise(rng, n, n / 8))))
    return m * (1.0 - 0.18 * np.clip(0.06 - vein, 0, None) / 0.06)


def _plaster(rng, n):
    return 1.0 + 0.035 * _noise(rng, n, n / 10) + 0.02 * _noise(rng, n, 1.5)


def _metal(rng, n):
    brush = _noise(rng, n, 0.6, stretch=80.0)
    sheen = np.cos(2 * np.pi * np.arange(n)[:, None] / n + rng.uniform(0, 2 * np.pi))
    return 1.0 + 0.08 * brush + 0.05 * sheen


def _plastic(rng, n):
    return 1.0 + 0.025 * _noise(rng, n, 1.0) + 0.02 * _noise(rng, n, n / 8)


def _ceramic(rng, n):
    glaze = _noise(rng, n, n / 6)
    return 1.0 + 0.06 * glaze + 0.05 * np.clip(glaze - 1.2, 0, None) + 0.012 * _noise(rng, n, 1)


def _paper(rng, n):
    fibres = _noise(rng, n, 0.7, stretch=5.0)
    lines = np.ones((n, n))
    lines[(np.arange(n) % max(4, n // 24)) == 0] = 0.9  # ruled / page-edge lines along u
    return lines * (1.0 + 0.04 * fibres + 0.03 * _noise(rng, n, n / 8))


def _foliage(rng, n):
    m = 0.45 + 0.08 * _noise(rng, n, 3.0)  # shadow between the leaves
    big = np.zeros((3 * n, 3 * n))
    for _ in range(60):
        centre = rng.uniform(0, n, 2)
        length, width = rng.uniform(n / 14, n / 7), rng.uniform(n / 40, n / 22)
        angle = rng.uniform(0, 180)
        shade = rng.uniform(0.85, 1.45)
        for dy in (0, n, 2 * n):  # drawn in all nine copies so the tile wraps
            for dx in (0, n, 2 * n):
                cv2.ellipse(big, (int(centre[0] + dx), int(centre[1] + dy)),
                            (int(length), int(width)), angle, 0, 360, shade, -1)
    leaves = big[n:2 * n, n:2 * n]
    vein = 0.9 + 0.1 * np.abs(np.tanh(3 * _noise(rng, n, 1.5)))
    return np.where(leaves > 0, leaves * vein, m)


_GENERATORS = {
    "wood": _wood, "fabric": _fabric, "leather": _leather, "carpet": _carpet,
    "tiles": _tiles, "stone": _stone, "plaster": _plaster, "metal": _metal,
    "plastic": _plastic, "ceramic": _ceramic, "paper": _paper, "foliage": _foliage,
}


def _check(material: str, rgb, size: int) -> tuple[float, float, float]:
    if material not in _GENERATORS:
        textured = sorted(set(MATERIAL_TILE_M) - {FLAT})
        raise SceneError(f"no texture for material {material!r}; expected one of {textured}")
    try:
        color = tuple(float(c) for c in rgb)
    except (TypeError, ValueError):
        raise SceneError(f"texture colour {rgb!r} must be three numbers in [0, 1]")
    if len(color) != 3 or not all(0.0 <= c <= 1.0 for c in color):
        raise SceneError(f"texture colour {rgb!r} must be three numbers in [0, 1]")
    if not (isinstance(size, int) and 8 <= size <= 4096):
        raise SceneError(f"texture size {size!r} must be an integer from 8 to 4096 pixels")
    return color


def texture_image(material: str, rgb, seed: int, size: int = TEXTURE_PX) -> np.ndarray:
    """The (size, size, 3) uint8 RGB tile of `material` around base colour `rgb` (floats in
    [0, 1]); rows run along v, columns along u. The pattern depends on (material, seed)
    only; after clipping, its mean is shifted back onto the base colour."""
    rgb, seed = _canonical(_check(material, rgb, size), seed)
    color = np.array(rgb)
    rng = np.random.default_rng([seed, zlib.crc32(material.encode())])
    pattern = _GENERATORS[material](rng, size)
    pattern = pattern / pattern.mean()
    image = np.clip(pattern[..., None] * color * 255.0, 0, 255)
    for _ in range(6):  # clipping moves the mean: shift it back (bright colours need a few)
        image = np.clip(image + (color * 255.0 - image.mean(axis=(0, 1))), 0, 255)
    return np.rint(image).astype(np.uint8)


def _canonical(rgb, seed: int) -> tuple[tuple[float, ...], int]:
    """Colours to the nearest 1/32 and seeds to one of `PATTERN_SEEDS` patterns, so the
    cache stays bounded however many scenes are sampled (a step of 1/32 is about 8 grey
    levels; the palettes' own jitter is wider)."""
    return tuple(round(float(c) * 32) / 32 for c in rgb), int(seed) % PATTERN_SEEDS


def _key(material: str, rgb, seed: int, size: int) -> tuple:
    return (GENERATOR_REVISION, material, *_canonical(rgb, seed), int(size))


def texture_path(material: str, rgb, seed: int, size: int = TEXTURE_PX) -> Path:
    """The cached PNG of `texture_image(material, rgb, seed, size)`, made if missing.

    Written through a temporary file and a rename, so two processes making the same
    texture at once both leave one whole file; a process asks the disk once per texture."""
    key = _key(material, rgb, seed, size)
    cached = _MEMO.get(key)
    if cached is not None:
        return cached
    digest = hashlib.sha256(repr(key).encode()).hexdigest()[:20]
    path = texture_dir() / f"{material}-{digest}.png"
    if not path.is_file():
        write_png(path, texture_image(material, rgb, seed, size))
        logger.debug("made texture %s", path.name)
    _MEMO[key] = path
    return path
