"""Losses for training CLIP-UNet on placement masks: soft dice (per sample or over the
batch) plus an optional positive-weighted, optionally focal, binary cross-entropy, an
optional instance-peak term and an optional location term.

Per-sample dice gives an empty target the loss 1 - eps / (sum(p) + eps): its only lesson is
"predict nothing", and where many samples of a category are empty the model learns to
predict that category nowhere. Batch dice sums the overlap over the whole batch, so an
empty-target sample only adds its false positives to the denominator and a batch is
scored by how much of all its targets was found.

Dice and BCE reward covering target pixels, wherever they are; the paper's recall counts
target regions, and a small target (a book on a shelf) can lose every pixel to a large one
at no great cost in either. The instance-peak term asks each target instance for one
confident pixel: the BCE of the instance's highest logit against 1.

Dice and BCE score each pixel on its own, so nothing asks the map to rank the target above
the other places it marks; where the map is unsure everywhere (no pixel over 0.5), its
highest pixel is then mostly off the target. The location term treats each sample's map
as a distribution over the image (a softmax over its pixels) and asks for the target's
share of it: -log of the softmax mass on the target pixels. It depends only on the logits'
differences, so it ranks places without moving the map's level, which BCE sets.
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


def instance_peak_terms(logits: torch.Tensor, instances: torch.Tensor) -> torch.Tensor:
    """softplus(-max logit) over the pixels of each target instance, one term per instance
    present: B x 1 x H x W `logits`, B x (1 x) H x W `instances` (0: no target; ids need not
    be consecutive). The gradient reaches only each instance's highest pixel."""
    b = logits.shape[0]
    flat = logits.float().reshape(b, -1)
    ids = instances.reshape(b, -1).long()
    if ids.shape != flat.shape:
        raise ValueError(f"instance map {tuple(instances.shape)} does not match the logits "
                         f"{tuple(logits.shape)}")
    n = int(ids.max()) + 1 if ids.numel() else 1
    index = (ids + n * torch.arange(b)[:, None]).flatten()
    peaks = flat.new_full((b * n,), float("-inf")).scatter_reduce(
        0, index, flat.flatten(), "amax", include_self=True)
    present = torch.zeros(b * n, dtype=torch.bool).index_fill_(0, index, True)
    present[::n] = False  # id 0 is the background
    return F.softplus(-peaks[present])


def instance_peak_loss(logits: torch.Tensor, instances: torch.Tensor) -> torch.Tensor:
    """Mean of `instance_peak_terms` (0 for a batch with no target)."""
    return _mean_or_zero(instance_peak_terms(logits, instances), logits)


def location_terms(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """-log(softmax mass over the target pixels) of each sample that has a target: B x 1 x
    H x W `logits` and `target` (> 0: target). Unchanged by adding a constant to a
    sample's logits."""
    flat = logits.float().flatten(1)
    on = target.flatten(1) > 0
    if on.shape != flat.shape:
        raise ValueError(f"target {tuple(target.shape)} does not match the logits "
                         f"{tuple(logits.shape)}")
    has = on.any(1)
    inside = torch.logsumexp(flat.masked_fill(~on, float("-inf")), 1)
    return (torch.logsumexp(flat, 1) - inside)[has]


def location_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean of `location_terms` (0 for a batch with no target)."""
    return _mean_or_zero(location_terms(logits, target), logits)


def _mean_or_zero(terms: torch.Tensor, logits: torch.Tensor) -> torch.Tensor:
    """The mean of per-target `terms`, or a zero still attached to `logits`' graph (a
    batch with no target: no term, no gradient, and backward still runs)."""
    return terms.mean() if len(terms) else logits.float().sum() * 0


def placement_loss(logits: torch.Tensor, target: torch.Tensor, *, dice: str = "sample",
                   bce_weight: float = 0.0, bce_pos_weight: float = 1.0,
                   focal_gamma: float = 0.0, peak_weight: float = 0.0, instances=None,
                   location_weight: float = 0.0, reduce=None) -> torch.Tensor:
    """dice + bce_weight * BCE + peak_weight * instance peak + location_weight * location:
    the training loss of `TrainConfig`'s recipe fields (`instances`, the target instance
    map, is needed only with `peak_weight`).

    `reduce`, for a batch split between N processes (DDP), sums a tensor over them and
    sums the gradients back (an autograd all-reduce): every sum and mean of the loss is
    then over the whole batch, so each process gets the loss of the global batch, equal to
    one process's up to rounding. Each process's gradient is then N times its own samples'
    share (the backward sums the N processes' identical losses' gradients), which DDP's
    mean over the N processes turns into the gradient of the global batch's loss."""
    if peak_weight and instances is None:
        raise ValueError("peak_weight needs the target instance map")
    if reduce is not None:
        return _split_batch_loss(logits, target, reduce, dice, bce_weight, bce_pos_weight,
                                 focal_gamma, peak_weight, instances, location_weight)
    loss = dice_loss(logits, target, mode=dice)
    if bce_weight:
        loss = loss + bce_weight * bce_loss(logits, target, bce_pos_weight, focal_gamma)
    if peak_weight:
        loss = loss + peak_weight * instance_peak_loss(logits, instances)
    if location_weight:
        loss = loss + location_weight * location_loss(logits, target)
    return loss


def _split_batch_loss(logits, target, reduce, dice: str, bce_weight: float,
                      bce_pos_weight: float, focal_gamma: float, peak_weight: float,
                      instances, location_weight: float = 0.0,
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
    if peak_weight:
        peaks = instance_peak_terms(logits, instances)
        sums += [peaks.sum(), p.new_tensor(float(len(peaks)))]
    if location_weight:
        places = location_terms(logits, target)
        sums += [places.sum(), p.new_tensor(float(len(places)))]
    s = reduce(torch.stack(sums))
    loss = 1 - (2 * s[0] + eps) / (s[1] + s[2] + eps) if dice == "batch" else s[0] / s[1]
    at = 3 if dice == "batch" else 2
    if bce_weight:
        loss = loss + bce_weight * s[at] / s[at + 1]
        at += 2
    if peak_weight:
        loss = loss + peak_weight * s[at] / s[at + 1].clamp(min=1)
        at += 2
    if location_weight:
        loss = loss + location_weight * s[at] / s[at + 1].clamp(min=1)
    return loss
