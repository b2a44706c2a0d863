"""Generate a dataset: run `generate_scene` for every scene not yet complete, one task per
scene on an `Executor` (local processes or Ray), then rebuild the manifest. Running the
same command again after a crash or a kill finishes the job: complete scenes (those with
a part) are kept, the rest redone.
"""

import json
import logging
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from sp_drake.data.config import DatasetConfig
from sp_drake.data.format import (part_path, read_info, read_parts, write_info,
                                  write_manifest)
from sp_drake.data.scene_samples import generate_scene, record_failed_scene
from sp_drake.errors import DatasetError
from sp_drake.executor import Executor, TaskCost, run_tasks
from sp_drake.vocabulary import OBJECT_CATEGORIES

logger = logging.getLogger(__name__)


def _check_or_write_info(root: Path, config: DatasetConfig) -> None:
    wanted = json.loads(json.dumps(config.as_dict()))
    if (root / "dataset.json").exists():
        have = read_info(root, for_writing=True)["config"]
        if have != wanted:
            raise DatasetError(f"{root} holds a dataset generated with another config; "
                               "resume with the same options or choose a new --out")
    else:
        root.mkdir(parents=True, exist_ok=True)
        write_info(root, wanted)


def pending_scenes(root: Path, config: DatasetConfig) -> list[int]:
    return [i for i in range(config.scenes) if not part_path(root, i).is_file()]


# A scene's renders: one core, and the VTK scene plus its samples in memory. A process
# keeps about 35 MB of every scene it renders (measured: 6.8 GB after 195 scenes in one
# process), so a worker is replaced after 50 scenes.
SCENE_COST = TaskCost(cpus=1, memory_mb=1500, max_per_worker=50)


def _generate_one(_, job):
    config, scene_id, root = job
    part = generate_scene(config, scene_id, root)
    return part["status"], len(part["samples"])


def generate_dataset(root, config: DatasetConfig, *, workers: int = 1,
                     executor: Executor | None = None, progress: bool = True) -> list[dict]:
    """Generate (or finish) the dataset at `root` on `executor` (default: `workers` local
    processes); returns the manifest records."""
    root = Path(root)
    config.check()
    executor = (executor or Executor(workers=workers)).check()
    _check_or_write_info(root, config)
    todo = pending_scenes(root, config)
    bar = tqdm(total=config.scenes, initial=config.scenes - len(todo), unit="scene",
               desc="generating", disable=not progress)

    def lost(job, reason: str) -> None:
        record_failed_scene(config, job[1], root, f"task failed: {reason}")
        bar.update(1)

    jobs = [(config, i, str(root)) for i in todo]
    for _, (status, n) in run_tasks(_generate_one, jobs, executor=executor, on_failure=lost,
                                    cost=SCENE_COST):
        bar.update(1)
        bar.set_postfix(last=f"{n} samples" if status == "ok" else "failed")
    bar.close()
    return rebuild_manifest(root)


def rebuild_manifest(root) -> list[dict]:
    parts = sorted(read_parts(root), key=lambda p: p["scene_id"])
    failed = [p for p in parts if p["status"] != "ok"]
    for p in failed:
        logger.warning("scene %d skipped: %s", p["scene_id"], p["error"])
    records = [r for p in parts for r in p["samples"]]
    write_manifest(root, records)
    return records


def count_table(records: list[dict]) -> str:
    """Per-category sample counts by split, like the paper's dataset table."""
    counts = Counter((r["category"], r["split"]) for r in records)
    with_target = Counter(r["category"] for r in records if r["target_pixels"] > 0)
    splits = ("train", "val", "test")
    header = f"{'category':14s}" + "".join(f"{s:>8s}" for s in splits) + \
        f"{'total':>8s}{'w/ target':>11s}"
    lines = [header, "-" * len(header)]
    for c in OBJECT_CATEGORIES:
        row = [counts[(c, s)] for s in splits]
        lines.append(f"{c:14s}" + "".join(f"{n:8d}" for n in row) + f"{sum(row):8d}"
                     f"{with_target[c]:11d}")
    totals = [sum(counts[(c, s)] for c in OBJECT_CATEGORIES) for s in splits]
    lines.append("-" * len(header))
    lines.append(f"{'all':14s}" + "".join(f"{n:8d}" for n in totals) + f"{sum(totals):8d}"
                 f"{sum(with_target.values()):11d}")
    scenes = {s: len({r['scene_id'] for r in records if r['split'] == s}) for s in splits}
    lines.append(f"{'scenes':14s}" + "".join(f"{scenes[s]:8d}" for s in splits))
    return "\n".join(lines)
