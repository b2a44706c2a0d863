"""Time `sp_drake.metrics.score_regions` on 480x640 images, both modes: median ms per image
for a few typical predictions against a render-label GT map with five regions.
Writes benchmarks/results/metrics.json.

    .venv/bin/python benchmarks/metrics.py [--repeats 200]
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.metrics import MODES, score_regions  # noqa: E402

H, W = 480, 640


def ground_truth() -> np.ndarray:
    """Five receptacle-like regions with render-label ids."""
    gt = np.zeros((H, W), np.int32)
    for i, (r0, r1, c0, c1) in enumerate([(300, 420, 20, 300), (200, 260, 350, 620),
                                          (80, 140, 60, 200), (380, 470, 400, 630),
                                          (20, 60, 300, 500)]):
        gt[r0:r1, c0:c1] = (10 + i) * 1000 + 1
    return gt


def predictions(rng: np.random.Generator) -> dict[str, np.ndarray]:
    smooth = cv2.GaussianBlur(rng.random((H, W)).astype(np.float32), (0, 0), 12)
    smooth = (smooth - smooth.min()) / (smooth.max() - smooth.min())
    box = np.zeros((H, W), np.float32)
    box[120:360, 160:480] = 0.9
    return {
        "model_like": smooth,  # float probabilities, a few dozen blobs
        "box": box,  # one region (a VLM box / the center baseline)
        "empty": np.zeros((H, W), np.float32),
        "salt_noise": (rng.random((H, W)) > 0.9).astype(np.float32),  # ~25k tiny regions
    }


def time_one(pred, gt, mode, repeats) -> list[float]:
    times = []
    for _ in range(repeats + 5):
        t0 = time.perf_counter()
        score_regions(pred, gt, mode=mode)
        times.append(time.perf_counter() - t0)
    return times[5:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "metrics.json"))
    args = parser.parse_args()

    gt = ground_truth()
    results = {}
    for name, pred in predictions(np.random.default_rng(0)).items():
        for mode in MODES:
            times = time_one(pred, gt, mode, args.repeats)
            results[f"{name}/{mode}"] = {
                "repeats": len(times), "median_ms": round(1e3 * statistics.median(times), 3),
                "p90_ms": round(1e3 * float(np.percentile(times, 90)), 3),
                "regions": int(cv2.connectedComponents((pred > 0.5).view(np.uint8))[0] - 1)}
            r = results[f"{name}/{mode}"]
            print(f"{name:11s} {mode:8s} median {r['median_ms']:6.3f} ms  p90 {r['p90_ms']:6.3f}"
                  f" ms  ({r['regions']} predicted regions)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "metrics", "machine": machine_info(),
                               "image": f"{W}x{H}", "gt_regions": 5,
                               "results": results}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
