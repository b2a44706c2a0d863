"""Losses for training CLIP-UNet on placement masks: soft dice (per sample or over the
batch) plus an optional positive-weighted, optionally focal, binary cross-entropy.

Per-sample dice gives an empty target the loss 1 - eps / (sum(p) + eps): its only lesson is
"predict nothing", and where many samples of a category are empty the model learns to
predict that category nowhere. Batch dice sums the overlap over the whole batch, so an
empty-target sample only adds its false positives to the denominator and a batch is
scored by how much of all its targets was found.
"""

import torch
import torch.nn.functional as F

DICE_MODES = ("sample", "batch")
DICE_EPS = 1.0  # smoothing of the dice ratio


def dice_loss(logits: torch.Tensor, target: torch.Tensor, eps: float = DICE_EPS,
              mode: str = "sample") -> torch.Tensor:
    """Soft dice loss. `sample`: per sample over H x W, averaged over the batch (an empty
    target gives 1 - eps / (sum(p) + eps): it still pushes the prediction to zero).
    `batch`: one dice over every pixel of the batch."""
    if mode not in DICE_MODES:
        raise ValueError(f"dice mode {mode!r}: expected one of {DICE_MODES}")
    p = torch.sigmoid(logits.float()).flatten(1)
    t = target.float().flatten(1)
    if mode == "batch":
        p, t = p.flatten()[None], t.flatten()[None]
    dice = (2 * (p * t).sum(1) + eps) / (p.sum(1) + t.sum(1) + eps)
    return (1 - dice).mean()


def bce_loss(logits: torch.Tensor, target: torch.Tensor, pos_weight: float = 1.0,
             focal_gamma: float = 0.0) -> torch.Tensor:
    """Mean binary cross-entropy with positives weighted by `pos_weight` (small targets
    are a few pixels among thousands of negatives); `focal_gamma` > 0 scales each pixel's
    term by (1 - p_t) ** gamma, so pixels already classified well count less."""
    return _bce_terms(logits, target, pos_weight, focal_gamma).mean()


def _bce_terms(logits: torch.Tensor, target: torch.Tensor, pos_weight: float,
               focal_gamma: float) -> torch.Tensor:
    """bce_loss's per-pixel terms."""
    logits, target = logits.float(), target.float()
    weight = None if pos_weight == 1.0 else torch.tensor(pos_weight)
    bce = F.binary_cross_entropy_with_logits(logits, target, pos_weight=weight,
                                             reduction="none")
    if focal_gamma:
        p = torch.sigmoid(logits)
        p_t = p * target + (1 - p) * (1 - target)
        bce = bce * (1 - p_t) ** focal_gamma
    return bce


def placement_loss(logits: torch.Tensor, target: torch.Tensor, *, dice: str = "sample",
                   bce_weight: float = 0.0, bce_pos_weight: float = 1.0,
                   focal_gamma: float = 0.0, reduce=None) -> torch.Tensor:
    """dice + bce_weight * BCE: the training loss of `TrainConfig`'s recipe fields.

    `reduce`, for a batch split between N processes (DDP), sums a tensor over them and
    sums the gradients back (an autograd all-reduce): every sum and mean of the loss is
    then over the whole batch, so each process gets the loss of the global batch, equal to
    one process's up to rounding. Each process's gradient is then N times its own samples'
    share (the backward sums the N processes' identical losses' gradients), which DDP's
    mean over the N processes turns into the gradient of the global batch's loss."""
    if reduce is not None:
        return _split_batch_loss(logits, target, reduce, dice, bce_weight, bce_pos_weight,
                                 focal_gamma)
    loss = dice_loss(logits, target, mode=dice)
    if bce_weight:
        loss = loss + bce_weight * bce_loss(logits, target, bce_pos_weight, focal_gamma)
    return loss


def _split_batch_loss(logits, target, reduce, dice: str, bce_weight: float,
                      bce_pos_weight: float, focal_gamma: float,
                      eps: float = DICE_EPS) -> torch.Tensor:
    """placement_loss from the sums of this process's part of the batch, `reduce`d (summed
    over the processes) in one call."""
    if dice not in DICE_MODES:
        raise ValueError(f"dice mode {dice!r}: expected one of {DICE_MODES}")
    p = torch.sigmoid(logits.float()).flatten(1)
    t = target.float().flatten(1)
    if dice == "batch":
        sums = [(p * t).sum(), p.sum(), t.sum()]
    else:
        per_sample = (2 * (p * t).sum(1) + eps) / (p.sum(1) + t.sum(1) + eps)
        sums = [(1 - per_sample).sum(), p.new_tensor(float(len(p)))]
    if bce_weight:
        bce = _bce_terms(logits, target, bce_pos_weight, focal_gamma)
        sums += [bce.sum(), p.new_tensor(float(bce.numel()))]
    s = reduce(torch.stack(sums))
    loss = 1 - (2 * s[0] + eps) / (s[1] + s[2] + eps) if dice == "batch" else s[0] / s[1]
    if bce_weight:
        loss = loss + bce_weight * s[-2] / s[-1]
    return loss
