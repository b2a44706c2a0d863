"""The `sp-drake` command: real runs on small images, and one-line errors with exit 2."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from sp_drake.cli import main
from sp_drake.perception.placer import SemanticPlacer
from sp_drake.sim.scene.scene_spec import load_scene


def test_scene_sample_house_writes_plan_and_renders_in_a_room(tmp_path, capsys):
    path = tmp_path / "house.yaml"
    assert main(["scene", "sample", "--seed", "7", "--house", "4", "--out", str(path)]) == 0
    house = load_scene(path)
    assert house.room_type == "house" and len(house.rooms) == 4
    plan = cv2.imread(str(tmp_path / "house.png"))
    assert plan is not None and plan.shape[0] > 200
    doors = sum(len(w.doors) for w in house.walls)
    assert f"{doors} doors" in capsys.readouterr().out and doors >= 3
    out = tmp_path / "render"
    assert main(["scene", "render", str(path), "--out", str(out),
                 "--width", "64", "--height", "48"]) == 0
    record = json.loads((out / "camera.json").read_text())
    assert record["intrinsics"]["width"] == 64
    assert main(["scene", "sample", "--house", "2", "--room", "kitchen",
                 "--out", str(tmp_path / "x.yaml")]) == 2
    assert main(["scene", "sample", "--house", "9", "--out", str(tmp_path / "x.yaml")]) == 2
    assert "1 to 6 rooms" in capsys.readouterr().err


def test_scene_sample_then_render(tmp_path, capsys):
    scene_path = tmp_path / "scene.yaml"
    assert main(["scene", "sample", "--seed", "7", "--room", "living_room",
                 "--out", str(scene_path)]) == 0
    scene = load_scene(scene_path)
    assert scene.room_type == "living_room" and any(o.category == "cushion"
                                                    for o in scene.objects)
    out = tmp_path / "out"
    assert main(["scene", "render", str(scene_path), "--out", str(out),
                 "--width", "160", "--height", "120"]) == 0
    rgb = cv2.imread(str(out / "rgb.png"))
    assert rgb.shape == (120, 160, 3)
    depth = np.load(out / "depth.npy")
    assert depth.dtype == np.float32 and depth.shape == (120, 160)
    labels = cv2.imread(str(out / "labels.png"), cv2.IMREAD_UNCHANGED)
    assert labels.dtype == np.uint16
    record = json.loads((out / "camera.json").read_text())
    assert record["intrinsics"]["width"] == 160
    target = cv2.imread(str(out / "cushion" / "target.png"), cv2.IMREAD_UNCHANGED)
    assert target.dtype == np.uint16 and (target > 0).sum() > 0  # the default view sees them
    assert set(np.unique(target)) - {0} <= set(np.unique(labels))
    for name in ("rgb_free.png", "receptacles.png", "surfaces.png", "overlay.png"):
        assert (out / "cushion" / name).is_file()
    assert "cushion" in capsys.readouterr().out


def test_render_with_explicit_camera(tmp_path):
    scene_path = tmp_path / "scene.yaml"
    main(["scene", "sample", "--seed", "1", "--room", "kitchen", "--out", str(scene_path)])
    out = tmp_path / "out"
    assert main(["scene", "render", str(scene_path), "--out", str(out), "--width", "64",
                 "--height", "48", "--camera", "1.0,1.0,1.3,45,-20"]) == 0
    assert cv2.imread(str(out / "rgb.png")).shape == (48, 64, 3)


@pytest.mark.parametrize("args, message", [
    (["scene", "render", "MISSING.yaml", "--out", "x"], "cannot read scene file"),
    (["scene", "render", "BAD.yaml", "--out", "x"], "not valid YAML"),
    (["scene", "render", "GOOD.yaml", "--out", "x", "--camera", "1,2,3"], "five numbers"),
    (["scene", "render", "GOOD.yaml", "--out", "x", "--width", "2"], "too small"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    (tmp_path / "BAD.yaml").write_text("room: [1, 2\n")
    main(["scene", "sample", "--seed", "0", "--out", str(tmp_path / "GOOD.yaml")])
    args = [str(tmp_path / a) if a.endswith(".yaml") else a for a in args]
    run = subprocess.run([sys.executable, "-m", "sp_drake.cli", *args], capture_output=True,
                         text=True, cwd=tmp_path)
    assert run.returncode == 2
    assert message in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr


@pytest.mark.slow
def test_demo_runs_on_its_defaults(tmp_path):
    run = subprocess.run([sys.executable, "-m", "sp_drake.cli", "demo", "--out",
                          str(tmp_path / "demo")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "demo" / "cushion" / "overlay.png").is_file()
    assert (tmp_path / "demo" / "scene.yaml").is_file()
    if SemanticPlacer.has_default():
        assert (tmp_path / "demo" / "cushion" / "prediction.png").is_file()
        assert "shipped model ->" in run.stdout
    else:
        assert "no shipped model" in run.stdout


def test_data_generate_validate_export_import(tmp_path, capsys):
    root = tmp_path / "sp"
    assert main(["data", "generate", "--out", str(root), "--scenes", "1", "--width", "48",
                 "--height", "36", "--splits", "1", "0", "0", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "samples in" in out and "cushion" in out
    assert main(["data", "validate", str(root)]) == 0
    assert main(["data", "export-coco", str(root), "--out", str(tmp_path / "coco")]) == 0
    assert main(["data", "import-coco", str(tmp_path / "coco"), "--out",
                 str(tmp_path / "back")]) == 0
    first = json.loads((root / "manifest.jsonl").read_text().splitlines()[0])
    (root / first["files"]["surfaces"]).unlink()
    assert main(["data", "validate", str(root)]) == 1
    assert first["id"] in capsys.readouterr().out


def test_data_errors_are_one_line(tmp_path):
    run = subprocess.run([sys.executable, "-m", "sp_drake.cli", "data", "validate",
                          str(tmp_path)], capture_output=True, text=True)
    assert run.returncode == 2 and "not an SP dataset" in run.stderr
    run = subprocess.run([sys.executable, "-m", "sp_drake.cli", "data", "generate", "--out",
                          str(tmp_path / "x"), "--splits", "0.5", "0.5", "0.5"],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "sum to 1" in run.stderr


def test_eval_writes_a_report_and_compares(tiny_dataset, tmp_path, capsys):
    root, _ = tiny_dataset
    for method in ("oracle", "center"):
        assert main(["eval", "--data", str(root), "--split", "train", "--method", method,
                     "--out", str(tmp_path / method), "--quiet"]) == 0
    assert (tmp_path / "oracle" / "metrics.json").is_file()
    assert json.loads((tmp_path / "oracle" / "metrics.json").read_text())["method"] == "oracle"
    capsys.readouterr()
    assert main(["eval", "--compare", str(tmp_path / "oracle"), str(tmp_path / "center")]) == 0
    table = capsys.readouterr().out
    assert "| oracle |" in table and "| center |" in table
    assert main(["eval", "--data", str(root), "--method", "nonsense", "--out",
                 str(tmp_path / "x")]) == 2


def test_train_then_predict_on_any_image(tiny_dataset, tmp_path, capsys):
    root, _ = tiny_dataset
    run = tmp_path / "run"
    config = tmp_path / "train.yaml"
    config.write_text("warmup_steps: 0\n")  # the default 100 is longer than this tiny run
    assert main(["train", "--config", str(config), "--data", str(root), "--out", str(run),
                 "--epochs", "1", "--batch-size", "2", "--size", "32", "48", "--quiet"]) == 0
    assert (run / "best" / "config.json").is_file() and (run / "log.csv").is_file()
    photo = tmp_path / "photo.jpg"
    cv2.imwrite(str(photo), np.random.default_rng(0).integers(0, 255, (50, 70, 3), np.uint8))
    out = tmp_path / "lamp.png"
    assert main(["predict", "--image", str(photo), "--object", "table lamp", "--out", str(out),
                 "--checkpoint", str(run / "best")]) == 0
    prob = np.load(tmp_path / "lamp_prob.npy")
    assert prob.shape == (50, 70) and prob.dtype == np.float32
    assert ((prob >= 0) & (prob <= 1)).all()
    assert cv2.imread(str(out)).shape == (50, 70, 3)
    assert cv2.imread(str(tmp_path / "lamp_mask.png"), cv2.IMREAD_UNCHANGED).shape == (50, 70)
    assert main(["model", "export", str(run / "best"), "--out", str(tmp_path / "half")]) == 0
    source = json.loads((tmp_path / "half" / "config.json").read_text())["exported_from"]
    assert source.endswith("run/best") and not Path(source).is_absolute()
    half = np.load(tmp_path / "lamp_prob.npy")
    assert main(["predict", "--image", str(photo), "--object", "table lamp", "--out",
                 str(tmp_path / "half.png"), "--checkpoint", str(tmp_path / "half")]) == 0
    assert np.abs(np.load(tmp_path / "half_prob.npy") - half).max() < 0.02  # float16 weights
    assert main(["eval", "--data", str(root), "--split", "val", "--method", "clip-unet",
                 "--checkpoint", str(run / "best"), "--out", str(tmp_path / "rep"),
                 "--quiet"]) == 0


def test_the_shipped_model_takes_any_object_name(tmp_path):
    """Its text encoder embeds names by meaning: a name it was not trained on is predicted
    for, with a note naming the nearest trained category."""
    cv2.imwrite(str(tmp_path / "OK.png"), np.zeros((16, 16, 3), np.uint8))
    run = subprocess.run([sys.executable, "-m", "sp_drake.cli", "predict", "--image", "OK.png",
                          "--object", "sofa pillow", "--out", "o.png"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "nearest trained category: cushion" in run.stderr
    assert (tmp_path / "o_prob.npy").is_file()


@pytest.mark.parametrize("args, message", [
    (["predict", "--image", "NOPE.jpg", "--object", "vase", "--out", "o.png"], "no such file"),
    (["predict", "--image", "TEXT.jpg", "--object", "vase", "--out", "o.png"],
     "not a readable image"),
    (["predict", "--image", "TEXT.jpg", "--object", "vase", "--out", "o.png",
      "--checkpoint", "NOPE"], "checkpoint"),
])
def test_predict_bad_input_is_one_line(tmp_path, args, message):
    (tmp_path / "TEXT.jpg").write_text("this is not an image")
    cv2.imwrite(str(tmp_path / "OK.png"), np.zeros((8, 8, 3), np.uint8))
    if "--checkpoint" in args:
        args = [a.replace("TEXT.jpg", "OK.png") for a in args]
    run = subprocess.run([sys.executable, "-m", "sp_drake.cli", *args], capture_output=True,
                         text=True, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert message in run.stderr and "Traceback" not in run.stderr
