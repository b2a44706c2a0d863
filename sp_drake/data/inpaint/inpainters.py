"""Step C, inpaint: the `Inpainter` interface, mask preparation, OpenCV's Telea and
Navier-Stokes methods built in, and LaMa / Stable Diffusion from local weights.

Masks are dilated before inpainting (object edges and shadows bleed past a mask), and a
mask covering more than `max_fraction` of the image is not inpainted at all: the official
pipeline drops those, since no inpainter fills that much plausibly.
"""

from typing import Protocol

import cv2
import numpy as np

from sp_drake.data.inpaint.optional import diffusers_pipeline, torchscript_model
from sp_drake.errors import ConfigError, ImageError

INPAINTERS = ("telea", "ns", "lama", "sd")


class Inpainter(Protocol):
    name: str

    def inpaint(self, image: np.ndarray, mask: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
        """`image` (H x W x 3 uint8 RGB) with the pixels of `mask` (bool) filled in;
        pixels outside the mask are kept."""


def check_image_and_mask(image: np.ndarray, mask: np.ndarray) -> None:
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ImageError(f"inpaint: expected H x W x 3 uint8 RGB, got {image.dtype} "
                         f"{image.shape}")
    if mask.shape != image.shape[:2] or mask.dtype != bool:
        raise ImageError(f"inpaint: expected a bool {image.shape[:2]} mask, got "
                         f"{mask.dtype} {mask.shape}")


def too_large(mask: np.ndarray, max_fraction: float) -> bool:
    return mask.mean() > max_fraction


def dilate(mask: np.ndarray, fraction: float) -> np.ndarray:
    """Grow `mask` by `fraction` of the image's shorter side (at least 1 px when > 0)."""
    if fraction <= 0:
        return mask.copy()
    r = max(1, round(fraction * min(mask.shape)))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


class OpenCVInpainter:
    """cv2.inpaint: `telea` (fast marching) or `ns` (Navier-Stokes), RGB in and out."""

    def __init__(self, method: str = "telea", radius: float = 3.0):
        flags = {"telea": cv2.INPAINT_TELEA, "ns": cv2.INPAINT_NS}
        if method not in flags:
            raise ConfigError(f"OpenCV inpainter {method!r}: expected telea or ns")
        self.name, self.flag, self.radius = method, flags[method], radius

    def inpaint(self, image, mask, rng=None):
        check_image_and_mask(image, mask)
        return cv2.inpaint(image, mask.astype(np.uint8), self.radius, self.flag)


class LamaInpainter:
    """LaMa as a TorchScript export (e.g. big-lama.pt): (image, mask) in [0, 1], 1 x 3 x H x W
    and 1 x 1 x H x W with H, W multiples of 8, giving the image in [0, 1]."""

    name = "lama"

    def __init__(self, weights: str):
        self.model = torchscript_model(weights, "LaMa", "--inpaint-weights")

    def inpaint(self, image, mask, rng=None):
        import torch

        check_image_and_mask(image, mask)
        h, w = mask.shape
        ph, pw = -h % 8, -w % 8
        x = np.pad(image, ((0, ph), (0, pw), (0, 0)), mode="reflect")
        m = np.pad(mask, ((0, ph), (0, pw)), mode="reflect")
        with torch.no_grad():
            out = self.model(torch.from_numpy(x).permute(2, 0, 1)[None].float() / 255,
                             torch.from_numpy(m)[None, None].float())
        out = (out[0].permute(1, 2, 0).clamp(0, 1).numpy() * 255).round().astype(np.uint8)
        return np.where(mask[..., None], out[:h, :w], image)


class DiffusionInpainter:
    """Stable Diffusion inpainting (diffusers, a local model folder), empty prompt, seeded;
    run at the nearest multiple of 8 and composited back so unmasked pixels are kept."""

    name = "sd"

    def __init__(self, weights: str, steps: int = 25):
        self.pipe = diffusers_pipeline("inpaint", weights, "--inpaint-weights")
        self.steps = steps

    def inpaint(self, image, mask, rng):
        import torch
        from PIL import Image

        check_image_and_mask(image, mask)
        h, w = mask.shape
        size = (max(8, w // 8 * 8), max(8, h // 8 * 8))
        g = torch.Generator().manual_seed(int(rng.integers(2**31)))
        out = self.pipe(prompt="", image=Image.fromarray(image).resize(size),
                        mask_image=Image.fromarray(mask.astype(np.uint8) * 255).resize(size),
                        num_inference_steps=self.steps, generator=g, height=size[1],
                        width=size[0]).images[0]
        out = np.asarray(out.convert("RGB").resize((w, h)), dtype=np.uint8)
        return np.where(mask[..., None], out, image)


def make_inpainter(name: str, *, weights: str = "", radius: float = 3.0) -> Inpainter:
    if name in ("telea", "ns"):
        return OpenCVInpainter(name, radius)
    if name == "lama":
        return LamaInpainter(weights)
    if name == "sd":
        return DiffusionInpainter(weights)
    raise ConfigError(f"inpainter {name!r}: expected one of {', '.join(INPAINTERS)}")
