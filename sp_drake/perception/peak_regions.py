"""Decoding a placement map into object-sized regions around its peaks.

A model trained with dice + BCE spreads its probability over the whole surface an object
may go on, with a peak where it fits best: thresholded at 0.5, a region often covers a
table top many times the object's size, so it is no single placement. Keeping, in each
region over the threshold, only the pixels within `peak_fraction` of that region's peak
turns every region into a blob around its best place. At 0.9 (chosen on the val split of
the shipped model's dataset) the blobs' median area is that of the objects' own masks.
The pixels dropped are capped at the threshold, not zeroed: they are no longer predicted,
and a consumer that looks lower (the eSP map's fallback) still sees them.
"""

import cv2
import numpy as np

from sp_drake.errors import ConfigError

THRESHOLD = 0.5  # the metrics' binarisation


def check_peak_fraction(value) -> float:
    """`value` as a fraction in [0, 1) (0: no decoding), or a ConfigError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 <= float(value) < 1.0:
        raise ConfigError(f"peak_fraction {value!r}: expected a number in [0, 1) "
                          "(0 keeps every pixel over the threshold)")
    return float(value)


def peak_regions(prob: np.ndarray, peak_fraction: float) -> np.ndarray:
    """`prob` (H x W float32) with each 8-connected region over THRESHOLD cut down to its
    pixels of at least `peak_fraction` x the region's peak; the rest of the region is set
    to THRESHOLD. A new array; `prob` is left as it was."""
    if not peak_fraction:
        return prob.copy()
    above = prob > THRESHOLD
    n, regions = cv2.connectedComponents(above.view(np.uint8), connectivity=8)
    if n <= 1:
        return prob.copy()
    inside = np.flatnonzero(above)
    peaks = np.zeros(n, np.float32)  # scipy's labelled maximum took 35 ms a frame
    np.maximum.at(peaks, regions.ravel()[inside], prob.ravel()[inside])
    dropped = above & (prob < peak_fraction * peaks[regions])
    return np.where(dropped, np.float32(THRESHOLD), prob).astype(np.float32)
