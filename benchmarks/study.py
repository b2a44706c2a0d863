"""Load on the study server: concurrent scripted participants over HTTP on 127.0.0.1.

The benchmark builds a synthetic study in a temporary folder (the test helpers' images at
240x320, the size `study make` writes, and their three methods), starts the real server as
`sp-drake study serve` does, in its own process on a free port (so the clients do not share
its interpreter), and lets `--participants` scripted participants (threads, plain urllib,
no browser, no pause between requests: a worst case) go through the whole study at once:
the start page, Start, then per item the ranking page, every image in it, and the answer
(a random ranking), and the final page. Then it checks the SQLite store: every
acknowledged answer stored once, nothing lost, nothing duplicated.

Latency is per request as the client sees it (connect to last byte): p50 (median), p95 and
max per kind (page GET, start POST, answer POST, media GET). Writes
benchmarks/results/study.json.

    .venv/bin/python benchmarks/study.py [--participants 20] [--items 20] [--images 100]
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.study.make import write_study  # noqa: E402
from sp_drake.study.store import Store  # noqa: E402
from tests.study.conftest import METHODS, synthetic_images  # noqa: E402
from tests.study.web_client import request  # noqa: E402

IMAGE_SIZE = (240, 320)
MEDIA = re.compile(r'src="(/media/[^"]+)"')


def build_study(root: Path, images: int, per_participant: int, seed: int):
    return write_study(synthetic_images(images, size=IMAGE_SIZE), root, methods=list(METHODS),
                       sources={"from": "benchmark", "methods": {m: {} for m in METHODS}},
                       per_participant=per_participant, seed=seed)


def serve(root: Path) -> tuple[subprocess.Popen, str]:
    """`sp-drake study serve ROOT --port 0` in its own process; (process, base URL)."""
    proc = subprocess.Popen([sys.executable, "-m", "sp_drake.cli", "study", "serve",
                             str(root), "--port", "0"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    line = proc.stdout.readline()
    if "participants open http://" not in line:
        proc.kill()
        raise RuntimeError(f"the server did not start: {line!r}")
    return proc, line.split()[-1].rstrip("/")


class Participant:
    """One scripted participant; every request's (kind, seconds, status) is recorded."""

    def __init__(self, base: str, seed: int):
        self.base, self.rng = base, np.random.default_rng(seed)
        self.timings: list[tuple[str, float, int]] = []
        self.acknowledged: dict[tuple[str, str], tuple[str, ...]] = {}
        self.pid = None

    def timed(self, kind: str, path: str, **kwargs):
        t0 = time.perf_counter()
        status, headers, body = request(self.base + path, **kwargs)
        self.timings.append((kind, time.perf_counter() - t0, status))
        return status, headers, body

    def run(self, start: threading.Barrier) -> None:
        start.wait()
        self.timed("page GET", "/")
        status, headers, _ = self.timed("start POST", "/start", data=b"", follow=False,
                                        content_type="application/x-www-form-urlencoded")
        if status != 303:
            return
        self.pid = headers["Location"].rsplit("/", 1)[-1]
        cookie = f"sp_study_participant={self.pid}"
        while True:
            status, _, html = self.timed("page GET", f"/p/{self.pid}", cookie=cookie)
            if status != 200 or 'id="done"' in html:
                return
            item = re.search(r"const item = \"([^\"]+)\"", html).group(1)
            letters = sorted(set(re.findall(r'data-id="([^"]+)"', html)))
            for src in MEDIA.findall(html):
                self.timed("media GET", src, cookie=cookie)
            ranking = [letters[i] for i in self.rng.permutation(len(letters))]
            status, _, body = self.timed(
                "answer POST", f"/p/{self.pid}/answer", cookie=cookie,
                data=json.dumps({"item": item, "ranking": ranking}).encode())
            if status != 200 or not json.loads(body)["stored"]:
                return
            self.acknowledged[(self.pid, item)] = tuple(ranking)


def latency_ms(seconds: list[float]) -> dict:
    ms = sorted(1e3 * s for s in seconds)
    p95 = statistics.quantiles(ms, n=20, method="inclusive")[-1] if len(ms) > 1 else ms[0]
    return {"requests": len(ms), "p50": round(statistics.median(ms), 1),
            "p95": round(p95, 1), "max": round(ms[-1], 1)}


def check_store(study, participants: list[Participant]) -> dict:
    """Lost: acknowledged but not stored as sent. Duplicated: a (participant, item) stored
    more than once. Unexpected: stored but never acknowledged."""
    rows = Store(study).answers()
    counts = Counter((a.participant, a.item) for a in rows)
    stored = {(a.participant, a.item): a.ranking for a in rows}
    acknowledged = {k: v for p in participants for k, v in p.acknowledged.items()}
    return {"expected": len(participants) * study.per_participant,
            "acknowledged": len(acknowledged), "stored": len(rows),
            "lost": sum(stored.get(k) != v for k, v in acknowledged.items()),
            "duplicated": sum(n - 1 for n in counts.values()),
            "unexpected": len(stored.keys() - acknowledged.keys()),
            "participants_finished": Store(study).progress()["finished"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=20)
    parser.add_argument("--items", type=int, default=20, help="items per participant")
    parser.add_argument("--images", type=int, default=100, help="images in the study")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "study.json"))
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        study = build_study(Path(tmp) / "study", args.images, args.items, args.seed)
        media_bytes = [p.stat().st_size for p in (study.root / "media").rglob("*.jpg")]
        proc, base = serve(study.root)
        try:
            people = [Participant(base, args.seed + 1 + n) for n in range(args.participants)]
            start = threading.Barrier(len(people))
            threads = [threading.Thread(target=p.run, args=(start,)) for p in people]
            t0 = time.perf_counter()
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            wall = time.perf_counter() - t0
        finally:
            proc.terminate()
            proc.wait(timeout=10)
            proc.stdout.close()
        answers = check_store(study, people)

    timings = [t for p in people for t in p.timings]
    by_kind = defaultdict(list)
    for kind, seconds, _ in timings:
        by_kind[kind].append(seconds)
    errors = Counter(f"{kind} {status}" for kind, _, status in timings
                     if status not in (200, 303))
    result = {
        "benchmark": "study", "machine": machine_info(),
        "load_average": [round(v, 2) for v in os.getloadavg()],  # others share these cores
        "participants": args.participants, "items_per_participant": args.items,
        "images": args.images, "candidates_per_item": len(METHODS),
        "image_size": list(IMAGE_SIZE),
        "median_media_bytes": int(statistics.median(media_bytes)),
        "latency_ms": {kind: latency_ms(by_kind[kind]) for kind in
                       ("page GET", "start POST", "answer POST", "media GET")},
        "requests": len(timings), "errors": dict(errors),
        "wall_s": round(wall, 2), "requests_per_s": round(len(timings) / wall, 1),
        "answers": answers,
    }
    for kind, row in result["latency_ms"].items():
        print(f"{kind:12s} {row['requests']:5d} requests  p50 {row['p50']:7.1f} ms  "
              f"p95 {row['p95']:7.1f} ms  max {row['max']:7.1f} ms")
    print(f"{args.participants} participants x {args.items} items: {answers['stored']} answers "
          f"stored of {answers['expected']}, lost {answers['lost']}, duplicated "
          f"{answers['duplicated']}, errors {dict(errors) or 0}; {len(timings)} requests in "
          f"{wall:.1f} s ({result['requests_per_s']} requests/s)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
