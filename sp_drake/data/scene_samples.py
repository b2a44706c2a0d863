"""The unit of dataset work: every sample of one scene, a pure function of
(config, scene id). Any executor can run it; it writes the scene's files, then its part.
"""

import logging
import shutil
from pathlib import Path

import numpy as np

from sp_drake.data.camera_effects import applies, camera_effects
from sp_drake.data.config import DatasetConfig
from sp_drake.data.format import (sample_files, scene_dir, scene_file, write_part,
                                  write_sample_files)
from sp_drake.data.viewpoints import coverage, object_candidates, random_viewpoints
from sp_drake.errors import SPError
from sp_drake.sim.truth.ground_truth import ground_truth
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.house_sampler import sample_house
from sp_drake.sim.scene.house_spec import HOUSE
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_spec import ROOM_TYPES, save_scene
from sp_drake.vocabulary import OBJECT_CATEGORIES

logger = logging.getLogger(__name__)


def split_of(config: DatasetConfig, scene_id: int) -> str:
    """Scenes are split (not samples): a seeded permutation cut at the configured fractions."""
    order = np.random.default_rng([config.seed, 7]).permutation(config.scenes)
    position = int(np.flatnonzero(order == scene_id)[0])
    cut = 0.0
    for split in ("train", "val", "test"):
        cut += config.splits.get(split, 0.0) * config.scenes
        if position < round(cut):
            return split
    return "train"


def scene_seed(config: DatasetConfig, scene_id: int) -> int:
    return int(np.random.SeedSequence([config.seed, scene_id]).generate_state(1)[0])


def effects_rng(config: DatasetConfig, scene_id: int, view_index: int,
                category: str) -> np.random.Generator:
    """The camera effects' own stream per sample, apart from the view sampling's, so
    turning effects on or off leaves the views (and a resumed scene) the same."""
    return np.random.default_rng(
        [config.seed, scene_id, 2, view_index, OBJECT_CATEGORIES.index(category)])


def _views(renderer: SceneRenderer, scene, config: DatasetConfig, rng) -> list:
    """Kept "looking at object" views (coverage-filtered), then the random views."""
    v = config.views
    labels_of = renderer.station.scene.labels
    views = []
    for obj in scene.objects:
        kept = 0
        wanted = v.views_per_category.get(obj.category, v.views_per_object)
        tries = v.candidates_per_object * max(1, -(-wanted // max(1, v.views_per_object)))
        for candidate in object_candidates(scene, obj, v, rng)[:tries]:
            if kept >= wanted:
                break
            if coverage(renderer.render_labels(candidate.X_WC), labels_of[obj.name]) \
                    >= v.min_coverage:
                views.append(candidate)
                kept += 1
    return views + random_viewpoints(scene, v, v.random_views_per_scene, rng)


def _new_part(config: DatasetConfig, scene_id: int) -> dict:
    return {"scene_id": scene_id, "scene_seed": scene_seed(config, scene_id),
            "room_type": (HOUSE if config.house_rooms
                          else ROOM_TYPES[scene_id % len(ROOM_TYPES)]),
            "split": split_of(config, scene_id), "status": "ok", "error": "", "samples": [],
            "dropped_train_samples": 0}


def generate_scene(config: DatasetConfig, scene_id: int, root) -> dict:
    """Render and write every sample of scene `scene_id`; returns the scene's part (also
    written to disk, last). A scene that cannot be laid out or rendered is recorded as
    failed, not raised."""
    root = Path(root)
    part = _new_part(config, scene_id)
    seed, room_type = part["scene_seed"], part["room_type"]
    out = scene_dir(root, scene_id)
    shutil.rmtree(out, ignore_errors=True)  # leftovers of an interrupted run
    try:
        part["samples"], part["dropped_train_samples"] = _render_scene(
            config, scene_id, seed, room_type, part["split"], root)
    except (SPError, RuntimeError) as e:
        logger.warning("scene %d (seed %d) failed and is skipped: %s", scene_id, seed, e)
        return record_failed_scene(config, scene_id, root, f"{type(e).__name__}: {e}")
    write_part(root, scene_id, part)
    return part


def record_failed_scene(config: DatasetConfig, scene_id: int, root, reason: str) -> dict:
    """Write scene `scene_id` as failed (no samples) with `reason`; returns its part."""
    shutil.rmtree(scene_dir(Path(root), scene_id), ignore_errors=True)
    part = {**_new_part(config, scene_id), "status": "failed", "error": reason}
    write_part(Path(root), scene_id, part)
    return part


def _render_scene(config, scene_id, seed, room_type, split, root) -> tuple[list[dict], int]:
    """The records of a scene's samples, and how many train samples had too little target."""
    scene = (sample_house(seed, config.house_rooms) if config.house_rooms
             else sample_scene(seed, room_type))
    save_scene(scene, Path(root) / scene_file(scene_id))  # geometry, materials and lights
    renderer = SceneRenderer(scene, camera=config.camera)
    handles = renderer.station.scene
    rng = np.random.default_rng([config.seed, scene_id, 1])
    categories = sorted({o.category for o in scene.objects})
    records, dropped = [], 0
    for index, view in enumerate(_views(renderer, scene, config, rng)):
        frame = renderer.render(view.X_WC)
        for category in categories:
            hidden = handles.names_of(category)
            shown = np.isin(frame.labels, [handles.labels[n] for n in hidden]).mean()
            if view.kind == "object" and not shown:
                continue  # looking views keep the categories they show; random keep all
            if split == "train" and shown < config.train_min_target_fraction:
                dropped += 1  # the target pixels are where the instances show
                continue
            free = renderer.render(view.X_WC, hidden=hidden)
            truth = ground_truth(category, frame.labels, free.labels, free.depth,
                                 free.intrinsics, view.X_WC)
            sample_id = f"{scene_id:06d}-{index:03d}-{category.replace(' ', '_')}"
            files = sample_files(scene_id, sample_id)
            rgb, effects = free.rgb, None
            if applies(config.camera_effects, split):
                rgb, effects = camera_effects(free.rgb, config.camera_effects,
                                              effects_rng(config, scene_id, index, category))
            write_sample_files(root, files, {
                "rgb": rgb, "depth": free.depth, "labels": free.labels,
                "target": truth.target, "receptacles": truth.receptacles,
                "surfaces": truth.surfaces})
            k = free.intrinsics
            records.append({
                "id": sample_id, "scene_id": scene_id, "scene_seed": seed,
                "room_type": room_type, "split": split, "view_kind": view.kind,
                "view_index": index, "looked_at": view.looked_at, "category": category,
                "category_id": OBJECT_CATEGORIES.index(category), "files": files,
                "scene_file": scene_file(scene_id),
                "camera_effects": None if effects is None else effects.as_dict(),
                "width": k.width, "height": k.height,
                "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
                "X_WC": view.X_WC.GetAsMatrix4().tolist(),
                "target_instances": sorted(int(i) for i in np.unique(truth.target) if i),
                "target_pixels": int((truth.target > 0).sum()),
                "surface_pixels": int((truth.surfaces > 0).sum()),
            })
    return records, dropped
