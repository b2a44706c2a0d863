"""Build (or finish) an inpainted dataset: run `pipeline.process_image` for every source
image without a part, as tasks on an `Executor` (local processes or Ray), then rebuild
the manifest. The unit of
completion is one source image (its part is written last), so running the same command
again after a crash or a kill finishes the job; other options on the same root are refused.

Jobs group source images (all views of one scene share a renderer; photos go
`PHOTOS_PER_JOB` at a time, each job sent only its images' annotations).
"""

import hashlib
import json
import logging
from pathlib import Path

from tqdm import tqdm

from sp_drake.data.format import part_path, read_info, read_parts, write_info, write_manifest
from sp_drake.data.inpaint.config import InpaintConfig
from sp_drake.data.inpaint.detectors import CocoAnnotations, LabelDetector, PassThroughSegmenter
from sp_drake.data.inpaint.enhancers import make_enhancer
from sp_drake.data.inpaint.inpainters import make_inpainter
from sp_drake.data.inpaint.pipeline import Stages, process_image, record_failed_source
from sp_drake.data.inpaint.sources import PhotoLoader, SimLoader, list_photos, list_sim_views
from sp_drake.errors import ConfigError, DatasetError
from sp_drake.executor import Executor, TaskCost, run_tasks

log = logging.getLogger(__name__)

PIPELINE = "sp_drake.data.inpaint"
PHOTOS_PER_JOB = 16


def _stages(config: InpaintConfig, detector, segmenter) -> Stages:
    return Stages(detector=detector, segmenter=segmenter or PassThroughSegmenter(),
                  inpainter=make_inpainter(config.inpainter, weights=config.inpaint_weights,
                                           radius=config.inpaint_radius),
                  enhancers=[make_enhancer(e, weights=config.enhance_weights)
                             for e in config.enhance])


# A job's images (a scene's views share its renderer): one core, the renderer and images.
JOB_COST = TaskCost(cpus=1, memory_mb=1500)


def _run_job(_, job) -> list[tuple[str, int]]:
    """Process one group of sources; (status, samples) per source."""
    config, root, mode, where, detector, segmenter, items = job
    stages = _stages(config, detector, segmenter)
    loader = SimLoader(where, items[0][1].scene_id) if mode == "sim" else PhotoLoader(where)
    parts = [process_image(loader, source, index, config, stages, root)
             for index, source in items]
    return [(p["status"], len(p["samples"])) for p in parts]


def _fingerprint(sources) -> str:
    return hashlib.sha256("\n".join(s.key for s in sources).encode()).hexdigest()[:16]


def _check_or_write_info(root: Path, wanted: dict) -> None:
    wanted = json.loads(json.dumps(wanted))
    if (root / "dataset.json").exists():
        if read_info(root, for_writing=True)["config"] != wanted:
            raise DatasetError(f"{root} holds a dataset built from other sources or options; "
                               "resume with the same command or choose a new --out")
    else:
        root.mkdir(parents=True, exist_ok=True)
        write_info(root, wanted)


def build_dataset(root, config: InpaintConfig, *, images=None, annotations=None,
                  from_sim=None, detector=None, segmenter=None, workers: int = 1,
                  executor: Executor | None = None, progress: bool = True) -> dict:
    """Build the dataset at `root` from a photo folder (`images`, objects from a COCO
    `annotations` file or a `detector` of your own) or from a simulated dataset
    (`from_sim`); returns `summary(root)`, on `executor` (default: `workers` local
    processes). A `detector` or `segmenter` of your own goes to the worker processes, so
    with more than one worker it must pickle."""
    root = Path(root)
    config.check()
    executor = (executor or Executor(workers=workers)).check()
    if (images is None) == (from_sim is None):
        raise ConfigError("give either a photo folder (--images) or a simulated dataset "
                          "(--from-sim)")
    if from_sim is not None:
        if annotations or detector:
            raise ConfigError("--from-sim takes its detections from the render labels; "
                              "--annotations is for photos")
        mode, where, detector = "sim", Path(from_sim), LabelDetector()
        sources = list_sim_views(where, config.splits)
    else:
        if annotations and detector:
            raise ConfigError("give either --annotations or a detector, not both")
        if annotations:
            detector = CocoAnnotations.load(annotations)
        if detector is None:
            raise ConfigError("photos need their objects: pass --annotations COCO.json (no "
                              "detector weights ship offline; a Detector plugs in from Python)")
        mode, where = "photos", Path(images)
        sources = list_photos(where, seed=config.seed, val_fraction=config.val_fraction)
    _check_or_write_info(root, {
        "pipeline": PIPELINE, "options": config.as_dict(), "mode": mode,
        "source": str(where.resolve()),
        "annotations": str(Path(annotations).resolve()) if annotations else "",
        "detector": detector.name, "sources": len(sources),
        "sources_sha256": _fingerprint(sources)})

    todo = [(i, s) for i, s in enumerate(sources) if not part_path(root, i).is_file()]
    groups: dict = {}
    for i, s in todo:
        key = s.scene_id if mode == "sim" else i // PHOTOS_PER_JOB
        groups.setdefault(key, []).append((i, s))
    jobs = [(config, str(root), mode, str(where),
             detector.subset([s.path for _, s in items])
             if isinstance(detector, CocoAnnotations) else detector, segmenter, items)
            for items in groups.values()]
    bar = tqdm(total=len(sources), initial=len(sources) - len(todo), unit="image",
               desc="inpainting", disable=not progress)

    def lost(job, reason: str) -> None:
        for index, source in job[-1]:
            record_failed_source(source, index, root, f"task failed: {reason}")
        bar.update(len(job[-1]))

    for _, results in run_tasks(_run_job, jobs, executor=executor, on_failure=lost,
                                cost=JOB_COST):
        bar.update(len(results))
        bar.set_postfix(samples=sum(n for _, n in results))
    bar.close()
    parts = sorted(read_parts(root), key=lambda p: p["scene_id"])
    write_manifest(root, [r for p in parts for r in p["samples"]])
    return summary(root)


def summary(root) -> dict:
    """Counts over the whole build: sources by status, samples, and the filter's record;
    in sim also its check against the truth (a removal "truly failed" when over half of a
    removed object still shows in the inpainting)."""
    parts = read_parts(root)
    checks = [c for p in parts for c in p.get("filter", [])]
    out = {"sources": len(parts),
           **{s: sum(p["status"] == s for p in parts) for s in ("ok", "skipped", "failed")},
           "samples": sum(len(p["samples"]) for p in parts),
           "inpainted": len(checks), "discarded": sum(not c["passed"] for c in checks)}
    if any("truly_failed" in c for c in checks):
        bad = [c for c in checks if c["truly_failed"]]
        out.update(truly_failed=len(bad), caught=sum(not c["passed"] for c in bad),
                   false_alarms=sum(not c["passed"] and not c["truly_failed"]
                                    for c in checks))
    return out
