"""Image encoders for CLIP-UNet: four feature stages at /4, /8, /16 and /32 of the input.

`clip-rn50` is the CLIP RN50 visual trunk (stem + layer1..4; the attention pool is not
used), frozen, with weights read from a local open_clip / OpenAI checkpoint file. The
`resnet18` / `resnet34` encoders are torchvision's architectures trained from scratch, so
the model can be trained on a CPU without pretrained weights. Every encoder normalises its
[0, 1] RGB input with CLIP's mean / std itself.
"""

import logging
from pathlib import Path

import torch
import torchvision
from open_clip.constants import OPENAI_DATASET_MEAN, OPENAI_DATASET_STD
from open_clip.modified_resnet import ModifiedResNet
from safetensors import SafetensorError
from safetensors.torch import load_file
from torch import nn

from sp_drake.errors import CheckpointError, ConfigError

log = logging.getLogger(__name__)

# Channels of the four stages (/4, /8, /16, /32) of each encoder.
ENCODER_CHANNELS: dict[str, tuple[int, int, int, int]] = {
    "clip-rn50": (256, 512, 1024, 2048),
    "resnet18": (64, 128, 256, 512),
    "resnet34": (64, 128, 256, 512),
}


def read_clip_state_dict(path) -> dict[str, torch.Tensor]:
    """All tensors of a CLIP checkpoint (float32), without unpickling arbitrary objects.

    Accepts a `.safetensors` file, an open_clip state dict (`torch.load(weights_only=True)`)
    or OpenAI's TorchScript archive (`RN50.pt`, read with `torch.jit.load`, which runs no
    Python pickle; only its tensors are kept)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"CLIP weights {path}: no such file (expected a local "
                              "open_clip/OpenAI RN50 checkpoint; nothing is downloaded)")
    try:
        if path.suffix == ".safetensors":
            state = load_file(path)
        else:
            try:
                state = torch.load(path, map_location="cpu", weights_only=True)
            except RuntimeError as e:
                if "TorchScript" not in str(e):
                    raise
                state = torch.jit.load(path, map_location="cpu").state_dict()
    except (OSError, RuntimeError, ValueError, SafetensorError) as e:
        raise CheckpointError(f"CLIP weights {path}: cannot read ({e})") from None
    if isinstance(state, dict) and isinstance(state.get("state_dict"), dict):
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise CheckpointError(f"CLIP weights {path}: expected a state dict of tensors")
    return {k.removeprefix("module."): v.float() for k, v in state.items()
            if isinstance(v, torch.Tensor)}


class _Normalize(nn.Module):
    def __init__(self):
        super().__init__()
        self.register_buffer("mean", torch.tensor(OPENAI_DATASET_MEAN).view(1, 3, 1, 1),
                             persistent=False)
        self.register_buffer("std", torch.tensor(OPENAI_DATASET_STD).view(1, 3, 1, 1),
                             persistent=False)

    def forward(self, x):
        return (x - self.mean) / self.std


class ClipRN50Encoder(nn.Module):
    """Frozen CLIP RN50 trunk. BatchNorm stays in eval mode even while the model trains,
    unless `bn_drift` (what the official code does: running statistics drift)."""

    channels = ENCODER_CHANNELS["clip-rn50"]

    def __init__(self, weights: str = "", *, random_init: bool = False, bn_drift: bool = False):
        super().__init__()
        if not weights and not random_init:
            raise ConfigError("encoder clip-rn50 needs clip_weights: a local CLIP RN50 "
                              "checkpoint file (random weights only with clip_random_init)")
        self.normalize = _Normalize()
        self.trunk = ModifiedResNet(layers=[3, 4, 6, 3], output_dim=1024, heads=32, width=64)
        del self.trunk.attnpool  # features are taken before the attention pool
        if weights:
            state = {k.removeprefix("visual."): v
                     for k, v in read_clip_state_dict(weights).items()
                     if k.startswith("visual.") and not k.startswith("visual.attnpool.")}
            try:
                self.trunk.load_state_dict(state)
            except RuntimeError as e:
                raise CheckpointError(f"CLIP weights {weights}: not a CLIP RN50 visual "
                                      f"tower ({str(e).splitlines()[0]})") from None
            log.info("clip-rn50 encoder: weights from %s", weights)
        self.trunk.requires_grad_(False)
        self.bn_drift = bn_drift
        self.train(False)

    def train(self, mode: bool = True):
        super().train(mode)
        self.trunk.train(mode and self.bn_drift)
        return self

    def forward(self, x) -> list[torch.Tensor]:
        with torch.no_grad():
            x = self.trunk.stem(self.normalize(x))
            feats = []
            for layer in (self.trunk.layer1, self.trunk.layer2, self.trunk.layer3,
                          self.trunk.layer4):
                x = layer(x)
                feats.append(x)
        return feats


class ResNetEncoder(nn.Module):
    """A torchvision ResNet-18/34 (random init, trainable) cut into its four stages."""

    def __init__(self, name: str):
        super().__init__()
        self.channels = ENCODER_CHANNELS[name]
        net = getattr(torchvision.models, name)(weights=None)
        self.normalize = _Normalize()
        self.stem = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool)
        self.stages = nn.ModuleList([net.layer1, net.layer2, net.layer3, net.layer4])

    def forward(self, x) -> list[torch.Tensor]:
        x = self.stem(self.normalize(x))
        feats = []
        for stage in self.stages:
            x = stage(x)
            feats.append(x)
        return feats


def build_encoder(name: str, *, clip_weights: str = "", clip_random_init: bool = False,
                  bn_drift: bool = False) -> nn.Module:
    """The encoder called `name` (a key of ENCODER_CHANNELS)."""
    if name == "clip-rn50":
        return ClipRN50Encoder(clip_weights, random_init=clip_random_init, bn_drift=bn_drift)
    if name in ENCODER_CHANNELS:
        return ResNetEncoder(name)
    raise ConfigError(f"unknown encoder {name!r}; expected one of {', '.join(ENCODER_CHANNELS)}")
