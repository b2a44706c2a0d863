"""COCO RLE export/import round-trips exactly; official-style records import too."""

import json
import shutil

import cv2
import numpy as np
import pytest

from sp_drake.data.coco import decode, encode, export_coco, import_coco
from sp_drake.data.dataset import SPDataset
from sp_drake.data.format import read_manifest, read_sample
from sp_drake.data.validate import validate_dataset
from sp_drake.errors import DatasetError


def test_rle_round_trip():
    m = np.zeros((7, 9), bool)
    m[1:4, 2:8] = True
    m[6, 0] = True
    rle = encode(m)
    assert isinstance(rle["counts"], str) and rle["size"] == [7, 9]
    assert np.array_equal(decode(rle), m)


def test_export_then_import_is_exact(tiny_dataset, tmp_path):
    root, records = tiny_dataset
    counts = export_coco(root, tmp_path / "coco")
    assert sum(counts.values()) == len(records)
    rows = json.loads((tmp_path / "coco" / "train" / "train_records.json").read_text())
    with_target = next(r for r in rows if r["annotations"])
    a = with_target["annotations"][0]
    assert {"segmentation", "object_category", "bbox", "receptacle_mask"} <= set(a)
    assert import_coco(tmp_path / "coco", tmp_path / "back") == len(records)
    assert validate_dataset(tmp_path / "back") == []
    original = {r["id"]: r for r in records}
    for r in read_manifest(tmp_path / "back"):
        x, y = read_sample(root, original[r["id"]]), read_sample(tmp_path / "back", r)
        for key in ("rgb", "depth", "target", "receptacles", "surfaces"):
            assert np.array_equal(getattr(x, key), getattr(y, key)), (r["id"], key)
        assert x.category == y.category
        assert r["camera_effects"] == original[r["id"]]["camera_effects"]
    assert any(r["camera_effects"] for r in read_manifest(tmp_path / "back"))


def test_a_failed_export_leaves_nothing(tiny_dataset, tmp_path):
    root, records = tiny_dataset
    broken = tmp_path / "broken"
    shutil.copytree(root, broken)
    last = records[-1]  # the last sample written: the export fails after many files
    (broken / last["files"]["depth"]).write_bytes(b"not an array")
    with pytest.raises(DatasetError, match="cannot read"):
        export_coco(broken, tmp_path / "coco")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken"]


def test_export_refuses_a_folder_with_files(tiny_dataset, tmp_path):
    (tmp_path / "coco").mkdir()
    (tmp_path / "coco" / "keep.txt").write_text("mine")
    with pytest.raises(DatasetError, match="not an empty folder"):
        export_coco(tiny_dataset[0], tmp_path / "coco")
    assert (tmp_path / "coco" / "keep.txt").read_text() == "mine"


def test_official_style_records_import_and_load(tmp_path):
    src = tmp_path / "official" / "train"
    (src / "images").mkdir(parents=True)
    image = np.zeros((20, 30, 3), np.uint8)
    cv2.imwrite(str(src / "images" / "a.png"), image)
    target = np.zeros((20, 30), bool)
    target[5:10, 5:10] = True
    sofa = np.zeros((20, 30), bool)
    sofa[8:20, :] = True
    records = [{"img_path": "train/images/a.png",
                "annotations": [{"object_category": "cushion", "segmentation": encode(target),
                                 "bbox": [5, 5, 5, 5], "receptacle_mask": [encode(sofa)]}]}]
    (src / "train_records.json").write_text(json.dumps(records))
    assert import_coco(tmp_path / "official", tmp_path / "ds") == 1
    item = SPDataset(tmp_path / "ds", "train")[0]
    assert item["category"] == "cushion"
    assert item["target"].sum() == 25 and (item["receptacles"] > 0).sum() == sofa.sum()
    assert validate_dataset(tmp_path / "ds") == []
    assert read_manifest(tmp_path / "ds")[0]["camera_effects"] is None
    records[0]["camera_effects"] = {"gain": 1.0}
    (src / "train_records.json").write_text(json.dumps(records))
    with pytest.raises(DatasetError, match="record 0: camera_effects must have the keys"):
        import_coco(tmp_path / "official", tmp_path / "ds2")
