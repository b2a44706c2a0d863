"""The typed options of an inpainting build (saved in the output's dataset.json, so a
resumed build must use the same)."""

from dataclasses import asdict, dataclass, field

from sp_drake.data.inpaint.enhancers import ENHANCERS
from sp_drake.data.inpaint.filter import FEATURE_SIMILARITY, REDETECTORS
from sp_drake.data.inpaint.inpainters import INPAINTERS
from sp_drake.errors import ConfigError
from sp_drake.typed_yaml import check_finite, expect


@dataclass
class InpaintConfig:
    seed: int = 0
    inpainter: str = "telea"  # telea | ns | lama | sd
    inpaint_weights: str = ""  # lama: TorchScript file; sd: diffusers inpainting folder
    inpaint_radius: float = 3.0  # telea / ns neighbourhood, pixels
    # One sample per enhancer per inpainted image; the paper's two variants by default.
    enhance: list[str] = field(default_factory=lambda: ["noise-denoise", "img2img"])
    enhance_weights: str = ""  # diffusers img2img folder: the diffusion enhancers
    dilate: float = 0.02  # grow masks by this fraction of the image's shorter side
    max_mask_fraction: float = 0.10  # instances covering more are never inpainted
    distractors: list[int] = field(default_factory=lambda: [1, 4])  # [min, max] instances
    targets_per_image: int = 1  # target categories per source image (0: every eligible)
    iou_threshold: float = 0.9  # the filter's re-detection IoU
    # The filter's stand-in re-detector where the detector reads annotations, not pixels:
    # features (frozen ImageNet features still alike) | appearance (pixels still alike).
    redetector: str = "features"
    feature_similarity: float = FEATURE_SIMILARITY
    val_fraction: float = 0.0  # photos: share of source images put in the val split
    splits: list[str] = field(default_factory=lambda: ["train", "val", "test"])  # sim

    def check(self) -> "InpaintConfig":
        if self.redetector not in REDETECTORS:
            raise ConfigError(f"redetector {self.redetector!r}: expected one of "
                              f"{', '.join(REDETECTORS)}")
        expect(-1 <= self.feature_similarity <= 1, "feature_similarity",
               self.feature_similarity, "a cosine in [-1, 1]")
        if self.inpainter not in INPAINTERS:
            raise ConfigError(f"inpainter {self.inpainter!r}: expected one of "
                              f"{', '.join(INPAINTERS)}")
        bad = [e for e in self.enhance if e not in ENHANCERS]
        if bad or not self.enhance or len(set(self.enhance)) != len(self.enhance):
            raise ConfigError(f"enhance {self.enhance}: expected distinct names from "
                              f"{', '.join(ENHANCERS)}")
        check_finite(self, "")
        expect(self.seed >= 0, "seed", self.seed, ">= 0 (numpy seeds are non-negative)")
        expect(self.inpaint_radius > 0, "inpaint_radius", self.inpaint_radius, "> 0 pixels")
        expect(len(self.distractors) == 2, "distractors", self.distractors, "[min, max]")
        lo, hi = self.distractors
        if not 0 <= lo <= hi:
            raise ConfigError(f"distractors {self.distractors}: expected [min, max], "
                              "0 <= min <= max")
        if not 0 < self.max_mask_fraction <= 1 or not 0 <= self.dilate < 0.5:
            raise ConfigError("max_mask_fraction must be in (0, 1] and dilate in [0, 0.5)")
        if not 0 <= self.iou_threshold <= 1 or not 0 <= self.val_fraction <= 1:
            raise ConfigError("iou_threshold and val_fraction must be in [0, 1]")
        if self.targets_per_image < 0:
            raise ConfigError("targets_per_image must be >= 0")
        if not self.splits or set(self.splits) - {"train", "val", "test"}:
            raise ConfigError(f"splits {self.splits}: expected some of train, val, test")
        return self

    def as_dict(self) -> dict:
        return asdict(self)
