"""The paper's region metrics on hand-built cases, and where the official mode differs."""

import math

import numpy as np
import pytest
from scipy import ndimage

from sp_drake.errors import ConfigError, ImageError
from sp_drake.metrics import RegionScore, bootstrap_ci, score_regions, summarize

A, B = 10001, 13002  # GT ids are arbitrary positive ints (render labels)


def _gt(shape=(20, 20)):
    return np.zeros(shape, np.int32)


def _pred(shape=(20, 20)):
    return np.zeros(shape, bool)


def _same(score: RegionScore, tp, fp, fn, precision, recall):
    assert (score.tp, score.fp, score.fn) == (tp, fp, fn)
    for got, want in ((score.precision, precision), (score.recall, recall)):
        assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want)


def test_two_predictions_inside_one_region_are_one_tp_and_no_fp():
    gt, pred = _gt(), _pred()
    gt[2:12, 2:12] = A
    pred[3:5, 3:5] = pred[8:10, 8:10] = True
    _same(score_regions(pred, gt), 1, 0, 0, 1.0, 1.0)


def test_region_split_40_40_20_over_two_regions_is_a_false_positive():
    gt, pred = _gt(), _pred()
    gt[0:4, 0:10], gt[4:8, 0:10] = A, B
    pred[0:10, 0:10] = True  # 40 px on A, 40 on B, 20 on background
    _same(score_regions(pred, gt), 0, 1, 2, 0.0, 0.0)


def test_hits_on_two_regions_both_count():
    gt, pred = _gt(), _pred()
    gt[0:5, 0:4], gt[5:10, 0:4] = A, B
    pred[0:10, 0:2] = True  # IoP 0.5 with each
    _same(score_regions(pred, gt), 2, 0, 0, 1.0, 1.0)


def test_no_ground_truth_region():
    gt, pred = _gt(), _pred()
    pred[1:3, 1:3] = True
    _same(score_regions(pred, gt), 0, 1, 0, 0.0, float("nan"))
    _same(score_regions(_pred(), gt), 0, 0, 0, float("nan"), float("nan"))


def test_no_prediction():
    gt = _gt()
    gt[1:5, 1:5], gt[10:15, 10:15] = A, B
    _same(score_regions(_pred(), gt), 0, 0, 2, float("nan"), 0.0)


def test_diagonal_touching_pixels_are_one_region():
    gt, pred = _gt(), _pred()
    gt[0, 0] = A
    pred[0, 0] = pred[1, 1] = True  # 8-connected: one region of 2 px, IoP 0.5
    _same(score_regions(pred, gt), 1, 0, 0, 1.0, 1.0)
    gt[:] = 0
    gt[15:, 15:] = B
    _same(score_regions(pred, gt), 0, 1, 1, 0.0, 0.0)  # one FP, not two


def test_iop_exactly_at_threshold_is_a_hit():
    gt, pred = _gt(), _pred()
    gt[0:2, 0:4] = A
    pred[0:4, 0:4] = True  # 8 of 16 px
    _same(score_regions(pred, gt), 1, 0, 0, 1.0, 1.0)
    _same(score_regions(pred, gt, threshold=0.51), 0, 1, 1, 0.0, 0.0)


def test_probabilities_binarised_strictly_above_half():
    gt = _gt()
    gt[0:4, 0:4] = A
    prob = np.zeros((20, 20), np.float32)
    prob[0:4, 0:4] = 0.9
    prob[10:14, 10:14] = 0.5  # not a prediction
    _same(score_regions(prob, gt), 1, 0, 0, 1.0, 1.0)


def test_ids_beyond_the_lookup_table_give_the_same_scores():
    gt, pred = _gt(), _pred()
    gt[0:4, 0:4], gt[10:14, 10:14] = 7, 9
    pred[0:3, 0:3] = pred[18:, 18:] = True
    small = score_regions(pred, gt)
    big = gt.astype(np.int64) * (1 << 40)
    assert score_regions(pred, big) == small
    assert score_regions(pred, np.where(gt > 0, gt, 3).astype(np.int64) * (1 << 40)) \
        == score_regions(pred, np.where(gt > 0, gt, 3))  # no background pixel at all


# --- official mode: each documented difference, one at a time -------------------------------

def _two_components_with_a_half_hit():
    gt, pred = _gt(), _pred()
    gt[0:2, 0:4], gt[10:20, 10:20] = A, B
    pred[0:4, 0:4] = True  # IoP 0.5 with A
    pred[10:14, 10:14] = True  # IoP 1 with B
    return pred, gt


def test_official_iop_test_is_strict():
    pred, gt = _two_components_with_a_half_hit()
    _same(score_regions(pred, gt), 2, 0, 0, 1.0, 1.0)
    _same(score_regions(pred, gt, mode="official"), 1, 1, 1, 0.5, 0.5)


def test_official_single_component_scores_zero():
    gt, pred = _gt(), _pred()
    gt[0:10, 0:10] = A
    pred[2:8, 2:8] = True
    _same(score_regions(pred, gt), 1, 0, 0, 1.0, 1.0)
    _same(score_regions(pred, gt, mode="official"), 0, 1, 1, 0.0, 0.0)


def test_official_skips_components_sharing_little_with_ground_truth():
    gt, pred = _gt((100, 100)), _pred((100, 100))
    gt[0:20, 0:20], gt[50:60, 50:60] = A, B
    pred[0:10, 0:10] = True  # 100 px on A: 1% of the image, kept
    pred[50:52, 50:52] = True  # 4 px on B: 0.04% of the image, skipped
    pred[80:90, 80:90] = True  # on nothing: an FP for the paper, skipped by official
    _same(score_regions(pred, gt), 2, 1, 0, 2 / 3, 1.0)
    _same(score_regions(pred, gt, mode="official"), 1, 0, 1, 1.0, 0.5)


def test_official_counts_false_positives_per_overlapped_region():
    gt, pred = _gt(), _pred()
    gt[0:6, 0:10], gt[6:10, 0:10], gt[15:20, 15:20] = A, B, B + 1
    pred[0:10, 0:10] = True  # IoP 0.6 with A, 0.4 with B
    pred[15:17, 15:17] = True
    _same(score_regions(pred, gt), 2, 0, 1, 1.0, 2 / 3)
    _same(score_regions(pred, gt, mode="official"), 2, 1, 1, 2 / 3, 2 / 3)


def test_official_never_returns_nan():
    gt = _gt()
    pred = _pred()
    pred[0:2, 0:2] = True
    _same(score_regions(_pred(), gt, mode="official"), 0, 0, 0, 1.0, 1.0)
    _same(score_regions(pred, gt, mode="official"), 0, 1, 0, 0.0, 1.0)
    gt[5:10, 5:10] = A
    _same(score_regions(_pred(), gt, mode="official"), 0, 0, 1, 0.0, 0.0)


# --- against a plain loop over regions --------------------------------------------------------

def _reference_paper(pred, gt, t=0.5):
    comps, n = ndimage.label(pred, structure=np.ones((3, 3)))
    ids = [i for i in np.unique(gt) if i != 0]
    hit_regions, fp = set(), 0
    for c in range(1, n + 1):
        p = comps == c
        hits = [i for i in ids if (p & (gt == i)).sum() / p.sum() >= t]
        hit_regions.update(hits)
        fp += not hits
    tp = len(hit_regions)
    return RegionScore(tp, fp, len(ids) - tp, tp / (tp + fp) if n else float("nan"),
                       tp / len(ids) if ids else float("nan"))


@pytest.mark.parametrize("seed", range(6))
def test_matches_a_loop_over_regions(seed):
    rng = np.random.default_rng(seed)
    gt = np.kron(rng.integers(0, 4, (6, 8)), np.ones((5, 5), np.int64)) * 1000
    pred = rng.random((30, 40)) > 0.8 + 0.03 * seed
    got, want = score_regions(pred, gt), _reference_paper(pred, gt)
    _same(got, want.tp, want.fp, want.fn, want.precision, want.recall)


# --- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("pred, gt, error", [
    (np.zeros((4, 4), bool), np.zeros((4, 5), np.int32), ImageError),
    (np.zeros((4, 4, 1), bool), np.zeros((4, 4), np.int32), ImageError),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.int32), ImageError),
    (np.full((4, 4), np.nan), np.zeros((4, 4), np.int32), ImageError),
    (np.zeros((4, 4), bool), np.zeros((4, 4), bool), ImageError),
    (np.zeros((4, 4), bool), np.zeros((4, 4), np.float32), ImageError),
    (np.zeros((4, 4), bool), np.full((4, 4), -1, np.int32), ImageError),
])
def test_bad_input_raises_image_error(pred, gt, error):
    with pytest.raises(error, match="prediction|ground truth"):
        score_regions(pred, gt)


def test_bad_mode_or_threshold_raises_config_error():
    pred, gt = _pred(), _gt()
    with pytest.raises(ConfigError, match="mode"):
        score_regions(pred, gt, mode="coco")
    with pytest.raises(ConfigError, match="threshold"):
        score_regions(pred, gt, threshold=0.0)


# --- summaries -----------------------------------------------------------------------------------

def test_summarize_means_over_defined_images_with_counts():
    nan = float("nan")
    scores = [RegionScore(1, 0, 0, 1.0, 1.0), RegionScore(0, 1, 1, 0.0, 0.0),
              RegionScore(0, 0, 2, nan, 0.0), RegionScore(0, 2, 0, 0.0, nan)]
    s = summarize(scores, seed=3)
    assert s["images"] == 4 and (s["tp"], s["fp"], s["fn"]) == (1, 3, 3)
    assert s["precision"]["n"] == 3 and s["precision"]["mean"] == pytest.approx(1 / 3)
    assert s["recall"]["n"] == 3 and s["recall"]["mean"] == pytest.approx(1 / 3)
    lo, hi = s["precision"]["ci95"]
    assert 0.0 <= lo <= 1 / 3 <= hi <= 1.0
    assert summarize(scores, seed=3) == s  # seeded
    empty = summarize([RegionScore(0, 0, 0, nan, nan)])
    assert empty["precision"] == {"mean": None, "n": 0, "ci95": None}


def test_bootstrap_interval_narrows_with_more_data():
    rng = np.random.default_rng(0)
    few = bootstrap_ci(rng.random(20), rng=np.random.default_rng(1))
    many = bootstrap_ci(rng.random(2000), rng=np.random.default_rng(1))
    assert few[1] - few[0] > 3 * (many[1] - many[0])
    assert many[0] < 0.5 < many[1]
    assert bootstrap_ci([], rng=np.random.default_rng(0)) is None
