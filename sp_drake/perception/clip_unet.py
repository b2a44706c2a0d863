"""CLIP-UNet (paper "Learning Object Placement Affordance"; shapes of the official code),
its typed configuration, and its saved form (safetensors weights + JSON config).

Decoder, widths for clip-rn50: 3x3 conv 2048->1024 + ReLU; before each of the first three
Up blocks the text embedding is projected (Linear) to the current width (1024, 512, 256),
tiled over H x W and multiplied in; Up = bilinear x2, pad, concat [skip, x], two 3x3
conv+BN+ReLU (2048->512 with layer3, 1024->256 with layer2, 512->128 with layer1); three
bottleneck stages (64, 32, 16 ch) each followed by x2 upsampling; 1x1 conv to one channel;
bilinear resize to the input size.

For other encoders the widths follow the encoder's channels c1..c4 (/4../32): the first conv
gives c3, the Up blocks give c2, c1 and c1 / 2 (the width of the skip met next), the
bottleneck stages halve from there; no width below MIN_WIDTHS (so the narrow EfficientNet
skips still get a usable head). This is exactly the official shape for clip-rn50 and a
quarter of it for the resnets; for efficientnet-lite2 (24, 48, 120, 352) it is 120; 48, 32,
32; 16, 8, 4. A nonzero `decoder_scale` instead scales the official widths.

Input size: each side a multiple of 16, at least 32. The network runs at any size (each Up
block pads or crops to its skip), but only at multiples of 16 do the /4, /8 and /16 skips
line up with the upsampled features; the /32 stage then pads by at most one cell. (Asking
for multiples of 32 would refuse the dataset's own 240 x 320 frames.)
"""

import json
import logging
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import torch
import torch.nn.functional as F
from safetensors import SafetensorError
from safetensors.torch import load_file, save
from torch import nn

from sp_drake.errors import CheckpointError, ConfigError
from sp_drake.files import atomic_write_bytes, atomic_write_text
from sp_drake.perception.encoders import ENCODER_CHANNELS, build_encoder
from sp_drake.perception.text_encoders import TEXT_DIMS, CategoryText
from sp_drake.typed_yaml import check_finite, check_types, expect

log = logging.getLogger(__name__)

FORMAT = "sp_drake.clip_unet"
WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
# Decoder widths (first conv, three Up blocks, three bottleneck stages): the official code's,
# and the least any encoder's channels give.
OFFICIAL_WIDTHS = (1024, 512, 256, 128, 64, 32, 16)
MIN_WIDTHS = (32, 32, 32, 32, 16, 8, 4)
SIZE_MULTIPLE, MIN_SIZE = 16, 32


@dataclass
class ModelConfig:
    """Everything that defines a CLIP-UNet; saved beside its weights."""

    encoder: str = "resnet18"  # clip-rn50 | resnet18 | resnet34 | efficientnet-lite0/2
    text_encoder: str = "learned"  # clip | sentence | learned
    prompt: str = "a photo of a {}"  # template for the clip / sentence text encoders
    input_size: tuple[int, int] = (240, 320)  # (H, W) the network sees
    learned_text_dim: int = 256
    decoder_scale: float = 0.0  # decoder widths relative to the official; 0: encoder's own
    encoder_trainable_stages: int = 0  # efficientnet-lite: fine-tune its last N of 4 stages
    bn_drift: bool = False  # clip-rn50 only: let frozen BN statistics drift (official code)
    clip_weights: str = ""  # local CLIP RN50 checkpoint (clip-rn50 encoder / clip text)
    clip_random_init: bool = False  # tests only: CLIP towers with random weights

    def __post_init__(self):
        """Checked as it is built, so a training YAML and a checkpoint's config.json fail
        on the same rules before any network is made."""
        check_types(self, "model config")
        size = self.input_size
        expect(isinstance(size, (tuple, list)) and len(size) == 2
               and all(isinstance(v, int) and not isinstance(v, bool) for v in size),
               "model.input_size", size, "[H, W], two integers")
        self.input_size = tuple(size)
        expect(all(v >= MIN_SIZE and v % SIZE_MULTIPLE == 0 for v in size),
               "model.input_size", list(size),
               f"each side a multiple of {SIZE_MULTIPLE}, at least {MIN_SIZE}")
        expect(self.encoder in ENCODER_CHANNELS, "model.encoder", self.encoder,
               f"one of {', '.join(ENCODER_CHANNELS)}")
        expect(self.text_encoder in TEXT_DIMS, "model.text_encoder", self.text_encoder,
               f"one of {', '.join(TEXT_DIMS)}")
        expect(self.prompt.count("{}") == 1, "model.prompt", self.prompt,
               'a template with one "{}" for the object name')
        expect(self.learned_text_dim >= 1, "model.learned_text_dim", self.learned_text_dim,
               ">= 1")
        check_finite(self.decoder_scale, "model.decoder_scale")
        expect(self.decoder_scale >= 0, "model.decoder_scale", self.decoder_scale,
               ">= 0 (0: the encoder's own widths)")
        expect(0 <= self.encoder_trainable_stages <= 4, "model.encoder_trainable_stages",
               self.encoder_trainable_stages, "0..4")

    def decoder_widths(self) -> tuple[int, ...]:
        """Widths of the first conv, the three Up blocks and the three bottleneck stages."""
        if self.decoder_scale:
            return tuple(max(1, round(c * self.decoder_scale)) for c in OFFICIAL_WIDTHS)
        c1, c2, c3, _ = ENCODER_CHANNELS[self.encoder]
        up3 = c1 // 2
        return tuple(max(w, m) for w, m in
                     zip((c3, c2, c1, up3, up3 // 2, up3 // 4, up3 // 8), MIN_WIDTHS))

    @classmethod
    def from_dict(cls, data: dict) -> "ModelConfig":
        if not isinstance(data, dict):
            raise ConfigError(f"model config: expected a mapping of ModelConfig fields, "
                              f"got {data!r}")
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise ConfigError(f"model config: unknown fields {sorted(map(str, unknown))}")
        return cls(**data)


def _conv_bn_relu(cin: int, cout: int) -> list[nn.Module]:
    return [nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout),
            nn.ReLU(inplace=True)]


class Up(nn.Module):
    """Bilinear x2, pad to the skip's size, concat [skip, x], two 3x3 conv+BN+ReLU."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.conv = nn.Sequential(*_conv_bn_relu(cin, cin // 2), *_conv_bn_relu(cin // 2, cout))

    def forward(self, x, skip):
        x = F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=True)
        dy, dx = skip.shape[-2] - x.shape[-2], skip.shape[-1] - x.shape[-1]
        x = F.pad(x, [dx // 2, dx - dx // 2, dy // 2, dy - dy // 2])
        return self.conv(torch.cat([skip, x], dim=1))


class Bottleneck(nn.Module):
    """Residual 1x1 -> 3x3 -> 1x1 block (projection shortcut when the width changes)."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.body = nn.Sequential(nn.Conv2d(cin, cout, 1), nn.ReLU(inplace=True),
                                  nn.Conv2d(cout, cout, 3, padding=1), nn.ReLU(inplace=True),
                                  nn.Conv2d(cout, cout, 1))
        self.shortcut = nn.Conv2d(cin, cout, 1) if cin != cout else nn.Identity()

    def forward(self, x):
        return F.relu(self.body(x) + self.shortcut(x))


def _stage(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(Bottleneck(cin, cout), Bottleneck(cout, cout),
                         nn.Upsample(scale_factor=2, mode="bilinear", align_corners=True))


class CLIPUNet(nn.Module):
    """(image B x 3 x H x W in [0, 1], category ids B) -> placement logits B x 1 x H x W.

    `pretrained=False` skips reading CLIP / EfficientNet-Lite weights and text models (the
    frozen parts start random or zero): for a model whose full state is loaded from a
    checkpoint next, which therefore needs no weights package."""

    def __init__(self, config: ModelConfig, *, pretrained: bool = True):
        super().__init__()
        self.config = config
        random_clip = config.clip_random_init or not pretrained
        self.encoder = build_encoder(config.encoder, clip_weights="" if random_clip
                                     else config.clip_weights,
                                     clip_random_init=random_clip, bn_drift=config.bn_drift,
                                     pretrained=pretrained,
                                     trainable_stages=config.encoder_trainable_stages)
        self.text = CategoryText(config.text_encoder, prompt=config.prompt,
                                 learned_dim=config.learned_text_dim,
                                 clip_weights=config.clip_weights,
                                 clip_random_init=config.clip_random_init,
                                 pretrained=pretrained)
        c1, c2, c3, c4 = self.encoder.channels
        w0, w1, w2, w3, h1, h2, h3 = config.decoder_widths()
        self.conv1 = nn.Sequential(nn.Conv2d(c4, w0, 3, padding=1, bias=False),
                                   nn.ReLU(inplace=True))
        self.text_proj = nn.ModuleList([nn.Linear(self.text.dim, w) for w in (w0, w1, w2)])
        self.ups = nn.ModuleList([Up(c3 + w0, w1), Up(c2 + w1, w2), Up(c1 + w2, w3)])
        self.head = nn.Sequential(_stage(w3, h1), _stage(h1, h2), _stage(h2, h3),
                                  nn.Conv2d(h3, 1, 1))

    def set_encoder_trainable_stages(self, stages: int) -> None:
        """Fine-tune the last `stages` encoder stages from here on (EfficientNet-Lite only;
        0 is every encoder's frozen state), and say so in the config saved with it."""
        if stages == self.config.encoder_trainable_stages:
            return
        if not hasattr(self.encoder, "set_trainable_stages"):
            raise ConfigError(f"encoder_trainable_stages is for the efficientnet-lite "
                              f"encoders, not {self.config.encoder}")
        self.encoder.set_trainable_stages(stages)
        self.config = replace(self.config, encoder_trainable_stages=stages)

    def forward(self, image: torch.Tensor, category_ids: torch.Tensor) -> torch.Tensor:
        return self.upsample_logits(self.coarse_logits(image, category_ids), image.shape[-2:])

    def coarse_logits(self, image: torch.Tensor, category_ids: torch.Tensor) -> torch.Tensor:
        """The model up to its logits before the head's last x2 upsampling (one channel),
        for a caller that upsamples them itself (`upsample_logits`): the placer, whose ONNX
        Runtime graph padded that one channel to eight to upsample it."""
        return self._coarse_decode(self.encoder(image), category_ids)

    def decode(self, feats: list[torch.Tensor], category_ids: torch.Tensor,
               size) -> torch.Tensor:
        """The model after its encoder: logits at `size` (H, W) from the encoder's features
        of the image, for a caller that runs a frozen encoder elsewhere (the training loop
        in ONNX Runtime)."""
        return self.upsample_logits(self._coarse_decode(feats, category_ids), size)

    def upsample_logits(self, coarse: torch.Tensor, size) -> torch.Tensor:
        """`coarse_logits` through the head's last x2 upsampling, then resized to `size`:
        the model's logits."""
        return F.interpolate(self.head[-2][-1](coarse), size=tuple(size), mode="bilinear",
                             align_corners=False)

    def _coarse_decode(self, feats: list[torch.Tensor], category_ids: torch.Tensor):
        text = self.text(category_ids)
        x = self.conv1(feats[3])
        for proj, up, skip in zip(self.text_proj, self.ups, feats[2::-1]):
            x = x * proj(text).to(x.dtype)[:, :, None, None]
            x = up(x, skip)
        return _head_before_upsampling(self.head, x)


def _head_before_upsampling(head: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """`head(x)` but for the last stage's x2 upsampling, which moves after the 1x1 output
    conv: the same map once upsampled, since a 1x1 conv commutes with bilinear
    interpolation (its weights sum to 1), but the conv and the upsampling then run on one
    channel, not on the last stage's several at twice the size: on the shipped recipe's
    batch the head's forward and backward took 0.73x the time (`benchmarks/model.py`,
    part recipe_training)."""
    *stages, last, to_logits = head
    for stage in stages:
        x = stage(x)
    *blocks, _ = last
    for block in blocks:
        x = block(x)
    return to_logits(x)


def cpu_has_bf16() -> bool:
    """Whether this CPU runs bf16 natively (AMX / AVX-512 BF16), where it is 2-4x faster."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


def use_bf16(precision: str) -> bool:
    if precision not in ("auto", "fp32", "bf16"):
        raise ConfigError(f"precision {precision!r}: expected auto, fp32 or bf16")
    return precision == "bf16" or (precision == "auto" and cpu_has_bf16())


def write_model(path, model: CLIPUNet, extra: dict | None = None,
                dtype: torch.dtype = torch.float32) -> Path:
    """Save `model` as `path/model.safetensors` + `path/config.json` (each atomically).
    `dtype` may halve the file for shipping (bfloat16 / float16); loading casts back.
    BatchNorm statistics and any tensor beyond the dtype's range stay float32 (a running
    variance of ~8e5 is inf in float16 and ruins the model)."""
    path = Path(path)
    tensors = {k: (v.to(dtype) if _narrowable(k, v, dtype) else v).contiguous()
               for k, v in model.state_dict().items()}
    atomic_write_bytes(path / WEIGHTS_FILE, save(tensors))
    meta = {"format": FORMAT, "version": 1, "model": asdict(model.config), **(extra or {})}
    atomic_write_text(path / CONFIG_FILE, json.dumps(meta, indent=2) + "\n")
    return path


def _narrowable(name: str, tensor: torch.Tensor, dtype: torch.dtype) -> bool:
    if not tensor.is_floating_point() or dtype == tensor.dtype:
        return False
    if name.endswith(("running_mean", "running_var")):
        return False
    return bool(tensor.abs().max() < torch.finfo(dtype).max / 2) if tensor.numel() else True


def read_model_config(path) -> dict:
    """The JSON beside a saved model (its "model" entry is a ModelConfig)."""
    file = Path(path) / CONFIG_FILE
    try:
        meta = json.loads(file.read_text())
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path}: no {CONFIG_FILE} (expected a folder "
                              f"holding {WEIGHTS_FILE} and {CONFIG_FILE})") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CheckpointError(f"checkpoint {path}: cannot read {CONFIG_FILE} ({e})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {path}: {CONFIG_FILE} is not a {FORMAT} config")
    return meta


def read_model(path) -> tuple[CLIPUNet, dict]:
    """Load a saved model (eval mode, float32) and its JSON; CheckpointError when the
    folder is missing, corrupt or does not match its config. Never unpickles."""
    meta = read_model_config(path)
    try:
        config = ModelConfig.from_dict(meta.get("model"))
        model = CLIPUNet(config, pretrained=False)
    except ConfigError as e:
        raise CheckpointError(f"checkpoint {path}: bad model config ({e})") from None
    file = Path(path) / WEIGHTS_FILE
    try:
        state = load_file(file)
        model.load_state_dict(_checked_state(state, model.state_dict()))
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path}: no {WEIGHTS_FILE}") from None
    except (OSError, RuntimeError, SafetensorError, ValueError) as e:
        raise CheckpointError(f"checkpoint {path}: cannot load {WEIGHTS_FILE} "
                              f"({str(e).splitlines()[0]})") from None
    log.info("loaded %s (%s encoder, %s text)", path, config.encoder, config.text_encoder)
    return model.eval(), meta


def _checked_state(state: dict, expected: dict) -> dict:
    """`state` cast to float32 where the model holds floats; a ValueError for a tensor of
    the wrong kind (integers where weights belong: copying would cast them silently) or
    holding NaN or infinity (garbage bytes under a valid header). Missing, extra and
    wrongly shaped tensors are left to `load_state_dict`, which names them."""
    out = {}
    for name, tensor in state.items():
        want = expected.get(name)
        if want is not None and want.is_floating_point():
            if not tensor.is_floating_point():
                raise ValueError(f"{name} is {tensor.dtype}, expected floating point")
            tensor = tensor.float()
            if not torch.isfinite(tensor).all():
                raise ValueError(f"{name} holds NaN or infinite values")
        elif want is not None and tensor.dtype != want.dtype:
            raise ValueError(f"{name} is {tensor.dtype}, expected {want.dtype}")
        out[name] = tensor
    return out
