"""Write a study folder from images with one predicted mask per method.

Every mask is drawn in the same neutral style, the candidates of each item are shuffled by
the seed and named by letters, so nothing a participant sees tells one method from another.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sp_drake.errors import ConfigError, ImageError
from sp_drake.files import atomic_write_bytes, atomic_write_text
from sp_drake.overlay import overlay
from sp_drake.study.layout import (FORMAT, IMAGE_NAME, ITEMS_FILE, KEY_FILE, MEDIA_DIR,
                                   VERSION, Study, load_study)

NEUTRAL_COLOR = (40, 220, 40)
JPEG_QUALITY = 90


@dataclass
class StudyImage:
    """One image to be ranked: where it came from, the object, and each method's mask."""

    source: str  # a dataset sample id or a photo's file name
    object_name: str
    rgb: np.ndarray  # H x W x 3 uint8
    masks: dict[str, np.ndarray]  # method label -> bool H x W


def write_jpeg(path, rgb: np.ndarray) -> Path:
    """JPEG keeps a 400-image study small enough to copy to a lab machine."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise ImageError(f"JPEG encoding failed for {path}")
    return atomic_write_bytes(path, buf.tobytes())


def check_sizes(images: int, per_participant: int) -> None:
    if images < 1 or per_participant < 1:
        raise ConfigError(f"need --images >= 1 and --per-participant >= 1, got {images} "
                          f"and {per_participant}")
    if per_participant > images:
        raise ConfigError(f"--per-participant {per_participant} is more than the study's "
                          f"{images} images")


def check_available(n_available: int, images: int) -> None:
    if images > n_available:
        raise ConfigError(f"asked for {images} images but only {n_available} are available")


def check_out_folder(out) -> Path:
    """A study is written into a new or empty folder only, so no answers are overwritten."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(f"{out}: exists and is not an empty folder; a study is written "
                          "into a new folder (this keeps an earlier study and its answers)")
    return out


def write_study(images: list[StudyImage], out, *, methods: list[str], sources: dict,
                per_participant: int, seed: int) -> Study:
    """Write media/, key.json, then items.json last (a folder without it is no study)."""
    out = check_out_folder(out)
    check_sizes(len(images), per_participant)
    if len(methods) < 2 or len(set(methods)) != len(methods):
        raise ConfigError(f"a study needs at least two methods with distinct names, "
                          f"got {methods}")
    rng = np.random.default_rng(seed)
    letters = [chr(ord("A") + i) for i in range(len(methods))]
    items, key_items = [], {}
    for n, image in enumerate(images, start=1):
        item_id = f"i{n:04d}"
        order = [methods[i] for i in rng.permutation(len(methods))]
        folder = out / MEDIA_DIR / item_id
        write_jpeg(folder / IMAGE_NAME, image.rgb)
        for letter, label in zip(letters, order):
            write_jpeg(folder / f"{letter}.jpg",
                       overlay(image.rgb, image.masks[label], color=NEUTRAL_COLOR))
        items.append({"id": item_id, "object": image.object_name, "candidates": letters})
        key_items[item_id] = {"source": image.source, "object": image.object_name,
                              "candidates": dict(zip(letters, order))}
    key = {"format": FORMAT, "version": VERSION, "methods": list(methods),
           "sources": sources, "items": key_items}
    atomic_write_text(out / KEY_FILE, json.dumps(key, indent=2) + "\n")
    atomic_write_text(out / ITEMS_FILE, json.dumps(
        {"format": FORMAT, "version": VERSION, "per_participant": per_participant,
         "seed": seed, "items": items}, indent=2) + "\n")
    return load_study(out)
