"""Where target recall is lost: every target instance of every N-th image of a split,
sorted by what the model's map does there. `silent`: no pixel of the map over 0.5 inside
the instance; `seen, missed`: pixels over 0.5 inside it, but no predicted region (peak
regions, decoded as the placer does) lies at least half on it; `hit`: a region does (the
metric's hit). Counted per category and for small (< 400 px) and large instances, so a
training change can be aimed at the share it can move. The peak decoding is the placer's
unless `--peak-fraction` / `--peak-margin` say otherwise. Per image with a target, also
counted: the images where the map passes 0.5 nowhere, and of those the ones whose highest
pixel lies on a target (what lowering the threshold, or placing at the map's top anyway,
could reach there). And the metric's target recall twice, over every target instance and
over those of at least `--min-fraction` of the image only (default 0.3%, the train split's
`train_min_target_fraction`: a smaller one is a sliver at the frame's edge or an object
hidden behind furniture, which the train split counts as no target), with the share of
instances under it: how much of the recall the metric asks for lies in such slivers.

    .venv/bin/python scripts/recall_misses.py --data data/sp_rich --split val --every 6 \
        [--checkpoint models/sp_default] [--peak-fraction F] [--peak-margin M] \
        [--margins-per-category] [--peak-count N] [--min-fraction 0.003] \
        --out reports/recall_misses_val.json
"""

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sp_drake.data.dataset import SPDataset
from sp_drake.files import atomic_write_text
from sp_drake.metrics import score_regions
from sp_drake.perception.peak_regions import (THRESHOLD, check_peak_count, check_peak_fraction,
                                               check_peak_margin, peak_discs, peak_regions)
from sp_drake.perception.placer import (PEAK_AREAS, PEAK_COUNT, PEAK_DROP, PEAK_FRACTION,
                                        PEAK_MARGIN, PEAK_MARGINS, SemanticPlacer)

SMALL_PX = 400
MIN_FRACTION = 0.003  # the train split's train_min_target_fraction (models/sp_default/data.yaml)
OUTCOMES = ("hit", "seen, missed", "silent")
IMAGE_COUNTS = ("with a target", "no region", "no region, top pixel on a target")


def instance_outcome(raw: np.ndarray, decoded: np.ndarray, instance: np.ndarray) -> str:
    """What the map does at one target instance (a boolean mask)."""
    if not (raw[instance] > THRESHOLD).any():
        return "silent"
    return "hit" if score_regions(decoded, instance.astype(np.int32)).tp else "seen, missed"


def image_counts(raw: np.ndarray, target: np.ndarray) -> Counter:
    """IMAGE_COUNTS for one image with a target (`target`: its instance map)."""
    silent = not (raw > THRESHOLD).any()
    return Counter({"with a target": 1, "no region": int(silent),
                    "no region, top pixel on a target":
                        int(silent and target.flat[int(np.argmax(raw))] > 0)})


def recall_pair(decoded: np.ndarray, target: np.ndarray, min_fraction: float) -> tuple:
    """The image's target recall over every instance, and over those of at least
    `min_fraction` of the image only (NaN where it has none)."""
    ids, sizes = np.unique(target[target > 0], return_counts=True)
    small = ids[sizes < min_fraction * target.size]
    visible = np.where(np.isin(target, small), 0, target)
    return score_regions(decoded, target).recall, score_regions(decoded, visible).recall


def recall_summary(pairs) -> dict:
    """Mean target recall (%) over the images, all instances and the large enough
    ones (over the images that have one), with those image counts."""
    every, visible = np.array(pairs, dtype=float).reshape(-1, 2).T
    seen = ~np.isnan(visible)
    return {"images": int(len(every)), "all_instances": round(100 * float(np.mean(every)), 1),
            "images_with_a_large_enough_instance": int(seen.sum()),
            "large_enough_instances": round(100 * float(np.mean(visible[seen])), 1)
            if seen.any() else None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val", choices=["val", "test"])
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--peak-fraction", type=float, default=PEAK_FRACTION)
    parser.add_argument("--peak-margin", type=float, default=PEAK_MARGIN,
                        help="one margin for every category (default: the placer's own)")
    parser.add_argument("--margins-per-category", action="store_true",
                        help="the margins per category of before (PEAK_MARGINS) instead")
    parser.add_argument("--peak-count", type=int, default=PEAK_COUNT,
                        help="then up to this many discs a region (the placer's areas per "
                             "category; 0: none)")
    parser.add_argument("--min-fraction", type=float, default=MIN_FRACTION,
                        help="the least share of the image a target instance has in the "
                             "second recall (default: the train split's threshold)")
    parser.add_argument("--every", type=int, default=1, help="use every N-th sample")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    count = check_peak_count(args.peak_count)
    fraction = check_peak_fraction(args.peak_fraction)
    margin = None if args.margins_per_category else check_peak_margin(args.peak_margin)
    if not 0.0 <= args.min_fraction < 1.0:
        parser.error(f"--min-fraction {args.min_fraction}: expected a share of the image "
                     "in [0, 1)")

    placer = SemanticPlacer.load(args.checkpoint, peak_fraction=0.0, peak_margin=0.0,
                                 peak_count=0)
    dataset = SPDataset(args.data, args.split)
    by_category, by_size = {}, {"small": Counter(), "large": Counter()}
    by_fraction = {"under": Counter(), "at least": Counter()}
    images, recalls = {}, {}
    for i in tqdm(range(0, len(dataset), args.every), unit="img"):
        sample = dataset.raw(i)
        ids = np.unique(sample.target[sample.target > 0])
        if not len(ids):
            continue
        raw = placer.predict(sample.rgb, sample.category)
        decoded = peak_regions(raw, fraction,
                               PEAK_MARGINS[sample.category] if margin is None else margin)
        decoded = peak_discs(decoded, PEAK_AREAS[sample.category], count, PEAK_DROP)
        for g in ids:
            instance = sample.target == g
            outcome = instance_outcome(raw, decoded, instance)
            by_category.setdefault(sample.category, Counter())[outcome] += 1
            by_size["small" if instance.sum() < SMALL_PX else "large"][outcome] += 1
            share = "under" if instance.mean() < args.min_fraction else "at least"
            by_fraction[share][outcome] += 1
        images.setdefault(sample.category, Counter()).update(image_counts(raw, sample.target))
        recalls.setdefault(sample.category, []).append(
            recall_pair(decoded, sample.target, args.min_fraction))
    total = sum(by_size.values(), Counter())
    all_images = sum(images.values(), Counter())
    result = {"data": str(args.data), "split": args.split, "every": args.every,
              "checkpoint": args.checkpoint or "models/sp_default",
              "peak_fraction": fraction,
              "peak_margin": PEAK_MARGINS if margin is None else margin,
              "peak_count": count, "peak_area": PEAK_AREAS if count else None,
              "instances": sum(total.values()),
              "all": {k: total[k] for k in OUTCOMES},
              "by_size": {s: {k: c[k] for k in OUTCOMES} for s, c in by_size.items()},
              "by_category": {cat: {k: c[k] for k in OUTCOMES}
                              for cat, c in sorted(by_category.items())},
              "by_fraction": {"min_fraction": args.min_fraction,
                              **{s: {k: c[k] for k in OUTCOMES}
                                 for s, c in by_fraction.items()}},
              "target_recall": recall_summary(sum(recalls.values(), [])),
              "target_recall_by_category": {cat: recall_summary(r)
                                            for cat, r in sorted(recalls.items())},
              "images": {k: all_images[k] for k in IMAGE_COUNTS},
              "images_by_category": {cat: {k: c[k] for k in IMAGE_COUNTS}
                                     for cat, c in sorted(images.items())}}
    print(json.dumps({k: result[k] for k in ("instances", "all", "by_size", "by_fraction",
                                             "target_recall", "images")}))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
