"""Step E, enhance: the `Enhancer` interface and the paper's two variants, each as a
classical built-in and, given local Stable Diffusion weights, as the diffusion original.

Why: a model trained on raw inpaintings learns to find the inpainting artifacts (smooth,
smeared patches) instead of placements (paper, footnote on step E). Both variants change
the whole image so that filled and untouched pixels share the same fine texture:
- ``noise-denoise``: add 5% Gaussian noise, then denoise (non-local means; SDEdit with
  weights), as Affordance Diffusion does;
- ``img2img``: re-synthesise fine texture everywhere (edge-preserving smoothing plus fresh
  band-limited grain; with weights, SD img2img prompted "high resolution, 4k").
"""

from typing import Protocol

import cv2
import numpy as np

from sp_drake.data.inpaint.optional import diffusers_pipeline
from sp_drake.errors import ConfigError

ENHANCERS = ("noise-denoise", "img2img", "none")
NOISE_FRACTION = 0.05  # the paper's 5% Gaussian noise (sigma, of the 0-255 range)


class Enhancer(Protocol):
    name: str

    def enhance(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """An H x W x 3 uint8 RGB image like `image`, with its fine texture renewed."""


def add_noise(image: np.ndarray, rng: np.random.Generator,
              fraction: float = NOISE_FRACTION) -> np.ndarray:
    noisy = image + rng.normal(0.0, fraction * 255.0, image.shape)
    return np.clip(noisy, 0, 255).round().astype(np.uint8)


class Identity:
    name = "none"

    def enhance(self, image, rng):
        return image


class NoiseDenoise:
    """5% Gaussian noise, then OpenCV's non-local means with a strength matched to it."""

    name = "noise-denoise"

    def enhance(self, image, rng):
        h = 0.8 * NOISE_FRACTION * 255.0
        return cv2.fastNlMeansDenoisingColored(add_noise(image, rng), None, h, h, 5, 15)


class TextureResynthesis:
    """A classical img2img stand-in: a bilateral filter removes fine texture everywhere
    (inpainted or not), then 2% grain blurred to ~1 px adds the same new texture back."""

    name = "img2img"

    def enhance(self, image, rng):
        smooth = cv2.bilateralFilter(image, 5, 30, 3)
        grain = cv2.GaussianBlur(rng.normal(0.0, 1.0, image.shape).astype(np.float32), (0, 0), 0.8)
        grain *= 0.02 * 255.0 / max(float(grain.std()), 1e-6)
        return np.clip(smooth + grain, 0, 255).round().astype(np.uint8)


class DiffusionEnhancer:
    """The paper's diffusion versions: SDEdit (5% noise, then SD img2img at low strength,
    empty prompt) or SD img2img prompted "high resolution, 4k"."""

    def __init__(self, variant: str, weights: str, steps: int = 25):
        self.name = variant
        self.pipe = diffusers_pipeline("img2img", weights, "--enhance-weights")
        self.steps = steps
        self.prompt, self.strength = (("", 0.2) if variant == "noise-denoise"
                                      else ("high resolution, 4k", 0.3))

    def enhance(self, image, rng):
        import torch
        from PIL import Image

        h, w = image.shape[:2]
        x = add_noise(image, rng) if self.name == "noise-denoise" else image
        size = (max(8, w // 8 * 8), max(8, h // 8 * 8))
        g = torch.Generator().manual_seed(int(rng.integers(2**31)))
        out = self.pipe(prompt=self.prompt, image=Image.fromarray(x).resize(size),
                        strength=self.strength, num_inference_steps=self.steps,
                        generator=g).images[0]
        return np.asarray(out.convert("RGB").resize((w, h)), dtype=np.uint8)


def make_enhancer(name: str, *, weights: str = "") -> Enhancer:
    """`name` in ENHANCERS; with `weights` (a local SD img2img folder), the diffusion one."""
    if name == "none":
        return Identity()
    if name not in ENHANCERS:
        raise ConfigError(f"enhancer {name!r}: expected one of {', '.join(ENHANCERS)}")
    if weights:
        return DiffusionEnhancer(name, weights)
    return NoiseDenoise() if name == "noise-denoise" else TextureResynthesis()
