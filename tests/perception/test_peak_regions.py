"""Peak regions: each region over 0.5 cut down to the pixels near its own peak, by a
fraction of its probability or a margin below its logit; or into object-sized discs at its
peaks."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.metrics import score_regions
from sp_drake.perception.peak_regions import (THRESHOLD, check_peak_area, check_peak_count,
                                               check_peak_drop, check_peak_fraction,
                                               check_peak_margin, peak_discs, peak_regions)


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


def _three_seats(shape=(40, 120)):
    """A sofa-wide saturated region whose logits rise a little at three seats, one target
    under each."""
    seat = np.abs(np.mgrid[:shape[0], :shape[1]][0] - 20) < 10
    logit = 8 + sum(_bump(shape, (20, x), 5, h) for x, h in ((20, 1.0), (60, 0.8), (100, 0.6)))
    target = np.zeros(shape, np.int32)
    for i, x in enumerate((20, 60, 100), start=1):
        target[15:25, x - 5:x + 5] = i
    return np.where(seat, _sigmoid(logit), 0.05).astype(np.float32), target


def _regions(prob):
    import cv2
    n, labels = cv2.connectedComponents((prob > THRESHOLD).view(np.uint8), connectivity=8)
    return n - 1, labels


def test_discs_place_one_object_at_each_peak_of_a_wide_region():
    """One cut per region hits one seat of three; a disc at each peak hits all three."""
    prob, target = _three_seats()
    area = 100 / prob.size  # a disc about the size of a target (10 x 10 px)
    assert score_regions(peak_regions(prob, peak_margin=2.0), target).tp <= 1
    out = peak_discs(prob, area, count=3, drop=2.0)
    assert _regions(out)[0] == 3
    assert score_regions(out, target).tp == 3
    kept = out > THRESHOLD
    assert kept[20, 20] and kept[20, 60] and kept[20, 100]
    np.testing.assert_array_equal(out[kept], prob[kept])
    assert (out[(prob > THRESHOLD) & ~kept] == THRESHOLD).all()
    assert kept.sum() <= 3 * 1.3 * 100  # three discs of about 100 px
    assert peak_discs(prob, area, count=1, drop=2.0)[20, 60] == THRESHOLD


def test_a_next_disc_only_where_its_logit_is_within_the_drop():
    prob, _ = _three_seats()
    area = 100 / prob.size
    # the seats' peaks are 0.2 and 0.4 logits under the first one (bumps 1.0, 0.8, 0.6)
    assert _regions(peak_discs(prob, area, count=3, drop=0.1))[0] == 1
    assert _regions(peak_discs(prob, area, count=3, drop=0.3))[0] == 2
    assert _regions(peak_discs(prob, area, count=3, drop=1e6))[0] == 3  # any finite drop


def test_discs_never_touch_so_each_stays_its_own_region():
    prob = np.full((30, 200), 0.999, np.float32)  # flat: every pixel could be the next peak
    out = peak_discs(prob, 50 / prob.size, count=10, drop=1.0)
    n, labels = _regions(out)
    assert n >= 5
    assert all((labels == i).sum() <= 50 * 1.3 for i in range(1, n + 1))


def test_a_region_smaller_than_a_disc_is_kept_whole_and_each_region_gets_its_own():
    prob = (_bump((40, 80), (20, 15), 3, 0.98) + _bump((40, 80), (20, 65), 3, 0.6))
    prob = prob.astype(np.float32)
    out = peak_discs(prob, 0.2, count=3, drop=1.0)
    np.testing.assert_array_equal(out, prob)


def test_no_count_or_no_region_leaves_the_probabilities_as_they_are():
    prob, _ = _three_seats()
    np.testing.assert_array_equal(peak_discs(prob, 0.01, 0, 1.0), prob)
    quiet = prob * 0.4
    np.testing.assert_array_equal(peak_discs(quiet, 0.01, 3, 1.0), quiet)
    before = prob.copy()
    peak_discs(prob, 0.01, 3, 1.0)
    np.testing.assert_array_equal(prob, before)


@pytest.mark.parametrize("check, bad, name", [
    (check_peak_count, -1, "peak_count"), (check_peak_count, 1.5, "peak_count"),
    (check_peak_count, True, "peak_count"), (check_peak_area, 0.0, "peak_area"),
    (check_peak_area, 1.0, "peak_area"), (check_peak_area, "0.01", "peak_area"),
    (check_peak_drop, -1.0, "peak_drop"), (check_peak_drop, float("inf"), "peak_drop")])
def test_bad_disc_settings_are_refused(check, bad, name):
    with pytest.raises(ConfigError, match=name):
        check(bad)
