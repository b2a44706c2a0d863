"""The paper's two training stages, measured on one val split at a small scale: a model
trained on clean renders only, one on inpainted + enhanced renders only (the paper's
web-image recipe, `inpaint build --from-sim`), and the two-stage model (pretrained on the
inpainted set, fine-tuned on the clean one); the clean-only model trained for the same
extra steps is the fair partner of the two-stage one. Every model starts from the shipped
recipe (`models/sp_default/train.yaml`) and is scored on the clean dataset's val split with
a peak fraction of 0.9 (`scripts/peak_fraction_sweep.py`; the placer's decoding when the
model card's table was made) and 0 (the map as it is).

    .venv/bin/python scripts/two_stage_table.py --data data/sp_rich --scenes 30 \
        --steps 400 --finetune-steps 200 --out runs/two_stage

Both training sets come from the same first `--scenes` train scenes of `--data`: the clean
set is their views as rendered (objects removed in the simulator), the inpainted set those
views re-rendered with their objects, which the pipeline then removes. Each step of the
way is skipped when its output is there, so the same command finishes an interrupted run.
"""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import yaml

from sp_drake.data.format import read_manifest, scene_dir, write_manifest
from sp_drake.files import atomic_write_text

REPO = Path(__file__).resolve().parent.parent
SHIPPED_RECIPE = REPO / "models" / "sp_default" / "train.yaml"
SWEEP = REPO / "scripts" / "peak_fraction_sweep.py"


def dataset_view(out: Path, info_from: Path, sources: dict[Path, list[dict]]) -> None:
    """A dataset root at `out` made of other datasets' records, keyed by source root. The
    first source's files keep their paths, with the rest of its scene folders (scene.yaml:
    what `--from-sim` reads); each other source's go under a folder of their own. Files are
    hard links (a dataset refuses paths that lead outside its root, so no symlinks)."""
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "dataset.json", (info_from / "dataset.json").read_text())
    records = []
    for i, (root, recs) in enumerate(sources.items()):
        prefix = "" if i == 0 else f"source{i}/"
        files = {f for r in recs for f in r["files"].values()}
        if i == 0:
            files |= {str(f.relative_to(root)) for s in {r["scene_id"] for r in recs}
                      for f in scene_dir(root, s).iterdir() if f.is_file()}
        for f in files:
            link = out / f"{prefix}{f}"
            if not link.exists():
                link.parent.mkdir(parents=True, exist_ok=True)
                os.link(Path(root) / f, link)
        records += [{**r, "files": {k: f"{prefix}{v}" for k, v in r["files"].items()}}
                    for r in recs]
    write_manifest(out, records)


def run(cmd: list[str]) -> None:
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def train(name: str, data: Path, steps: int, out: Path, *, init: Path | None = None,
          lr: float, warmup: int) -> Path:
    """One training run of the shipped recipe, its epochs set so that it takes about
    `steps` steps on `data`; returns its best model."""
    run_dir = out / "runs" / name
    if (run_dir / "best").exists() and (run_dir / "done").exists():
        return run_dir / "best"
    recipe = yaml.safe_load(SHIPPED_RECIPE.read_text())
    n_train = sum(r["split"] == "train" for r in read_manifest(data))
    per_epoch = n_train // recipe["batch_size"]
    recipe.update(data=str(data), out=str(run_dir), epochs=max(1, round(steps / per_epoch)),
                  lr=lr, warmup_steps=warmup, init=str(init) if init else "")
    config = out / "configs" / f"{name}.yaml"
    config.parent.mkdir(parents=True, exist_ok=True)
    config.write_text(yaml.safe_dump(recipe))
    print(f"{name}: {n_train} train samples, {recipe['epochs']} epochs of {per_epoch} steps")
    run([sys.executable, "-m", "sp_drake.cli", "train", "--config", str(config), "--quiet"]
        + (["--resume"] if run_dir.exists() else []))
    (run_dir / "done").write_text("")
    return run_dir / "best"


def score(name: str, model: Path, data: Path, every: int, out: Path) -> dict:
    path = out / "scores" / f"{name}.json"
    if not path.exists():
        run([sys.executable, str(SWEEP), "--data", str(data), "--split", "val",
             "--checkpoint", str(model), "--fractions", "0", "0.9", "--every", str(every),
             "--out", str(path)])
    return json.loads(path.read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a generated dataset")
    parser.add_argument("--scenes", type=int, default=30, help="train scenes used")
    parser.add_argument("--steps", type=int, default=400, help="steps of a first stage")
    parser.add_argument("--finetune-steps", type=int, default=200)
    parser.add_argument("--every", type=int, default=6, help="score every N-th val sample")
    parser.add_argument("--workers", type=int, default=1, help="inpaint build workers")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()

    records = read_manifest(args.data)
    scenes = sorted({r["scene_id"] for r in records if r["split"] == "train"})[:args.scenes]
    chosen = set(scenes)
    train_recs = [r for r in records if r["split"] == "train" and r["scene_id"] in chosen]
    val_recs = [r for r in records if r["split"] == "val"]
    clean = args.out / "clean"
    dataset_view(clean, args.data, {args.data: train_recs + val_recs})
    build = args.out / "inpainted_build"
    run([sys.executable, "-m", "sp_drake.cli", "inpaint", "build", "--from-sim", str(clean),
         "--splits", "train", "--out", str(build), "--workers", str(args.workers),
         "--quiet"])
    inpainted = args.out / "inpainted"
    dataset_view(inpainted, clean, {build: read_manifest(build), args.data: val_recs})

    first = dict(lr=1e-3, warmup=min(200, args.steps // 4))
    second = dict(lr=3e-4, warmup=min(50, args.finetune_steps // 4))
    clean_only = train("clean", clean, args.steps, args.out, **first)
    inpainted_only = train("inpainted", inpainted, args.steps, args.out, **first)
    models = {
        "clean only": clean_only,
        "clean only, + fine-tune steps on clean": train(
            "clean_more", clean, args.finetune_steps, args.out, init=clean_only, **second),
        "inpainted only": inpainted_only,
        "two-stage: inpainted, then clean": train(
            "two_stage", clean, args.finetune_steps, args.out, init=inpainted_only, **second),
    }
    rows = []
    for name, model in models.items():
        result = score(Path(model).parent.name, model, args.data, args.every, args.out)
        raw, peaks = result["rows"]
        rows.append({"model": name, "TrP": peaks["TrP"], "RSP": peaks["RSP"],
                     "RSR": peaks["RSR"], "target recall": peaks["target recall"],
                     "TrP (map as it is)": raw["TrP"], "images": peaks["images"]})
    table = {"data": str(args.data), "scenes": scenes, "steps": args.steps,
             "finetune_steps": args.finetune_steps, "train_samples": {
                 "clean": len(train_recs), "inpainted": len(read_manifest(build))},
             "rows": rows}
    atomic_write_text(args.out / "two_stage.json", json.dumps(table, indent=2) + "\n")
    print("| model | TrP | RSP | RSR | target recall | TrP, map as it is |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['model']} | {r['TrP']} | {r['RSP']} | {r['RSR']} | "
              f"{r['target recall']} | {r['TrP (map as it is)']} |")


if __name__ == "__main__":
    main()
