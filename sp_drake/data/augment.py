"""Training augmentation that keeps the image and every aligned map together.

Geometric steps (horizontal flip, affine) move the image (bilinear) and every map — masks,
instance maps, depth — (nearest) with the same parameters; photometric steps (blur, noise,
colour jitter) touch the image only. Randomness comes from the `torch.Generator` passed in.
"""

from dataclasses import dataclass

import torch
from torchvision.transforms.v2 import functional as F

NEAREST = F.InterpolationMode.NEAREST
BILINEAR = F.InterpolationMode.BILINEAR


@dataclass
class AugmentConfig:
    flip_p: float = 0.5
    affine_p: float = 0.5
    max_rotation_deg: float = 30.0
    max_translate: float = 0.1  # fraction of width / height
    scale: tuple[float, float] = (0.9, 1.1)
    blur_p: float = 0.3
    blur_sigma: tuple[float, float] = (0.1, 1.5)
    noise_p: float = 0.3
    noise_std: tuple[float, float] = (0.0, 0.04)
    jitter_p: float = 0.8
    brightness: float = 0.2
    contrast: float = 0.2
    saturation: float = 0.2
    hue: float = 0.02


def _u(g: torch.Generator, lo: float, hi: float) -> float:
    return float(lo + (hi - lo) * torch.rand((), generator=g))


def _p(g: torch.Generator, p: float) -> bool:
    return bool(torch.rand((), generator=g) < p)


def augment(image: torch.Tensor, maps: dict[str, torch.Tensor], g: torch.Generator,
            config: AugmentConfig = AugmentConfig(),
            fills: dict[str, float] | None = None) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """`image`: 3 x H x W float in [0, 1]; `maps`: name -> C x H x W (or H x W) tensors.
    `fills`: value for pixels an affine brings in from outside (default 0; depth: inf)."""
    fills = fills or {}
    maps = dict(maps)
    if _p(g, config.flip_p):
        image = F.horizontal_flip(image)
        maps = {k: F.horizontal_flip(v) for k, v in maps.items()}
    if _p(g, config.affine_p):
        h, w = image.shape[-2:]
        params = dict(angle=_u(g, -config.max_rotation_deg, config.max_rotation_deg),
                      translate=[round(_u(g, -1, 1) * config.max_translate * w),
                                 round(_u(g, -1, 1) * config.max_translate * h)],
                      scale=_u(g, *config.scale), shear=[0.0, 0.0])
        image = F.affine(image, interpolation=BILINEAR, fill=0.0, **params)
        maps = {k: _affine_map(v, params, fills.get(k, 0)) for k, v in maps.items()}
    if _p(g, config.blur_p):
        sigma = _u(g, *config.blur_sigma)
        image = F.gaussian_blur(image, kernel_size=[5, 5], sigma=[sigma, sigma])
    if _p(g, config.noise_p):
        noise = torch.randn(image.shape, generator=g) * _u(g, *config.noise_std)
        image = (image + noise).clamp(0.0, 1.0)
    if _p(g, config.jitter_p):
        image = F.adjust_brightness(image, _u(g, 1 - config.brightness, 1 + config.brightness))
        image = F.adjust_contrast(image, _u(g, 1 - config.contrast, 1 + config.contrast))
        image = F.adjust_saturation(image, _u(g, 1 - config.saturation, 1 + config.saturation))
        image = F.adjust_hue(image, _u(g, -config.hue, config.hue))
    return image, maps


def _affine_map(m: torch.Tensor, params: dict, fill) -> torch.Tensor:
    squeeze = m.ndim == 2
    out = F.affine(m[None] if squeeze else m, interpolation=NEAREST, fill=fill, **params)
    return out[0] if squeeze else out
