"""The paper's inpainting-artifact experiment, small enough for this CPU (~15 min at the
defaults on 2 cores when nothing else runs).

The shipped model's architecture (models/sp_default/train.yaml) is trained on
  (a) clean simulated pairs (the object-free render is the input),
  (b) inpainted pairs without enhancement (the objects inpainted away in the with-object
      render of the same train views),
  (c) inpainted + enhanced pairs (the paper's two variants per inpainting),
  (d) (c), then fine-tuned on (a),
and each final checkpoint is scored on the same clean held-out val split (TrP / RSP / RSR,
`sp_drake.evaluation`, paper mode), like the paper's pretraining ablation. It also measures
the artifacts themselves: the mean absolute difference (0-255) of each sample's image to
the true object-free render, inside and outside the inpainting mask, per inpainter and
enhancer, and how the filter fared against the simulator's truth.

Smaller than the shipped run, on purpose: the first --train-scenes train scenes and whole
val scenes up to --val-samples samples of --data, the input --size (default 96 x 128
instead of 128 x 160), --epochs, and a warm-up cut to a tenth of the steps. (b) trains
twice the epochs of (c) because (c) has two samples per inpainting: both take the same
number of steps. The final checkpoint of each run is scored (no model selection on val).

    .venv/bin/python benchmarks/artifacts.py [--data data/sp] [--work runs/artifacts]
        [--train-scenes 32] [--val-samples 150] [--size 96 128] [--epochs 6]
        [--finetune-epochs 3] [--inpainters telea ns] [--workers 2]
Writes benchmarks/results/artifacts.json.
"""

import argparse
import json
import os
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.data.dataset import SPDataset  # noqa: E402
from sp_drake.data.format import (read_info, read_manifest, read_parts, scene_dir,  # noqa: E402
                                  write_info, write_manifest, write_part)
from sp_drake.data.inpaint.build import build_dataset  # noqa: E402
from sp_drake.data.inpaint.config import InpaintConfig  # noqa: E402
from sp_drake.evaluation import evaluate  # noqa: E402
from sp_drake.perception.placer import SemanticPlacer  # noqa: E402
from sp_drake.training import TrainConfig, latest_checkpoint, train  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
FIGURES = ("TrP", "RSP", "RSR")


def link_subset(src: Path, dst: Path, keep) -> int:
    """A dataset at `dst` holding the records of `src` for which `keep(record)` is true,
    its files hard-linked (copied across file systems); returns the sample count."""
    shutil.rmtree(dst, ignore_errors=True)
    write_info(dst, read_info(src)["config"])
    records = []
    for part in read_parts(src):
        samples = [r for r in part["samples"] if keep(r)]
        if not samples:
            continue
        for r in samples:
            for rel in r["files"].values():
                (dst / rel).parent.mkdir(parents=True, exist_ok=True)
                try:
                    os.link(src / rel, dst / rel)
                except OSError:
                    shutil.copy2(src / rel, dst / rel)
        write_part(dst, part["scene_id"], {**part, "samples": samples})
        records += samples
    write_manifest(dst, sorted(records, key=lambda r: (r["scene_id"], r["id"])))
    return len(records)


def clean_subset(data: Path, dst: Path, train_scenes: int, val_samples: int) -> Path:
    """The first `train_scenes` train scenes and whole val scenes up to `val_samples`."""
    records = read_manifest(data)
    train_ids = sorted({r["scene_id"] for r in records if r["split"] == "train"})[:train_scenes]
    val_ids, n = [], 0
    for sid in sorted({r["scene_id"] for r in records if r["split"] == "val"}):
        if n >= val_samples:
            break
        val_ids.append(sid)
        n += sum(r["scene_id"] == sid for r in records)
    keep = set(train_ids) | set(val_ids)
    link_subset(data, dst, lambda r: r["scene_id"] in keep)
    for sid in keep:  # the inpainting build re-renders views from the scenes
        yaml_path = scene_dir(dst, sid) / "scene.yaml"
        yaml_path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(scene_dir(data, sid) / "scene.yaml", yaml_path)
    return dst


def train_config(args, data: Path, out: Path, epochs: int, init: str = "") -> TrainConfig:
    base = yaml.safe_load((REPO / "models" / "sp_default" / "train.yaml").read_text())
    model = {**base.pop("model"), "input_size": list(args.size)}
    config = TrainConfig.from_dict({**base, "model": model})
    steps = len(SPDataset(data, "train")) // args.batch_size * epochs
    return replace(config, data=str(data), out=str(out), init=init, epochs=epochs,
                   batch_size=args.batch_size, warmup_steps=max(1, steps // 10),
                   val_limit=min(config.val_limit, 100), eval_every=epochs, seed=args.seed)


def run_training(config: TrainConfig) -> Path:
    shutil.rmtree(config.out, ignore_errors=True)
    t0 = time.perf_counter()
    train(config, progress=False)
    checkpoint = latest_checkpoint(config.out)
    print(f"  trained {config.out} ({config.epochs} epochs on {config.data}) in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)
    return checkpoint


def score(checkpoint: Path, val_root: Path) -> dict:
    val = SPDataset(val_root, "val")
    evaluation = evaluate(SemanticPlacer.load(checkpoint), (val.raw(i) for i in range(len(val))))
    return {k: v for k, v in evaluation.figures().items() if k in FIGURES}


def artifact_table(root: Path) -> dict:
    by_enhancer: dict[str, list] = {}
    for r in read_manifest(root):
        by_enhancer.setdefault(r["enhancer"], []).append(r["artifact"])
    return {e: {"samples": len(a),
                "inside": round(float(np.mean([x["inside"] for x in a])), 2),
                "outside": round(float(np.mean([x["outside"] for x in a])), 2)}
            for e, a in by_enhancer.items()}


def _pct(figure: dict) -> str:
    return "   —  " if figure["mean"] is None else f"{100 * figure['mean']:6.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/sp", help="a generated (simulated) dataset")
    parser.add_argument("--work", default="runs/artifacts", help="datasets and runs go here")
    parser.add_argument("--train-scenes", type=int, default=32)
    parser.add_argument("--val-samples", type=int, default=150)
    parser.add_argument("--size", type=int, nargs=2, default=[96, 128], metavar=("H", "W"))
    parser.add_argument("--epochs", type=int, default=6)
    parser.add_argument("--finetune-epochs", type=int, default=3)
    parser.add_argument("--batch-size", type=int, default=16)
    parser.add_argument("--inpainters", nargs="+", default=["telea", "ns"],
                        choices=["telea", "ns"], help="the first one trains (b)-(d)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(REPO / "benchmarks" / "results" /
                                             "artifacts.json"))
    args = parser.parse_args()
    start = time.perf_counter()
    work = Path(args.work)
    clean = clean_subset(Path(args.data), work / "clean", args.train_scenes, args.val_samples)
    n_clean = {s: len(SPDataset(clean, s)) for s in ("train", "val")}
    print(f"clean subset: {n_clean['train']} train / {n_clean['val']} val samples", flush=True)

    artifacts, filters = {}, {}
    for name in args.inpainters:
        root = work / f"inpainted-{name}"
        shutil.rmtree(root, ignore_errors=True)
        t0 = time.perf_counter()
        config = InpaintConfig(seed=args.seed, inpainter=name, targets_per_image=0,
                               enhance=["none", "noise-denoise", "img2img"], splits=["train"])
        filters[name] = build_dataset(root, config, from_sim=clean, workers=args.workers,
                                      progress=False)
        artifacts[name] = artifact_table(root)
        print(f"  inpainted with {name} in {time.perf_counter() - t0:.0f} s: {filters[name]}",
              flush=True)
    main_root = work / f"inpainted-{args.inpainters[0]}"
    raw = work / "train-b"
    enhanced = work / "train-c"
    link_subset(main_root, raw, lambda r: r["enhancer"] == "none")
    link_subset(main_root, enhanced, lambda r: r["enhancer"] != "none")

    runs = work / "runs"
    e = args.epochs
    ckpt = {"a": run_training(train_config(args, clean, runs / "a", e)),
            "b": run_training(train_config(args, raw, runs / "b", 2 * e)),
            "c": run_training(train_config(args, enhanced, runs / "c", e))}
    ckpt["d"] = run_training(train_config(args, clean, runs / "d", args.finetune_epochs,
                                          init=str(ckpt["c"])))
    labels = {"a": "clean sim", "b": "inpainted", "c": "inpainted + enhanced",
              "d": "inpainted + enhanced -> clean sim"}
    rows = {k: {"train": labels[k], **score(ckpt[k], clean)} for k in "abcd"}

    print(f"\nclean val: {n_clean['val']} samples; {args.size[0]}x{args.size[1]} input\n")
    print(f"{'':4s}{'trained on':36s}" + "".join(f"{f:>8s}" for f in FIGURES))
    for k, row in rows.items():
        print(f"({k}) {row['train']:36s}" + "".join(f"  {_pct(row[f])}" for f in FIGURES))
    print("\nartifacts: mean |image - true object-free render| (0-255)")
    for name, table in artifacts.items():
        for enhancer, a in table.items():
            print(f"  {name:6s} {enhancer:14s} inside {a['inside']:6.2f}  outside "
                  f"{a['outside']:6.2f}  ({a['samples']} samples)")
    for name, f in filters.items():
        print(f"  filter ({name}): discarded {f['discarded']} of {f['inpainted']}; caught "
              f"{f.get('caught', 0)} of {f.get('truly_failed', 0)} true failures, "
              f"{f.get('false_alarms', 0)} false alarms")
    seconds = time.perf_counter() - start
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "benchmark": "artifacts", "machine": machine_info(), "args": {**vars(args), "out": os.path.relpath(args.out, REPO)},
        "command": "python benchmarks/artifacts.py " + " ".join(sys.argv[1:]),
        "samples": {"clean_train": n_clean["train"], "val": n_clean["val"],
                    "inpainted_train": len(read_manifest(raw)),
                    "enhanced_train": len(read_manifest(enhanced))},
        "figures": rows, "artifacts": artifacts, "filter": filters,
        "seconds": round(seconds, 1)}, indent=2) + "\n")
    print(f"\nwrote {out} ({seconds / 60:.1f} min)")


if __name__ == "__main__":
    main()
