"""Sanity baselines that never look at the image: random blobs and a centred box.

Any method worth reporting must beat both; they also show what the metrics give for
predictions that carry no information.
"""

import cv2
import numpy as np

from sp_drake.errors import ConfigError
from sp_drake.perception.sp_method import check_inputs, image_seed


class RandomMethod:
    """`blobs` filled ellipses at uniformly random centres, each of area
    `coverage / blobs` of the image (aspect ratio 1:2 to 2:1, random angle); the union
    covers at most `coverage` (less where blobs overlap or leave the frame). Seeded by
    `seed` and the image, so a re-run reproduces every prediction."""

    name = "random"

    def __init__(self, *, seed: int = 0, blobs: int = 3, coverage: float = 0.1):
        if blobs < 1 or not 0.0 < coverage <= 1.0:
            raise ConfigError(f"random baseline: need blobs >= 1 and 0 < coverage <= 1, "
                              f"got blobs={blobs}, coverage={coverage}")
        self.seed, self.blobs, self.coverage = int(seed), int(blobs), float(coverage)

    def predict(self, image, category: str, **context) -> np.ndarray:
        image, category = check_inputs(image, category)
        h, w = image.shape[:2]
        rng = image_seed(self.seed, image, category)
        mask = np.zeros((h, w), np.uint8)
        area = self.coverage * h * w / self.blobs
        for _ in range(self.blobs):
            aspect = np.exp(rng.uniform(np.log(0.5), np.log(2.0)))
            a = np.sqrt(area * aspect / np.pi)
            b = area / (np.pi * a)
            centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
            axes = (max(1, round(a)), max(1, round(b)))
            cv2.ellipse(mask, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
        return mask.astype(np.float32)

    def config(self) -> dict:
        return {"method": self.name, "seed": self.seed, "blobs": self.blobs,
                "coverage": self.coverage}


class CenterMethod:
    """An axis-aligned box centred in the image, `size` of its width and of its height
    (default 0.5: the central quarter of the image), for every category."""

    name = "center"

    def __init__(self, *, size: float = 0.5):
        if not 0.0 < size <= 1.0:
            raise ConfigError(f"center baseline: size must be in (0, 1], got {size}")
        self.size = float(size)

    def predict(self, image, category: str, **context) -> np.ndarray:
        image, category = check_inputs(image, category)
        h, w = image.shape[:2]
        out = np.zeros((h, w), np.float32)
        dh, dw = round(h * self.size / 2), round(w * self.size / 2)
        out[max(0, h // 2 - dh):h // 2 + dh, max(0, w // 2 - dw):w // 2 + dw] = 1.0
        return out

    def config(self) -> dict:
        return {"method": self.name, "size": self.size}
