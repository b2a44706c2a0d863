"""The inpainting pipeline end to end: on the tiny simulated dataset and on synthetic
photos with COCO annotations; resume after an interruption; the CLI."""

import json

import numpy as np
import pytest

from sp_drake.cli import main
from sp_drake.data.dataset import SPDataset
from sp_drake.data.format import read_manifest, read_parts
from sp_drake.data.inpaint import pipeline
from sp_drake.data.inpaint.build import build_dataset
from sp_drake.data.inpaint.config import InpaintConfig
from sp_drake.data.validate import validate_dataset
from sp_drake.errors import ConfigError, DatasetError
from sp_drake.files import write_png
from sp_drake.sim.truth.labels import decode_label
from tests.data.test_inpaint_stages import textured


# The tiny 64 x 48 images are too small for the feature re-detector (3 x 4 cells at stride
# 16, all context), so the pipeline's mechanics are tested with the appearance one.
TINY = dict(targets_per_image=0, redetector="appearance")


def test_sim_pipeline_writes_valid_samples(tiny_dataset, tmp_path):
    src, _ = tiny_dataset
    out = tmp_path / "inp"
    s = build_dataset(out, InpaintConfig(**TINY), from_sim=src, progress=False)
    assert validate_dataset(out) == []
    records = read_manifest(out)
    assert s["samples"] == len(records) > 0 and s["failed"] == 0
    assert s["truly_failed"] >= s["caught"] and "false_alarms" in s
    assert {r["enhancer"] for r in records} == {"noise-denoise", "img2img"}
    for r in records:
        roles = [x["role"] for x in r["removed"]]
        assert roles.count("target") >= 1 and roles.count("distractor") <= 4
        assert all(x["category"] != r["category"] for x in r["removed"]
                   if x["role"] == "distractor")
        assert r["target_pixels"] > 0 and r["inpainter"] == "telea"
        assert r["source"]["kind"] == "sim" and r["artifact"]["inside"] is not None
    item = SPDataset(out, "train")[0] if SPDataset(out, "train") else SPDataset(out, "val")[0]
    assert item["target"].sum() > 0
    with pytest.raises(DatasetError, match="other sources or options"):
        build_dataset(out, InpaintConfig(seed=1), from_sim=src, progress=False)


def test_the_feature_filter_records_its_evidence_and_discards_by_it(tiny_dataset, tmp_path):
    src, _ = tiny_dataset
    config = InpaintConfig(targets_per_image=0, enhance=["none"])
    s = build_dataset(tmp_path / "inp", config, from_sim=src, progress=False)
    checks = [c for p in read_parts(tmp_path / "inp") for c in p["filter"]]
    assert checks and all(len(c["similarity"]) == 4 for c in checks)
    discarded = [c["similarity"][2] > config.feature_similarity for c in checks]
    assert [not c["passed"] for c in checks] == discarded
    assert s["discarded"] == sum(discarded)


def test_resume_after_interruption(tiny_dataset, tmp_path, monkeypatch):
    src, _ = tiny_dataset
    config = InpaintConfig(**TINY, enhance=["noise-denoise"])
    clean = tmp_path / "clean"
    build_dataset(clean, config, from_sim=src, progress=False)

    real, calls = pipeline._write_sample, []

    def crash_on_fifth(*args, **kwargs):
        calls.append(1)
        if len(calls) == 5:
            raise KeyboardInterrupt  # killed while writing a sample
        return real(*args, **kwargs)

    monkeypatch.setattr(pipeline, "_write_sample", crash_on_fifth)
    out = tmp_path / "resumed"
    with pytest.raises(KeyboardInterrupt):
        build_dataset(out, config, from_sim=src, progress=False)
    done = read_parts(out)
    assert not (out / "manifest.jsonl").exists() and 1 <= len(done) < len(read_parts(clean))
    assert len(list((out / "samples").rglob("*.rgb.png"))) >= sum(len(p["samples"]) for p in done)
    monkeypatch.setattr(pipeline, "_write_sample", real)
    build_dataset(out, config, from_sim=src, progress=False)
    assert validate_dataset(out) == []
    assert json.dumps(read_manifest(out)) == json.dumps(read_manifest(clean))


def _photos(tmp_path):
    """Two photos: a vase and a book on a couch; a huge potted plant; plus COCO records."""
    folder = tmp_path / "photos"
    images, annotations = [], []
    for i in range(2):
        image = textured(48, 64)
        image[30:48] = (60, 60, 150)  # couch
        image[20:30, 10:20] = (230, 20, 20)  # vase
        image[24:30, 40:52] = (20, 200, 40)  # book
        image[0:20, 30 + 4 * i:64] = (200, 200, 0)  # a plant over 10% of the image
        write_png(folder / f"room{i}.png", image)
        images.append({"id": i, "file_name": f"room{i}.png", "height": 48, "width": 64})
        for cat, (x, y, w, h) in ((86, (10, 20, 10, 10)), (84, (40, 24, 12, 6)),
                                  (63, (0, 30, 64, 18)), (64, (30 + 4 * i, 0, 34 - 4 * i, 20))):
            poly = [[x, y, x + w, y, x + w, y + h, x, y + h]]
            annotations.append({"id": len(annotations) + 1, "image_id": i, "category_id": cat,
                                "segmentation": poly, "bbox": [x, y, w, h], "iscrowd": 0})
    (folder / "notes.txt").write_text("not an image")
    coco = tmp_path / "coco.json"
    coco.write_text(json.dumps({"images": images, "annotations": annotations, "categories": [
        {"id": 86, "name": "vase"}, {"id": 84, "name": "book"}, {"id": 63, "name": "couch"},
        {"id": 64, "name": "potted plant"}]}))
    return folder, coco


def test_photos_with_coco_annotations(tmp_path):
    folder, coco = _photos(tmp_path)
    out = tmp_path / "web"
    s = build_dataset(out, InpaintConfig(**TINY), images=folder, annotations=coco,
                      progress=False)
    assert validate_dataset(out) == []
    records = read_manifest(out)
    assert s["sources"] == 2 and "truly_failed" not in s
    assert {r["category"] for r in records} == {"vase", "book"}  # the large plant: never
    assert len(records) == 2 * 2 * 2  # 2 photos x 2 targets x 2 enhancers
    ds = SPDataset(out, "train")
    for i, r in enumerate(ds.records):
        assert not r["has_labels"] and r["source"]["kind"] == "photo"
        assert r["source"]["image"] in ("room0.png", "room1.png")
        assert [x["category"] for x in r["removed"] if x["role"] == "distractor"] == \
            [{"vase": "book", "book": "vase"}[r["category"]]]
        raw = ds.raw(i)
        assert decode_label(r["target_instances"][0]).category == r["category"]
        assert np.isinf(raw.depth).all() and not raw.surfaces.any()
        assert raw.rgb[22:28, 12:18, 0].mean() < 180  # the red vase is gone from every sample
        receptacles = {decode_label(v).category for v in np.unique(raw.receptacles) if v}
        assert receptacles == ({"couch"} if r["category"] == "book" else set())


def test_cli_inpaint_build(tmp_path, capsys):
    folder, coco = _photos(tmp_path)
    out = tmp_path / "web"
    argv = ["inpaint", "build", "--images", str(folder), "--annotations", str(coco), "--out",
            str(out), "--workers", "1", "--enhance", "none", "--quiet"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "2 source images: 2 used" in text and "validate: 0 problem(s)" in text
    assert main(argv) == 0  # running it again finds it complete
    assert main(["inpaint", "build", "--images", str(folder), "--out", str(out)]) == 2
    assert "--annotations" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="enhance"):
        InpaintConfig(enhance=["sharpen"]).check()
