"""Training CLIP-UNet: epoch sampling, the loop, per-epoch validation and checkpoints
(the losses are in `training_losses`, the run's config in `training_config`).

A run folder holds `log.csv` + `log.png` (per-epoch loss and val TrP / RSP / RSR),
`checkpoints/step-NNNNNNN/` (the last two: model + optimizer state, written atomically at
each epoch's end and, with `checkpoint_every`, within epochs too) and `best/` (the model
with the best val TrP so far; what `SemanticPlacer.load` and `--init` read). The run is a
pure function of its config: sample order and augmentation derive from (seed, epoch,
index), the learning rate from the step, so `resume` continues exactly.
Validation scores the prediction at the model's input size (maps resized nearest), a
training-time monitor; `sp_drake.evaluation` gives the paper's figures at native size.

DDP (`train(..., nproc=N)`, or N processes started by torchrun): `batch_size` stays the
global batch; each rank trains on its slice of every batch of `epoch_batches`, the loss and
BatchNorm statistics are those of the global batch, and rank 0 alone validates, logs and
writes (see `train`).
"""

import io
import json
import logging
import math
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from safetensors import SafetensorError
from safetensors.torch import load_file, save
from torch.utils.data import DataLoader, Dataset
from tqdm import tqdm

from sp_drake.data.augment import AugmentConfig, augment
from sp_drake.data.dataset import SPDataset
from sp_drake.errors import CheckpointError, ConfigError, DatasetError
from sp_drake.files import atomic_write_bytes, atomic_write_text
from sp_drake.metrics import score_regions
from sp_drake.perception.clip_unet import (CLIPUNet, ModelConfig, read_model, use_bf16,
                                           write_model)
from sp_drake.perception.onnx_network import OnnxNetwork
from sp_drake.training_config import BALANCE_MODES, TrainConfig
from sp_drake.training_ddp import (distributed, launch, process_group, rank_slices,
                                   world_size, wrap_ddp)
from sp_drake.training_losses import dice_loss, placement_loss
from sp_drake.vocabulary import FLOOR_OBJECTS

log = logging.getLogger(__name__)

KEEP_CHECKPOINTS = 2
PROGRESS_EVERY = 100  # steps between progress lines in the log when no bar is shown
RUN_STATE = ("epoch", "batch", "step", "history", "best_trp", "loss_sum", "loss_count",
             "seconds")
LOG_FIELDS = ("epoch", "step", "lr", "train_loss", "val_loss", "val_trp", "val_rsp", "val_rsr",
              "val_samples", "seconds")


def learning_rate(step: int, config: TrainConfig, total_steps: int) -> float:
    """Linear warm-up, then cosine decay to 0 over the run or x gamma every step_every."""
    if step < config.warmup_steps:
        return config.lr * (step + 1) / config.warmup_steps
    if config.schedule == "cosine":
        t = (step - config.warmup_steps) / max(1, total_steps - config.warmup_steps)
        return config.lr * 0.5 * (1 + math.cos(math.pi * min(1.0, t)))
    if config.schedule == "step":
        return config.lr * config.gamma ** (step // config.step_every)
    raise ConfigError(f"schedule {config.schedule!r}: expected cosine or step")


class InMemorySplit(Dataset):
    """A split decoded once at the model's input size (image uint8), augmented on the fly
    with SPDataset's seeding: same (seed, epoch, index), same augmentation. An index
    i + k * len is the k-th repeat of sample i in an epoch (balanced sampling) and gets an
    augmentation of its own. A split kept for `scoring` holds its instance maps as
    they are; a train split keeps its target instances numbered 1..K in a byte each."""

    def __init__(self, source: SPDataset, indices, *, augment: bool, seed: int,
                 scoring: bool = False, progress: bool = False,
                 augment_config: AugmentConfig | None = None):
        self.augment, self.seed, self.epoch = augment, seed, 0
        self.augment_config = augment_config or AugmentConfig()
        self.items = []
        for i in tqdm(indices, desc=f"loading {source.split}", disable=not progress):
            s = source[i]
            instances = s["target_instances"]
            item = {"image": (s["image"] * 255).round().to(torch.uint8),
                    "target_instances": (instances.to(torch.int32) if scoring
                                         else _numbered_bytes(instances)),
                    "category": s["category"], "category_id": s["category_id"]}
            if scoring:
                item["surfaces"] = s["surfaces"].to(torch.int32)
            self.items.append(item)

    def __len__(self) -> int:
        return len(self.items)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __getitem__(self, index: int) -> dict:
        s = self.items[index % len(self.items)]
        image, instances = s["image"].float() / 255, s["target_instances"]
        if self.augment:
            g = torch.Generator().manual_seed(
                int(np.random.SeedSequence([self.seed, self.epoch, index]).generate_state(1)[0]))
            image, maps = augment(image, {"target_instances": instances}, g,
                                  self.augment_config)
            instances = maps["target_instances"]
        return {"image": image, "target": (instances > 0).float(),
                "target_instances": instances, "category_id": s["category_id"]}


def _numbered_bytes(instances: torch.Tensor) -> torch.Tensor:
    """An instance map renumbered 0 (no target), 1..K in uint8: a train split's targets in
    the memory of a mask."""
    ids, numbered = torch.unique(instances, return_inverse=True)
    if ids[0] != 0:
        numbered = numbered + 1
    if int(numbered.max()) > 255:
        raise DatasetError(f"{len(ids)} target instances in one sample: at most 255 fit")
    return numbered.to(torch.uint8)


def validate(model: CLIPUNet, val: InMemorySplit, *, batch_size: int, bf16: bool) -> dict:
    """Mean val dice loss, TrP, RSP and RSR (means over the images where each is defined)."""
    model.eval()
    losses, trp, rsp, rsr = [], [], [], []
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        for start in range(0, len(val), batch_size):
            items = val.items[start:start + batch_size]
            image = torch.stack([s["image"] for s in items]).float() / 255
            ids = torch.tensor([s["category_id"] for s in items])
            image = image.contiguous(memory_format=torch.channels_last)
            logits = model(image, ids).float()
            for s, lg in zip(items, logits):
                target = s["target_instances"].numpy()
                losses.append(float(dice_loss(lg[None], torch.from_numpy(target > 0)[None])))
                prob = torch.sigmoid(lg[0]).numpy()
                trp.append(score_regions(prob, target).precision)
                if s["category"] not in FLOOR_OBJECTS:  # no receptacle: no RSP / RSR
                    r = score_regions(prob, s["surfaces"].numpy())
                    rsp.append(r.precision)
                    rsr.append(r.recall)
    return {"val_loss": _mean(losses), "val_trp": _mean(trp), "val_rsp": _mean(rsp),
            "val_rsr": _mean(rsr), "val_samples": len(val)}


def _mean(values) -> float:
    """Mean over the defined (finite) values; NaN when none is."""
    values = np.asarray(values, float)
    return float(values[np.isfinite(values)].mean()) if np.isfinite(values).any() else float("nan")


def _flatten(obj, prefix: str, tensors: dict):
    """A JSON-able copy of `obj` with its tensors moved into `tensors` (for safetensors)."""
    if isinstance(obj, torch.Tensor):
        tensors[prefix] = obj.detach().contiguous()
        return {"__tensor__": prefix}
    if isinstance(obj, dict):
        return {"__items__": [[k, _flatten(v, f"{prefix}.{k}", tensors)] for k, v in obj.items()]}
    if isinstance(obj, (list, tuple)):
        return [_flatten(v, f"{prefix}.{i}", tensors) for i, v in enumerate(obj)]
    return obj


def _unflatten(obj, tensors: dict):
    if isinstance(obj, dict) and "__tensor__" in obj:
        return tensors[obj["__tensor__"]]
    if isinstance(obj, dict):
        return {k: _unflatten(v, tensors) for k, v in obj["__items__"]}
    if isinstance(obj, list):
        return [_unflatten(v, tensors) for v in obj]
    return obj


def _write_dir_atomically(path: Path, write) -> None:
    """Write a folder through a temporary sibling and renames; an old `path` is replaced
    only once the new one is complete."""
    tmp = path.with_name(f".{path.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    write(tmp)
    old = path.with_name(f".{path.name}.old")
    if path.exists():
        shutil.rmtree(old, ignore_errors=True)
        path.rename(old)
    tmp.rename(path)
    shutil.rmtree(old, ignore_errors=True)


def write_checkpoint(path: Path, model: CLIPUNet, optimizer, state: dict) -> None:
    """Model (model.safetensors + config.json, `state` inside) and the optimiser state and
    RNG (optimizer.safetensors + optimizer.json)."""
    def write(tmp: Path):
        write_model(tmp, model, extra=state)
        tensors = {}
        meta = _flatten({"optimizer": optimizer.state_dict(),
                         "torch_rng": torch.get_rng_state()}, "s", tensors)
        atomic_write_bytes(tmp / "optimizer.safetensors", save(tensors))
        atomic_write_text(tmp / "optimizer.json", json.dumps(meta) + "\n")
    _write_dir_atomically(path, write)


def read_checkpoint(path: Path) -> tuple[CLIPUNet, dict, dict]:
    """(model, its config.json, {"optimizer": state_dict, "torch_rng": tensor})."""
    model, meta = read_model(path)
    try:
        tensors = load_file(path / "optimizer.safetensors")
        extra = _unflatten(json.loads((path / "optimizer.json").read_text()), tensors)
    except (OSError, SafetensorError, json.JSONDecodeError, KeyError, TypeError,
            ValueError) as e:
        raise CheckpointError(f"checkpoint {path}: cannot read the optimiser state ({e})") \
            from None
    return model, meta, extra


def latest_checkpoint(out) -> Path | None:
    steps = sorted((Path(out) / "checkpoints").glob("step-*"))
    return steps[-1] if steps else None


def _build_optimizer(model: CLIPUNet, config: TrainConfig):
    params = [p for p in model.parameters() if p.requires_grad]
    if config.optimizer == "adamw":
        return torch.optim.AdamW(params, lr=config.lr, weight_decay=config.weight_decay,
                                 foreach=True)
    if config.optimizer == "sgd":
        return torch.optim.SGD(params, lr=config.lr, momentum=0.9,
                               weight_decay=config.weight_decay)
    raise ConfigError(f"optimizer {config.optimizer!r}: expected adamw or sgd")


def epoch_batches(categories: Sequence[str], batch_size: int, seed: int, epoch: int,
                  balance: str = "none") -> list[list[int]]:
    """The full batches of one epoch, a pure function of (seed, epoch): `resume` skips the
    batches already done. `categories[i]` is sample i's category. An epoch has as many
    draws as samples; with `balance` "category" they are split equally between the
    categories, each drawing its samples without replacement and starting over when they
    run out: draw i + k * n is the k-th repeat of sample i."""
    n = len(categories)
    g = torch.Generator().manual_seed(
        int(np.random.SeedSequence([seed, epoch, 7]).generate_state(1)[0]))
    if balance == "none":
        order = torch.randperm(n, generator=g).tolist()
    elif balance == "category":
        order = _category_balanced_draws(categories, g)
    else:
        raise ConfigError(f"balance {balance!r}: expected one of {', '.join(BALANCE_MODES)}")
    return [order[i:i + batch_size] for i in range(0, n - batch_size + 1, batch_size)]


def _category_balanced_draws(categories: Sequence[str], g: torch.Generator) -> list[int]:
    n = len(categories)
    groups: dict[str, list[int]] = {}
    for i, c in enumerate(categories):
        groups.setdefault(c, []).append(i)
    names = sorted(groups)
    quota = [n // len(names)] * len(names)
    for k in torch.randperm(len(names), generator=g)[:n % len(names)].tolist():
        quota[k] += 1
    draws = []
    for name, q in zip(names, quota):
        members = groups[name]
        for repeat in range(math.ceil(q / len(members))):
            take = torch.randperm(len(members), generator=g)[:q - repeat * len(members)]
            draws += [members[j] + repeat * n for j in take.tolist()]
    return [draws[j] for j in torch.randperm(len(draws), generator=g).tolist()]


def _write_log(out: Path, history: list[dict]) -> None:
    lines = [",".join(LOG_FIELDS)]
    lines += [",".join(str(row.get(k, "")) for k in LOG_FIELDS) for row in history]
    atomic_write_text(out / "log.csv", "\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.5))
    epochs = [r["epoch"] for r in history]
    for key in ("train_loss", "val_loss"):
        a.plot(epochs, [r.get(key, float("nan")) for r in history], marker="o", label=key)
    for key in ("val_trp", "val_rsp", "val_rsr"):
        b.plot(epochs, [r.get(key, float("nan")) for r in history], marker="o", label=key[4:])
    a.set(xlabel="epoch", ylabel="dice loss")
    b.set(xlabel="epoch", ylabel="val", ylim=(0, 1))
    for ax in (a, b):
        ax.legend()
        ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(out / "log.png", buf.getvalue())


def train(config: TrainConfig, *, resume: bool = False, progress: bool = True,
          nproc: int = 1) -> Path:
    """Train (or, with `resume`, continue the run in `config.out`); returns the run folder.
    `config.init` starts from a saved model's weights (fine-tuning, fresh optimiser) and
    its model config, except `model.encoder_trainable_stages`, which the run's config sets
    (a frozen-encoder model's last stages fine-tuned further), and the input size where the
    run's `init_input_size` names one.
    A frozen encoder runs without autograd (the encoders do so themselves) and keeps its
    BatchNorm in eval mode; only the trainable parameters are optimised and clipped.

    `nproc` > 1 trains with DDP on that many local processes (gloo on 127.0.0.1); in a
    process started by torchrun (WORLD_SIZE > 1 in the environment) or one whose process
    group is already initialised, this process is one rank of such a run. `batch_size` is
    the global batch and must divide by the number of ranks. Rank 0 alone validates, logs,
    shows the bar and writes `best/`, the checkpoints (of the unwrapped model: they load
    as a one-process run's) and the log; the others wait for it. On resume every rank reads
    the latest checkpoint and continues at its (epoch, batch). One process: the run is
    exactly as without DDP."""
    world = world_size(nproc)
    if world > 1 and config.batch_size % world:
        raise ConfigError(f"train config: batch_size {config.batch_size}: expected a multiple "
                          f"of the {world} DDP processes (each takes an equal slice of "
                          "every batch)")
    if nproc > 1:
        return launch(config, resume=resume, progress=progress, nproc=nproc)
    if world > 1 and not dist.is_initialized():
        with process_group():
            return _train_rank(config, resume, progress)
    return _train_rank(config, resume, progress)


def _train_rank(config: TrainConfig, resume: bool, progress: bool) -> Path:
    """The run on this process: all of it, or one DDP rank's part."""
    rank, world = (dist.get_rank(), dist.get_world_size()) if distributed() else (0, 1)
    main = rank == 0
    out = Path(config.out)
    bf16 = use_bf16(config.precision)
    progress = progress and main and sys.stderr.isatty()
    torch.manual_seed(config.seed)
    ckpt = latest_checkpoint(out) if resume else None
    if resume and ckpt is None and main:
        log.warning("resume: no checkpoint in %s; starting a new run", out)
    if ckpt is not None:
        model, meta, extra = read_checkpoint(ckpt)
        same = asdict(model.config) == asdict(ModelConfig.from_dict(asdict(config.model)))
        if not same and not config.init:
            raise ConfigError(f"resume: the model config differs from {ckpt}'s")
        config = replace(config, model=model.config)
        missing = [k for k in RUN_STATE if k not in meta]
        if missing:
            raise CheckpointError(f"checkpoint {ckpt}: config.json lacks the run state "
                                  f"{missing} (not a training checkpoint)")
        state = {k: meta[k] for k in RUN_STATE}
        if main:
            log.info("resuming %s at step %d", ckpt, state["step"])
    elif config.init:
        model, _ = read_model(config.init)
        model.set_encoder_trainable_stages(config.model.encoder_trainable_stages)
        if config.init_input_size:
            model.config = replace(model.config, input_size=tuple(config.init_input_size))
        config = replace(config, model=model.config)
        if main:
            log.info("fine-tuning from %s", config.init)
    else:
        model = CLIPUNet(config.model)
    if ckpt is None:
        state = {"epoch": 0, "batch": 0, "step": 0, "history": [], "best_trp": -1.0,
                 "loss_sum": 0.0, "loss_count": 0, "seconds": 0.0}
    optimizer = _build_optimizer(model, config)
    trainable = [p for p in model.parameters() if p.requires_grad]
    if main:
        log.info("%s encoder: %d trainable parameters; %d in the whole model",
                 model.config.encoder, sum(p.numel() for p in model.encoder.parameters()
                                           if p.requires_grad),
                 sum(p.numel() for p in trainable))
    if ckpt is not None:
        try:
            optimizer.load_state_dict(extra["optimizer"])
            torch.set_rng_state(extra["torch_rng"])
        except (KeyError, TypeError, ValueError, RuntimeError) as e:
            raise CheckpointError(f"checkpoint {ckpt}: the optimiser state does not fit "
                                  f"this model ({str(e).splitlines()[0]})") from None
    # channels_last in fp32 too: the shipped recipe's step took 0.62x the default layout's
    # on 2 cores of an AMD EPYC without AVX-512 (benchmarks/model.py, part recipe_training)
    model = model.to(memory_format=torch.channels_last)
    net, reduce = (wrap_ddp(model) if world > 1 else (model, None))
    encoder = onnx_frozen_encoder(model, bf16=bf16, world=world, batch=config.batch_size,
                                  size=tuple(config.model.input_size))
    if encoder is not None and main:
        log.info("the frozen encoder runs in ONNX Runtime")

    size = tuple(config.model.input_size)
    augmentation = AugmentConfig(max_rotation_deg=config.max_rotation_deg)
    train_roots = [config.data, *config.more_train_data]
    train_src = SPDataset(train_roots, "train", augment=config.augment and not config.preload,
                          size=size, seed=config.seed, targets_only=config.targets_only,
                          augment_config=augmentation)
    if len(train_src) < config.batch_size:
        raise ConfigError(f"{', '.join(train_roots)}: {len(train_src)} train samples, "
                          f"fewer than batch_size {config.batch_size}")
    total = len(train_src) // config.batch_size * config.epochs
    if config.warmup_steps >= total:
        raise ConfigError(f"train config: warmup_steps {config.warmup_steps}: expected "
                          f"fewer than the run's {total} steps ({config.epochs} epochs of "
                          f"{len(train_src) // config.batch_size} batches); the learning "
                          "rate would never reach lr")
    train_set = (InMemorySplit(train_src, range(len(train_src)), augment=config.augment,
                               seed=config.seed, progress=progress,
                               augment_config=augmentation)
                 if config.preload else train_src)
    val_src = SPDataset(config.data, "val", size=size)
    n_val = len(val_src) if not config.val_limit else min(config.val_limit, len(val_src))
    if not main:  # only rank 0 validates
        n_val = 0
    val_idx = np.linspace(0, len(val_src) - 1, n_val).round().astype(int) if n_val else []
    val_set = InMemorySplit(val_src, sorted(set(val_idx)), augment=False, seed=0,
                            scoring=True, progress=progress)

    categories = [r["category"] for r in train_src.records]
    per_epoch = len(train_set) // config.batch_size
    # the schedule spans the epochs (total); max_steps cuts it short
    stop_at = min(total, config.max_steps) if config.max_steps else total
    bar = tqdm(total=stop_at, initial=state["step"], desc="train", disable=not progress)
    t0 = time.perf_counter() - state["seconds"]
    stop = state["step"] >= stop_at
    while not stop and state["epoch"] < config.epochs:
        epoch = state["epoch"]
        train_set.set_epoch(epoch)
        batches = epoch_batches(categories, config.batch_size, config.seed, epoch,
                                config.balance)
        if not config.preload:  # SPDataset: a repeated draw repeats its augmentation
            batches = [[i % len(train_set) for i in b] for b in batches]
        batches = batches[state["batch"]:]
        if world > 1:
            batches = rank_slices(batches, rank, world)
        loader = DataLoader(train_set, batch_sampler=batches, num_workers=config.num_workers)
        net.train()
        for batch in loader:
            lr = learning_rate(state["step"], config, total)
            for group in optimizer.param_groups:
                group["lr"] = lr
            image = batch["image"].contiguous(memory_format=torch.channels_last)
            if encoder is not None:
                logits = net.decode(encoder(image), batch["category_id"], image.shape[-2:])
            else:
                with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                    logits = net(image, batch["category_id"])
            loss = placement_loss(logits, batch["target"][:, None], dice=config.dice,
                                  bce_weight=config.bce_weight,
                                  bce_pos_weight=config.bce_pos_weight,
                                  focal_gamma=config.focal_gamma,
                                  peak_weight=config.peak_weight,
                                  location_weight=config.location_weight,
                                  instances=batch.get("target_instances"), reduce=reduce)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if config.grad_clip:
                torch.nn.utils.clip_grad_norm_(trainable, config.grad_clip)
            optimizer.step()
            state["step"] += 1
            state["batch"] += 1
            state["loss_sum"] += loss.item()
            state["loss_count"] += 1
            bar.update(1)
            bar.set_postfix(loss=f"{loss.item():.3f}", lr=f"{lr:.2e}")
            if main and not progress and state["step"] % PROGRESS_EVERY == 0:
                log.info("step %d of %d: loss %.4f, lr %.2e, %.0f s", state["step"], stop_at,
                         state["loss_sum"] / state["loss_count"], lr, time.perf_counter() - t0)
            every = config.checkpoint_every
            if (main and every and state["step"] % every == 0
                    and state["batch"] < per_epoch and state["step"] < stop_at):
                state["seconds"] = time.perf_counter() - t0
                _write_run_checkpoint(out, model, optimizer, config, state)
            if state["step"] >= stop_at:
                stop = True
                break
        epoch_done = state["batch"] >= per_epoch
        if (epoch_done or stop) and main:
            _end_of_epoch(out, model, optimizer, config, state, val_set, bf16,
                          epoch_done, time.perf_counter() - t0)
        if (epoch_done or stop) and world > 1:  # the others wait for rank 0's state
            shared = [state]
            dist.broadcast_object_list(shared, src=0)
            state = shared[0]
    bar.close()
    return out


def onnx_frozen_encoder(model: CLIPUNet, *, bf16: bool, world: int, batch: int,
                        size) -> OnnxNetwork | None:
    """`model`'s encoder as an ONNX Runtime session where nothing in it trains (no trainable
    parameter; no BatchNorm or dropout in train mode, as the export is of eval mode) and the
    loop runs fp32 on one process (every batch is full: the session takes the batch size).
    On 2 cores of an AMD EPYC its forward on the shipped recipe's batch took 0.34x torch's
    and the benchmark's step about 0.86x (`benchmarks/model.py`, part recipe_training), the
    loop with its data path 0.95x. None otherwise: torch runs it.
    Leaves `model` in train mode, the mode the check is of."""
    model.train()
    encoder = model.encoder
    mode_dependent = (torch.nn.modules.batchnorm._BatchNorm, torch.nn.modules.dropout._DropoutNd)
    if bf16 or world > 1 or any(p.requires_grad for p in encoder.parameters()) \
            or any(m.training for m in encoder.modules() if isinstance(m, mode_dependent)):
        return None
    return OnnxNetwork(encoder, torch.zeros(batch, 3, *size))


def _write_run_checkpoint(out: Path, model, optimizer, config: TrainConfig, state: dict,
                          val: dict | None = None) -> None:
    """The checkpoint of the run's state at this step (the last KEEP_CHECKPOINTS kept)."""
    meta = {"train": asdict(config), **state, **({"val": val} if val else {})}
    write_checkpoint(out / "checkpoints" / f"step-{state['step']:07d}", model, optimizer, meta)
    for old in sorted((out / "checkpoints").glob("step-*"))[:-KEEP_CHECKPOINTS]:
        shutil.rmtree(old, ignore_errors=True)


def _end_of_epoch(out: Path, model, optimizer, config: TrainConfig, state: dict, val_set,
                  bf16: bool, epoch_done: bool, seconds: float) -> None:
    """Validate, log, keep the best model and write the checkpoint."""
    row = {"epoch": state["epoch"] + 1, "step": state["step"],
           "lr": optimizer.param_groups[0]["lr"],
           "train_loss": state["loss_sum"] / max(1, state["loss_count"]),
           "seconds": round(seconds, 1)}
    if len(val_set) and (not epoch_done or (state["epoch"] + 1) % config.eval_every == 0):
        row.update(validate(model, val_set, batch_size=config.batch_size, bf16=bf16))
    state["history"].append(row)
    if epoch_done:
        state.update(epoch=state["epoch"] + 1, batch=0, loss_sum=0.0, loss_count=0)
    state["seconds"] = seconds
    trp = row.get("val_trp", float("nan"))
    if np.isfinite(trp) and trp > state["best_trp"]:
        state["best_trp"] = trp
        train_meta = {"train": asdict(config), **state, "val": row}
        _write_dir_atomically(out / "best", lambda p: write_model(p, model, extra=train_meta))
        log.info("new best val TrP %.3f at step %d", trp, state["step"])
    _write_run_checkpoint(out, model, optimizer, config, state, val=row)
    _write_log(out, state["history"])
    log.info("epoch %d step %d: %s", row["epoch"], state["step"],
             ", ".join(f"{k} {v:.4g}" for k, v in row.items() if isinstance(v, float)))

