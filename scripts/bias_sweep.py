"""How a logit bias before the placer's discs moves the paper's metrics, overall and per
category: the model runs once per image, then every logit is raised by each bias b (the
same as cutting the map at sigmoid(-b) instead of 0.5) and the shipped discs decode it.
Then each category's bias of the highest target recall and the figures of those combined:
chosen on the images scored, so an upper bound for a bias per category, not a figure to
report as held out.

    .venv/bin/python scripts/bias_sweep.py --data data/sp_rich --split val --every 6 \
        [--checkpoint models/sp_default] [--biases 0 0.5 1 2] --out reports/bias_val.json
"""

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.special import expit, logit
from tqdm import tqdm

from sp_drake.data.dataset import SPDataset
from sp_drake.evaluation import Evaluation, score_sample
from sp_drake.files import atomic_write_text
from sp_drake.perception.peak_regions import peak_discs
from sp_drake.perception.placer import PEAK_AREAS, PEAK_COUNT, PEAK_DROP, SemanticPlacer


def percent(figures: dict) -> dict:
    return {k: round(100 * v["mean"], 1) if v["mean"] is not None else None
            for k, v in figures.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--split", default="val", choices=["val", "test"])
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--biases", type=float, nargs="+", default=[0.0, 0.5, 1.0, 2.0])
    parser.add_argument("--every", type=int, default=1, help="score every N-th sample")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    placer = SemanticPlacer.load(args.checkpoint, peak_count=0)
    dataset = SPDataset(args.data, args.split)
    runs = {b: Evaluation(method="clip-unet", mode="paper", threshold=0.5) for b in args.biases}
    for i in tqdm(range(0, len(dataset), args.every), unit="img"):
        sample = dataset.raw(i)
        logits = logit(placer.predict(sample.rgb, sample.category).astype(np.float64))
        for b in args.biases:
            prob = expit(logits + b).astype(np.float32)
            discs = peak_discs(prob, PEAK_AREAS[sample.category], PEAK_COUNT, PEAK_DROP)
            runs[b].results.append(score_sample(discs, sample))
    rows = [{"bias": b, "images": len(run.results), **percent(run.figures()),
             "per_category": {c: percent({k: v for k, v in f.items() if k != "images"})
                              for c, f in run.per_category().items()}}
            for b, run in runs.items()]
    for row in rows:
        print({k: v for k, v in row.items() if k != "per_category"})
    categories = sorted(rows[0]["per_category"])
    best = {c: max(rows, key=lambda r: (r["per_category"][c]["target recall"] or 0,
                                        -r["bias"]))["bias"] for c in categories}
    chosen = []
    for c, b in best.items():
        chosen += [r for r in runs[b].results if r.category == c]
    combined = percent(Evaluation(method="clip-unet", mode="paper", threshold=0.5,
                                  results=chosen).figures())
    print(f"each category's bias of the highest recall: {best}\n  combined: {combined}")
    result = {"data": str(args.data), "split": args.split, "every": args.every,
              "checkpoint": args.checkpoint or "models/sp_default", "rows": rows,
              "best_recall_bias": best, "best_recall_bias_combined": combined}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
