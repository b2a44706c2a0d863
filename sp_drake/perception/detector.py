"""Open-vocabulary detector interface, and a simulated detector built on render labels.

The Prior+Detector baseline asks a detector for receptacle names. Real ones (Detic,
OWL-ViT, Grounded-SAM) need weights this project cannot fetch, so the default detector
reads the simulator's segmentation and degrades it on purpose — misses, spurious masks,
eroded or dilated outlines, all seeded — to show how detector quality moves the figures.
A real detector plugs in by implementing `Detector`.
"""

from dataclasses import asdict, dataclass
from typing import NamedTuple, Protocol

import cv2
import numpy as np

from sp_drake.errors import ConfigError
from sp_drake.perception.sp_method import context_map, image_seed
from sp_drake.sim.truth.labels import decode_label


class Detection(NamedTuple):
    name: str  # the asked-for name this mask was reported as
    mask: np.ndarray  # bool H x W
    score: float


class Detector(Protocol):
    def detect(self, image: np.ndarray, names, **context) -> list[Detection]:
        """Masks of the instances of `names` visible in the RGB `image`."""

    def config(self) -> dict:
        """What a report records about the detector."""


@dataclass(frozen=True)
class DetectorRealism:
    """How far the simulated detector is from the simulator's perfect segmentation."""

    miss_rate: float = 0.0  # probability that a visible instance goes undetected
    false_positive_rate: float = 0.0  # per asked name: probability of one spurious mask
    blob_fraction: float = 0.5  # share of spurious masks that are random blobs, not instances
    mask_px: int = 0  # dilate (> 0) or erode (< 0) every mask by this many pixels
    mask_px_jitter: int = 0  # plus a uniform random extra in [-jitter, jitter] per mask
    min_pixels: int = 0  # instances with fewer visible pixels are never detected
    min_score: float = 1.0  # scores are uniform in [min_score, 1]

    def check(self) -> "DetectorRealism":
        for field in ("miss_rate", "false_positive_rate", "blob_fraction", "min_score"):
            if not 0.0 <= getattr(self, field) <= 1.0:
                raise ConfigError(f"detector {field}={getattr(self, field)}: expected 0..1")
        if self.mask_px_jitter < 0 or self.min_pixels < 0:
            raise ConfigError("detector mask_px_jitter and min_pixels must be >= 0")
        return self

    @staticmethod
    def perfect() -> "DetectorRealism":
        return DetectorRealism()

    @staticmethod
    def realistic() -> "DetectorRealism":
        """Roughly a good open-vocabulary detector on clean indoor renders: one instance
        in five missed, occasional spurious masks, outlines off by a few pixels."""
        return DetectorRealism(miss_rate=0.2, false_positive_rate=0.15, mask_px_jitter=3,
                               min_pixels=200, min_score=0.3)


REALISM_PRESETS = {"perfect": DetectorRealism.perfect, "realistic": DetectorRealism.realistic}


def realism_preset(name: str) -> DetectorRealism:
    if name not in REALISM_PRESETS:
        raise ConfigError(f"detector preset {name!r}: expected one of {', '.join(REALISM_PRESETS)}")
    return REALISM_PRESETS[name]()


def _resize_mask(mask: np.ndarray, px: int) -> np.ndarray:
    if px == 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * abs(px) + 1, 2 * abs(px) + 1))
    op = cv2.dilate if px > 0 else cv2.erode
    return op(mask.view(np.uint8), kernel).astype(bool)


def _random_blob(rng: np.random.Generator, shape) -> np.ndarray:
    """A filled ellipse covering 1-5% of the image at a random place."""
    h, w = shape
    area = rng.uniform(0.01, 0.05) * h * w
    a = np.sqrt(area / np.pi * rng.uniform(0.5, 2.0))
    blob = np.zeros(shape, np.uint8)
    cv2.ellipse(blob, (int(rng.integers(0, w)), int(rng.integers(0, h))),
                (max(1, round(a)), max(1, round(area / (np.pi * a)))),
                float(rng.uniform(0, 180)), 0, 360, 1, -1)
    return blob.astype(bool)


class SegmentationDetector:
    """Detects receptacles from the render `labels` in the context, with `realism`.
    Seeded by `seed` and the image, so results do not depend on evaluation order."""

    def __init__(self, realism: DetectorRealism | None = None, *, seed: int = 0):
        self.realism = (realism or DetectorRealism()).check()
        self.seed = int(seed)

    def detect(self, image, names, **context) -> list[Detection]:
        image = np.asarray(image)
        labels = context_map(context, "labels", image.shape[:2], method="segmentation detector")
        names = list(dict.fromkeys(names))
        rng = image_seed(self.seed, image, "|".join(names))
        r = self.realism
        values, counts = np.unique(labels, return_counts=True)
        present = [(decode_label(v), int(n)) for v, n in zip(values, counts)]
        present = [(info, n) for info, n in present if info.role != "background"]
        detections = []
        for info, n in present:
            if info.category in names and n >= r.min_pixels and rng.random() >= r.miss_rate:
                detections.append((info.category, labels == info.label))
        others = [info.label for info, _ in present if info.category not in names]
        for name in names:
            if rng.random() < r.false_positive_rate:
                if others and rng.random() >= r.blob_fraction:
                    detections.append((name, labels == others[rng.integers(len(others))]))
                else:
                    detections.append((name, _random_blob(rng, labels.shape)))
        out = []
        for name, mask in detections:
            px = r.mask_px + (int(rng.integers(-r.mask_px_jitter, r.mask_px_jitter + 1))
                              if r.mask_px_jitter else 0)
            mask = _resize_mask(mask, px)
            if mask.any():
                out.append(Detection(name, mask, float(rng.uniform(r.min_score, 1.0))))
        return out

    def config(self) -> dict:
        return {"detector": "segmentation", "seed": self.seed, **asdict(self.realism)}
