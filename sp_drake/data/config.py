"""The typed configuration of a generated SP dataset (saved in the dataset's root)."""

from dataclasses import asdict, dataclass, field

from sp_drake.errors import ConfigError
from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.typed_yaml import check_finite, expect, load_typed_yaml
from sp_drake.vocabulary import OBJECT_CATEGORIES


@dataclass
class ViewpointConfig:
    """How views are sampled (the paper's "looking at object" and "random" viewpoints)."""

    radii: list[float] = field(default_factory=lambda: [0.5, 1.0, 1.5, 2.0])  # metres
    angle_step_deg: float = 10.0
    head_height: float = 1.29  # Stretch head camera above the floor, metres
    height_jitter: float = 0.05  # uniform +- metres
    min_coverage: float = 0.05  # fraction of the frame the looked-at object must cover
    views_per_object: int = 2  # kept "looking at object" views per object instance
    # Per category, kept views per instance instead of `views_per_object` (more for
    # categories that are rare in rooms or small in the frame).
    views_per_category: dict[str, int] = field(default_factory=dict)
    candidates_per_object: int = 12  # rendered candidates tried per object, at most
    random_views_per_scene: int = 4
    random_tilt_deg: list[float] = field(default_factory=lambda: [-45.0, 0.0])
    wall_clearance: float = 0.15  # a camera stays this far from walls
    furniture_clearance: float = 0.10  # ... and from furniture and floor objects


@dataclass
class CameraEffectsConfig:
    """Seeded camera realism on the model's input image (`camera_effects.py`). Each range
    is [low, high], drawn uniformly per sample; 8-bit levels for noise, pixels for blur.
    Default: train split only, so val/test stay clean renders to score against."""

    enabled: bool = True
    splits: list[str] = field(default_factory=lambda: ["train"])
    gain: list[float] = field(default_factory=lambda: [0.9, 1.1])  # about +-0.15 EV
    gamma: list[float] = field(default_factory=lambda: [0.9, 1.1])
    read_noise: list[float] = field(default_factory=lambda: [0.5, 2.0])  # std, levels
    shot_noise: list[float] = field(default_factory=lambda: [0.01, 0.06])  # levels^2/level
    blur_sigma: list[float] = field(default_factory=lambda: [0.0, 0.7])  # pixels
    motion_blur_p: float = 0.2  # chance of a short motion streak
    motion_length: list[float] = field(default_factory=lambda: [1.0, 3.0])  # pixels

    def check(self) -> "CameraEffectsConfig":
        if unknown := set(self.splits) - {"train", "val", "test"}:
            raise ConfigError(f"camera_effects.splits: unknown split(s) {sorted(unknown)}; "
                              "expected a list of train/val/test")
        for name, positive in (("gain", True), ("gamma", True), ("read_noise", False),
                               ("shot_noise", False), ("blur_sigma", False),
                               ("motion_length", False)):
            bounds = getattr(self, name)
            if (len(bounds) != 2 or bounds[0] > bounds[1] or bounds[0] < 0
                    or (positive and bounds[0] == 0)):
                low = "low > 0" if positive else "low >= 0"
                raise ConfigError(f"camera_effects.{name} must be [low, high] with {low} "
                                  f"and low <= high, got {bounds}")
        if not 0 <= self.motion_blur_p <= 1:
            raise ConfigError(f"camera_effects.motion_blur_p must be in [0, 1], "
                              f"got {self.motion_blur_p}")
        return self


@dataclass
class DatasetConfig:
    seed: int = 0
    scenes: int = 200
    splits: dict[str, float] = field(
        default_factory=lambda: {"train": 0.8, "val": 0.1, "test": 0.1})
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(width=320, height=240))
    views: ViewpointConfig = field(default_factory=ViewpointConfig)
    camera_effects: CameraEffectsConfig = field(default_factory=CameraEffectsConfig)
    # A train sample whose visible target covers less than this fraction of the image (no
    # target, a sliver at the frame's edge, a target hidden behind furniture) is not
    # written: training learns from views that show where the object was. Val and test
    # keep every sample (their empty-target views are what RSP and RSR need).
    train_min_target_fraction: float = 0.0
    # 0: every scene is one room, the room types in turn; 2..6: every scene is a house of
    # that many rooms (each view is taken inside one room; a doorway may show the next).
    house_rooms: int = 0

    def check(self) -> "DatasetConfig":
        check_finite(self, "")
        expect(self.seed >= 0, "seed", self.seed, ">= 0 (numpy seeds are non-negative)")
        if self.scenes < 1:
            raise ConfigError(f"scenes must be >= 1, got {self.scenes}")
        expect(self.house_rooms == 0 or 2 <= self.house_rooms <= 6, "house_rooms",
               self.house_rooms, "0 (single rooms) or 2..6 rooms a house")
        if set(self.splits) - {"train", "val", "test"} or not self.splits:
            raise ConfigError(f"splits must name train/val/test fractions, got {self.splits}")
        if any(f < 0 for f in self.splits.values()) or abs(sum(self.splits.values()) - 1) > 1e-6:
            raise ConfigError(f"split fractions must be >= 0 and sum to 1, got {self.splits}")
        self.camera.check()
        v = self.views
        if not v.radii or min(v.radii) <= 0 or not 0 < v.angle_step_deg <= 360:
            raise ConfigError(f"viewpoint radii must be > 0 and the angle step in (0, 360]")
        if not 0 <= v.min_coverage < 1:
            raise ConfigError(f"min_coverage must be in [0, 1), got {v.min_coverage}")
        if min(v.views_per_object, v.candidates_per_object, v.random_views_per_scene) < 0:
            raise ConfigError("view counts must be >= 0")
        if len(v.random_tilt_deg) != 2 or v.random_tilt_deg[0] > v.random_tilt_deg[1]:
            raise ConfigError(f"random_tilt_deg must be [low, high], got {v.random_tilt_deg}")
        expect(-90 <= v.random_tilt_deg[0] and v.random_tilt_deg[1] <= 90,
               "views.random_tilt_deg", v.random_tilt_deg, "degrees within [-90, 90]")
        expect(v.head_height > 0, "views.head_height", v.head_height, "> 0 m")
        for name in ("height_jitter", "wall_clearance", "furniture_clearance"):
            expect(getattr(v, name) >= 0, f"views.{name}", getattr(v, name), ">= 0 m")
        unknown = set(v.views_per_category) - set(OBJECT_CATEGORIES)
        if unknown:
            raise ConfigError(f"views.views_per_category: unknown categories {sorted(unknown)}")
        if any(n < 0 for n in v.views_per_category.values()):
            raise ConfigError("views.views_per_category: counts must be >= 0")
        if not 0 <= self.train_min_target_fraction < 1:
            raise ConfigError(f"train_min_target_fraction must be in [0, 1), "
                              f"got {self.train_min_target_fraction}")
        self.camera_effects.check()
        return self

    def as_dict(self) -> dict:
        return asdict(self)


def load_dataset_config(path) -> DatasetConfig:
    """A DatasetConfig from a YAML file of its fields (missing ones keep their defaults)."""
    return load_typed_yaml(path, DatasetConfig, "dataset config")
