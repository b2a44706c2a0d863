"""A figure of what the discs change: val images whose target stood in several places
and where the discs give more regions than the margins, one row each: where the objects
stood | the margins' regions (`--peak-count 0`, a margin per category) | the placer's
discs (up to PEAK_COUNT a region, no margin).

    .venv/bin/python scripts/peak_discs_examples.py --data data/sp_rich --split val \
        --every 6 [--rows 4] [--categories book cushion toaster] [--scale 0.75] \
        --out docs/images/peak_discs_val.png
"""

import argparse
from pathlib import Path

import cv2
import numpy as np

from sp_drake.data.dataset import SPDataset
from sp_drake.files import write_png
from sp_drake.overlay import overlay, side_by_side
from sp_drake.perception.peak_regions import THRESHOLD, peak_discs, peak_regions
from sp_drake.perception.placer import PEAK_AREAS, PEAK_DROP, PEAK_MARGINS, SemanticPlacer


def region_count(prob: np.ndarray) -> int:
    return cv2.connectedComponents((prob > THRESHOLD).view(np.uint8), connectivity=8)[0] - 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val", choices=["val", "test"])
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--every", type=int, default=6)
    parser.add_argument("--rows", type=int, default=4)
    parser.add_argument("--count", type=int, default=3, help="discs a region at most")
    parser.add_argument("--categories", nargs="+", default=["book", "cushion", "toaster"])
    parser.add_argument("--scale", type=float, default=1.0, help="resize the figure by this")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    placer = SemanticPlacer.load(args.checkpoint, peak_fraction=0.0, peak_margin=0.0,
                                 peak_count=0)
    dataset = SPDataset(args.data, args.split)
    rows = []
    for i in range(0, len(dataset), args.every):
        sample = dataset.raw(i)
        if sample.category not in args.categories or \
                len(np.unique(sample.target[sample.target > 0])) < 2:
            continue
        raw = placer.predict(sample.rgb, sample.category)
        margins = peak_regions(raw, 0.0, PEAK_MARGINS[sample.category])
        discs = peak_discs(raw, PEAK_AREAS[sample.category], args.count, PEAK_DROP)
        if region_count(discs) <= region_count(margins):
            continue
        rows.append(side_by_side([overlay(sample.rgb, sample.target > 0, color=(255, 40, 40)),
                                  overlay(sample.rgb, margins > THRESHOLD, color=(40, 220, 40)),
                                  overlay(sample.rgb, discs > THRESHOLD, color=(40, 220, 40))]))
        print(f"sample {i} ({sample.category}): {region_count(margins)} -> "
              f"{region_count(discs)} regions")
        if len(rows) == args.rows:
            break
    if not rows:
        raise SystemExit("no image where the discs give more regions than the margins")
    figure = np.concatenate(rows, axis=0)
    if args.scale != 1.0:
        figure = cv2.resize(figure, None, fx=args.scale, fy=args.scale,
                            interpolation=cv2.INTER_AREA)
    print(f"wrote {write_png(args.out, figure)}")


if __name__ == "__main__":
    main()
