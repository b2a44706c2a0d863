"""Generation end to end on tiny scenes: loader round trip, resume after kill -9, validate,
camera effects on train images only, version 1 datasets read but not resumed."""

import json
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest

from sp_drake.data import generate, scene_samples
from sp_drake.data.camera_effects import CameraEffects
from sp_drake.data.coco import export_coco
from sp_drake.data.dataset import SPDataset
from sp_drake.data.format import (FORMAT_VERSION, part_path, read_info, read_manifest,
                                  read_parts, read_sample)
from sp_drake.data.generate import count_table, generate_dataset
from sp_drake.data.validate import validate_dataset
from sp_drake.errors import DatasetError, SceneError
from sp_drake.sim.scene.house_sampler import sample_house
from sp_drake.sim.scene.house_spec import room_at
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_spec import scene_to_yaml
from tests.conftest import tiny_config


def test_tiny_generation_is_valid_and_split_by_scene(tiny_dataset):
    root, records = tiny_dataset
    assert records and validate_dataset(root) == []
    by_scene = {}
    for r in records:
        by_scene.setdefault(r["scene_id"], set()).add(r["split"])
    assert all(len(s) == 1 for s in by_scene.values())  # a scene lives in one split
    assert {r["split"] for r in records} == {"train", "val", "test"}
    assert {r["view_kind"] for r in records} == {"object", "random"}
    assert any(r["target_pixels"] > 0 for r in records)
    table = count_table(records)
    assert "cushion" in table and str(len(records)) in table


def test_loader_round_trip(tiny_dataset):
    root, records = tiny_dataset
    ds = SPDataset(root, "train")
    assert len(ds) == sum(r["split"] == "train" for r in records)
    item = ds[0]
    raw = ds.raw(0)
    assert item["image"].shape == (3, 48, 64)
    assert np.array_equal((item["image"].permute(1, 2, 0).numpy() * 255).round(), raw.rgb)
    assert np.array_equal(item["target"].numpy() > 0, raw.target > 0)
    assert np.array_equal(item["surfaces"].numpy(), raw.surfaces)
    assert item["depth"].shape == (1, 48, 64)
    small = SPDataset(root, "train", size=(24, 32))[0]
    assert small["image"].shape == (3, 24, 32) and small["target"].shape == (24, 32)
    assert small["intrinsics"][0, 0] == pytest.approx(item["intrinsics"][0, 0] / 2)
    with pytest.raises(DatasetError, match="train split only"):
        SPDataset(root, "val", augment=True)


def test_same_config_same_samples(tiny_dataset, tmp_path):
    root, records = tiny_dataset
    again = generate_dataset(tmp_path / "again", tiny_config(), progress=False)
    assert [r["id"] for r in again] == [r["id"] for r in records]
    assert json.dumps(again, sort_keys=True) == json.dumps(records, sort_keys=True)


def test_kill_9_then_resume_finishes_cleanly(tiny_dataset, tmp_path):
    _, clean = tiny_dataset
    root = tmp_path / "killed"
    code = ("import sys; from tests.conftest import tiny_config; "
            "from sp_drake.data.generate import generate_dataset; "
            f"generate_dataset({str(root)!r}, tiny_config(), progress=False)")
    proc = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 120
    while time.time() < deadline and not part_path(root, 0).is_file():
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert part_path(root, 0).is_file() and not (root / "manifest.jsonl").exists()
    records = generate_dataset(root, tiny_config(), progress=False)
    assert sorted(r["id"] for r in records) == sorted(r["id"] for r in clean)
    assert validate_dataset(root) == []


def test_resume_with_another_config_is_refused(tiny_dataset):
    root, _ = tiny_dataset
    other = tiny_config()
    other.seed = 99
    with pytest.raises(DatasetError, match="another config"):
        generate_dataset(root, other, progress=False)


def test_validate_reports_damage_by_sample(tiny_dataset, tmp_path):
    src, records = tiny_dataset
    root = tmp_path / "damaged"
    shutil.copytree(src, root)
    a, b, c = records[0], records[1], records[2]
    (root / a["files"]["target"]).unlink()
    (root / b["files"]["rgb"]).write_bytes(b"not a png")
    np.save(root / c["files"]["depth"], np.zeros((3, 3), np.float16))
    problems = validate_dataset(root)
    flagged = {p.sample_id for p in problems}
    assert {a["id"], b["id"], c["id"]} <= flagged
    lines = (root / "manifest.jsonl").read_text().splitlines()
    (root / "manifest.jsonl").write_text("\n".join(lines[1:]) + "\n")
    assert any("not in manifest" in p.message for p in validate_dataset(root))
    val = next(i for i, line in enumerate(lines[1:], 1) if '"split": "val"' in line)
    effects = next(r["camera_effects"] for r in records if r["split"] == "train")
    lines[val] = json.dumps({**json.loads(lines[val]), "camera_effects": effects})
    (root / "manifest.jsonl").write_text("\n".join(lines[1:]) + "\n")
    assert any("camera_effects is set on a val sample" in p.message
               for p in validate_dataset(root))


def test_failed_scene_is_recorded_and_skipped(tmp_path, monkeypatch):
    def impossible(seed, room_type=None):
        raise SceneError(f"could not lay out a {room_type} for seed {seed}")

    monkeypatch.setattr(scene_samples, "sample_scene", impossible)
    # in this process (no worker limit), where the patched sampler is the one called
    monkeypatch.setattr(generate, "SCENE_COST", replace(generate.SCENE_COST, max_per_worker=0))
    records = generate_dataset(tmp_path / "failing", tiny_config(scenes=2), progress=False)
    assert records == []
    parts = read_parts(tmp_path / "failing")
    assert [p["status"] for p in parts] == ["failed", "failed"]
    assert "could not lay out" in parts[0]["error"]
    assert read_manifest(tmp_path / "failing") == []


def test_targets_only_keeps_the_samples_with_a_visible_target(tiny_dataset):
    root, _ = tiny_dataset
    everything = SPDataset(root, "train")
    with_target = SPDataset(root, "train", targets_only=True)
    assert all(r["target_pixels"] > 0 for r in with_target.records)
    assert len(with_target) == sum(r["target_pixels"] > 0 for r in everything.records)
    assert 0 < len(with_target) < len(everything)


@pytest.fixture(scope="module")
def clean_twin(tiny_dataset, tmp_path_factory):
    """The tiny dataset generated again with camera effects off."""
    config = tiny_config()
    config.camera_effects.enabled = False
    root = tmp_path_factory.mktemp("clean") / "sp"
    return root, generate_dataset(root, config, progress=False)


def test_several_roots_are_one_split_in_order(tiny_dataset, clean_twin):
    first, second = SPDataset(tiny_dataset[0], "train"), SPDataset(clean_twin[0], "train")
    both = SPDataset([tiny_dataset[0], clean_twin[0]], "train")
    assert len(both) == len(first) + len(second) > len(first) > 0
    assert both.records == first.records + second.records
    # a sample with camera effects in the first root is a clean render in the second
    i = next(i for i, r in enumerate(first.records) if r["camera_effects"] is not None)
    n = len(first)
    assert np.array_equal(both.raw(i).rgb, first.raw(i).rgb)
    assert np.array_equal(both.raw(n + i).rgb, second.raw(i).rgb)
    assert not np.array_equal(both.raw(n + i).rgb, first.raw(i).rgb)
    with pytest.raises(DatasetError, match="no dataset root"):
        SPDataset([], "train")
    with pytest.raises(DatasetError, match=r"nowhere is not an SP dataset"):
        SPDataset([tiny_dataset[0], tiny_dataset[0].parent / "nowhere"], "train")


def test_train_images_get_recorded_effects_and_nothing_else_changes(tiny_dataset, clean_twin):
    root, records = tiny_dataset
    clean_root, clean = clean_twin
    assert read_info(root)["version"] == FORMAT_VERSION == 2
    assert all(r["camera_effects"] is None for r in clean)
    assert [{**r, "camera_effects": None} for r in records] == clean  # same views, same files
    for r, c in zip(records, clean):
        x, y = read_sample(root, r), read_sample(clean_root, c)
        for key in ("depth", "labels", "target", "receptacles", "surfaces"):
            assert np.array_equal(getattr(x, key), getattr(y, key)), (r["id"], key)
        if r["split"] == "train":
            CameraEffects.from_dict(r["camera_effects"])
            diff = np.abs(x.rgb.astype(float) - y.rgb)
            assert 0 < diff.mean() < 20, r["id"]
        else:
            assert r["camera_effects"] is None and np.array_equal(x.rgb, y.rgb), r["id"]
    assert validate_dataset(clean_root) == []


def test_samples_point_at_their_scene_and_its_appearance(tiny_dataset):
    root, records = tiny_dataset
    for r in {r["scene_id"]: r for r in records}.values():
        text = (root / r["scene_file"]).read_text()
        assert "lighting:" in text and "material:" in text
        assert text == scene_to_yaml(sample_scene(r["scene_seed"], r["room_type"]))


def _as_version_1(src, root):
    """A copy of `src` as the version 1 generator wrote it: no camera_effects, no
    scene_file, version 1 in dataset.json."""
    shutil.copytree(src, root)
    info = json.loads((root / "dataset.json").read_text())
    info["version"] = 1
    del info["config"]["camera_effects"]
    (root / "dataset.json").write_text(json.dumps(info))

    def old(r):
        return {k: v for k, v in r.items() if k not in ("camera_effects", "scene_file")}

    for path in (root / "parts").glob("*/*.json"):
        part = json.loads(path.read_text())
        part["samples"] = [old(r) for r in part["samples"]]
        path.write_text(json.dumps(part))
    lines = (root / "manifest.jsonl").read_text().splitlines()
    (root / "manifest.jsonl").write_text(
        "".join(json.dumps(old(json.loads(line))) + "\n" for line in lines))


def test_version_1_dataset_reads_as_clean_and_is_not_resumed(tiny_dataset, tmp_path):
    root = tmp_path / "v1"
    _as_version_1(tiny_dataset[0], root)
    assert "camera_effects" not in (root / "manifest.jsonl").read_text()
    train = SPDataset(root, "train")
    assert len(train) and train.raw(0).record["camera_effects"] is None
    assert train[0]["image"].shape == (3, 48, 64)
    assert validate_dataset(root) == []
    assert sum(export_coco(root, tmp_path / "coco").values()) == len(read_manifest(root))
    with pytest.raises(DatasetError, match=r"dataset at .*v1 is format v1; .*regenerate"):
        generate_dataset(root, tiny_config(), progress=False)


def test_unknown_format_version_is_refused(tiny_dataset, tmp_path):
    root = tmp_path / "v9"
    shutil.copytree(tiny_dataset[0], root)
    info = json.loads((root / "dataset.json").read_text())
    (root / "dataset.json").write_text(json.dumps({**info, "version": 9}))
    with pytest.raises(DatasetError, match="v9, expected sp_drake.sp_dataset v1 or v2"):
        SPDataset(root, "train")


def test_target_rich_training_data(tiny_dataset, tmp_path):
    """With a minimum target fraction, train samples show a target that big (the rest are
    counted as dropped), val/test keep every sample; per-category view counts add views."""
    _, everything = tiny_dataset
    config = tiny_config()
    config.train_min_target_fraction = 0.02
    config.views.views_per_category = {"book": 3}
    records = generate_dataset(tmp_path / "rich", config, workers=1, progress=False)
    train = [r for r in records if r["split"] == "train"]
    assert train and all(r["target_pixels"] >= 0.02 * r["width"] * r["height"] for r in train)
    dropped = sum(p["dropped_train_samples"] for p in read_parts(tmp_path / "rich"))
    small = [r for r in everything if r["split"] == "train"
             and r["target_pixels"] < 0.02 * r["width"] * r["height"]]
    assert dropped >= len(small) > 0
    def random_held_out(rs):
        return [r["category"] for r in rs if r["split"] != "train" and r["view_kind"] == "random"]
    assert random_held_out(records) == random_held_out(everything)
    books = [r for r in records if r["view_kind"] == "object" and "book" in r["looked_at"]]
    old_books = [r for r in everything if r["view_kind"] == "object" and "book" in r["looked_at"]]
    assert len({(r["scene_id"], r["view_index"]) for r in books}) > len(
        {(r["scene_id"], r["view_index"]) for r in old_books})


def test_dataset_config_file_and_flags(tmp_path):
    from sp_drake.cli import main

    (tmp_path / "data.yaml").write_text(
        "scenes: 1\nseed: 5\ncamera: {width: 48, height: 36}\ntrain_min_target_fraction: 0.5\n"
        "views: {views_per_object: 1, candidates_per_object: 2, random_views_per_scene: 1}\n")
    assert main(["data", "generate", "--config", str(tmp_path / "data.yaml"),
                 "--width", "40", "--out", str(tmp_path / "d"), "--quiet"]) == 0
    config = read_info(tmp_path / "d")["config"]
    assert config["camera"]["width"] == 40 and config["camera"]["height"] == 36
    assert config["train_min_target_fraction"] == 0.5 and config["scenes"] == 1
    (tmp_path / "bad.yaml").write_text("views: {views_per_category: {unicorn: 2}}\n")
    assert main(["data", "generate", "--config", str(tmp_path / "bad.yaml"),
                 "--out", str(tmp_path / "e"), "--quiet"]) == 2


def test_a_house_dataset_takes_each_view_inside_one_room(tmp_path):
    config = replace(tiny_config(scenes=1), house_rooms=3,
                     splits={"train": 1.0, "val": 0.0, "test": 0.0})
    records = generate_dataset(tmp_path / "houses", config, workers=1, progress=False)
    assert records and validate_dataset(tmp_path / "houses") == []
    house = sample_house(scene_samples.scene_seed(config, 0), 3)
    assert {r["room_type"] for r in records} == {"house"}
    objects = {o.name: o for o in house.objects}
    for r in records:
        x, y = np.asarray(r["X_WC"])[:2, 3]
        room = room_at(house.rooms, x, y)
        assert room is not None  # never in a wall or a doorway
        if r["view_kind"] == "object":
            looked_at = objects[r["looked_at"]]
            assert room_at(house.rooms, *looked_at.xyz[:2]).name == room.name
