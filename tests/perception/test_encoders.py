"""EfficientNet-Lite encoders: strict ImageNet weights, stages, freezing, CLIP-UNet use."""

from pathlib import Path

import matplotlib
import numpy as np
import pytest
import torch
from PIL import Image

from sp_drake.errors import CheckpointError, ConfigError
from sp_drake.perception import encoders
from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig, read_model, write_model
from sp_drake.perception.encoders import (EfficientNetLiteEncoder, lite_classifier,
                                          lite_weights_path, load_lite_weights,
                                          read_lite_state_dict)

LITES = ["efficientnet-lite2", "efficientnet-lite0"]
MILITARY_UNIFORM = 652  # ImageNet class index


@pytest.fixture(scope="module")
def lite2_state():
    return read_lite_state_dict(lite_weights_path("efficientnet-lite2"))


def _grace_hopper(size: int = 260) -> torch.Tensor:
    """matplotlib's sample photo as the Lite models expect it: RGB, short side resized,
    centre crop, mean = std = 0.5."""
    image = Image.open(Path(matplotlib.get_data_path()) / "sample_data" / "grace_hopper.jpg")
    image = image.convert("RGB")
    scale = size / min(image.size)
    image = image.resize((round(image.width * scale), round(image.height * scale)),
                         Image.BICUBIC)
    left, top = (image.width - size) // 2, (image.height - size) // 2
    image = image.crop((left, top, left + size, top + size))
    x = torch.from_numpy(np.asarray(image, np.float32) / 255).permute(2, 0, 1)[None]
    return (x - 0.5) / 0.5


@pytest.mark.parametrize("name", LITES)
def test_imagenet_weights_load_strictly_and_classify(name):
    net = lite_classifier(name).eval()
    with torch.no_grad():
        top5 = net(_grace_hopper()).topk(5).indices[0].tolist()
    assert MILITARY_UNIFORM in top5


def test_encoder_weights_are_the_packages(lite2_state):
    encoder = EfficientNetLiteEncoder("efficientnet-lite2")
    assert torch.equal(encoder.stem[0].weight, lite2_state["_conv_stem.weight"])
    last = encoder.stages[-1][-1]
    assert torch.equal(last.conv_pwl.weight, lite2_state["_blocks.20._project_conv.weight"])
    assert torch.equal(last.bn3.running_var, lite2_state["_blocks.20._bn2.running_var"])


def _fresh_lite2():
    return lite_classifier("efficientnet-lite2", pretrained=False)


def test_a_missing_key_is_named(lite2_state):
    state = dict(lite2_state)
    del state["_blocks.3._expand_conv.weight"]
    with pytest.raises(CheckpointError,
                       match=r"missing from the checkpoint: blocks\.1\.2\.conv_pw\.weight"):
        load_lite_weights(_fresh_lite2(), state, "test")


def test_an_unexpected_key_is_named(lite2_state):
    state = dict(lite2_state, **{"_blocks.21._bn0.weight": torch.zeros(3)})
    with pytest.raises(CheckpointError,
                       match=r"unexpected checkpoint keys: _blocks\.21\._bn0\.weight"):
        load_lite_weights(_fresh_lite2(), state, "test")


def test_a_misshaped_key_is_named(lite2_state):
    state = dict(lite2_state, **{"_fc.weight": torch.zeros(10, 1280)})
    with pytest.raises(CheckpointError, match=r"mis-shaped: _fc\.weight \(10, 1280\)") as e:
        load_lite_weights(_fresh_lite2(), state, "test")
    assert "missing" not in str(e.value)


def test_lite0_weights_do_not_fit_lite2():
    state = read_lite_state_dict(lite_weights_path("efficientnet-lite0"))
    with pytest.raises(CheckpointError, match="mis-shaped"):
        load_lite_weights(_fresh_lite2(), state, "lite0")


def test_unreadable_weight_files_are_checkpoint_errors(tmp_path):
    with pytest.raises(CheckpointError, match="no such file"):
        read_lite_state_dict(tmp_path / "absent.pth")
    garbage = tmp_path / "garbage.pth"
    garbage.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read"):
        read_lite_state_dict(garbage)
    tensor = tmp_path / "tensor.pth"
    torch.save(torch.zeros(3), tensor)
    with pytest.raises(CheckpointError, match="state dict"):
        read_lite_state_dict(tensor)


@pytest.mark.parametrize("name", LITES)
def test_four_stages_at_strides_4_to_32(name):
    encoder = EfficientNetLiteEncoder(name, pretrained=False)
    feats = encoder(torch.rand(1, 3, 64, 96))
    assert tuple(f.shape[1] for f in feats) == encoders.ENCODER_CHANNELS[name]
    assert [f.shape[-2:] for f in feats] == [(16, 24), (8, 12), (4, 6), (2, 3)]


def _batchnorms(module):
    return [m for m in module.modules() if isinstance(m, torch.nn.BatchNorm2d)]


def test_frozen_encoder_keeps_bn_in_eval_and_gets_no_grads():
    encoder = EfficientNetLiteEncoder("efficientnet-lite2", pretrained=False).train()
    assert not any(bn.training for bn in _batchnorms(encoder))
    bn = encoder.stages[2][0].bn1
    before = bn.running_mean.clone()
    feats = encoder(torch.rand(2, 3, 32, 64))
    assert not any(f.requires_grad for f in feats)
    assert not any(p.requires_grad for p in encoder.parameters())
    assert torch.equal(before, bn.running_mean)


def test_trainable_stages_fine_tune_with_their_bn():
    encoder = EfficientNetLiteEncoder("efficientnet-lite2", pretrained=False,
                                      trainable_stages=2).train()
    frozen, trainable = encoder.stages[:2], encoder.stages[2:]
    assert all(bn.training for s in trainable for bn in _batchnorms(s))
    assert not any(bn.training for s in [encoder.stem, *frozen] for bn in _batchnorms(s))
    feats = encoder(torch.rand(2, 3, 32, 64))
    (feats[2].mean() + feats[3].mean()).backward()
    assert all(p.grad is not None for s in trainable for p in s.parameters())
    assert all(p.grad is None for s in [encoder.stem, *frozen] for p in s.parameters())


def test_trainable_stages_are_checked():
    with pytest.raises(ConfigError, match="0..4"):
        EfficientNetLiteEncoder("efficientnet-lite0", pretrained=False, trainable_stages=5)
    with pytest.raises(ConfigError, match="efficientnet-lite"):
        CLIPUNet(ModelConfig(encoder="resnet18", encoder_trainable_stages=1))


def test_a_frozen_model_can_fine_tune_its_last_stages_later(tmp_path):
    model = CLIPUNet(ModelConfig(encoder="efficientnet-lite0", input_size=(32, 64)),
                     pretrained=False)
    assert not any(p.requires_grad for p in model.encoder.parameters())
    model.set_encoder_trainable_stages(1)
    assert model.config.encoder_trainable_stages == 1
    assert all(p.requires_grad for p in model.encoder.stages[-1].parameters())
    assert not any(p.requires_grad for p in model.encoder.stages[-2].parameters())
    assert model.train().encoder.stages[-1][0].bn1.training
    write_model(tmp_path / "m", model.eval())
    assert read_model(tmp_path / "m")[0].config.encoder_trainable_stages == 1
    resnet = CLIPUNet(ModelConfig(encoder="resnet18", input_size=(32, 64)))
    resnet.set_encoder_trainable_stages(0)  # the state it is in: nothing to do
    with pytest.raises(ConfigError, match="efficientnet-lite"):
        resnet.set_encoder_trainable_stages(2)


def test_decoder_widths_follow_the_lite2_channels():
    model = CLIPUNet(ModelConfig(encoder="efficientnet-lite2"), pretrained=False)
    assert model.conv1[0].in_channels == 352
    assert [p.out_features for p in model.text_proj] == [120, 48, 32]
    assert [u.conv[0].in_channels for u in model.ups] == [240, 96, 56]
    assert [u.conv[-3].out_channels for u in model.ups] == [48, 32, 32]


def test_clip_unet_with_lite2_trains_and_round_trips(tmp_path, monkeypatch):
    torch.manual_seed(0)
    model = CLIPUNet(ModelConfig(encoder="efficientnet-lite2", input_size=(32, 64),
                                 encoder_trainable_stages=1)).train()
    x, ids = torch.rand(2, 3, 32, 64), torch.tensor([1, 4])
    out = model(x, ids)
    assert out.shape == (2, 1, 32, 64)
    out.mean().backward()
    assert model.conv1[0].weight.grad is not None
    assert model.encoder.stages[-1][0].conv_pw.weight.grad is not None
    assert model.encoder.stem[0].weight.grad is None
    model.eval()
    write_model(tmp_path / "m", model)
    assert (tmp_path / "m" / "model.safetensors").stat().st_size < 30e6

    def no_package(name):
        raise AssertionError("loading a checkpoint must not read the weights package")
    monkeypatch.setattr(encoders, "lite_weights_path", no_package)
    loaded, _ = read_model(tmp_path / "m")
    with torch.no_grad():
        assert torch.equal(model(x, ids), loaded(x, ids))
