"""Study images from a folder of plain photos: the methods run on them.

Photos have no ground truth, so only the methods that need none can run on them. Every
(photo, object) pair is a possible item; the seed picks which become the study.
"""

from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from sp_drake.errors import ConfigError, ImageError
from sp_drake.image_io import read_rgb
from sp_drake.study.make import StudyImage, check_available
from sp_drake.vocabulary import OBJECT_CATEGORIES

PHOTO_METHODS = ("clip-unet", "random", "center", "vlm")
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".webp")
MAX_SIDE = 640  # large photos are shrunk: the page shows several side by side


def _method_options(name: str, *, seed: int, checkpoint) -> dict:
    if name == "random":
        return {"seed": seed}
    if name == "clip-unet":
        return {"checkpoint": checkpoint}
    return {}


def _shrink(rgb: np.ndarray) -> np.ndarray:
    h, w = rgb.shape[:2]
    scale = MAX_SIDE / max(h, w)
    if scale >= 1:
        return rgb
    return cv2.resize(rgb, (round(w * scale), round(h * scale)), interpolation=cv2.INTER_AREA)


def images_from_photos(folder, *, methods: list[str], images: int, seed: int,
                       objects: list[str] | None = None, checkpoint=None,
                       progress: bool = False) -> tuple[list[StudyImage], list[str], dict]:
    """Pick `images` (photo, object) pairs (seeded) and predict each with every method.
    Returns the images, the method labels and the sources record for the key."""
    from sp_drake.perception.methods import make_method

    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError(f"--images-dir {folder}: no such folder")
    unfit = [m for m in methods if m not in PHOTO_METHODS]
    if unfit:
        raise ConfigError(f"{', '.join(unfit)}: need simulator ground truth and cannot run on "
                          f"plain photos (use --reports); photo methods: "
                          f"{', '.join(PHOTO_METHODS)}")
    photos = sorted(p for p in folder.iterdir() if p.suffix.lower() in PHOTO_SUFFIXES)
    if not photos:
        raise ConfigError(f"--images-dir {folder}: no photos ({', '.join(PHOTO_SUFFIXES)})")
    objects = list(objects or OBJECT_CATEGORIES)
    pairs = [(p, o) for p in photos for o in objects]
    check_available(len(pairs), images)
    chosen = sorted(np.random.default_rng(seed).choice(len(pairs), images, replace=False))
    options = {m: _method_options(m, seed=seed, checkpoint=checkpoint) for m in methods}
    built = {m: make_method(m, **options[m]) for m in methods}
    out = []
    for i in tqdm(chosen, desc="study: predict", disable=not progress, unit="img"):
        photo, object_name = pairs[i]
        rgb = _shrink(read_rgb(photo))
        masks = {}
        for name, method in built.items():
            prob = np.asarray(method.predict(rgb, object_name))
            if prob.shape != rgb.shape[:2]:
                raise ImageError(f"{name}: predicted a {prob.shape} map for {photo} of size "
                                 f"{rgb.shape[:2]}")
            masks[name] = prob > 0.5
        out.append(StudyImage(photo.name, object_name, rgb, masks))
    sources = {"from": "photos", "folder": str(folder), "objects": objects,
               "methods": {m: {"method": m,
                               "options": {k: str(v) for k, v in options[m].items()}}
                           for m in methods}}
    return out, list(methods), sources
