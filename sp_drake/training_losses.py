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


def dice_loss(logits: torch.Tensor, target: torch.Tensor, eps: float = 1.0,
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
    logits, target = logits.float(), target.float()
    weight = None if pos_weight == 1.0 else torch.tensor(pos_weight)
    bce = F.binary_cross_entropy_with_logits(logits, target, pos_weight=weight,
                                             reduction="none")
    if focal_gamma:
        p = torch.sigmoid(logits)
        p_t = p * target + (1 - p) * (1 - target)
        bce = bce * (1 - p_t) ** focal_gamma
    return bce.mean()


def placement_loss(logits: torch.Tensor, target: torch.Tensor, *, dice: str = "sample",
                   bce_weight: float = 0.0, bce_pos_weight: float = 1.0,
                   focal_gamma: float = 0.0) -> torch.Tensor:
    """dice + bce_weight * BCE: the training loss of `TrainConfig`'s recipe fields."""
    loss = dice_loss(logits, target, mode=dice)
    if bce_weight:
        loss = loss + bce_weight * bce_loss(logits, target, bce_pos_weight, focal_gamma)
    return loss
