"""Cheap camera realism for rendered RGB: exposure, sensor noise and slight blur.

Renders are noise-free and perfectly focused; a real head camera is not. These effects
narrow that gap a little at generation time, on the model's input image only (never on
depth, labels or masks). Everything works on 8-bit encoded values, in the order a camera
applies them: optical / motion blur, then exposure (gamma on [0, 1], then gain), then
sensor noise (read noise plus signal-dependent shot noise), then quantisation.

`draw_effects` turns a `numpy.random.Generator` into `CameraEffects` (all parameters,
including the noise seed), and `apply_effects` is a pure function of the image and those
parameters, so a recorded parameter set reproduces the image exactly.
"""

import math
from dataclasses import asdict, dataclass, fields

import cv2
import numpy as np

from sp_drake.data.config import CameraEffectsConfig
from sp_drake.errors import DatasetError, ImageError


@dataclass(frozen=True)
class CameraEffects:
    """The drawn parameters of one image (what a sample's record keeps)."""

    gain: float  # multiplies the exposure-corrected intensity in [0, 1]
    gamma: float  # exponent on [0, 1] intensities, before the gain
    read_noise: float  # std of the signal-independent noise, in 8-bit levels
    shot_noise: float  # noise variance per level of signal (levels^2 / level)
    blur_sigma: float  # Gaussian blur std in pixels (0 = none)
    motion_length: float  # motion blur streak length in pixels (0 = none)
    motion_angle_deg: float  # streak direction in the image, from +x towards +y
    noise_seed: int  # seeds the noise pattern

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> "CameraEffects":
        """Parse a record's ``camera_effects``; DatasetError naming what is wrong."""
        names = [f.name for f in fields(cls)]
        if not isinstance(values, dict) or set(values) != set(names):
            got = sorted(values) if isinstance(values, dict) else type(values).__name__
            raise DatasetError(f"camera_effects must have the keys {names}, got {got}")
        for name in names:
            v = values[name]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise DatasetError(f"camera_effects.{name} must be a finite number, got {v!r}")
        if values["gain"] <= 0 or values["gamma"] <= 0 or min(
                values[n] for n in ("read_noise", "shot_noise", "blur_sigma",
                                    "motion_length")) < 0:
            raise DatasetError(f"camera_effects out of range: {values}")
        return cls(**{n: int(values[n]) if n == "noise_seed" else float(values[n])
                      for n in names})


def applies(config: CameraEffectsConfig, split: str) -> bool:
    return config.enabled and split in config.splits


def _uniform(rng: np.random.Generator, bounds) -> float:
    low, high = bounds
    return float(rng.uniform(low, high)) if high > low else float(low)


def draw_effects(config: CameraEffectsConfig, rng: np.random.Generator) -> CameraEffects:
    """Draw one parameter set; the draws always happen in the same order and number, so
    the parameters depend on the generator's state only."""
    gain = _uniform(rng, config.gain)
    gamma = _uniform(rng, config.gamma)
    read_noise = _uniform(rng, config.read_noise)
    shot_noise = _uniform(rng, config.shot_noise)
    blur_sigma = _uniform(rng, config.blur_sigma)
    moving = bool(rng.random() < config.motion_blur_p)
    motion_length = _uniform(rng, config.motion_length)
    motion_angle = float(rng.uniform(0.0, 180.0))
    noise_seed = int(rng.integers(0, 2**31))
    return CameraEffects(gain=gain, gamma=gamma, read_noise=read_noise,
                         shot_noise=shot_noise, blur_sigma=blur_sigma,
                         motion_length=motion_length if moving else 0.0,
                         motion_angle_deg=motion_angle if moving else 0.0,
                         noise_seed=noise_seed)


def motion_kernel(length: float, angle_deg: float) -> np.ndarray:
    """A normalised line kernel `length` pixels long: points along the streak splatted
    bilinearly, so sub-pixel lengths and any angle give a smooth, centred kernel."""
    half = int(math.ceil(length / 2)) + 1
    size = 2 * half + 1
    kernel = np.zeros((size, size), np.float64)
    direction = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    for t in np.linspace(-length / 2, length / 2, max(2, int(math.ceil(length * 4)) + 1)):
        x, y = half + t * direction
        x0, y0 = int(math.floor(x)), int(math.floor(y))
        fx, fy = x - x0, y - y0
        kernel[y0, x0] += (1 - fx) * (1 - fy)
        kernel[y0, x0 + 1] += fx * (1 - fy)
        kernel[y0 + 1, x0] += (1 - fx) * fy
        kernel[y0 + 1, x0 + 1] += fx * fy
    return (kernel / kernel.sum()).astype(np.float32)


def apply_effects(image: np.ndarray, effects: CameraEffects) -> np.ndarray:
    """The image as the camera described by `effects` would record it (H x W x 3 uint8);
    the same image and parameters give the same result."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ImageError(f"camera effects need an H x W x 3 uint8 RGB image, got "
                         f"{image.dtype} array of shape {image.shape}")
    x = image.astype(np.float32)
    if effects.blur_sigma > 0:
        x = cv2.GaussianBlur(x, (0, 0), sigmaX=effects.blur_sigma,
                             borderType=cv2.BORDER_REFLECT_101)
    if effects.motion_length > 0:
        x = cv2.filter2D(x, -1, motion_kernel(effects.motion_length, effects.motion_angle_deg),
                         borderType=cv2.BORDER_REFLECT_101)
    x = 255.0 * np.clip(effects.gain * np.power(np.clip(x / 255.0, 0.0, 1.0), effects.gamma),
                        0.0, 1.0)
    noise = np.random.default_rng(effects.noise_seed).standard_normal(x.shape, np.float32)
    x = x + noise * np.sqrt(effects.read_noise ** 2 + effects.shot_noise * x)
    return np.clip(np.rint(x), 0, 255).astype(np.uint8)


def camera_effects(image: np.ndarray, config: CameraEffectsConfig,
                   rng: np.random.Generator) -> tuple[np.ndarray, CameraEffects]:
    """Draw parameters from `rng` and apply them; returns the image and the parameters."""
    effects = draw_effects(config, rng)
    return apply_effects(image, effects), effects
