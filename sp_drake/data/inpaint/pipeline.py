"""One source image through steps B-E, a pure function of (config, image): detect and
segment, sample a target category and 1-4 distractors of other categories, inpaint them
away, filter, enhance, and write the samples and then (last) the image's part.

A target category is eligible only if none of its instances is too large to inpaint
(otherwise an instance would stay visible in the "object-free" image); distractors come
from the inpaintable instances of the other categories.
"""

import logging
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform

from sp_drake.data.format import sample_files, scene_dir, write_part, write_sample_files
from sp_drake.data.inpaint.config import InpaintConfig
from sp_drake.data.inpaint.detectors import Detection, Detector, Segmenter
from sp_drake.data.inpaint.enhancers import Enhancer
from sp_drake.data.inpaint.filter import check_removal, redetector, remaining_fraction
from sp_drake.data.inpaint.inpainters import Inpainter, dilate, too_large
from sp_drake.data.inpaint.sources import LoadedImage, SourceImage, key_seed
from sp_drake.errors import SPError
from sp_drake.sim.truth.ground_truth import ground_truth
from sp_drake.vocabulary import OBJECT_CATEGORIES, valid_receptacles

log = logging.getLogger(__name__)

TRULY_FAILED = 0.5  # sim truth: a removal failed if over half the object still shows


@dataclass
class Stages:
    detector: Detector
    segmenter: Segmenter
    inpainter: Inpainter
    enhancers: list[Enhancer]


def eligible_targets(objects: list[Detection], max_fraction: float) -> list[str]:
    """Categories seen whose every instance is small enough to inpaint, in vocabulary order."""
    seen = {d.category for d in objects}
    blocked = {d.category for d in objects if too_large(d.mask, max_fraction)}
    return [c for c in OBJECT_CATEGORIES if c in seen - blocked]


def sample_targets(eligible: list[str], count: int, rng: np.random.Generator) -> list[str]:
    """`count` distinct target categories (all when count is 0 or exceeds the choice)."""
    if count == 0 or count >= len(eligible):
        return list(eligible)
    return [eligible[i] for i in sorted(rng.choice(len(eligible), count, replace=False))]


def sample_distractors(objects: list[Detection], target: str, rng: np.random.Generator,
                       low: int = 1, high: int = 4, max_fraction: float = 1.0
                       ) -> list[Detection]:
    """Between `low` and `high` (uniform) instances of categories other than `target`,
    only from inpaintable ones; all of them when fewer are available."""
    pool = [d for d in objects if d.category != target and not too_large(d.mask, max_fraction)]
    n = min(int(rng.integers(low, high + 1)), len(pool))
    return [pool[i] for i in sorted(rng.choice(len(pool), n, replace=False))]


def _paint(detections: list[Detection], shape) -> np.ndarray:
    out = np.zeros(shape, np.int32)
    for d in detections:
        out[d.mask] = d.instance_id
    return out


def _maps(image: LoadedImage, category: str, target: list[Detection],
          receptacles: list[Detection], free) -> dict[str, np.ndarray]:
    """The sample's maps: from the true object-free render in sim; for photos, target and
    receptacle masks from the detections and no labels, depth or upward surfaces."""
    shape = image.rgb.shape[:2]
    if free is not None:
        truth = ground_truth(category, image.labels, free.labels, free.depth,
                             image.intrinsics, RigidTransform(image.X_WC))
        return {"labels": free.labels, "depth": free.depth, "target": _paint(target, shape),
                "receptacles": truth.receptacles, "surfaces": truth.surfaces}
    valid = set(valid_receptacles(category))
    return {"labels": np.zeros(shape, np.int32), "depth": image.depth,
            "target": _paint(target, shape),
            "receptacles": _paint([d for d in receptacles if d.category in valid], shape),
            "surfaces": np.zeros(shape, np.int32)}


def _artifact(image: np.ndarray, free_rgb: np.ndarray, mask: np.ndarray) -> dict:
    """Mean absolute difference (0-255, over channels) to the true object-free render,
    inside and outside the inpainting mask."""
    diff = np.abs(image.astype(np.int16) - free_rgb.astype(np.int16)).mean(-1)
    return {"inside": round(float(diff[mask].mean()), 3) if mask.any() else None,
            "outside": round(float(diff[~mask].mean()), 3) if (~mask).any() else None}


def process_image(loader, source: SourceImage, index: int, config: InpaintConfig,
                  stages: Stages, root) -> dict:
    """Load source image `index` (`loader.load(source)`), write all its samples and then its
    part; returns the part. A source that cannot be read or processed is recorded as
    failed, not raised."""
    root = Path(root)
    part = _new_part(source, index)
    shutil.rmtree(scene_dir(root, index), ignore_errors=True)  # an interrupted run's leftovers
    try:
        _process(loader.load(source), index, config, stages, root, part)
    except (SPError, RuntimeError) as e:
        log.warning("source %s failed and is skipped: %s", source.key, e)
        return record_failed_source(source, index, root, f"{type(e).__name__}: {e}")
    write_part(root, index, part)
    return part


def _new_part(source: SourceImage, index: int) -> dict:
    return {"scene_id": index, "source": source.key, "split": source.split, "status": "ok",
            "error": "", "samples": [], "filter": []}


def record_failed_source(source: SourceImage, index: int, root, reason: str) -> dict:
    """Write source image `index` as failed (no samples) with `reason`; returns its part."""
    shutil.rmtree(scene_dir(Path(root), index), ignore_errors=True)
    part = {**_new_part(source, index), "status": "failed", "error": reason}
    write_part(Path(root), index, part)
    return part


def _process(image: LoadedImage, index, config, stages: Stages, root, part) -> None:
    rgb, source = image.rgb, image.source
    detections = stages.segmenter.segment(rgb, stages.detector.detect(rgb, image))
    objects = [d for d in detections if d.is_object]
    receptacles = [d for d in detections if not d.is_object]
    rng = np.random.default_rng(key_seed(config.seed, source.key))
    eligible = eligible_targets(objects, config.max_mask_fraction)
    if not eligible:
        part.update(status="skipped", error="no inpaintable object of our categories"
                    if objects else "no object of our categories detected")
        return
    low, high = config.distractors
    for category in sample_targets(eligible, config.targets_per_image, rng):
        target = [d for d in objects if d.category == category]
        distractors = sample_distractors(objects, category, rng, low, high,
                                         config.max_mask_fraction)
        removed = target + distractors
        mask = dilate(np.logical_or.reduce([d.mask for d in removed]), config.dilate)
        inpainted = stages.inpainter.inpaint(rgb, mask, rng)
        again = (stages.detector if stages.detector.sees_pixels
                 else redetector(config.redetector, rgb, removed, config.feature_similarity))
        result = check_removal(removed, again.detect(inpainted, image), config.iou_threshold)
        free = image.render_free([d.instance_id for d in removed]) if image.render_free \
            else None
        check = {"category": category, "passed": result.passed, "worst_iou": result.worst_iou}
        if getattr(again, "scores", None):  # the feature matcher's evidence, to calibrate it:
            # per level, the most alike of the removed instances
            check["similarity"] = np.max(list(again.scores.values()), axis=0).tolist()
        if free is not None:
            check["truly_failed"] = any(
                remaining_fraction(inpainted, rgb, free.rgb, d.mask) > TRULY_FAILED
                for d in removed)
        part["filter"].append(check)
        if not result.passed:
            continue
        maps = _maps(image, category, target, receptacles, free)
        for enhancer in stages.enhancers:
            enhanced = enhancer.enhance(inpainted, rng)
            part["samples"].append(_write_sample(
                root, index, image, category, enhanced, maps, stages, enhancer, target,
                distractors, result, _artifact(enhanced, free.rgb, mask) if free else None))


def _write_sample(root, index, image: LoadedImage, category, rgb, maps, stages, enhancer,
                  target, distractors, result, artifact) -> dict:
    source = image.source
    sample_id = f"{index:06d}-{category.replace(' ', '_')}-{enhancer.name}"
    files = sample_files(index, sample_id)
    write_sample_files(root, files, {"rgb": rgb, **maps})
    k = image.intrinsics
    provenance = ({"kind": "sim", "image": source.key, "scene_id": source.scene_id,
                   "view_index": source.view_index, "samples": list(source.samples)}
                  if image.render_free else {"kind": "photo", "image": source.path})
    record = {
        "id": sample_id, "scene_id": index, "split": source.split, "view_kind": "inpainted",
        "category": category, "category_id": OBJECT_CATEGORIES.index(category),
        "files": files, "width": k.width, "height": k.height,
        "has_labels": image.labels is not None, "camera_effects": None,
        "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
        "X_WC": np.asarray(image.X_WC).tolist(),
        "target_instances": sorted(int(i) for i in np.unique(maps["target"]) if i),
        "target_pixels": int((maps["target"] > 0).sum()),
        "surface_pixels": int((maps["surfaces"] > 0).sum()),
        "source": provenance, "detector": stages.detector.name,
        "segmenter": stages.segmenter.name, "inpainter": stages.inpainter.name,
        "enhancer": enhancer.name,
        "removed": [{"instance_id": d.instance_id, "category": d.category, "role": role,
                     "pixels": int(d.mask.sum())}
                    for role, ds in (("target", target), ("distractor", distractors))
                    for d in ds],
        "filter_worst_iou": result.worst_iou,
    }
    if artifact is not None:
        record["artifact"] = artifact
    return record
