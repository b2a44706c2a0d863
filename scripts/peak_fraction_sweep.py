"""How the placer's peak fraction (`perception/peak_regions.py`) moves the paper's metrics:
the model runs once per image, then each fraction's decoding is scored. Also gives the
median area of the predicted regions against that of the objects' own masks, the rule the
shipped fraction was chosen by (on val: the highest fraction whose regions are still at
least as large as the objects). On test, give only the fraction chosen and 0 (the raw map).

    .venv/bin/python scripts/peak_fraction_sweep.py --data data/sp_rich --split val \
        [--checkpoint models/sp_default] [--fractions 0 0.7 0.8 0.85 0.9 0.95] \
        [--every 1] --out reports/peak_fraction_val.json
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
from sp_drake.perception.placer import SemanticPlacer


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
    parser.add_argument("--every", type=int, default=1, help="score every N-th sample")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    placer = SemanticPlacer.load(args.checkpoint, peak_fraction=0.0)
    dataset = SPDataset(args.data, args.split)
    runs = {f: Evaluation(method="clip-unet", mode="paper", threshold=0.5)
            for f in args.fractions}
    areas = {f: [] for f in args.fractions}
    object_areas = []
    for i in tqdm(range(0, len(dataset), args.every), unit="img"):
        sample = dataset.raw(i)
        raw = placer.predict(sample.rgb, sample.category)
        object_areas += np.unique(sample.target[sample.target > 0],
                                  return_counts=True)[1].tolist()
        for f in args.fractions:
            prob = peak_regions(raw, f)
            runs[f].results.append(score_sample(prob, sample))
            areas[f] += region_areas(prob)
    rows = []
    for f in args.fractions:
        figures = runs[f].figures()
        rows.append({"peak_fraction": f, "images": len(runs[f].results),
                     **{k: round(100 * v["mean"], 1) if v["mean"] is not None else None
                        for k, v in figures.items()},
                     "regions": len(areas[f]),
                     "median_region_px": float(np.median(areas[f])) if areas[f] else None,
                     "ci95": {k: v["ci95"] for k, v in figures.items()},
                     "per_category": runs[f].per_category()})
        print({k: v for k, v in rows[-1].items() if k not in ("per_category", "ci95")})
    result = {"data": str(args.data), "split": args.split,
              "checkpoint": args.checkpoint or "models/sp_default",
              "median_object_px": float(np.median(object_areas)), "rows": rows}
    print(f"median object mask: {result['median_object_px']:.0f} px")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
