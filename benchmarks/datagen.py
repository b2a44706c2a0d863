"""Dataset generation throughput: samples per second with one worker at 320x240 and
640x480, and with two workers at 320x240 (the same scenes each time).
Writes benchmarks/results/datagen.json.

    .venv/bin/python benchmarks/datagen.py [--scenes 8]
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.data.config import DatasetConfig  # noqa: E402
from sp_drake.data.generate import generate_dataset  # noqa: E402
from sp_drake.sim.render.cameras import CameraSpec  # noqa: E402


def run(scenes: int, width: int, height: int, workers: int) -> dict:
    config = DatasetConfig(seed=0, scenes=scenes, camera=CameraSpec(width=width, height=height))
    with tempfile.TemporaryDirectory() as root:
        start = time.perf_counter()
        records = generate_dataset(Path(root) / "sp", config, workers=workers, progress=False)
        seconds = time.perf_counter() - start
    return {"width": width, "height": height, "workers": workers, "scenes": scenes,
            "samples": len(records), "seconds": round(seconds, 2),
            "samples_per_s": round(len(records) / seconds, 2),
            "samples_per_s_per_worker": round(len(records) / seconds / workers, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=8)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "datagen.json"))
    args = parser.parse_args()
    results = [run(args.scenes, 320, 240, 1), run(args.scenes, 640, 480, 1),
               run(args.scenes, 320, 240, 2)]
    for r in results:
        print(f"{r['width']}x{r['height']} workers={r['workers']}: {r['samples']} samples in "
              f"{r['seconds']:.1f} s = {r['samples_per_s']:.2f} samples/s "
              f"({r['samples_per_s_per_worker']:.2f} per worker)")
    speedup = results[2]["samples_per_s"] / results[0]["samples_per_s"]
    print(f"2 workers vs 1 at 320x240: {speedup:.2f}x")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "datagen", "machine": machine_info(),
                               "results": results, "two_worker_speedup": round(speedup, 2)},
                              indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
