"""Run an SP method over dataset samples and score every image (paper Table 1 figures).

Per image, the binarised prediction is scored three times with `metrics.score_regions`:
against the target regions (TrP = precision, and target recall), against the
receptacle-surface instance map (RSP / RSR) and against the whole receptacles (receptacle
precision / recall). Floor objects (the trash can) have no valid receptacle, so they are
left out of the receptacle figures. In `mode="official"` the authors' code also masks the
prediction with its own upward-surface estimate before RSP / RSR; that step is not
reproduced here: both modes score the raw prediction against our surface map.
"""

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from sp_drake.errors import ImageError
from sp_drake.metrics import RegionScore, score_regions, summarize
from sp_drake.vocabulary import FLOOR_OBJECTS

log = logging.getLogger(__name__)

# Report name -> (which ground truth, which ratio).
FIGURES: dict[str, tuple[str, str]] = {
    "TrP": ("target", "precision"),
    "RSP": ("surfaces", "precision"),
    "RSR": ("surfaces", "recall"),
    "target recall": ("target", "recall"),
    "receptacle precision": ("receptacles", "precision"),
    "receptacle recall": ("receptacles", "recall"),
}


@dataclass(frozen=True)
class ImageResult:
    sample_id: str
    category: str
    target: RegionScore
    surfaces: RegionScore | None  # None for floor objects
    receptacles: RegionScore | None
    seconds: float  # the method's prediction time


@dataclass
class Example:
    """One image kept for the qualitative figure."""

    sample_id: str
    category: str
    rgb: np.ndarray
    target: np.ndarray
    surfaces: np.ndarray
    prediction: np.ndarray  # bool


@dataclass
class Evaluation:
    method: str
    mode: str
    threshold: float
    results: list[ImageResult] = field(default_factory=list)
    examples: list[Example] = field(default_factory=list)

    def figures(self, results=None, *, seed: int = 0, n_resamples: int = 1000) -> dict:
        """Each figure's mean over the images where it is defined, that count, and a
        seeded 95% bootstrap interval."""
        results = self.results if results is None else results
        out = {}
        for name, (truth, ratio) in FIGURES.items():
            scores = [getattr(r, truth) for r in results if getattr(r, truth) is not None]
            out[name] = summarize(scores, seed=seed, n_resamples=n_resamples)[ratio]
        return out

    def per_category(self, *, seed: int = 0, n_resamples: int = 1000) -> dict[str, dict]:
        categories = sorted({r.category for r in self.results})
        return {c: {"images": sum(r.category == c for r in self.results),
                    **self.figures([r for r in self.results if r.category == c],
                                   seed=seed, n_resamples=n_resamples)}
                for c in categories}


def score_sample(prediction: np.ndarray, sample, *, mode: str = "paper",
                 threshold: float = 0.5, seconds: float = 0.0) -> ImageResult:
    """Score one prediction against a sample's three ground-truth maps."""
    floor = sample.category in FLOOR_OBJECTS
    return ImageResult(
        sample_id=str(sample.sample_id), category=sample.category,
        target=score_regions(prediction, sample.target, threshold, mode),
        surfaces=None if floor else score_regions(prediction, sample.surfaces, threshold, mode),
        receptacles=None if floor else score_regions(prediction, sample.receptacles,
                                                     threshold, mode),
        seconds=seconds)


def evaluate(method, samples, *, mode: str = "paper", threshold: float = 0.5,
             n_examples: int = 8, progress: bool = False) -> Evaluation:
    """Predict and score every sample (objects with `sample_id, category, rgb, target,
    receptacles, surfaces, labels, depth, intrinsics`); keep the first `n_examples`
    for the qualitative figure."""
    evaluation = Evaluation(method=method.name, mode=mode, threshold=threshold)
    for sample in tqdm(samples, desc=f"eval {method.name}", disable=not progress, unit="img"):
        t0 = time.perf_counter()
        prob = method.predict(sample.rgb, sample.category, target=sample.target,
                              labels=sample.labels, depth=sample.depth,
                              intrinsics=sample.intrinsics)
        seconds = time.perf_counter() - t0
        prob = np.asarray(prob)
        if prob.shape != sample.rgb.shape[:2]:
            raise ImageError(f"{method.name} predicted a {prob.shape} map for sample "
                             f"{sample.sample_id} of size {sample.rgb.shape[:2]}")
        evaluation.results.append(score_sample(prob, sample, mode=mode, threshold=threshold,
                                               seconds=seconds))
        if len(evaluation.examples) < n_examples:
            evaluation.examples.append(Example(str(sample.sample_id), sample.category,
                                               sample.rgb, sample.target, sample.surfaces,
                                               prob > 0.5))
    log.info("%s: scored %d images (%s mode)", method.name, len(evaluation.results), mode)
    return evaluation
