"""The Prior+Detector baseline: receptacles an LLM says the object goes on, found by a detector.

The receptacle list is the paper's "LLM prior" table (deliberately not the evaluation
table), mapped onto the receptacle kinds the simulator builds; names it cannot build
("window sill", "balcony", rooms for the trash can, ...) are dropped, so a category
with none left predicts nothing. The paper unites the masks of all detected valid
receptacles (`keep="all"`); the official code keeps only the largest (`keep="largest"`).
"""

import logging

import numpy as np

from sp_drake.errors import CategoryError, ConfigError
from sp_drake.perception.detector import Detector, SegmentationDetector
from sp_drake.perception.sp_method import check_inputs
from sp_drake.vocabulary import LLM_PRIOR_RECEPTACLES, canonical_receptacle, check_object_category

log = logging.getLogger(__name__)

KEEP = ("all", "largest")


def prior_receptacles(category: str) -> tuple[str, ...]:
    """Simulator receptacle kinds of the LLM-prior table for `category`, in table order."""
    kinds = []
    for name in LLM_PRIOR_RECEPTACLES[check_object_category(category)]:
        try:
            kinds.append(canonical_receptacle(name))
        except CategoryError:
            log.debug("prior receptacle %r of %r has no simulator kind; dropped", name, category)
    return tuple(dict.fromkeys(kinds))


class PriorDetectorMethod:
    """Masks of the prior table's receptacles that `detector` finds with score >= min_score."""

    name = "prior-detector"

    def __init__(self, *, detector: Detector | None = None, keep: str = "all",
                 min_score: float = 0.0):
        if keep not in KEEP:
            raise ConfigError(f"prior-detector keep={keep!r}: expected one of {', '.join(KEEP)}")
        self.detector = detector if detector is not None else SegmentationDetector()
        self.keep, self.min_score = keep, float(min_score)

    def predict(self, image, category: str, **context) -> np.ndarray:
        image, category = check_inputs(image, category)
        out = np.zeros(image.shape[:2], bool)
        names = prior_receptacles(category)
        if not names:
            return out.astype(np.float32)
        masks = [d.mask for d in self.detector.detect(image, names, **context)
                 if d.score >= self.min_score and d.name in names]
        if self.keep == "largest" and masks:
            masks = [max(masks, key=lambda m: int(m.sum()))]
        for mask in masks:
            out |= mask
        return out.astype(np.float32)

    def config(self) -> dict:
        return {"method": self.name, "keep": self.keep, "min_score": self.min_score,
                **self.detector.config()}
