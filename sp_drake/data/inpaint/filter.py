"""Step D, filter: is a removed object still there after inpainting?

The paper re-runs its detector on the inpainted image and discards the result when any
detection overlaps an original instance with IoU > 0.9 (a failed inpainting leaves the
object where it was). We check every removed instance (target and distractors) against
the re-detections of its category. Detectors that read annotations rather than pixels
cannot re-detect, so `AppearanceMatcher` stands in: an original instance is found again at
the pixels that still look as they did. In the simulator the truth is known (the
object-free render), which `remaining_fraction` uses to count the removals that really
failed, so the filter's catch rate can be reported.
"""

from dataclasses import dataclass

import numpy as np

from sp_drake.data.inpaint.detectors import Detection

IOU_THRESHOLD = 0.9
COLOUR_TOLERANCE = 12  # max channel difference (0-255) for a pixel to look unchanged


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
