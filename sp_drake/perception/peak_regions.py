"""Decoding a placement map into object-sized regions around its peaks.

A model trained with dice + BCE spreads its probability over the whole surface an object
may go on, with a peak where it fits best: thresholded at 0.5, a region often covers a
table top many times the object's size, so it is no single placement. Each region over
the threshold is therefore cut down to the pixels near that region's own peak, by either
or both of two rules:
- `peak_fraction`: the pixels of at least that fraction of the peak's probability;
- `peak_margin`: the pixels whose logit is within that margin of the peak's logit. Where
  the network is sure, its map is flat near 1 over a whole seat or table top and a
  fraction of the peak keeps all of it; the logits under that plateau still rise to the
  place the network rates best, and a margin in logits finds it.
The placer's defaults were chosen on the val split of the shipped model's dataset, by the
rule that the regions' median area stay at least that of the objects' own masks (the
model card, "Peak regions"). The pixels dropped are capped at the threshold, not zeroed:
they are no longer predicted, and a consumer that looks lower (the eSP map's fallback)
still sees them.

`peak_discs` then cuts what is left into object-sized placements: a disc of an object's area
around a region's highest pixel and, where the region is large enough to hold more, around
its next peaks. One cut per region gives one placement for a sofa with three seats or a
shelf of books, and the paper's recall counts every place an object stood.
"""

import math

import cv2
import numpy as np

from sp_drake.errors import ConfigError

THRESHOLD = 0.5  # the metrics' binarisation
_BELOW_ONE = float(np.nextafter(np.float32(1), np.float32(0)))  # a peak of 1.0 has no logit


def check_peak_fraction(value) -> float:
    """`value` as a fraction in [0, 1) (0: no cut by fraction), or a ConfigError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 <= float(value) < 1.0:
        raise ConfigError(f"peak_fraction {value!r}: expected a number in [0, 1) "
                          "(0 keeps every pixel over the threshold)")
    return float(value)


def check_peak_margin(value) -> float:
    """`value` as a margin in logits, finite and >= 0 (0: no cut by margin), or a
    ConfigError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 <= float(value) < math.inf:
        raise ConfigError(f"peak_margin {value!r}: expected a finite number >= 0 "
                          "(logits below the region's peak; 0 keeps every pixel)")
    return float(value)


def check_peak_count(value) -> int:
    """`value` as a number of placements per region, an int >= 0 (0: no discs), or a
    ConfigError."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ConfigError(f"peak_count {value!r}: expected an integer >= 0 "
                          "(placements per region; 0 keeps the regions whole)")
    return value


def check_peak_area(value) -> float:
    """`value` as a disc's area in (0, 1) of the image, or a ConfigError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 < float(value) < 1.0:
        raise ConfigError(f"peak_area {value!r}: expected a share of the image in (0, 1)")
    return float(value)


def check_peak_drop(value) -> float:
    """`value` as a drop in logits, finite and >= 0, or a ConfigError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 <= float(value) < math.inf:
        raise ConfigError(f"peak_drop {value!r}: expected a finite number >= 0 (logits "
                          "below a region's highest at which a next placement may lie)")
    return float(value)


def _below_peak(peak, margin: float) -> np.ndarray:
    """The probability whose logit is `margin` below that of `peak` (a probability or an
    array of them, taken as at least THRESHOLD; a peak of 1.0 as the float32 under it)."""
    top = np.clip(np.asarray(peak, np.float64), THRESHOLD, _BELOW_ONE)
    return 1.0 / (1.0 + np.exp(np.minimum(margin - (np.log(top) - np.log1p(-top)), 700.0)))


def peak_regions(prob: np.ndarray, peak_fraction: float = 0.0,
                 peak_margin: float = 0.0) -> np.ndarray:
    """`prob` (H x W float32) with each 8-connected region over THRESHOLD cut down to its
    pixels of at least `peak_fraction` x the region's peak probability and, with a
    `peak_margin`, of a logit at least the peak's logit minus that margin; the rest of the
    region is set to THRESHOLD. A new array; `prob` is left as it was."""
    if not peak_fraction and not peak_margin:
        return prob.copy()
    above = prob > THRESHOLD
    n, regions = cv2.connectedComponents(above.view(np.uint8), connectivity=8)
    if n <= 1:
        return prob.copy()
    inside = np.flatnonzero(above)
    peaks = np.zeros(n, np.float32)  # scipy's labelled maximum took 35 ms a frame
    np.maximum.at(peaks, regions.ravel()[inside], prob.ravel()[inside])
    cut = peak_fraction * peaks.astype(np.float64)
    if peak_margin:
        cut = np.maximum(cut, _below_peak(peaks, peak_margin))  # [0]: background
    dropped = above & (prob < cut.astype(np.float32)[regions])
    return np.where(dropped, np.float32(THRESHOLD), prob).astype(np.float32)


def peak_discs(prob: np.ndarray, area: float, count: int, drop: float) -> np.ndarray:
    """`prob` (H x W float32) with each 8-connected region over THRESHOLD cut down to up to
    `count` discs of `area` (a share of the image): the first around the region's highest
    pixel, each next one around the highest pixel farther than two radii and two pixels
    from every disc's centre (so discs never touch and the metric sees each as one region),
    while that pixel's logit is within `drop` of the region's highest. Only the region's
    own pixels are kept; the rest is set to THRESHOLD. A new array; `prob` is left as it
    was."""
    above = prob > THRESHOLD
    if not count or not above.any():
        return prob.copy()
    n, regions = cv2.connectedComponents(above.view(np.uint8), connectivity=8)
    radius = math.sqrt(area * prob.size / math.pi)
    apart = (2 * radius + 2) ** 2
    ys, xs = np.nonzero(above)
    values = prob[ys, xs]
    labels = regions[ys, xs]
    order = np.argsort(labels, kind="stable") if n > 2 else np.arange(len(ys))
    starts = np.searchsorted(labels[order], np.arange(1, n + 1))
    keep = np.zeros(len(ys), bool)
    for start, end in zip(starts[:-1], starts[1:]):
        pixels = order[start:end]
        y, x, v = ys[pixels], xs[pixels], values[pixels]
        free = v >= np.float32(_below_peak(v.max(), drop))  # probabilities rank as logits do
        for _ in range(count):
            if not free.any():
                break
            j = np.flatnonzero(free)[np.argmax(v[free])]
            d2 = (y - y[j]) ** 2 + (x - x[j]) ** 2
            keep[pixels[d2 <= radius ** 2]] = True
            free &= d2 > apart
    out = prob.copy()
    out[ys[~keep], xs[~keep]] = np.float32(THRESHOLD)
    return out
