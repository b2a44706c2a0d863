"""`TrainConfig`: the typed configuration of a training run (read from YAML), checked as
it is built so a bad value fails with its field's name before any data is read. Defaults
train as the shipped model was trained."""

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import yaml

from sp_drake.errors import ConfigError
from sp_drake.perception.clip_unet import ModelConfig
from sp_drake.training_losses import DICE_MODES
from sp_drake.typed_yaml import check_types

BALANCE_MODES = ("none", "category")


@dataclass
class TrainConfig:
    data: str = "data/sp"  # dataset root (train and val splits)
    # more dataset roots whose train splits join `data`'s (more scenes than one dataset
    # holds; e.g. a train-only dataset of another seed); val stays `data`'s
    more_train_data: list = field(default_factory=list)
    out: str = "runs/sp"  # run folder
    model: ModelConfig = field(default_factory=ModelConfig)
    init: str = ""  # a saved model to fine-tune from (its model config is used, but for
    # model.encoder_trainable_stages, which this config sets, and init_input_size below)
    # with init: train at this [H, W] input instead of the saved model's ([]: its own); the
    # network is fully convolutional, so its weights fit any size
    init_input_size: list = field(default_factory=list)
    batch_size: int = 16
    epochs: int = 10
    max_steps: int = 0  # stop after this many steps (0: run all epochs); the lr schedule
    #                     still spans `epochs`, so a stopped run resumes exactly
    optimizer: str = "adamw"  # adamw | sgd (momentum 0.9)
    lr: float = 1e-3
    weight_decay: float = 1e-4
    schedule: str = "cosine"  # cosine | step (x gamma every step_every steps)
    warmup_steps: int = 100
    step_every: int = 1000
    gamma: float = 0.1
    grad_clip: float = 1.0  # max gradient norm (0: off)
    dice: str = "sample"  # sample (per-sample soft dice) | batch (one dice over the batch)
    bce_weight: float = 0.0  # loss = dice + bce_weight * BCE
    bce_pos_weight: float = 1.0  # weight of the BCE's positive pixels (small targets)
    focal_gamma: float = 0.0  # focal BCE exponent (0: plain BCE)
    # + peak_weight * the BCE of each target instance's highest logit against 1: every
    # target, however small, asked for one confident pixel (target recall counts regions)
    peak_weight: float = 0.0
    # + location_weight * -log(the share of a softmax over each map's pixels on its target):
    # ranks the target above the other places the map marks (training_losses.py)
    location_weight: float = 0.0
    # none: every sample once an epoch; category: an epoch of the same length drawn so every
    # category is about equally represented (rare ones repeat, common ones are subsampled)
    balance: str = "none"
    # Train only on samples with a visible target: the dice loss of an empty target only
    # pushes predictions to zero, and where most of a category's samples are empty the
    # model learns to predict it nowhere.
    targets_only: bool = False
    seed: int = 0
    precision: str = "auto"  # auto (bf16 where the CPU has it) | fp32 | bf16
    augment: bool = True
    # the augmentation's largest in-plane rotation, degrees (0: flips, shifts and zooms
    # only; the frames the model is scored on and the robot's camera are level)
    max_rotation_deg: float = 30.0
    preload: bool = True  # decode the train split into memory once
    num_workers: int = 0
    val_limit: int = 0  # validate on this many evenly spaced val samples (0: all)
    eval_every: int = 1  # epochs
    # also write a checkpoint every this many steps within an epoch (0: at epoch ends
    # only), so a run stopped mid-epoch resumes losing at most that many steps
    checkpoint_every: int = 0

    def __post_init__(self):
        check_types(self, "train config")
        _check_values(self)

    @classmethod
    def from_dict(cls, data: dict) -> "TrainConfig":
        """From YAML: unknown fields are an error; "1e-3" (a string in YAML 1.1) is read as
        a number where a float is expected."""
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise ConfigError(f"train config: unknown fields {sorted(map(str, unknown))}")
        data = dict(data)
        if isinstance(data.get("model"), dict):
            try:
                data["model"] = ModelConfig.from_dict(data["model"])
            except ConfigError as e:
                raise ConfigError(f"train config: {e}") from None
        for f in fields(cls):
            if f.type is float and isinstance(data.get(f.name), str):
                try:
                    data[f.name] = float(data[f.name])
                except ValueError:
                    pass  # _check_types names the field
        return cls(**data)


def load_train_config(path) -> TrainConfig:
    """The TrainConfig in a YAML file of its fields; every problem is a ConfigError naming
    the file (CLI flags override the result with `dataclasses.replace`, which checks
    them by the same rules)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"cannot read train config {path}: {e}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(data, dict | None):
        raise ConfigError(f"{path}: expected a mapping of TrainConfig fields, "
                          f"got {type(data).__name__}")
    try:
        return TrainConfig.from_dict(data or {})
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


def _check_values(c: TrainConfig) -> None:
    """Each rule names its field, so a bad YAML value fails before any data is read."""
    rules = [("batch_size", c.batch_size >= 1, ">= 1"), ("epochs", c.epochs >= 1, ">= 1"),
             ("max_steps", c.max_steps >= 0, ">= 0"), ("lr", c.lr > 0, "> 0"),
             ("seed", c.seed >= 0, ">= 0 (numpy seeds are non-negative)"),
             ("weight_decay", c.weight_decay >= 0, ">= 0"),
             ("warmup_steps", c.warmup_steps >= 0, ">= 0"),
             ("step_every", c.step_every >= 1, ">= 1"), ("gamma", c.gamma > 0, "> 0"),
             ("grad_clip", c.grad_clip >= 0, ">= 0"), ("bce_weight", c.bce_weight >= 0, ">= 0"),
             ("bce_pos_weight", c.bce_pos_weight > 0, "> 0"),
             ("focal_gamma", c.focal_gamma >= 0, ">= 0"),
             ("peak_weight", c.peak_weight >= 0, ">= 0"),
             ("location_weight", c.location_weight >= 0, ">= 0"),
             ("max_rotation_deg", 0 <= c.max_rotation_deg <= 180, "0..180"),
             ("num_workers", c.num_workers >= 0, ">= 0"), ("val_limit", c.val_limit >= 0, ">= 0"),
             ("eval_every", c.eval_every >= 1, ">= 1"),
             ("checkpoint_every", c.checkpoint_every >= 0, ">= 0 (0: at epoch ends only)")]
    if not all(isinstance(root, str) and root for root in c.more_train_data):
        raise ConfigError(f"train config: more_train_data {c.more_train_data!r}: expected "
                          "a list of dataset roots")
    choices = [("optimizer", ("adamw", "sgd")), ("schedule", ("cosine", "step")),
               ("precision", ("auto", "fp32", "bf16")), ("dice", DICE_MODES),
               ("balance", BALANCE_MODES)]
    if c.init_input_size:
        try:
            ModelConfig(input_size=c.init_input_size)
        except ConfigError as e:
            raise ConfigError(f"train config: init_input_size {c.init_input_size!r}: "
                              f"{e}") from None
    for name, ok, expected in rules:
        value = getattr(c, name)
        if not ok or (isinstance(value, float) and not math.isfinite(value)):
            raise ConfigError(f"train config: {name} {value!r}: expected {expected}")
    for name, allowed in choices:
        if getattr(c, name) not in allowed:
            raise ConfigError(f"train config: {name} {getattr(c, name)!r}: expected one of "
                              f"{', '.join(allowed)}")
    for name, neutral in (("bce_pos_weight", 1.0), ("focal_gamma", 0.0)):
        if getattr(c, name) != neutral and not c.bce_weight:
            raise ConfigError(f"train config: {name} {getattr(c, name)!r} acts on the BCE "
                              f"term, which bce_weight 0 turns off")
