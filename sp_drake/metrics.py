"""The paper's region metrics (IoP hits, per-image precision / recall) and dataset summaries.

Paper definition (`mode="paper"`, the default): binarise the prediction (prob > 0.5); the
predicted regions are its 8-connected components. A predicted region p hits GT region r_i
when IoP(p, r_i) = |p & r_i| / |p| >= T. TP = GT regions hit by at least one predicted
region (several hits on one region count once); FP = predicted regions that hit no GT
region; FN = K - TP. Precision = TP / (TP + FP), NaN with no predicted region; recall =
TP / (TP + FN), NaN with no GT region.

`mode="official"` reproduces what the authors' released evaluation code computes, which
differs from the paper's text:
- a predicted component is skipped (neither TP nor FP) when the pixels it shares with GT
  regions cover less than 0.5% of the image; so a component touching no GT region is
  never an FP;
- FP counts (component, GT region) pairs: every GT region a kept component overlaps with
  IoP <= T adds one FP, even when the component hits another region;
- the IoP test is strict: IoP > T;
- exactly one predicted component (before the 0.5% filter) scores 0: precision = recall = 0,
  with the counts tp = 0, fp = 1, fn = K;
- no figure is ever NaN: no GT region gives recall 1 and precision 1 if nothing is predicted
  else 0 (counts tp = 0, fp = number of components, fn = 0); no predicted component with
  GT regions gives precision = recall = 0; TP + FP = 0 after filtering gives precision 0.
  (The official code adds 1e-6 to denominators; here the ratios are exact.)
"""

from dataclasses import dataclass

import cv2
import numpy as np

from sp_drake.errors import ConfigError, ImageError

MODES = ("paper", "official")
OFFICIAL_MIN_AREA = 0.005  # fraction of the image a component must share with GT regions
_LUT_MAX_ID = 1 << 22  # GT ids up to this are relabelled with a lookup table, else np.unique
_MAX_TABLE = 1 << 28  # (components + 1) x (GT regions + 1) overlap counts at most


@dataclass(frozen=True)
class RegionScore:
    """One image's region counts and ratios; a ratio is NaN where it is undefined."""

    tp: int
    fp: int
    fn: int
    precision: float
    recall: float


def binarize(pred) -> np.ndarray:
    """A bool mask from a bool mask or float probabilities (> 0.5)."""
    pred = np.asarray(pred)
    if pred.ndim != 2:
        raise ImageError(f"prediction: expected an H x W mask, got shape {pred.shape}")
    if pred.dtype == bool:
        return pred
    if np.issubdtype(pred.dtype, np.floating):
        if np.isnan(pred).any():
            raise ImageError("prediction contains NaN; expected probabilities in [0, 1]")
        return pred > 0.5
    raise ImageError(f"prediction: expected a bool mask or float probabilities, got {pred.dtype}")


def _check_gt(gt, shape) -> np.ndarray:
    gt = np.asarray(gt)
    if gt.ndim != 2 or gt.dtype == bool or not np.issubdtype(gt.dtype, np.integer):
        raise ImageError(f"ground truth: expected an H x W integer instance map (0 = background),"
                         f" got {gt.dtype} {gt.shape}")
    if gt.shape != shape:
        raise ImageError(f"ground truth {gt.shape} and prediction {shape} differ in size")
    return gt


def _dense_ids(gt: np.ndarray) -> tuple[np.ndarray, int]:
    """GT relabelled 0..K as int64 (0 = background), and K, the number of GT regions."""
    lo, hi = (int(gt.min()), int(gt.max())) if gt.size else (0, 0)
    if lo < 0:
        raise ImageError(f"ground truth has negative instance id {lo}; ids must be >= 0")
    if hi <= _LUT_MAX_ID:  # a lookup table is several times faster than sorting
        dense = gt.astype(np.int64)  # the one full-size buffer; relabelled in place
        present = np.bincount(dense.ravel(), minlength=1) > 0
        present[0] = False
        lut = np.cumsum(present)
        np.take(lut, dense, out=dense, mode="clip")  # "clip": no buffered copy
        return dense, int(lut[-1])
    ids, inverse = np.unique(gt, return_inverse=True)
    return inverse.reshape(gt.shape) + int(ids[0] != 0), int((ids > 0).sum())


def _overlaps(mask: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Overlap counts (L x K) of the L predicted components with the K GT regions, and the
    component sizes: one connected-components pass and one bincount of (component, GT).
    Works in place: fresh full-size temporaries cost more than the arithmetic."""
    n, comp = cv2.connectedComponents(mask.view(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    flat, k = _dense_ids(gt)
    if n * (k + 1) > _MAX_TABLE:
        raise ImageError(f"too many regions to score: {n - 1} predicted x {k} ground truth")
    comp *= k + 1
    flat += comp
    table = np.bincount(flat.ravel(), minlength=n * (k + 1)).reshape(n, k + 1)[1:]
    return table[:, 1:], table.sum(axis=1), n - 1, k


def score_regions(pred, gt, threshold: float = 0.5, mode: str = "paper") -> RegionScore:
    """Score one prediction against one GT instance map (see the module docstring)."""
    if mode not in MODES:
        raise ConfigError(f"metrics mode {mode!r}: expected one of {', '.join(MODES)}")
    if not 0.0 < float(threshold) <= 1.0:
        raise ConfigError(f"IoP threshold {threshold}: expected a value in (0, 1]")
    mask = binarize(pred)
    gt = _check_gt(gt, mask.shape)
    overlap, size, n_pred, k = _overlaps(np.ascontiguousarray(mask), gt)
    if mode == "official":
        return _official(overlap, size, n_pred, k, float(threshold), mask.size)
    hit = overlap >= threshold * size[:, None]
    tp = int(hit.any(axis=0).sum())
    fp = int((~hit.any(axis=1)).sum())
    precision = tp / (tp + fp) if n_pred else float("nan")
    recall = tp / k if k else float("nan")
    return RegionScore(tp, fp, k - tp, precision, recall)


def _official(overlap, size, n_pred: int, k: int, threshold: float, area: int) -> RegionScore:
    if k == 0:
        return RegionScore(0, n_pred, 0, float(n_pred == 0), 1.0)
    if n_pred <= 1:
        return RegionScore(0, n_pred, k, 0.0, 0.0)
    keep = overlap.sum(axis=1) >= OFFICIAL_MIN_AREA * area
    overlap, size = overlap[keep], size[keep]
    hit = overlap > threshold * size[:, None]
    tp = int(hit.any(axis=0).sum())
    fp = int(((overlap > 0) & ~hit).sum())
    return RegionScore(tp, fp, k - tp, tp / (tp + fp) if tp + fp else 0.0, tp / k)


def bootstrap_ci(values, *, rng: np.random.Generator, n_resamples: int = 1000,
                 level: float = 0.95) -> tuple[float, float] | None:
    """Percentile bootstrap interval of the mean of `values` (None when empty)."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return None
    means = np.empty(n_resamples)
    chunk = max(1, 4_000_000 // values.size)  # bounds memory for large evaluation sets
    for start in range(0, n_resamples, chunk):
        stop = min(n_resamples, start + chunk)
        idx = rng.integers(0, values.size, size=(stop - start, values.size))
        means[start:stop] = values[idx].mean(axis=1)
    tail = 100 * (1 - level) / 2
    lo, hi = np.percentile(means, [tail, 100 - tail])
    return float(lo), float(hi)


def summarize_values(values, *, rng: np.random.Generator, n_resamples: int = 1000) -> dict:
    """Mean over the defined (non-NaN) values, their count and a 95% bootstrap interval;
    mean and interval are None when no value is defined."""
    values = np.asarray(values, dtype=np.float64)
    defined = values[~np.isnan(values)]
    if defined.size == 0:
        return {"mean": None, "n": 0, "ci95": None}
    lo, hi = bootstrap_ci(defined, rng=rng, n_resamples=n_resamples)
    return {"mean": float(defined.mean()), "n": int(defined.size), "ci95": [lo, hi]}


def summarize(scores, *, seed: int = 0, n_resamples: int = 1000) -> dict:
    """Dataset figures for a list of RegionScore: mean precision and recall over the images
    where each is defined (with that count and a seeded 95% bootstrap interval), the
    number of images and the summed counts."""
    scores = list(scores)
    rng = np.random.default_rng(seed)
    return {
        "images": len(scores),
        "precision": summarize_values([s.precision for s in scores], rng=rng,
                                      n_resamples=n_resamples),
        "recall": summarize_values([s.recall for s in scores], rng=rng, n_resamples=n_resamples),
        "tp": sum(s.tp for s in scores),
        "fp": sum(s.fp for s in scores),
        "fn": sum(s.fn for s in scores),
    }
