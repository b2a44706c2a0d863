"""Step B, find objects of interest: the `Detector` and `Segmenter` interfaces and their
offline defaults.

A detector returns `Detection`s of our object and receptacle categories. The built-in ones
read what is known about the source image rather than its pixels: the simulator's render
labels (`LabelDetector`) and a COCO instances file (`CocoAnnotations`); they say so with
``sees_pixels = False``, and the filter then re-detects with an appearance matcher
(`filter.AppearanceMatcher`). An open-vocabulary detector (Detic, OWL-ViT, ...) plugs in by
implementing `detect` on the pixels with ``sees_pixels = True``; the filter then re-runs it
on the inpainted image, as the paper does.
"""

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from pycocotools import mask as rle_codec

from sp_drake.data.inpaint.categories import map_name
from sp_drake.errors import DatasetError
from sp_drake.sim.truth.labels import decode_label, encode_label
from sp_drake.vocabulary import OBJECT_CATEGORIES

log = logging.getLogger(__name__)


@dataclass
class Detection:
    """One instance: our category, its bool H x W mask, an id unique in the image (a render
    label, so the id says what the instance is) and the detector's confidence."""

    category: str
    mask: np.ndarray
    instance_id: int
    score: float = 1.0

    @property
    def is_object(self) -> bool:
        return self.category in OBJECT_CATEGORIES


class Detector(Protocol):
    name: str
    sees_pixels: bool  # True: detect() looks at `image`, so the filter can re-run it

    def detect(self, image: np.ndarray, loaded) -> list[Detection]:
        """Instances in `image` (H x W x 3 uint8 RGB); `loaded` is the source image as
        loaded (`sources.LoadedImage`: its file, and in sim its render labels)."""


class Segmenter(Protocol):
    """Refines detections into fine masks (the paper prompts SAM with each box centre)."""

    name: str

    def segment(self, image: np.ndarray, detections: list[Detection]) -> list[Detection]: ...


class PassThroughSegmenter:
    """Keeps the detector's masks (render labels and COCO polygons are already fine)."""

    name = "pass-through"

    def segment(self, image: np.ndarray, detections: list[Detection]) -> list[Detection]:
        return detections


def detections_from_labels(labels: np.ndarray) -> list[Detection]:
    """Every object and receptacle instance of a render-label image."""
    out = []
    for label in np.unique(labels):
        info = decode_label(label)
        if info.role in ("object", "receptacle"):
            out.append(Detection(info.category, labels == label, int(label)))
    return out


class LabelDetector:
    """The simulator as detector: the instances of the with-object render's labels
    (`loaded.labels`, rendered together with the image)."""

    name = "sim-labels"
    sees_pixels = False

    def detect(self, image: np.ndarray, loaded) -> list[Detection]:
        return detections_from_labels(loaded.labels)


def _annotation_mask(ann: dict, h: int, w: int) -> np.ndarray:
    seg = ann.get("segmentation")
    if not seg:  # boxes only: a box mask, for a point-prompted segmenter to refine
        x, y, bw, bh = (int(round(v)) for v in ann["bbox"])
        mask = np.zeros((h, w), bool)
        mask[max(0, y):y + bh, max(0, x):x + bw] = True
        return mask
    if isinstance(seg, list):  # polygons
        rle = rle_codec.merge(rle_codec.frPyObjects(seg, h, w))
    elif isinstance(seg.get("counts"), list):  # uncompressed RLE
        rle = rle_codec.frPyObjects(seg, h, w)
    else:
        rle = {"size": seg["size"], "counts": seg["counts"].encode("ascii")
               if isinstance(seg["counts"], str) else seg["counts"]}
    return rle_codec.decode(rle).astype(bool)


class CocoAnnotations:
    """A COCO instances JSON as detector: the annotations of the image whose `file_name`
    is the source's path. Class names map through `categories.map_name`; unmapped classes
    and crowd regions (not single instances) are ignored."""

    name = "coco-annotations"
    sees_pixels = False

    def __init__(self, by_file: dict[str, tuple[dict, list[dict]]], path: str = ""):
        self._by_file = by_file
        self.path = path

    @classmethod
    def load(cls, path) -> "CocoAnnotations":
        try:
            data = json.loads(Path(path).read_text())
            names = {c["id"]: c["name"] for c in data["categories"]}
            images = {im["id"]: im for im in data["images"]}
            by_file = {im["file_name"]: (im, []) for im in images.values()}
            for ann in data["annotations"]:
                category = map_name(names[ann["category_id"]])
                if category and not ann.get("iscrowd", 0):
                    by_file[images[ann["image_id"]]["file_name"]][1].append(
                        {**ann, "our_category": category})
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise DatasetError(f"annotations {path}: not a readable COCO instances file "
                               f"({type(e).__name__}: {e})") from None
        log.info("%s: %d images, %d annotations of our categories", path, len(by_file),
                 sum(len(a) for _, a in by_file.values()))
        return cls(by_file, str(path))

    def _entry(self, file_name: str) -> tuple[dict, list[dict]]:
        """By the path relative to the image folder, else by the bare file name."""
        return self._by_file.get(file_name) or self._by_file.get(Path(file_name).name,
                                                                 ({}, []))

    def subset(self, file_names) -> "CocoAnnotations":
        """Only these images' annotations (what a worker process is sent)."""
        return CocoAnnotations({f: self._entry(f) for f in file_names}, self.path)

    def detect(self, image: np.ndarray, loaded) -> list[Detection]:
        path = loaded.source.path
        info, anns = self._entry(path)
        h, w = image.shape[:2]
        if info and (info.get("height", h), info.get("width", w)) != (h, w):
            raise DatasetError(f"{self.path}: {path} is {info['width']}x"
                               f"{info['height']} in the annotations but {w}x{h} on disk")
        counts: dict[str, int] = {}
        out = []
        for ann in anns:
            c = ann["our_category"]
            counts[c] = counts.get(c, 0) + 1
            mask = _annotation_mask(ann, h, w)
            if mask.any():
                out.append(Detection(c, mask, encode_label(c, counts[c]),
                                     float(ann.get("score", 1.0))))
        return out

