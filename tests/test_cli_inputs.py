"""What the `sp-drake` flags refuse (one line, exit 2) and what legitimate but unusual input
gets: a 1x1 or grayscale photo, a camera outside the room, an output folder not made yet."""

import cv2
import numpy as np
import pytest
import torch

from sp_drake.cli import main
from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig, write_model


def _error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("args, message", [
    (["eval", "--data", "d", "--method", "center", "--out", "o", "--limit", "-3"],
     "--limit -3: expected an integer >= 1"),
    (["eval", "--data", "d", "--method", "center", "--out", "o", "--limit", "0"], "--limit 0"),
    (["esp", "run", "--episodes", "e.yaml", "--out", "o", "--limit", "-3"], "--limit -3"),
    (["esp", "run", "--episodes", "e.yaml", "--out", "o", "--workers", "0"], "--workers 0"),
    (["data", "generate", "--out", "o", "--workers", "-1"], "--workers -1"),
    (["data", "generate", "--out", "o", "--ray-address", "head:6379"], "for the ray executor"),
    (["eval", "--data", "d", "--method", "center", "--out", "o", "--workers", "0"],
     "--workers 0"),
    (["scene", "sample", "--seed", "-1", "--out", "s.yaml"], "--seed -1"),
    (["esp", "episodes", "--seed", "-2", "--out", "e.yaml"], "seed -2"),
    (["data", "generate", "--out", "o", "--seed", "-1"], "seed -1"),
    (["train", "--lr", "-1"], "lr -1.0: expected > 0"),
    (["train", "--batch-size", "0"], "batch_size 0: expected >= 1"),
    (["train", "--size", "50", "70"], "model.input_size [50, 70]: expected each side a "
                                      "multiple of 16"),
    (["inpaint", "build", "--images", "p", "--out", "o", "--dilate", "nan"], "dilate"),
    (["eval", "--data", "d", "--method", "clip-unet", "--out", "o", "--peak-fraction", "1.5"],
     "peak_fraction 1.5: expected a number in [0, 1)"),
    (["predict", "--image", "i.png", "--object", "book", "--out", "o/p.png",
      "--peak-fraction", "-1"], "peak_fraction -1.0"),
    (["esp", "run", "--episodes", "e.yaml", "--sp-method", "clip-unet", "--out", "o",
      "--peak-margin", "-2"], "peak_margin -2.0: expected a finite number >= 0"),
    (["predict", "--image", "i.png", "--object", "book", "--out", "o/p.png",
      "--peak-count", "-1"], "peak_count -1: expected an integer >= 0"),
    (["eval", "--data", "d", "--method", "clip-unet", "--out", "o", "--peak-margin", "wide"],
     "peak_margin 'wide': expected a finite number >= 0"),
    (["eval", "--data", "d", "--method", "clip-unet", "--out", "o", "--peak-area", "2"],
     "peak_area 2.0: expected a share of the image in (0, 1)"),
])
def test_bad_flags_are_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    assert message in _error(capsys)
    assert not (tmp_path / "o").exists()


def test_a_camera_outside_the_room_is_refused(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    assert main(["scene", "sample", "--seed", "2", "--room", "bedroom", "--out", str(scene)]) == 0
    for camera in ("-1,1,1.3,0,0", "1,1,9,0,-30"):  # behind a wall, above the ceiling
        assert main(["scene", "render", str(scene), "--out", str(tmp_path / "r"), "--width",
                     "16", "--height", "16", f"--camera={camera}"]) == 2
        assert "--camera" in _error(capsys) and not (tmp_path / "r").exists()


def test_outputs_go_into_folders_that_do_not_exist_yet(tmp_path):
    """(predict's --out too: below.)"""
    out = tmp_path / "new" / "deeper" / "scene.yaml"
    assert main(["scene", "sample", "--seed", "4", "--out", str(out)]) == 0
    assert out.is_file()


def test_a_1x1_gray_photo_gets_a_prediction_at_its_size(tmp_path):
    """(Photos of every size and kind read as RGB: tests/test_fuzz_loaders.py.)"""
    torch.manual_seed(0)
    model = tmp_path / "model"
    write_model(model, CLIPUNet(ModelConfig(encoder="resnet18", text_encoder="learned",
                                            input_size=(32, 32), learned_text_dim=8)))
    photo = tmp_path / "photo.png"
    cv2.imwrite(str(photo), np.full((1, 1), 200, np.uint8))
    out = tmp_path / "not" / "yet" / "vase.png"
    assert main(["predict", "--image", str(photo), "--object", "vase", "--out", str(out),
                 "--checkpoint", str(model)]) == 0
    prob = np.load(tmp_path / "not" / "yet" / "vase_prob.npy")
    assert prob.shape == (1, 1) and 0 <= prob[0, 0] <= 1
    assert cv2.imread(str(out)).shape == (1, 1, 3)


def test_peak_flags_reach_the_placer_and_per_category_names_the_margins_of_before():
    import argparse

    from sp_drake.cli import _margin_arg, _peak_option
    from sp_drake.perception.placer import PEAK_MARGINS

    flags = argparse.Namespace(peak_fraction=None, peak_margin=_margin_arg("per-category"),
                               peak_count=0, peak_area=None)
    assert _peak_option(flags) == {"peak_margin": PEAK_MARGINS, "peak_count": 0}
    flags = argparse.Namespace(peak_fraction=0.9, peak_margin=_margin_arg("2"),
                               peak_count=None, peak_area=0.02)
    assert _peak_option(flags) == {"peak_fraction": 0.9, "peak_margin": 2.0, "peak_area": 0.02}
