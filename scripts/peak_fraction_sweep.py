"""How the placer's peak decoding (`perception/peak_regions.py`) moves the paper's metrics:
the model runs once per image, then each decoding is scored: each peak fraction (no
margin), then each peak margin in logits (no fraction). Also gives the median area of the
predicted regions against that of the objects' own masks, the rule the shipped decoding
was chosen by (on val: the tightest cut whose regions are still at least as large as the
objects), overall and per category. On test, give only the decoding chosen and 0 (the raw
map).

    .venv/bin/python scripts/peak_fraction_sweep.py --data data/sp_rich --split val \
        [--checkpoint models/sp_default] [--fractions 0 0.7 0.8 0.85 0.9 0.95] \
        [--margins 1.5 2 2.5] [--per-category] [--every 1] --out reports/peak_fraction_val.json
"""

import argparse
import json
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from sp_drake.data.dataset import SPDataset
from sp_drake.evaluation import Evaluation, score_sample
from sp_drake.files import atomic_write_text
from sp_drake.perception.peak_regions import THRESHOLD, peak_regions
from sp_drake.perception.placer import PEAK_MARGINS, SemanticPlacer

PER_CATEGORY = "per category"


def region_areas(prob: np.ndarray) -> list[int]:
    n, _, stats, _ = cv2.connectedComponentsWithStats(
        (prob > THRESHOLD).view(np.uint8), connectivity=8)
    return stats[1:, cv2.CC_STAT_AREA].tolist()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val", choices=["val", "test"])
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--fractions", type=float, nargs="+",
                        default=[0.0, 0.7, 0.8, 0.85, 0.9, 0.95])
    parser.add_argument("--margins", type=float, nargs="*", default=[],
                        help="peak margins in logits, each scored without a fraction")
    parser.add_argument("--per-category", action="store_true",
                        help="also score the placer's margins per category (PEAK_MARGINS)")
    parser.add_argument("--every", type=int, default=1, help="score every N-th sample")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    decodings = [(f, 0.0) for f in args.fractions] + [(0.0, m) for m in args.margins]
    decodings += [(0.0, PER_CATEGORY)] if args.per_category else []
    placer = SemanticPlacer.load(args.checkpoint, peak_fraction=0.0, peak_margin=0.0)
    dataset = SPDataset(args.data, args.split)
    runs = {d: Evaluation(method="clip-unet", mode="paper", threshold=0.5) for d in decodings}
    areas = {d: [] for d in decodings}
    category_areas = {d: {} for d in decodings}
    object_areas, category_object_areas = [], {}
    for i in tqdm(range(0, len(dataset), args.every), unit="img"):
        sample = dataset.raw(i)
        raw = placer.predict(sample.rgb, sample.category)
        masks = np.unique(sample.target[sample.target > 0], return_counts=True)[1].tolist()
        object_areas += masks
        category_object_areas.setdefault(sample.category, []).extend(masks)
        for d in decodings:
            margin = PEAK_MARGINS[sample.category] if d[1] == PER_CATEGORY else d[1]
            prob = peak_regions(raw, d[0], margin)
            runs[d].results.append(score_sample(prob, sample))
            found = region_areas(prob)
            areas[d] += found
            category_areas[d].setdefault(sample.category, []).extend(found)
    rows = []
    for d in decodings:
        figures = runs[d].figures()
        rows.append({"peak_fraction": d[0], "peak_margin": d[1], "images": len(runs[d].results),
                     **{k: round(100 * v["mean"], 1) if v["mean"] is not None else None
                        for k, v in figures.items()},
                     "regions": len(areas[d]),
                     "median_region_px": float(np.median(areas[d])) if areas[d] else None,
                     "median_region_px_per_category": {
                         c: float(np.median(a)) if a else None
                         for c, a in sorted(category_areas[d].items())},
                     "ci95": {k: v["ci95"] for k, v in figures.items()},
                     "per_category": runs[d].per_category()})
        print({k: v for k, v in rows[-1].items()
               if k not in ("per_category", "ci95", "median_region_px_per_category")})
    result = {"data": str(args.data), "split": args.split,
              "checkpoint": args.checkpoint or "models/sp_default",
              "per_category_margins": PEAK_MARGINS if args.per_category else None,
              "median_object_px": float(np.median(object_areas)),
              "median_object_px_per_category": {
                  c: float(np.median(a)) for c, a in sorted(category_object_areas.items())},
              "rows": rows}
    print(f"median object mask: {result['median_object_px']:.0f} px")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
