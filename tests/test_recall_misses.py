"""scripts/recall_misses.py sorts each target instance by what the map does there."""

import importlib.util
from pathlib import Path

import numpy as np

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "recall_misses.py"
spec = importlib.util.spec_from_file_location("recall_misses", SCRIPT)
recall_misses = importlib.util.module_from_spec(spec)
spec.loader.exec_module(recall_misses)


def _instance():
    mask = np.zeros((20, 20), bool)
    mask[5:10, 5:10] = True
    return mask


def test_no_pixel_over_the_threshold_inside_is_silent():
    raw = np.full((20, 20), 0.4, np.float32)
    raw[15:, 15:] = 0.9  # a region elsewhere does not make the instance seen
    assert recall_misses.instance_outcome(raw, raw, _instance()) == "silent"


def test_a_region_mostly_on_the_instance_is_a_hit():
    raw = np.zeros((20, 20), np.float32)
    raw[6:9, 6:9] = 0.8
    assert recall_misses.instance_outcome(raw, raw, _instance()) == "hit"


def test_a_region_spilling_over_the_instance_is_seen_but_missed():
    raw = np.zeros((20, 20), np.float32)
    raw[5:10, 5:10] = 0.8
    raw[:, 12:] = 0.8  # the instance's region is joined to a larger one off it
    raw[7, 10:12] = 0.8
    assert recall_misses.instance_outcome(raw, raw, _instance()) == "seen, missed"


def test_the_decoded_map_decides_the_hit():
    raw = np.zeros((20, 20), np.float32)
    raw[5:10, 5:10] = 0.8
    decoded = np.zeros_like(raw)  # the decoding dropped the region
    assert recall_misses.instance_outcome(raw, decoded, _instance()) == "seen, missed"


def test_an_image_without_a_region_is_counted_with_where_its_top_pixel_lies():
    target = _instance().astype(np.int32)
    raw = np.full((20, 20), 0.1, np.float32)
    raw[7, 7] = 0.4  # nothing over 0.5; the top pixel on the target
    assert recall_misses.image_counts(raw, target) == {
        "with a target": 1, "no region": 1, "no region, top pixel on a target": 1}
    raw[15, 15] = 0.45  # now the top pixel is off it
    assert recall_misses.image_counts(raw, target)["no region, top pixel on a target"] == 0
    raw[15, 15] = 0.6  # a region: the image is not counted as silent
    assert recall_misses.image_counts(raw, target)["no region"] == 0


def test_the_second_recall_leaves_out_the_instances_under_the_fraction():
    target = np.zeros((20, 20), np.int32)
    target[5:10, 5:10] = 1  # 25 px, 6% of the image
    target[0, 0:2] = 2  # a 2 px sliver, 0.5%
    decoded = np.zeros((20, 20), np.float32)
    decoded[6:9, 6:9] = 0.8  # hits the large instance only
    assert recall_misses.recall_pair(decoded, target, 0.01) == (0.5, 1.0)
    assert recall_misses.recall_pair(decoded, target, 0.0) == (0.5, 0.5)
    every, large = recall_misses.recall_pair(decoded, np.where(target == 2, 2, 0), 0.01)
    assert every == 0.0 and np.isnan(large)  # only a sliver: no second recall there
    summary = recall_misses.recall_summary([(0.5, 1.0), (0.0, float("nan"))])
    assert summary == {"images": 2, "all_instances": 25.0,
                       "images_with_a_large_enough_instance": 1,
                       "large_enough_instances": 100.0}
