"""Camera effects: seeded, reproducible from the recorded parameters, and slight."""

from dataclasses import replace

import numpy as np
import pytest

from sp_drake.data.camera_effects import (CameraEffects, applies, apply_effects, camera_effects,
                                          draw_effects, motion_kernel)
from sp_drake.data.config import CameraEffectsConfig, DatasetConfig
from sp_drake.errors import ConfigError, DatasetError, ImageError

NONE = CameraEffects(gain=1.0, gamma=1.0, read_noise=0.0, shot_noise=0.0, blur_sigma=0.0,
                     motion_length=0.0, motion_angle_deg=0.0, noise_seed=0)


def scene_image(h: int = 60, w: int = 80) -> np.ndarray:
    """A structured test image: a gradient wall, a dark box with sharp edges, a bright stripe."""
    y, x = np.mgrid[0:h, 0:w]
    img = np.stack([40 + 150 * x / w, 60 + 120 * y / h, np.full((h, w), 110.0)], axis=-1)
    img[15:40, 20:45] = (30, 25, 20)
    img[:, 60:64] = (235, 230, 220)
    return img.astype(np.uint8)


def test_same_seed_same_image_and_parameters():
    img, config = scene_image(), CameraEffectsConfig()
    a, pa = camera_effects(img, config, np.random.default_rng(3))
    b, pb = camera_effects(img, config, np.random.default_rng(3))
    c, pc = camera_effects(img, config, np.random.default_rng(4))
    assert pa == pb and np.array_equal(a, b)
    assert pa != pc and not np.array_equal(a, c)


def test_recorded_parameters_reproduce_the_image():
    img = scene_image()
    out, params = camera_effects(img, CameraEffectsConfig(motion_blur_p=1.0),
                                 np.random.default_rng(8))
    assert params.motion_length > 0
    again = apply_effects(img, CameraEffects.from_dict(params.as_dict()))
    assert np.array_equal(again, out)


def test_no_effect_parameters_leave_the_image_as_it_is():
    img = scene_image()
    assert np.array_equal(apply_effects(img, NONE), img)


def test_effects_are_slight_and_keep_the_structure():
    img = scene_image()
    config = CameraEffectsConfig(motion_blur_p=0.5)
    diffs, corrs = [], []
    for seed in range(40):
        out, params = camera_effects(img, config, np.random.default_rng(seed))
        assert out.shape == img.shape and out.dtype == np.uint8
        d = out.astype(np.float64) - img
        diffs.append(np.abs(d).mean())
        corrs.append(np.corrcoef(out.ravel().astype(float), img.ravel().astype(float))[0, 1])
        assert config.gain[0] <= params.gain <= config.gain[1]
        assert config.blur_sigma[0] <= params.blur_sigma <= config.blur_sigma[1]
    assert np.mean(diffs) < 10 and max(diffs) < 25  # 8-bit levels
    assert min(corrs) > 0.97
    assert 0.5 < np.mean(diffs) and len(set(np.round(diffs, 6))) == len(diffs)


def flat(value: int) -> np.ndarray:
    return np.full((64, 64, 3), value, np.uint8)


def test_noise_grows_with_the_signal():
    shot = replace(NONE, shot_noise=0.06, noise_seed=1)
    dark = apply_effects(flat(20), shot).astype(float).std()
    bright = apply_effects(flat(200), shot).astype(float).std()
    assert 0 < dark < bright < 5
    read = apply_effects(flat(128), replace(NONE, read_noise=2.0, noise_seed=1))
    assert read.astype(float).std() == pytest.approx(2.0, abs=0.3)


def test_blur_softens_edges_only_a_little():
    img = scene_image()
    for effects in (replace(NONE, blur_sigma=0.7),
                    replace(NONE, motion_length=3.0, motion_angle_deg=30.0)):
        out = apply_effects(img, effects).astype(float)
        edge = np.abs(np.diff(out, axis=1)).max()
        assert 60 < edge < np.abs(np.diff(img.astype(float), axis=1)).max()
        assert abs(out.mean() - img.mean()) < 1.0


def test_motion_kernel_is_normalised_and_centred():
    for length, angle in ((1.0, 0.0), (2.5, 45.0), (3.0, 170.0)):
        k = motion_kernel(length, angle)
        assert k.sum() == pytest.approx(1.0, abs=1e-6) and k.min() >= 0
        c = (np.array(k.shape) - 1) / 2
        ys, xs = np.mgrid[0:k.shape[0], 0:k.shape[1]]
        assert (k * ys).sum() == pytest.approx(c[0], abs=1e-5)
        assert (k * xs).sum() == pytest.approx(c[1], abs=1e-5)


def test_default_applies_to_train_only_and_off_draws_nothing():
    config = CameraEffectsConfig()
    assert applies(config, "train") and not applies(config, "val") \
        and not applies(config, "test")
    assert not applies(replace(config, enabled=False), "train")
    assert applies(replace(config, splits=["train", "test"]), "test")


def test_draws_stay_in_their_ranges():
    config = CameraEffectsConfig(gain=[1.0, 1.0], motion_blur_p=0.0)
    for seed in range(20):
        p = draw_effects(config, np.random.default_rng(seed))
        assert p.gain == 1.0 and p.motion_length == 0.0 and p.motion_angle_deg == 0.0
        assert 0.9 <= p.gamma <= 1.1 and 0.5 <= p.read_noise <= 2.0


def test_bad_image_is_refused():
    with pytest.raises(ImageError, match="H x W x 3 uint8"):
        apply_effects(np.zeros((4, 4), np.uint8), NONE)
    with pytest.raises(ImageError, match="float32"):
        apply_effects(np.zeros((4, 4, 3), np.float32), NONE)


def test_malformed_record_parameters_are_refused():
    good = NONE.as_dict()
    with pytest.raises(DatasetError, match="keys"):
        CameraEffects.from_dict({k: v for k, v in good.items() if k != "gain"})
    with pytest.raises(DatasetError, match="camera_effects.gamma"):
        CameraEffects.from_dict({**good, "gamma": "high"})
    with pytest.raises(DatasetError, match="out of range"):
        CameraEffects.from_dict({**good, "read_noise": -1.0})


@pytest.mark.parametrize("change, field", [
    ({"gain": [1.2, 0.8]}, "camera_effects.gain"),
    ({"gamma": [0.0, 1.1]}, "camera_effects.gamma"),
    ({"read_noise": [-1.0, 2.0]}, "camera_effects.read_noise"),
    ({"blur_sigma": [0.5]}, "camera_effects.blur_sigma"),
    ({"motion_blur_p": 1.5}, "camera_effects.motion_blur_p"),
    ({"splits": ["train", "holdout"]}, "camera_effects.splits"),
])
def test_config_errors_name_the_field(change, field):
    config = DatasetConfig(camera_effects=replace(CameraEffectsConfig(), **change))
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        config.check()
