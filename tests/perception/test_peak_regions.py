"""Peak regions: each region over 0.5 cut down to the pixels near its own peak, by a
fraction of its probability or a margin below its logit."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.metrics import score_regions
from sp_drake.perception.peak_regions import (THRESHOLD, check_peak_fraction, check_peak_margin,
                                               peak_regions)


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


def _sigmoid(logit):
    return (1 / (1 + np.exp(-logit))).astype(np.float32)


def test_a_margin_finds_the_place_under_a_saturated_plateau():
    """Flat near 1 over a whole seat, the fraction of the peak keeps the seat and hits
    nothing; the logits still rise to the object's place, and a margin keeps that."""
    shape = (40, 80)
    target = np.zeros(shape, np.int32)
    target[15:25, 55:65] = 1
    seat = np.abs(np.mgrid[:40, :80][0] - 20) < 12
    prob = np.where(seat, _sigmoid(8 + _bump(shape, (20, 60), 5, 4.0)), 0.05)
    assert (prob[seat] > 0.99).all()
    assert score_regions(peak_regions(prob, 0.9), target).tp == 0
    decoded = peak_regions(prob, peak_margin=2.0)
    assert score_regions(decoded, target).tp == 1
    assert decoded[20, 60] == prob[20, 60] and decoded[20, 10] == THRESHOLD


def test_the_tighter_of_fraction_and_margin_decides():
    prob = (0.3 + _bump((40, 60), (20, 30), 10, 0.69)).astype(np.float32)
    by_fraction, by_margin = peak_regions(prob, 0.9), peak_regions(prob, peak_margin=0.5)
    both = peak_regions(prob, 0.9, 0.5)
    tighter = min((by_fraction > THRESHOLD).sum(), (by_margin > THRESHOLD).sum())
    assert (both > THRESHOLD).sum() == tighter


def test_a_peak_of_exactly_one_keeps_its_pixels_and_no_nan():
    prob = np.full((20, 20), 0.1, np.float32)
    prob[5:15, 5:15] = _sigmoid(np.linspace(10, 30, 10))[None, :]
    prob[5:15, 14] = 1.0
    out = peak_regions(prob, peak_margin=1.0)
    assert np.isfinite(out).all() and (out[5:15, 14] == 1.0).all()
    assert (out[5:15, 5] == THRESHOLD).all()


def test_zero_cuts_and_empty_maps_leave_the_probabilities_as_they_are():
    prob = np.random.default_rng(0).random((30, 40)).astype(np.float32)
    np.testing.assert_array_equal(peak_regions(prob, 0.0, 0.0), prob)
    quiet = prob * 0.4
    np.testing.assert_array_equal(peak_regions(quiet, 0.9), quiet)
    np.testing.assert_array_equal(peak_regions(quiet, peak_margin=2.0), quiet)


@pytest.mark.parametrize("bad", [1.0, -0.1, float("nan"), "0.9", True, None])
def test_a_fraction_outside_zero_to_one_is_refused(bad):
    with pytest.raises(ConfigError, match="peak_fraction"):
        check_peak_fraction(bad)


@pytest.mark.parametrize("bad", [-0.5, float("inf"), float("nan"), "2", True, None])
def test_a_margin_below_zero_or_not_finite_is_refused(bad):
    with pytest.raises(ConfigError, match="peak_margin"):
        check_peak_margin(bad)
