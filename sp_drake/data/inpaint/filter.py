"""Step D, filter: is a removed object still there after inpainting?

The paper re-runs its detector on the inpainted image and discards the result when any
detection overlaps an original instance with IoU > 0.9 (a failed inpainting leaves the
object where it was). We check every removed instance (target and distractors) against
the re-detections of its category. Detectors that read annotations rather than pixels
cannot re-detect, so a re-detector of the original instances stands in:
`FeatureMatcher` (the default) finds an instance again where the frozen ImageNet features
inside its mask still look as they did; `AppearanceMatcher` where its pixels still match
within a colour tolerance (which a smoothing inpainter defeats even when the object stays).
In the simulator the truth is known (the object-free render), which `remaining_fraction`
uses to count the removals that really failed, so the filter's catch rate can be reported.
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch
import torch.nn.functional as F

from sp_drake.data.inpaint.detectors import Detection

IOU_THRESHOLD = 0.9
COLOUR_TOLERANCE = 12  # max channel difference (0-255) for a pixel to look unchanged
REDETECTORS = ("features", "appearance")
# The mean feature cosine inside a mask above which the object is still there; chosen, with
# the feature level, on a sim build of train scenes against the truth (scripts/calibrate_filter.py).
FEATURE_SIMILARITY = 0.48


class AppearanceMatcher:
    """A detector for the original instances only: in a new image, instance k is detected
    where its pixels are within `tolerance` of the original image."""

    name = "appearance-matcher"
    sees_pixels = True

    def __init__(self, original: np.ndarray, instances: list[Detection],
                 tolerance: int = COLOUR_TOLERANCE):
        self.original = original.astype(np.int16)
        self.instances = instances
        self.tolerance = tolerance

    def detect(self, image: np.ndarray, loaded=None) -> list[Detection]:
        same = np.abs(image.astype(np.int16) - self.original).max(-1) <= self.tolerance
        found = [Detection(d.category, d.mask & same, d.instance_id) for d in self.instances]
        return [d for d in found if d.mask.any()]


FEATURE_LEVEL = 2  # EfficientNet-Lite0 stage: 0..3 at strides 4, 8, 16, 32


@lru_cache(maxsize=1)
def _lite0() -> torch.nn.Module:
    from sp_drake.perception.encoders import EfficientNetLiteEncoder

    return EfficientNetLiteEncoder("efficientnet-lite0").eval()


def lite0_features(image: np.ndarray) -> list[torch.Tensor]:
    """Unit-length ImageNet EfficientNet-Lite0 feature vectors of an RGB uint8 image at
    its four levels, (C, H/s, W/s) for s = 4, 8, 16, 32."""
    x = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)[None].float() / 255.0
    with torch.inference_mode():
        return [F.normalize(f[0], dim=0) for f in _lite0()(x)]


def mask_similarity(before: torch.Tensor, after: torch.Tensor, mask: np.ndarray) -> float:
    """The cosine between two unit feature maps (C, h, w), averaged over the feature cells
    of the H x W bool `mask` (weighted by how much of each cell it covers)."""
    cosine = (before * after).sum(0)
    weight = F.adaptive_avg_pool2d(torch.from_numpy(mask[None, None].astype(np.float32)),
                                   cosine.shape)[0, 0]
    return float((weight * cosine).sum() / weight.sum()) if weight.sum() > 0 else 0.0


class FeatureMatcher:
    """A detector for the original instances only: in a new image, instance k is detected
    (at its original mask) when its `mask_similarity` at feature `level` is over
    `similarity`. Level 2 (stride 16) told failed removals from good ones best on the
    train-scene build; shallower levels see texture, which any inpainting changes.
    `scores` keeps each instance's similarity at every level after each `detect`."""

    name = "feature-matcher"
    sees_pixels = True

    def __init__(self, original: np.ndarray, instances: list[Detection],
                 similarity: float = FEATURE_SIMILARITY, level: int = FEATURE_LEVEL):
        self.original = lite0_features(original)
        self.instances = instances
        self.similarity, self.level = similarity, level
        self.scores: dict[int, list[float]] = {}

    def detect(self, image: np.ndarray, loaded=None) -> list[Detection]:
        features = lite0_features(image)
        self.scores = {d.instance_id: [round(mask_similarity(a, b, d.mask), 4)
                                       for a, b in zip(self.original, features)]
                       for d in self.instances}
        return [d for d in self.instances
                if self.scores[d.instance_id][self.level] > self.similarity]


def redetector(kind: str, original: np.ndarray, instances: list[Detection],
               similarity: float = FEATURE_SIMILARITY):
    """The stand-in re-detector `kind` (one of REDETECTORS) for `instances` of `original`."""
    if kind == "features":
        return FeatureMatcher(original, instances, similarity)
    return AppearanceMatcher(original, instances)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 0.0


@dataclass(frozen=True)
class FilterResult:
    passed: bool
    worst_iou: float  # the largest IoU of a re-detection with a removed instance
    instance: int  # that removed instance's id (0 when nothing was re-detected)


def check_removal(removed: list[Detection], redetections: list[Detection],
                  threshold: float = IOU_THRESHOLD) -> FilterResult:
    """Fail when a re-detection of a removed instance's category overlaps it with
    IoU > `threshold`."""
    worst, which = 0.0, 0
    for r in removed:
        for d in redetections:
            if d.category == r.category:
                v = iou(r.mask, d.mask)
                if v > worst:
                    worst, which = v, r.instance_id
    return FilterResult(passed=worst <= threshold, worst_iou=round(worst, 4), instance=which)


def remaining_fraction(inpainted: np.ndarray, with_object: np.ndarray, free: np.ndarray,
                       mask: np.ndarray, min_change: int = 2 * COLOUR_TOLERANCE) -> float:
    """Of the pixels of `mask` where the object visibly differs from the true background
    (`free`), the fraction at which the inpainting is still closer to the object."""
    a, o, f = (x.astype(np.int16) for x in (inpainted, with_object, free))
    visible = mask & (np.abs(o - f).max(-1) > min_change)
    if not visible.any():
        return 0.0
    closer = np.abs(a - o).sum(-1) < np.abs(a - f).sum(-1)
    return float(closer[visible].mean())
