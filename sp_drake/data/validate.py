"""Check a dataset end to end: every sample's files present and well-formed, instance ids
consistent with the labels, camera effects recorded where the config applies them, and
the manifest in sync with the scene parts."""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sp_drake.data.camera_effects import CameraEffects
from sp_drake.data.format import (SUFFIX, read_info, read_manifest, read_parts, read_sample,
                                  scene_dir)
from sp_drake.errors import DatasetError
from sp_drake.sim.truth.labels import category_mask
from sp_drake.vocabulary import valid_receptacles


@dataclass(frozen=True)
class Problem:
    sample_id: str  # or "scene NNNNNN" / "manifest"
    message: str


def _check_record(root: Path, record: dict, effect_splits: set[str] | None) -> list[str]:
    """The record's own fields: its camera effects and its scene file."""
    issues = []
    effects = record["camera_effects"]
    if effects is not None:
        try:
            CameraEffects.from_dict(effects)
        except DatasetError as e:
            issues.append(str(e))
    if effect_splits is not None and (effects is not None) != (record["split"] in effect_splits):
        issues.append(f"camera_effects is {'set' if effects else 'null'} on a {record['split']}"
                      f" sample; the config applies them to {sorted(effect_splits)}")
    if "scene_file" in record:
        path = (root / record["scene_file"]).resolve()
        if root.resolve() not in path.parents or not path.is_file():
            issues.append(f"scene file {record['scene_file']} is missing or outside {root}")
    return issues


def _check_sample(root: Path, record: dict) -> list[str]:
    try:
        s = read_sample(root, record)
    except DatasetError as e:
        return [str(e)]
    issues = []
    targets = sorted(int(i) for i in np.unique(s.target) if i)
    if targets != record["target_instances"]:
        issues.append(f"target ids {targets} differ from the manifest's "
                      f"{record['target_instances']}")
    if int((s.target > 0).sum()) != record["target_pixels"]:
        issues.append("target pixel count differs from the manifest")
    if not record.get("has_labels", True):
        return issues  # imported records: ids are 1..K, no render labels to check against
    if s.target.any() and not category_mask(s.target, [record["category"]])[s.target > 0].all():
        issues.append(f"target holds instances that are not {record['category']}")
    rec = s.receptacles > 0
    if (s.receptacles[rec] != s.labels[rec]).any():
        issues.append("receptacle ids disagree with the label image")
    if rec.any() and not category_mask(s.receptacles, valid_receptacles(record["category"]))[
            rec].all():
        issues.append("receptacle map holds a receptacle not valid for the category")
    surf = s.surfaces > 0
    if (s.surfaces[surf] != s.receptacles[surf]).any():
        issues.append("surface pixels outside their receptacle instance")
    return issues


def validate_dataset(root, *, progress=None) -> list[Problem]:
    """All problems found, by sample id; an empty list means the dataset is sound."""
    root = Path(root)
    effects = read_info(root)["config"].get("camera_effects")
    effect_splits = None if not isinstance(effects, dict) else (
        set(effects.get("splits", [])) if effects.get("enabled") else set())
    problems: list[Problem] = []
    parts = read_parts(root)
    from_parts = {r["id"]: r for p in parts for r in p["samples"]}
    try:
        manifest = read_manifest(root)
    except DatasetError as e:
        return [Problem("manifest", str(e))]
    ids = [r["id"] for r in manifest]
    if len(set(ids)) != len(ids):
        problems.append(Problem("manifest", "duplicate sample ids"))
    in_manifest = {r["id"]: r for r in manifest}
    for sid in sorted(set(from_parts) - set(in_manifest)):
        problems.append(Problem(sid, "in a scene part but not in manifest.jsonl"))
    for sid in sorted(set(in_manifest) - set(from_parts)):
        problems.append(Problem(sid, "in manifest.jsonl but in no scene part"))
    for sid, r in in_manifest.items():
        if sid in from_parts and json.dumps(r, sort_keys=True) != json.dumps(
                from_parts[sid], sort_keys=True):
            problems.append(Problem(sid, "manifest record differs from its scene part"))
    done = {p["scene_id"] for p in parts}
    for d in sorted((root / "samples").glob("*/*")):
        if d.is_dir() and (not d.name.isdigit() or int(d.name) not in done):
            problems.append(Problem(f"scene {d.name}", "files of an unfinished scene "
                                    "(run generate again to finish it)"))
    iterable = manifest if progress is None else progress(manifest)
    for record in iterable:
        for message in (_check_record(root, record, effect_splits)
                        + _check_sample(root, record)):
            problems.append(Problem(record["id"], message))
    known = {f"{r['id']}{suffix}" for r in manifest for suffix in SUFFIX.values()}
    for p in parts:
        d = scene_dir(root, p["scene_id"])
        for f in d.glob("*") if d.is_dir() else ():
            if f.name != "scene.yaml" and f.name not in known:
                problems.append(Problem(f"scene {p['scene_id']:06d}", f"stray file {f.name}"))
    return problems
