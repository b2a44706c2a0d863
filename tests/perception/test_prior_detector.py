"""Prior+Detector: the LLM-prior table's receptacles, found in the simulator's labels."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError, ImageError
from sp_drake.perception.detector import (Detection, DetectorRealism, SegmentationDetector,
                                          realism_preset)
from sp_drake.perception.methods import make_method
from sp_drake.perception.prior_detector import PriorDetectorMethod, prior_receptacles
from sp_drake.sim.truth.labels import encode_label

H, W = 50, 64
TABLE, BED, DESK, COUCH = (encode_label(k, 1) for k in ("table", "bed", "desk", "couch"))
FLOOR = encode_label("floor", 1)


def _scene():
    labels = np.full((H, W), FLOOR, np.int32)
    labels[10:20, 0:20] = TABLE  # 200 px
    labels[25:45, 0:30] = BED  # 600 px
    labels[10:20, 30:40] = DESK  # 100 px
    labels[25:45, 35:60] = COUCH  # 500 px
    image = np.zeros((H, W, 3), np.uint8)
    return image, labels


def test_prior_table_is_mapped_onto_simulator_kinds():
    assert prior_receptacles("book") == ("coffee table", "table", "shelves", "desk",
                                         "bedside table", "bed")
    assert prior_receptacles("potted plant") == ("table", "chest of drawers", "shelves")
    assert prior_receptacles("laptop") == ("desk", "table")  # "workstation" dropped
    assert prior_receptacles("trash can") == ()  # rooms, not receptacles


def test_perfect_detector_finds_the_prior_receptacles_in_the_labels():
    image, labels = _scene()
    prob = make_method("prior-detector").predict(image, "book", labels=labels)
    assert prob.dtype == np.float32
    assert np.array_equal(prob > 0.5, np.isin(labels, [TABLE, BED, DESK]))
    cushion = make_method("prior-detector").predict(image, "cushion", labels=labels)
    assert np.array_equal(cushion > 0.5, np.isin(labels, [COUCH, BED]))
    assert not make_method("prior-detector").predict(image, "trash can", labels=labels).any()


def test_official_variant_keeps_only_the_largest_mask():
    image, labels = _scene()
    prob = make_method("prior-detector", keep="largest").predict(image, "book", labels=labels)
    assert np.array_equal(prob > 0.5, labels == BED)


def test_detector_needs_the_labels():
    image, labels = _scene()
    with pytest.raises(ImageError, match="labels"):
        make_method("prior-detector").predict(image, "book")
    with pytest.raises(ImageError, match="labels"):
        make_method("prior-detector").predict(image, "book", labels=labels[:, :10])


def _detect(realism, names=("table", "bed", "desk"), seed=0):
    image, labels = _scene()
    return SegmentationDetector(realism, seed=seed).detect(image, names, labels=labels), labels


def test_miss_rate_and_min_pixels():
    found, _ = _detect(DetectorRealism(miss_rate=1.0))
    assert found == []
    found, _ = _detect(DetectorRealism(min_pixels=150))
    assert sorted(d.name for d in found) == ["bed", "table"]  # the 100 px desk is too small


def test_false_positives_on_other_instances_or_blobs():
    found, labels = _detect(DetectorRealism(false_positive_rate=1.0, blob_fraction=0.0),
                            names=("table",))
    assert len(found) == 2 and all(d.name == "table" for d in found)
    spurious = [d.mask for d in found if not np.array_equal(d.mask, labels == TABLE)]
    assert len(spurious) == 1
    ids = np.unique(labels[spurious[0]])
    assert len(ids) == 1 and ids[0] in (BED, DESK, COUCH, FLOOR)
    assert np.array_equal(spurious[0], labels == ids[0])
    found, labels = _detect(DetectorRealism(false_positive_rate=1.0, blob_fraction=1.0,
                                            miss_rate=1.0), names=("table",))
    assert len(found) == 1 and 0.0 < found[0].mask.mean() < 0.1  # a blob of 1-5%


def test_masks_dilate_and_erode():
    grown, labels = _detect(DetectorRealism(mask_px=2), names=("table",))
    shrunk, _ = _detect(DetectorRealism(mask_px=-2), names=("table",))
    table = labels == TABLE
    assert grown[0].mask.sum() > table.sum() > shrunk[0].mask.sum() > 0
    assert (grown[0].mask >= table).all() and (shrunk[0].mask <= table).all()


def test_realistic_preset_is_seeded_and_not_perfect():
    runs = [[(d.name, d.mask.sum(), d.score) for d in _detect(realism_preset("realistic"),
                                                                names=n, seed=s)[0]]
            for s in (0, 0, 1, 2, 3) for n in [("table", "bed", "desk", "couch")]]
    assert runs[0] == runs[1]
    perfect = [(d.name, d.mask.sum(), d.score) for d in
               _detect(realism_preset("perfect"), names=("table", "bed", "desk", "couch"))[0]]
    assert any(r != perfect for r in runs)
    assert len({str(r) for r in runs[1:]}) > 1
    with pytest.raises(ConfigError, match="preset"):
        realism_preset("psychic")
    with pytest.raises(ConfigError, match="miss_rate"):
        DetectorRealism(miss_rate=2.0).check()


class _FixedDetector:
    """A stand-in for a real open-vocabulary detector."""

    def __init__(self, detections):
        self.detections, self.asked = detections, []

    def detect(self, image, names, **context):
        self.asked.append(tuple(names))
        return self.detections

    def config(self):
        return {"detector": "fixed"}


def test_any_detector_plugs_in_and_low_scores_are_dropped():
    mask_a = np.zeros((H, W), bool)
    mask_a[0:5, 0:5] = True
    mask_b = np.zeros((H, W), bool)
    mask_b[30:40, 30:40] = True
    mask_c = np.zeros((H, W), bool)
    mask_c[45:, 60:] = True
    detector = _FixedDetector([Detection("table", mask_a, 0.9), Detection("desk", mask_b, 0.2),
                               Detection("couch", mask_c, 0.99)])  # couch: not asked
    method = PriorDetectorMethod(detector=detector, min_score=0.5)
    prob = method.predict(np.zeros((H, W, 3), np.uint8), "laptop")
    assert detector.asked == [("desk", "table")]
    assert np.array_equal(prob > 0.5, mask_a)
    assert method.config()["detector"] == "fixed"
    with pytest.raises(ConfigError, match="keep"):
        PriorDetectorMethod(keep="smallest")
