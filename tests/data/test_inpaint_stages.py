"""Each stage of the inpainting pipeline on tiny synthetic images."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from sp_drake.data.inpaint.categories import OBJECT_NAMES, RECEPTACLE_NAMES, map_name
from sp_drake.data.inpaint.detectors import CocoAnnotations, Detection
from sp_drake.data.inpaint.enhancers import make_enhancer
from sp_drake.data.inpaint.config import InpaintConfig
from sp_drake.data.inpaint.filter import (FEATURE_LEVEL, AppearanceMatcher, FeatureMatcher,
                                          check_removal, remaining_fraction)
from sp_drake.data.inpaint.inpainters import dilate, make_inpainter, too_large
from sp_drake.data.inpaint.pipeline import eligible_targets, sample_distractors, sample_targets
from sp_drake.data.inpaint.sources import SourceImage
from sp_drake.errors import CheckpointError, ConfigError, DatasetError
from sp_drake.sim.truth.labels import decode_label
from sp_drake.vocabulary import OBJECT_CATEGORIES, RECEPTACLE_CATEGORIES


def textured(h=64, w=64):
    """A smooth two-tone wood-like texture, no saturated red anywhere."""
    y, x = np.mgrid[0:h, 0:w]
    t = 0.5 + 0.25 * np.sin(x / 3.0) + 0.25 * np.sin((x + 2 * y) / 7.0)
    rgb = np.stack([90 + 60 * t, 110 + 50 * t, 80 + 40 * t], -1)
    return rgb.round().astype(np.uint8)


def with_square(bg, y0=24, x0=20, size=12, colour=(230, 20, 20)):
    image, mask = bg.copy(), np.zeros(bg.shape[:2], bool)
    mask[y0:y0 + size, x0:x0 + size] = True
    image[mask] = colour
    return image, mask


@pytest.mark.parametrize("name", ["telea", "ns"])
def test_inpainting_removes_a_square_from_texture(name):
    bg = textured()
    image, mask = with_square(bg)
    out = make_inpainter(name).inpaint(image, dilate(mask, 0.02), np.random.default_rng(0))
    before = np.abs(image.astype(int) - bg)[mask].mean()
    after = np.abs(out.astype(int) - bg)[mask].mean()
    assert after < 0.15 * before  # the square is gone, background colours in its place
    assert (out[mask][:, 0].astype(int) - out[mask][:, 1] < 60).all()  # no red left
    assert np.array_equal(out[~dilate(mask, 0.02)], image[~dilate(mask, 0.02)])
    square = Detection("vase", mask, 4001)
    assert check_removal([square], AppearanceMatcher(image, [square]).detect(out)).passed


def test_filter_discards_a_failed_inpaint():
    image, mask = with_square(textured())
    square = Detection("vase", mask, 4001)
    failed = image.copy()  # an inpainter that changed nothing
    result = check_removal([square], AppearanceMatcher(image, [square]).detect(failed))
    assert not result.passed and result.worst_iou == 1.0 and result.instance == 4001
    half = make_inpainter("telea").inpaint(image, mask, None)
    half[:18] = image[:18]  # the top half of the square survives: IoU 0.5, kept
    assert check_removal([square], AppearanceMatcher(image, [square]).detect(half)).passed
    other = Detection("book", mask, 3001)  # a re-detection of another category never counts
    assert check_removal([square], [other]).passed
    free = textured()
    assert remaining_fraction(failed, image, free, mask) == 1.0
    assert remaining_fraction(free, image, free, mask) == 0.0


def test_feature_filter_sees_an_object_that_a_smoothing_inpainter_left_behind():
    bg = textured(96, 128)
    image, mask = with_square(bg, y0=30, x0=40, size=24)
    image[mask] = np.where((np.indices((24, 24)).sum(0) // 4 % 2)[..., None].repeat(3, -1)
                           .reshape(-1, 3).astype(bool), 230, 20)  # a checked object
    square = Detection("vase", mask, 4001)
    removed = make_inpainter("telea").inpaint(image, dilate(mask, 0.02), None)
    matcher = FeatureMatcher(image, [square])
    assert check_removal([square], matcher.detect(removed)).passed
    gone = matcher.scores[4001][FEATURE_LEVEL]
    # A failed removal that only softened the object: every pixel moved by more than the
    # colour tolerance, so the appearance matcher finds nothing; its features still match.
    softened = image.copy()
    softened[mask] = (0.85 * image[mask] + 0.15 * 128).astype(np.uint8) + 1
    assert check_removal([square], AppearanceMatcher(image, [square]).detect(softened)).passed
    result = check_removal([square], matcher.detect(softened))
    assert not result.passed and result.instance == 4001
    assert matcher.scores[4001][FEATURE_LEVEL] > gone + 0.2
    assert matcher.detect(image) == [square]
    assert matcher.scores[4001] == pytest.approx([1.0] * 4)  # every level


def test_inpaint_config_refuses_an_unknown_redetector_and_a_bad_similarity():
    with pytest.raises(ConfigError, match="redetector"):
        InpaintConfig(redetector="owl").check()
    with pytest.raises(ConfigError, match="feature_similarity"):
        InpaintConfig(feature_similarity=1.5).check()


def test_masks_are_dilated_and_large_ones_dropped():
    mask = np.zeros((100, 100), bool)
    mask[40:50, 40:50] = True
    grown = dilate(mask, 0.02)  # 2 px
    assert grown[38, 45] and not grown[37, 45] and grown.sum() > mask.sum()
    assert np.array_equal(dilate(mask, 0.0), mask)
    assert not too_large(mask, 0.10)
    big = np.zeros((100, 100), bool)
    big[:, :11] = True  # 11% of the image
    objects = [Detection("vase", mask, 4001), Detection("book", big, 3001),
               Detection("book", mask, 3002)]
    assert eligible_targets(objects, 0.10) == ["vase"]  # one book too large: no book target
    picked = sample_distractors(objects, "vase", np.random.default_rng(0), 1, 4, 0.10)
    assert [d.instance_id for d in picked] == [3002]  # the large book is never inpainted


def test_distractors_are_1_to_4_instances_of_other_categories():
    rng = np.random.default_rng(3)
    m = np.zeros((8, 8), bool)
    objects = [Detection(c, m, 1000 * (1 + i) + k) for i, c in enumerate(OBJECT_CATEGORIES)
               for k in (1, 2)]
    counts = set()
    for _ in range(200):
        picked = sample_distractors(objects, "vase", rng)
        counts.add(len(picked))
        assert all(d.category != "vase" for d in picked)
        assert len({d.instance_id for d in picked}) == len(picked)
    assert counts == {1, 2, 3, 4}
    few = [Detection("vase", m, 4001), Detection("book", m, 3001)]
    assert len(sample_distractors(few, "vase", rng, 2, 4)) == 1  # only one other instance
    assert sample_distractors(few[:1], "vase", rng) == []
    targets = sample_targets(["book", "vase", "laptop"], 2, rng)
    assert len(set(targets)) == 2 and sample_targets(["book", "vase"], 0, rng) == ["book",
                                                                                     "vase"]


def test_coco_category_mapping():
    assert set(OBJECT_NAMES.values()) <= set(OBJECT_CATEGORIES)
    assert set(RECEPTACLE_NAMES.values()) <= set(RECEPTACLE_CATEGORIES)
    assert map_name("potted plant") == "potted plant" and map_name("Potted_Plant") == \
        "potted plant"
    assert map_name("clock") == "alarm clock" and map_name("couch") == "couch"
    assert map_name("dining table") == "table" and map_name("desk-stuff") == "desk"
    assert map_name("shelf") == "shelves" and map_name("pillow") == "cushion"
    assert map_name("chair") is None and map_name("person") is None


def _coco_file(tmp_path):
    seg_vase = [[10, 10, 20, 10, 20, 20, 10, 20]]  # polygon, 10 x 10 box
    data = {"images": [{"id": 7, "file_name": "a.png", "height": 40, "width": 50}],
            "categories": [{"id": 86, "name": "vase"}, {"id": 63, "name": "couch"},
                           {"id": 62, "name": "chair"}, {"id": 84, "name": "book"}],
            "annotations": [
                {"id": 1, "image_id": 7, "category_id": 86, "segmentation": seg_vase,
                 "bbox": [10, 10, 10, 10], "iscrowd": 0},
                {"id": 2, "image_id": 7, "category_id": 63, "segmentation": [],
                 "bbox": [0, 25, 50, 15], "iscrowd": 0},
                {"id": 3, "image_id": 7, "category_id": 62, "segmentation": seg_vase,
                 "bbox": [10, 10, 10, 10], "iscrowd": 0},
                {"id": 4, "image_id": 7, "category_id": 84, "iscrowd": 1, "bbox": [0, 0, 5, 5],
                 "segmentation": {"size": [40, 50], "counts": [0, 2000]}}]}
    path = tmp_path / "coco.json"
    path.write_text(json.dumps(data))
    return path


def test_coco_annotations_detect_our_categories(tmp_path):
    coco = CocoAnnotations.load(_coco_file(tmp_path))
    a_png = SimpleNamespace(source=SourceImage("a.png", "train", "a.png"))
    dets = coco.detect(np.zeros((40, 50, 3), np.uint8), a_png)
    by = {d.category: d for d in dets}
    assert sorted(by) == ["couch", "vase"]  # chair unmapped, the crowd of books ignored
    assert decode_label(by["vase"].instance_id).category == "vase"
    assert 90 <= by["vase"].mask.sum() <= 121 and by["vase"].is_object
    assert by["couch"].mask.sum() == 50 * 15 and not by["couch"].is_object  # box mask
    sub = coco.subset(["x/a.png"])  # looked up by bare name when not by path
    assert len(sub.detect(np.zeros((40, 50, 3), np.uint8),
                          SimpleNamespace(source=SourceImage("x/a.png", "train", "x/a.png")))) == 2
    with pytest.raises(DatasetError, match="annotations"):
        coco.detect(np.zeros((41, 50, 3), np.uint8), a_png)
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(DatasetError, match="COCO instances"):
        CocoAnnotations.load(tmp_path / "bad.json")


def test_enhancers_keep_the_image_and_renew_its_texture():
    image, _ = with_square(textured())
    for name in ("noise-denoise", "img2img"):
        a = make_enhancer(name).enhance(image, np.random.default_rng(1))
        b = make_enhancer(name).enhance(image, np.random.default_rng(1))
        assert a.shape == image.shape and a.dtype == np.uint8 and np.array_equal(a, b)
        diff = np.abs(a.astype(int) - image).mean()
        assert 0.5 < diff < 12  # changed everywhere a little, still the same picture
    assert make_enhancer("none").enhance(image, None) is image


def test_learned_models_need_local_weights(tmp_path):
    with pytest.raises(ConfigError, match="--inpaint-weights"):
        make_inpainter("lama")
    with pytest.raises(CheckpointError, match="do not exist"):
        make_inpainter("sd", weights=str(tmp_path / "missing"))
    with pytest.raises(ConfigError, match="diffusers|weights"):
        make_enhancer("img2img", weights=str(tmp_path))
    with pytest.raises(ConfigError, match="inpainter"):
        make_inpainter("photoshop")
