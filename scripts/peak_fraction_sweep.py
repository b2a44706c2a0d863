"""How the placer's peak decoding (`perception/peak_regions.py`) moves the paper's metrics:
the model runs once per image, then each decoding is scored: each peak fraction (no
margin), then each peak margin in logits (no fraction), then each disc area (`--areas`:
up to `--disc-count` object-sized discs a region, `peak_discs`, no margin). Also gives the
median area of the predicted regions against that of the objects' own masks, overall and
per category, and the rule the shipped decoding was chosen by (on val: per category, the
tightest margin, or the smallest disc, whose regions' median area is still at least the
objects'; the floor is the median object's mask, or the category's own where smaller),
with the figures of the cuts it picks combined. On test, give only the decoding chosen
and 0 (the raw map).

    .venv/bin/python scripts/peak_fraction_sweep.py --data data/sp_rich --split val \
        [--checkpoint models/sp_default] [--fractions 0 0.7 0.8 0.85 0.9 0.95] \
        [--margins 1.5 2 2.5] [--areas 0.01 0.012] [--disc-count 3] [--disc-drop 1] \
        [--per-category] [--every 1] --out reports/peak_fraction_val.json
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
from sp_drake.perception.peak_regions import THRESHOLD, peak_discs, peak_regions
from sp_drake.perception.placer import PEAK_AREAS, PEAK_DROP, PEAK_MARGINS, SemanticPlacer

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
    parser.add_argument("--areas", type=float, nargs="*", default=[],
                        help="disc areas (shares of the image), each scored as discs")
    parser.add_argument("--disc-count", type=int, default=3, help="discs a region at most")
    parser.add_argument("--disc-drop", type=float, default=PEAK_DROP,
                        help="logits under a region's highest where a next disc may lie")
    parser.add_argument("--per-category", action="store_true",
                        help="also score the placer's margins per category (PEAK_MARGINS) "
                             "and its discs per category (PEAK_AREAS)")
    parser.add_argument("--every", type=int, default=1, help="score every N-th sample")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    decodings = [(f, 0.0, 0.0) for f in args.fractions] + [(0.0, m, 0.0) for m in args.margins]
    decodings += [(0.0, 0.0, a) for a in args.areas]
    decodings += [(0.0, PER_CATEGORY, 0.0)] if args.per_category else []
    decodings += [(0.0, 0.0, PER_CATEGORY)] if args.per_category else []
    placer = SemanticPlacer.load(args.checkpoint, peak_fraction=0.0, peak_margin=0.0,
                                 peak_count=0)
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
            if d[2]:
                area = PEAK_AREAS[sample.category] if d[2] == PER_CATEGORY else d[2]
                prob = peak_discs(prob, area, args.disc_count, args.disc_drop)
            runs[d].results.append(score_sample(prob, sample))
            found = region_areas(prob)
            areas[d] += found
            category_areas[d].setdefault(sample.category, []).extend(found)
    rows = []
    for d in decodings:
        figures = runs[d].figures()
        rows.append({"peak_fraction": d[0], "peak_margin": d[1], "peak_area": d[2],
                     "images": len(runs[d].results),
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
              "per_category_areas": PEAK_AREAS if args.per_category else None,
              "disc_count": args.disc_count, "disc_drop": args.disc_drop,
              "median_object_px": float(np.median(object_areas)),
              "median_object_px_per_category": {
                  c: float(np.median(a)) for c, a in sorted(category_object_areas.items())},
              "rows": rows}
    print(f"median object mask: {result['median_object_px']:.0f} px")
    result["rule"] = {cut: by_rule(result, cut) for cut in ("peak_margin", "peak_area")
                      if any(_swept(r, cut) for r in rows)}
    for cut, chosen in result["rule"].items():
        print(f"the rule's {cut} per category: {chosen['picks']}\n  combined: {chosen['figures']}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")


def _swept(row: dict, cut: str) -> bool:
    """Whether `row` scores one value of `cut` alone (the other cuts off)."""
    others = {"peak_fraction", "peak_margin", "peak_area"} - {cut}
    return isinstance(row[cut], float) and row[cut] > 0 and not any(row[k] for k in others)


def by_rule(result: dict, cut: str) -> dict:
    """Per category, the tightest of the swept values of `cut` (smallest margin or disc)
    whose regions' median area reaches the floor, min(median object mask, the category's
    own); the loosest swept where none does. Then the figures of those picks combined:
    each category's mean weighted by its images."""
    rows = sorted((r for r in result["rows"] if _swept(r, cut)), key=lambda r: r[cut])
    overall = result["median_object_px"]
    picks, sums = {}, {}
    for category, own in result["median_object_px_per_category"].items():
        floor = min(overall, own)
        big_enough = [r for r in rows
                      if (r["median_region_px_per_category"].get(category) or 0) >= floor]
        pick = big_enough[0] if big_enough else rows[-1]
        picks[category] = pick[cut]
        for name, figure in pick["per_category"][category].items():
            if isinstance(figure, dict) and figure.get("mean") is not None and figure.get("n"):
                total = sums.setdefault(name, [0.0, 0])
                total[0] += figure["mean"] * figure["n"]
                total[1] += figure["n"]
    return {"picks": picks,
            "figures": {name: round(100 * t / n, 1) for name, (t, n) in sums.items()}}


if __name__ == "__main__":
    main()
