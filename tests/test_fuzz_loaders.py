"""Property-based tests of every loader that takes outside data: whatever the file holds,
the loader returns a valid object or raises the project's error type (`SPError`), never
another exception, and a failed import writes nothing.

Most inputs are a valid file with one part changed (a field set to any YAML/JSON value, a
file truncated or overwritten), which reaches far deeper than random bytes would."""

import copy
import io
import json
import math
import shutil
import tempfile
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
import yaml
from hypothesis import given
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_dump_typed
from safetensors.torch import load_file, save_file

from sp_drake.data.coco import encode, import_coco
from sp_drake.data.config import DatasetConfig, load_dataset_config
from sp_drake.data.dataset import SPDataset
from sp_drake.data.format import read_manifest
from sp_drake.data.validate import validate_dataset
from sp_drake.errors import SPError
from sp_drake.esp.config import EspConfig, load_esp_config
from sp_drake.esp.policy_memory import ARM_JOINTS
from sp_drake.planning.arm_mpc import ArmMPC
from sp_drake.esp.episodes import Episode, EpisodeSet, load_episodes, save_episodes
from sp_drake.image_io import read_rgb
from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig, read_model, write_model
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_spec import load_scene, scene_to_yaml, validate_scene
from sp_drake.training_config import TrainConfig, load_train_config
from sp_drake.typed_yaml import check_finite

SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=6))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=3)
                      | st.dictionaries(st.text(max_size=5), inner, max_size=3), max_leaves=6)


def _paths(data, prefix=()):
    """Every key path into nested dicts and lists."""
    items = (data.items() if isinstance(data, dict)
             else enumerate(data) if isinstance(data, list) else ())
    for k, v in items:
        yield prefix + (k,)
        yield from _paths(v, prefix + (k,))


def _mutated(draw, data):
    """`data` with one value somewhere (or a new key at the top) set to anything."""
    data = copy.deepcopy(data)
    paths = st.sampled_from(list(_paths(data)))
    path = draw(paths | st.tuples(st.text(max_size=6)) if isinstance(data, dict) else paths)
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    parent[path[-1]] = draw(VALUES)
    return data


def _write_yaml(path: Path, draw, valid: dict) -> None:
    """A mutated copy of `valid`, now and then a whole document of noise instead."""
    if draw(st.integers(0, 9)) == 0:
        path.write_bytes(draw(st.binary(max_size=40)))
    else:
        path.write_text(yaml.safe_dump(_mutated(draw, valid)))


def _loads_or_refuses(load, path):
    try:
        return load(path)
    except SPError:
        return None


@pytest.fixture(scope="module")
def valid_yaml():
    scene = sample_scene(3, "kitchen")
    episodes = EpisodeSet(episodes=[Episode(episode_id="a", category="toaster")])
    return {"dataset": yaml.safe_load(yaml_dump_typed(DatasetConfig())),
            "esp": yaml.safe_load(yaml_dump_typed(EspConfig())),
            "scene": yaml.safe_load(scene_to_yaml(scene)),
            "episodes": yaml.safe_load(yaml_dump_typed(episodes)),
            "train": json.loads(json.dumps(asdict(TrainConfig())))}


@given(data=st.data())
def test_typed_yaml_files_load_valid_or_refuse(valid_yaml, data):
    loaders = {"dataset": load_dataset_config, "esp": load_esp_config, "scene": load_scene,
               "episodes": load_episodes, "train": load_train_config}
    kind = data.draw(st.sampled_from(sorted(loaders)))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "in.yaml"
        _write_yaml(path, data.draw, valid_yaml[kind])
        loaded = _loads_or_refuses(loaders[kind], path)
    if loaded is None:
        return
    check_finite(loaded, "")
    if kind == "scene":
        validate_scene(loaded)
    elif kind == "train":
        assert isinstance(loaded.model, ModelConfig) and loaded.lr > 0
    else:
        loaded.check()  # what was loaded passes its own checks again
    if kind == "esp":  # a loaded config builds its arm controller
        ArmMPC(ARM_JOINTS, [-1.0] * len(ARM_JOINTS), [1.0] * len(ARM_JOINTS), loaded.mpc)


@given(field=st.sampled_from(["lr", "batch_size", "warmup_steps", "seed", "epochs", "model",
                              "dice", "precision", "val_limit"]), value=VALUES)
def test_train_config_from_any_value(field, value):
    try:
        config = TrainConfig.from_dict({field: value})
    except SPError:
        return
    assert config.batch_size >= 1 and config.lr > 0 and math.isfinite(config.lr)


def test_a_bad_arm_controller_section_is_refused_at_load(tmp_path):
    bad = tmp_path / "esp.yaml"
    for text, message in [("mpc: {horizon: 0}", "horizon >= 1"),
                          ("mpc: {velocity_limits: {arm: 0}}", "velocity limits must be"),
                          ("mpc: {acceleration_limits: {joint_wrist_pitch: -1}}",
                           "acceleration limits must be")]:
        bad.write_text(text + "\n")
        with pytest.raises(SPError, match=message):
            load_esp_config(bad)


def test_the_issues_examples_are_refused_with_their_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    for text, field in [("lr: -1", "lr -1.0"), ("batch_size: 0", "batch_size 0"),
                        ("model: {input_size: [50, 70]}", "model.input_size [50, 70]"),
                        ("model: {encoder: vit}", "model.encoder 'vit'"),
                        ("views: {radii: [.nan]}", "views.radii[0] nan"),
                        ("seed: -1", "seed -1")]:
        bad.write_text(text + "\n")
        load = load_dataset_config if text.startswith(("views", "seed")) else load_train_config
        with pytest.raises(SPError) as e:
            load(bad)
        assert str(bad) in str(e.value) and field in str(e.value) and "expected" in str(e.value)


# Images: any size from 1x1, gray / RGB / RGBA, 8 or 16 bit, PNG or JPEG, maybe truncated.
@given(h=st.integers(1, 24), w=st.integers(1, 24), channels=st.sampled_from([1, 3, 4]),
       depth=st.sampled_from([np.uint8, np.uint16]), ext=st.sampled_from([".png", ".jpg"]),
       cut=st.one_of(st.none(), st.floats(0, 1)), seed=st.integers(0, 9))
def test_any_image_file_reads_as_rgb_or_refuses(h, w, channels, depth, ext, cut, seed):
    pixels = np.random.default_rng(seed).integers(0, np.iinfo(depth).max, (h, w, channels))
    ext = ".png" if depth == np.uint16 or channels == 4 else ext  # JPEG: 8 bit, no alpha
    ok, encoded = cv2.imencode(ext, pixels.astype(depth).squeeze(-1) if channels == 1
                               else pixels.astype(depth))
    assert ok
    data = encoded.tobytes()
    if cut is not None:
        data = data[:int(len(data) * cut)]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"photo{ext}"
        path.write_bytes(data)
        image = _loads_or_refuses(read_rgb, path)
    if cut is None:
        assert image is not None  # every whole image of any size and kind is read
    if image is not None:
        assert image.dtype == np.uint8 and image.shape == (h, w, 3)


@given(st.binary(max_size=64))
def test_random_bytes_are_not_an_image(data):
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "x.png").write_bytes(data)
        image = _loads_or_refuses(read_rgb, Path(tmp) / "x.png")
    assert image is None or (image.ndim == 3 and image.shape[2] == 3)


# Datasets: one record of the tiny dataset's manifest or one of its files changed.
def _copy_dataset(src: Path, dst: Path) -> None:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("parts"))


@given(data=st.data())
def test_a_changed_manifest_record_loads_or_refuses(tiny_dataset, data):
    root, _ = tiny_dataset
    records = read_manifest(root)
    index = data.draw(st.integers(0, len(records) - 1))
    with tempfile.TemporaryDirectory() as tmp:
        copy_root = Path(tmp) / "sp"
        _copy_dataset(root, copy_root)
        lines = (copy_root / "manifest.jsonl").read_text().splitlines()
        lines[index] = json.dumps(_mutated(data.draw, json.loads(lines[index])))
        (copy_root / "manifest.jsonl").write_text("\n".join(lines) + "\n")
        try:
            split = json.loads(lines[index]).get("split")
            dataset = SPDataset(copy_root, split if split in ("train", "val", "test")
                                else "train")
            for i in range(len(dataset)):
                item = dataset[i]
                assert item["image"].shape[0] == 3
                assert item["target"].shape == item["image"].shape[1:]
        except SPError:
            pass
        try:
            assert isinstance(validate_dataset(copy_root), list)
        except SPError:
            pass


@given(data=st.data())
def test_a_damaged_sample_file_loads_or_refuses(tiny_dataset, data):
    root, _ = tiny_dataset
    record = data.draw(st.sampled_from(read_manifest(root)))
    key = data.draw(st.sampled_from(sorted(record["files"])))
    with tempfile.TemporaryDirectory() as tmp:
        copy_root = Path(tmp) / "sp"
        _copy_dataset(root, copy_root)
        path = copy_root / record["files"][key]
        damage = data.draw(st.sampled_from(["truncate", "noise", "small", "rgb", "pickle"]))
        if damage == "truncate":
            blob = path.read_bytes()
            path.write_bytes(blob[:data.draw(st.integers(0, len(blob) - 1))])
        elif damage == "noise":
            path.write_bytes(data.draw(st.binary(max_size=64)))
        elif damage in ("small", "rgb"):
            shape = (5, 7) if damage == "small" else (record["height"], record["width"], 3)
            cv2.imwrite(str(path.with_suffix(".tmp.png")), np.zeros(shape, np.uint8))
            path.with_suffix(".tmp.png").replace(path)
        else:
            buffer = io.BytesIO()
            np.save(buffer, np.array([{"a": 1}], dtype=object), allow_pickle=True)
            path.write_bytes(buffer.getvalue())
        dataset = SPDataset(copy_root, record["split"])
        i = [r["id"] for r in dataset.records].index(record["id"])
        try:
            item = dataset[i]
        except SPError:
            item = None
        if item is not None:
            h, w = record["height"], record["width"]
            assert item["image"].shape == (3, h, w) and item["depth"].shape == (1, h, w)
        if item is None:  # what the loader refuses, validate reports
            assert any(p.sample_id == record["id"] for p in validate_dataset(copy_root))


# COCO / official records: one changed record either imports whole or leaves nothing.
def _official_records(src: Path) -> list[dict]:
    (src / "train" / "images").mkdir(parents=True)
    cv2.imwrite(str(src / "train" / "images" / "a.png"), np.zeros((12, 16, 3), np.uint8))
    target = np.zeros((12, 16), bool)
    target[3:6, 3:6] = True
    return [{"id": "a", "img_path": "train/images/a.png", "category": "cushion",
             "annotations": [{"object_category": "cushion", "segmentation": encode(target),
                              "bbox": [3, 3, 3, 3], "receptacle_mask": [encode(~target)]}]}]


@given(data=st.data())
def test_coco_import_is_whole_or_nothing(data):
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "official", Path(tmp) / "new" / "ds"
        records = _mutated(data.draw, _official_records(src))
        (src / "train" / "train_records.json").write_text(json.dumps(records))
        try:
            n = import_coco(src, out)
        except SPError:
            assert not out.exists() and not list((Path(tmp) / "new").glob(".*"))
            return
        assert n == len(records) and validate_dataset(out) == []


def test_coco_ids_cannot_name_files_outside_the_dataset(tmp_path):
    records = _official_records(tmp_path / "official")
    records[0]["id"] = "../../escaped"
    (tmp_path / "official" / "train" / "train_records.json").write_text(json.dumps(records))
    with pytest.raises(SPError, match="id '../../escaped'"):
        import_coco(tmp_path / "official", tmp_path / "ds")
    assert not (tmp_path / "ds").exists() and not list(tmp_path.rglob("escaped*"))


# Checkpoints: truncated, overwritten, a pickle, tensors of the wrong shape or dtype, a
# changed config.json.
@pytest.fixture(scope="module")
def saved_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "m"
    torch.manual_seed(0)
    write_model(path, CLIPUNet(ModelConfig(encoder="resnet18", text_encoder="learned",
                                           input_size=(32, 32), learned_text_dim=8)))
    return path


@given(data=st.data())
def test_a_damaged_checkpoint_loads_or_refuses(saved_model, data):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m"
        shutil.copytree(saved_model, path)
        weights, config = path / "model.safetensors", path / "config.json"
        damage = data.draw(st.sampled_from(["truncate", "noise", "pickle", "shape", "dtype",
                                            "nan", "config"]))
        if damage == "truncate":
            blob = weights.read_bytes()
            weights.write_bytes(blob[:data.draw(st.integers(0, len(blob) - 1))])
        elif damage == "noise":
            weights.write_bytes(data.draw(st.binary(max_size=64)))
        elif damage == "pickle":
            torch.save({"x": torch.zeros(2)}, weights)
        elif damage == "config":
            config.write_text(json.dumps(_mutated(data.draw, json.loads(config.read_text()))))
        else:
            state = load_file(weights)
            name = data.draw(st.sampled_from(sorted(state)))
            state[name] = {"shape": torch.zeros(3, 1), "dtype": state[name].to(torch.int32),
                           "nan": torch.full_like(state[name], float("nan"))
                           if state[name].is_floating_point() else state[name]}[damage]
            save_file(state, weights)
        try:
            model, _ = read_model(path)
        except SPError:
            return
    x = torch.rand(1, 3, *model.config.input_size)
    with torch.no_grad():
        assert torch.isfinite(model(x, torch.tensor([0]))).all()


def test_a_checkpoint_with_integer_weights_is_refused(saved_model, tmp_path):
    path = tmp_path / "m"
    shutil.copytree(saved_model, path)
    state = load_file(path / "model.safetensors")
    state["conv1.0.weight"] = state["conv1.0.weight"].to(torch.int64)
    save_file(state, path / "model.safetensors")
    with pytest.raises(SPError, match="conv1.0.weight is torch.int64, expected floating"):
        read_model(path)
