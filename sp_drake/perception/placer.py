"""`SemanticPlacer`: a trained CLIP-UNet as an SP method — RGB image of any size and an
object name in, float32 placement probabilities at the image's size out. A model with the
sentence text encoder takes any object name; the others take the trained categories and
their aliases. Each region over 0.5 is cut into up to three discs of an object's area
around its peaks (`peak_discs`; the area depends on the object), so a sofa or a shelf gets
a placement at each place it rates best, not one region over all of it. The margin cut of
before (`peak_regions`, `peak_margin=PEAK_MARGINS`) remains. `peak_count=0` with no margin
or fraction gives the network's probabilities as they are. In fp32 the network runs in ONNX
Runtime, under bf16 as a frozen TorchScript graph (`runtime`)."""

import copy
import warnings
from collections.abc import Mapping
from dataclasses import asdict

import numpy as np
import torch
import torch.nn.functional as F

from sp_drake.errors import CategoryError, CheckpointError, ConfigError, ImageError, SPError
from sp_drake.perception.bn_folding import fold_batchnorm
from sp_drake.perception.clip_unet import CLIPUNet, read_model, use_bf16
from sp_drake.perception.onnx_network import OnnxNetwork
from sp_drake.perception.peak_regions import (check_peak_area, check_peak_count, check_peak_drop,
                                               check_peak_fraction, check_peak_margin,
                                               peak_discs, peak_regions)
from sp_drake.perception.text_encoders import nearest_category
from sp_drake.shipped import shipped_model_dir
from sp_drake.vocabulary import OBJECT_CATEGORIES, check_object_category

DEFAULT_MODEL = shipped_model_dir(missing_ok=True)
# The placer's default cuts no region by fraction or margin: its discs do the cutting.
# PEAK_MARGINS is the decoding of before, chosen on val per category (model card, "Peak
# regions"): the tightest margin whose regions are as large as a typical object's mask,
# or as the category's own objects' where those are smaller.
PEAK_FRACTION = 0.0
PEAK_MARGIN = 0.0
PEAK_MARGINS = {"alarm clock": 2.0, "book": 1.25, "cushion": 2.5, "laptop": 2.0,
                "potted plant": 2.0, "table lamp": 1.75, "toaster": 1.25, "trash can": 2.0,
                "vase": 2.0}
# Object-sized placements (`peak_discs`): up to PEAK_COUNT discs a region, at peaks within
# PEAK_DROP logits of its highest (count and drop chosen on val). A disc's area, a share of
# the image, is per category the smallest whose discs' median area on val is that of a
# typical object's mask, or of the category's own where those are smaller (model card,
# "Peak regions").
PEAK_COUNT = 3
PEAK_DROP = 1.0
PEAK_AREAS = {"alarm clock": 0.011, "book": 0.009, "cushion": 0.016, "laptop": 0.014,
              "potted plant": 0.013, "table lamp": 0.015, "toaster": 0.014, "trash can": 0.013,
              "vase": 0.013}
# What runs the network: "auto" picks by precision (`_runtime`).
RUNTIMES = ("auto", "torch", "onnxruntime")


def check_peak_margins(value) -> float | dict[str, float]:
    """`value` as one margin for every object (a number) or as a margin per trained
    category (a mapping naming each of them once, synonyms allowed), or a ConfigError."""
    return _per_category(value, check_peak_margin, "peak_margin", "margin")


def check_peak_areas(value) -> float | dict[str, float]:
    """`value` as one disc area for every object or one per trained category, as
    `check_peak_margins`."""
    return _per_category(value, check_peak_area, "peak_area", "area")


def _per_category(value, check, what: str, noun: str) -> float | dict[str, float]:
    if not isinstance(value, Mapping):
        return check(value)
    table = {}
    for name, item in value.items():
        try:
            category = check_object_category(name)
        except CategoryError as error:
            raise ConfigError(f"{what}: {error}") from None
        if category in table:
            raise ConfigError(f"{what}: {category!r} is given twice")
        table[category] = check(item)
    if missing := [c for c in OBJECT_CATEGORIES if c not in table]:
        raise ConfigError(f"{what}: no {noun} for {', '.join(missing)}")
    return table


class SemanticPlacer:
    name = "clip-unet"

    def __init__(self, model: CLIPUNet, *, source: str = "", precision: str = "auto",
                 batch_size: int = 8, peak_fraction: float = PEAK_FRACTION,
                 peak_margin: float | Mapping[str, float] = PEAK_MARGIN,
                 peak_count: int = PEAK_COUNT, peak_area: float | Mapping[str, float] = PEAK_AREAS,
                 peak_drop: float = PEAK_DROP, runtime: str = "auto"):
        # A copy with BatchNorm folded into the convolutions: the same function, faster
        # (most under bf16); `model` itself is left as it was and may go on training.
        self.model = fold_batchnorm(copy.deepcopy(model).eval())
        self.source = source
        self.bf16 = use_bf16(precision)
        self.batch_size = batch_size
        self.peak_fraction = check_peak_fraction(peak_fraction)
        self.peak_margin = check_peak_margins(peak_margin)
        self.peak_count = check_peak_count(peak_count)
        self.peak_area = check_peak_areas(peak_area)
        self.peak_drop = check_peak_drop(peak_drop)
        # bf16: weights cast once, not by autocast on every call (frozen weights are not
        # in autocast's cast cache). channels_last in fp32 too: the folded network took
        # 0.80x the default layout's time on a CPU without bf16 (`benchmarks/model.py`,
        # part placer)
        self.dtype = torch.bfloat16 if self.bf16 else torch.float32
        self.model = self.model.to(dtype=self.dtype, memory_format=torch.channels_last)
        self.runtime = _runtime(runtime, self.bf16)
        # The network gives the coarse logits; their upsampling (one channel) runs in torch.
        coarse = _CoarseLogits(self.model)
        examples = _example_inputs(self.model, self.dtype)
        self.network = (_frozen_graph(coarse, *examples) if self.runtime == "torch"
                        else OnnxNetwork(coarse, *examples))

    @staticmethod
    def has_default() -> bool:
        """Whether the shipped model is present."""
        return (DEFAULT_MODEL / "config.json").is_file()

    @classmethod
    def load(cls, path=None, **kwargs) -> "SemanticPlacer":
        """The model saved at `path` (a folder with model.safetensors + config.json; a
        training run's `best/`), or the shipped default when `path` is None."""
        if path is None:
            path = DEFAULT_MODEL
            if not cls.has_default():
                raise CheckpointError(f"the shipped model {path} is missing; train one "
                                      "with `sp-drake train` or pass a checkpoint path")
        model, _ = read_model(path)
        return cls(model, source=str(path), **kwargs)

    def config(self) -> dict:
        return {"name": self.name, "checkpoint": self.source, "bf16": self.bf16,
                "runtime": self.runtime,
                "peak_fraction": self.peak_fraction,
                "peak_margin": self.peak_margin, "peak_count": self.peak_count,
                "peak_area": self.peak_area, "peak_drop": self.peak_drop,
                **asdict(self.model.config)}

    @property
    def open_vocabulary(self) -> bool:
        """Whether any object name works, not only the trained categories and aliases."""
        return self.model.text.kind == "sentence"

    def margin_for(self, name: str) -> float:
        """The peak margin for the object named `name`: its category's, or for a name
        outside the vocabulary the category nearest it in meaning."""
        return _for_object(self.peak_margin, name)

    def area_for(self, name: str) -> float:
        """The placement disc's area for the object named `name`, as `margin_for`."""
        return _for_object(self.peak_area, name)

    def predict(self, image: np.ndarray, category: str, **context) -> np.ndarray:
        """float32 H x W probabilities for the object named `category` on `image` (H x W x 3
        uint8 RGB); the SP-method interface (context such as depth is not used)."""
        return self.predict_batch([image], [category])[0]

    def predict_batch(self, images, categories) -> list[np.ndarray]:
        """One probability map per (image, object name) pair; images may differ in size."""
        if len(images) != len(categories):
            raise SPError(f"{len(images)} images but {len(categories)} categories")
        images = [_checked_image(im) for im in images]
        conditions = _conditions(self.model, categories, self.dtype)
        cuts = [(self.margin_for(name), self.area_for(name)) for name in categories]
        out = []
        for start in range(0, len(images), self.batch_size):
            chunk = images[start:start + self.batch_size]
            x = torch.stack([self._to_input(im) for im in chunk]).to(self.dtype)
            x = x.contiguous(memory_format=torch.channels_last)
            with torch.inference_mode():
                coarse = self.network(x, conditions[start:start + self.batch_size]).float()
                logits = self.model.upsample_logits(coarse, x.shape[-2:])
            for im, lg, (margin, area) in zip(chunk, logits, cuts[start:start + self.batch_size]):
                lg = F.interpolate(lg[None], size=im.shape[:2], mode="bilinear",
                                   align_corners=False)
                prob = torch.sigmoid(lg[0, 0]).numpy().astype(np.float32)
                prob = peak_regions(prob, self.peak_fraction, margin)
                out.append(peak_discs(prob, area, self.peak_count, self.peak_drop))
        return out

    def _to_input(self, image: np.ndarray) -> torch.Tensor:
        """3 x h x w float in [0, 1] at the model's input size, resized as SPDataset does."""
        x = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1).float()[None] / 255
        size = tuple(self.model.config.input_size)
        if x.shape[-2:] != size:
            x = F.interpolate(x, size=size, mode="bilinear", align_corners=False,
                              antialias=True)
        return x[0]


def _for_object(value: float | dict[str, float], name: str) -> float:
    if not isinstance(value, dict):
        return value
    try:
        category = check_object_category(name)
    except CategoryError:
        category = nearest_category(name)[0]
    return value[category]


def _conditions(model: CLIPUNet, names, dtype: torch.dtype) -> torch.Tensor:
    """What the network takes for `names`: category ids, or embeddings in its dtype."""
    conditions = model.text.encode(names)
    return conditions.to(dtype) if conditions.is_floating_point() else conditions


def _runtime(name: str, bf16: bool) -> str:
    """`name` as the runtime the network runs in; "auto": torch under bf16 (its bf16
    kernels), ONNX Runtime otherwise (the faster in fp32 on these CPUs)."""
    if name not in RUNTIMES:
        raise ConfigError(f"runtime {name!r}: expected one of {', '.join(RUNTIMES)}")
    if name == "auto":
        return "torch" if bf16 else "onnxruntime"
    if name == "onnxruntime" and bf16:
        raise ConfigError("runtime 'onnxruntime' runs fp32 only; pass precision='fp32' "
                          "or runtime 'torch' for bf16")
    return name


def _example_inputs(model: CLIPUNet, dtype: torch.dtype) -> tuple[torch.Tensor, torch.Tensor]:
    """One image at the model's input size and one condition, to trace the network on."""
    image = torch.zeros(1, 3, *model.config.input_size, dtype=dtype)
    return image, _conditions(model, [OBJECT_CATEGORIES[0]], dtype)


class _CoarseLogits(torch.nn.Module):
    """`model.coarse_logits` as a module's forward, to export or trace. Left in the ONNX
    Runtime graph, the upsampling after it ran on one channel padded to eight at twice the
    input size, then reordered out of that blocked layout: in torch the 240 x 320 frame took
    0.97x the time (2 cores of an AMD EPYC; the model card, "Speed")."""

    def __init__(self, model: CLIPUNet):
        super().__init__()
        self.model = model

    def forward(self, image: torch.Tensor, conditions: torch.Tensor) -> torch.Tensor:
        return self.model.coarse_logits(image, conditions)


def _frozen_graph(model: torch.nn.Module, image: torch.Tensor,
                  condition: torch.Tensor) -> torch.jit.ScriptModule:
    """`model`'s forward traced and frozen into one TorchScript graph: the same function
    without eager mode's Python call per layer, which EfficientNet-Lite's many small layers
    pay on every frame (a 240 x 320 frame 0.85x the eager time on 2 cores of an AMD EPYC,
    fp32; `benchmarks/model.py`, part placer). Traced on one image; the graph takes any
    batch at the model's input size."""
    with warnings.catch_warnings():  # torch.jit's deprecation notes; the shape check traced
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        with torch.inference_mode():
            traced = torch.jit.trace(model, (image.contiguous(memory_format=torch.channels_last),
                                             condition), check_trace=False)
            return torch.jit.freeze(traced.eval())


def _checked_image(image) -> np.ndarray:
    """`image` as H x W x 3 uint8 RGB, or an ImageError."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ImageError(f"image: expected H x W x 3 uint8 RGB, got {image.dtype} {image.shape}")
    return image
