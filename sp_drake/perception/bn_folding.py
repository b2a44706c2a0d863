"""Folding BatchNorm into the convolution before it, for inference.

In eval mode a BatchNorm is a per-channel affine map, so conv followed by BN is one conv
with scaled weights and a bias. Under bf16 autocast an unfolded BatchNorm runs in float32
between bf16 convolutions, and in EfficientNet-Lite (a BatchNorm after every one of its
many small convolutions) that costs about as much as the convolutions themselves
(`benchmarks/model.py`, part `placer`).
"""

import torch
from torch import nn


def fold_batchnorm(module: nn.Module) -> nn.Module:
    """Fold, in place, every BatchNorm2d that directly follows a Conv2d of its width among
    its parent's children (the order in which torchvision, timm and this project's decoder
    register and apply them) and return `module`. For a model in eval mode that is not
    trained again: the folded model is the same function, not the same parameters."""
    if module.training:
        raise ValueError("fold_batchnorm: the model must be in eval mode")
    _fold_children(module)
    return module


def _fold_children(module: nn.Module) -> None:
    previous = None
    for name, child in list(module.named_children()):
        if (isinstance(child, nn.BatchNorm2d) and isinstance(previous, nn.Conv2d)
                and child.track_running_stats and previous.out_channels == child.num_features):
            _fold_into(previous, child)
            child = _what_follows(child)
            setattr(module, name, child)
        else:
            _fold_children(child)
        previous = child


@torch.no_grad()
def _fold_into(conv: nn.Conv2d, bn: nn.BatchNorm2d) -> None:
    """conv <- bn(conv(x)): weights scaled per output channel, the shift into its bias."""
    scale = torch.rsqrt(bn.running_var.float() + bn.eps)
    if bn.weight is not None:
        scale = scale * bn.weight.float()
    shift = -bn.running_mean.float() * scale
    if bn.bias is not None:
        shift = shift + bn.bias.float()
    bias = conv.bias.float() * scale if conv.bias is not None else 0
    conv.weight.copy_(conv.weight.float() * scale.view(-1, 1, 1, 1))
    conv.bias = nn.Parameter((bias + shift).to(conv.weight.dtype),
                             requires_grad=conv.weight.requires_grad)


def _what_follows(bn: nn.BatchNorm2d) -> nn.Module:
    """What is left of a folded BatchNorm: timm's BatchNormAct2d keeps its dropout and
    activation; a plain BatchNorm2d leaves nothing."""
    if hasattr(bn, "act"):
        return nn.Sequential(getattr(bn, "drop", nn.Identity()), bn.act)
    return nn.Identity()
