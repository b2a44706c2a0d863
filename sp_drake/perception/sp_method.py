"""The one interface every SP method follows, and the checks of what it is given.

A method maps the object-free RGB image and an object category to a float32 H x W
probability map (mask = prob > 0.5). Extra per-image inputs come as keyword context:
``target`` (int32 instance map of the target regions; only the oracle may use it),
``labels`` (int32 render labels of the same image: the simulator's segmentation),
``depth`` (float32 metres) and ``intrinsics``. A method ignores context it does not need.
"""

import zlib
from typing import Protocol

import numpy as np

from sp_drake.errors import ImageError
from sp_drake.vocabulary import check_object_category


class SPMethod(Protocol):
    name: str

    def predict(self, image: np.ndarray, category: str, **context) -> np.ndarray:
        """float32 H x W probabilities of placing `category` at each pixel of `image`."""

    def config(self) -> dict:
        """What a report records about the method (JSON-friendly; never a secret)."""


def check_inputs(image, category: str) -> tuple[np.ndarray, str]:
    """The image as H x W x 3 uint8 RGB and the normalised category, or an SPError."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ImageError(f"image: expected H x W x 3 uint8 RGB, got {image.dtype} {image.shape}")
    return image, check_object_category(category)


def context_map(context: dict, key: str, shape: tuple[int, int], *, method: str) -> np.ndarray:
    """The instance map `context[key]` (H x W integers matching the image), or an SPError."""
    if context.get(key) is None:
        raise ImageError(f"{method}: needs the {key!r} map of the image in its context")
    value = np.asarray(context[key])
    if value.shape != shape or value.dtype == bool or not np.issubdtype(value.dtype, np.integer):
        raise ImageError(f"{method}: {key!r} must be an integer {shape[0]}x{shape[1]} map, "
                         f"got {value.dtype} {value.shape}")
    return value


def image_seed(seed: int, image: np.ndarray, category: str) -> np.random.Generator:
    """A generator fixed by the seed, the image content and the category, so a seeded
    method gives the same prediction for an image whatever order the images come in."""
    key = zlib.crc32(np.ascontiguousarray(image).tobytes())
    key = zlib.crc32(category.encode(), key)
    return np.random.default_rng([int(seed), key])
