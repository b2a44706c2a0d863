"""Calibrate the inpainting filter's feature similarity against the simulator's truth.

Two `inpaint build --from-sim --redetector features` outputs (each records, for every
inpainting, the feature matcher's similarity at the four feature levels, the most alike of
the removed instances, and whether a removal truly failed): on the first (built from train
scenes) the level is the one whose similarity ranks failed removals above good ones best
(ROC AUC) and the threshold the one with the best catch rate minus false-alarm rate; both
are reported on the second (held-out scenes).

    .venv/bin/sp-drake inpaint build --from-sim data/filter_sim --splits train \
        --targets-per-image 0 --enhance none --out data/filter_train   (and --splits val)
    .venv/bin/python scripts/calibrate_filter.py --choose data/filter_train \
        --report data/filter_val [--out filter_calibration.json]
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from sp_drake.data.format import read_parts


def checks(root) -> tuple[np.ndarray, np.ndarray]:
    """(similarity (N, 4 levels), truly_failed (N,)) over every inpainting of a sim build."""
    rows = [c for p in read_parts(root) for c in p.get("filter", [])]
    rows = [c for c in rows if "similarity" in c and "truly_failed" in c]
    if not rows:
        sys.exit(f"{root}: no inpainting with a feature similarity and the sim truth "
                 "(build it with --from-sim --redetector features)")
    return (np.array([c["similarity"] for c in rows], dtype=np.float64),
            np.array([c["truly_failed"] for c in rows], dtype=bool))


def verdicts(similarity, failed, threshold: float) -> dict:
    caught = similarity > threshold
    return {"threshold": round(float(threshold), 4), "inpaintings": int(len(failed)),
            "truly_failed": int(failed.sum()), "caught": int((caught & failed).sum()),
            "false_alarms": int((caught & ~failed).sum()),
            "catch_rate": round(float((caught & failed).sum() / max(failed.sum(), 1)), 4),
            "false_alarm_rate": round(float((caught & ~failed).sum()
                                            / max((~failed).sum(), 1)), 4)}


def auc(similarity, failed) -> float:
    """How often a failed removal is more alike than a good one (ties count half)."""
    bad, good = similarity[failed], similarity[~failed]
    if not len(bad) or not len(good):
        return float("nan")
    above = (bad[:, None] > good[None, :]).mean() + 0.5 * (bad[:, None] == good[None, :]).mean()
    return round(float(above), 4)


def choose(similarity, failed) -> float:
    """The threshold (between observed values) with the best catch minus false-alarm rate."""
    values = np.unique(similarity)
    cuts = np.r_[values[0] - 1e-3, (values[1:] + values[:-1]) / 2, values[-1] + 1e-3]
    scores = [verdicts(similarity, failed, t) for t in cuts]
    best = max(range(len(cuts)), key=lambda i: (scores[i]["catch_rate"]
                                                - scores[i]["false_alarm_rate"], cuts[i]))
    return float(cuts[best])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--choose", required=True, help="sim build of train scenes")
    ap.add_argument("--report", required=True, help="sim build of held-out scenes")
    ap.add_argument("--out", help="write the figures as JSON here")
    args = ap.parse_args()
    similarity, failed = checks(args.choose)
    aucs = [auc(similarity[:, level], failed) for level in range(4)]
    level = int(np.nanargmax(aucs))
    threshold = choose(similarity[:, level], failed)
    held_similarity, held_failed = checks(args.report)
    result = {"auc_per_level_on_choose": aucs, "level": level,
              "chosen_on": verdicts(similarity[:, level], failed, threshold),
              "held_out": {"auc": auc(held_similarity[:, level], held_failed),
                           **verdicts(held_similarity[:, level], held_failed, threshold)}}
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
