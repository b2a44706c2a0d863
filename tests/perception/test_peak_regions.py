"""Peak regions: each region over 0.5 cut down to the pixels near its own peak."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.metrics import score_regions
from sp_drake.perception.peak_regions import THRESHOLD, check_peak_fraction, peak_regions


def _bump(shape, centre, sigma, height):
    y, x = np.mgrid[:shape[0], :shape[1]]
    return height * np.exp(-((y - centre[0]) ** 2 + (x - centre[1]) ** 2) / (2 * sigma ** 2))


def test_a_broad_region_shrinks_to_its_peak_and_the_rest_is_capped():
    prob = (0.3 + _bump((40, 60), (20, 40), 12, 0.65)).astype(np.float32)
    out = peak_regions(prob, 0.9)
    kept = out > THRESHOLD
    assert 0 < kept.sum() < (prob > THRESHOLD).sum() / 3
    assert kept[20, 40] and not kept[20, 20]
    np.testing.assert_array_equal(out[kept], prob[kept])
    dropped = (prob > THRESHOLD) & ~kept
    assert (out[dropped] == THRESHOLD).all()
    low = prob <= THRESHOLD
    np.testing.assert_array_equal(out[low], prob[low])


def test_every_region_keeps_its_own_peak_however_weak():
    prob = (_bump((40, 80), (20, 15), 5, 0.98) + _bump((40, 80), (20, 65), 5, 0.6))
    out = peak_regions(prob.astype(np.float32), 0.9)
    assert out[20, 15] > THRESHOLD and out[20, 65] > THRESHOLD


def test_a_target_under_a_table_wide_region_becomes_a_hit():
    """Thresholded as it is, a region four times the object's size hits nothing; its peak
    region lies on the object."""
    target = np.zeros((40, 80), np.int32)
    target[15:25, 35:45] = 1
    prob = np.where(np.abs(np.mgrid[:40, :80][0] - 20) < 10, 0.6, 0.1).astype(np.float32)
    prob = np.maximum(prob, _bump((40, 80), (20, 40), 4, 0.95)).astype(np.float32)
    assert score_regions(prob, target).tp == 0
    assert score_regions(peak_regions(prob, 0.9), target).tp == 1


def test_fraction_zero_and_empty_maps_leave_the_probabilities_as_they_are():
    prob = np.random.default_rng(0).random((30, 40)).astype(np.float32)
    np.testing.assert_array_equal(peak_regions(prob, 0.0), prob)
    quiet = prob * 0.4
    np.testing.assert_array_equal(peak_regions(quiet, 0.9), quiet)


@pytest.mark.parametrize("bad", [1.0, -0.1, float("nan"), "0.9", True, None])
def test_a_fraction_outside_zero_to_one_is_refused(bad):
    with pytest.raises(ConfigError, match="peak_fraction"):
        check_peak_fraction(bad)
