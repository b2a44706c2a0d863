"""COCO RLE records in the layout of the official seeing-unseen release, both ways.

Export writes ``OUT/<split>/<split>_records.json`` (a list of image records), with the
images and depth beside it::

    {"img_path": "<split>/images/<id>.png", "depth_img_path": "<split>/depth/<id>",
     "height": H, "width": W, "id": <id>, "category": <object>,
     "annotations": [{"object_category": <object>, "segmentation": RLE, "bbox": [x, y, w, h],
                      "area": n, "instance_id": k, "receptacle_mask": [RLE, ...]}],
     "receptacle_masks": [{"instance_id": k, "segmentation": RLE}],
     "surface_masks": [{"instance_id": k, "segmentation": RLE}],
     "camera_effects": {"gain": ..., ...} or null}

RLE is pycocotools' compressed form with ``counts`` as a string. ``depth_img_path`` has no
extension (the official loader appends ``.npy``). The record-level receptacle and surface
masks and the instance ids are this project's extension, so that export then import gives
back exactly the same maps; records without them (the official data) import with ids 1..K
and receptacle masks gathered from the annotations. ``camera_effects`` (the parameters the
image was recorded with, or null) is carried over the same way; records without it import
as clean. Import writes a dataset in this project's format, so `SPDataset` trains on
either.
"""

import json
import re
import shutil
from pathlib import Path

import cv2
import numpy as np
from pycocotools import mask as rle_codec

from sp_drake.data.camera_effects import CameraEffects
from sp_drake.data.format import (read_info, read_manifest, read_sample,
                                  sample_files, write_info, write_manifest, write_part,
                                  write_sample_files)
from sp_drake.errors import DatasetError, SPError
from sp_drake.files import atomic_write_text, write_npy, write_png
from sp_drake.vocabulary import OBJECT_CATEGORIES, check_object_category

SPLITS = ("train", "val", "test")
IMPORT_SCENE_SIZE = 100  # imported records are grouped this many to a "scene" folder
SAFE_ID = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")  # no separators, no leading dot


def encode(mask: np.ndarray) -> dict:
    rle = rle_codec.encode(np.asfortranarray(mask.astype(np.uint8)))
    return {"size": [int(v) for v in rle["size"]], "counts": rle["counts"].decode("ascii")}


def decode(rle: dict) -> np.ndarray:
    counts = rle["counts"]
    return rle_codec.decode({"size": rle["size"],
                             "counts": counts.encode("ascii") if isinstance(counts, str)
                             else counts}).astype(bool)


def _instances(instance_map: np.ndarray) -> list[dict]:
    return [{"instance_id": int(i), "segmentation": encode(instance_map == i)}
            for i in np.unique(instance_map) if i]


def _bbox(mask: np.ndarray) -> list[int]:
    ys, xs = np.nonzero(mask)
    return [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1),
            int(ys.max() - ys.min() + 1)]


def export_coco(root, out) -> dict[str, int]:
    """Write every split of the dataset at `root` as records under `out` (a new or empty
    folder); counts by split. Like an import, it is written whole or not at all."""
    root = Path(root)
    read_info(root)
    records = read_manifest(root)
    return _into_new_folder(Path(out), "export", lambda tmp: _export_into(root, records, tmp))


def _export_into(root: Path, records: list[dict], out: Path) -> dict[str, int]:
    counts = {}
    for split in SPLITS:
        rows = []
        for r in (r for r in records if r["split"] == split):
            s = read_sample(root, r)
            img = f"{split}/images/{s.sample_id}.png"
            depth = f"{split}/depth/{s.sample_id}"
            write_png(out / img, s.rgb)
            write_npy(out / (depth + ".npy"), s.depth)
            receptacles = _instances(s.receptacles)
            annotations = []
            for inst in _instances(s.target):
                m = decode(inst["segmentation"])
                annotations.append({
                    "object_category": s.category, "segmentation": inst["segmentation"],
                    "bbox": _bbox(m), "area": int(m.sum()), "iscrowd": 0,
                    "instance_id": inst["instance_id"],
                    "receptacle_mask": [x["segmentation"] for x in receptacles]})
            rows.append({"id": s.sample_id, "img_path": img, "depth_img_path": depth,
                         "height": int(s.rgb.shape[0]), "width": int(s.rgb.shape[1]),
                         "category": s.category, "annotations": annotations,
                         "receptacle_masks": receptacles,
                         "surface_masks": _instances(s.surfaces),
                         "camera_effects": r["camera_effects"]})
        if rows:
            atomic_write_text(out / split / f"{split}_records.json", json.dumps(rows))
        counts[split] = len(rows)
    return counts


def _paint(masks: list[tuple[int, np.ndarray]], shape) -> np.ndarray:
    out = np.zeros(shape, np.int32)
    for instance_id, m in masks:
        if m.shape != tuple(shape):
            raise DatasetError(f"mask of size {m.shape} on an image of size {tuple(shape)}")
        out[m] = instance_id
    return out


def _record_maps(rec: dict, shape) -> tuple[str, dict[str, np.ndarray]]:
    annotations = rec.get("annotations", [])
    category = rec.get("category") or (annotations[0]["object_category"].split("|")[0]
                                       .replace("_", " ") if annotations else "")
    category = check_object_category(category)
    target = _paint([(a.get("instance_id", k + 1), decode(a["segmentation"]))
                     for k, a in enumerate(annotations)], shape)
    if "receptacle_masks" in rec:
        receptacles = _paint([(x["instance_id"], decode(x["segmentation"]))
                              for x in rec["receptacle_masks"]], shape)
    else:
        rles = [m for a in annotations for m in (a.get("receptacle_mask") or [])]
        rles = rles if isinstance(rles, list) else [rles]
        receptacles = _paint([(k + 1, decode(m)) for k, m in enumerate(rles)], shape)
    surfaces = _paint([(x["instance_id"], decode(x["segmentation"]))
                       for x in rec.get("surface_masks", [])], shape)
    return category, {"target": target, "receptacles": receptacles, "surfaces": surfaces}


def _resolve(base: Path, path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else base / p


def import_coco(records_root, out) -> int:
    """Turn `<split>/<split>_records.json` files under `records_root` into a dataset at
    `out` (a new or empty folder) in this project's format; returns the number of samples.
    It is written into a hidden sibling and renamed into place once whole, so a bad
    record leaves nothing behind."""
    src = Path(records_root)
    return _into_new_folder(Path(out), "import", lambda tmp: _import_into(src, tmp))


def _into_new_folder(out: Path, verb: str, build):
    """`build(folder)` into a hidden sibling of `out`, renamed to `out` once it returned;
    on any failure nothing is left behind. `out` must be new or an empty folder."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise DatasetError(f"{out} already exists and is not an empty folder; {verb} into a "
                           "new folder")
    tmp = out.with_name(f".{out.name}.{verb}ing")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        result = build(tmp)
        if out.exists():
            out.rmdir()
        tmp.rename(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return result


# What a malformed record (a field missing or of the wrong type, a bad RLE) raises inside
# the decoders; turned into a DatasetError naming the file and the record.
RECORD_ERRORS = (KeyError, IndexError, TypeError, ValueError, AttributeError, OverflowError)


def _import_into(src: Path, out: Path) -> int:
    write_info(out, {"imported_from": "coco-records"})
    manifest, scene_id, batch = [], 0, []

    def flush():
        nonlocal scene_id, batch
        if batch:
            write_part(out, scene_id, {"scene_id": scene_id, "status": "ok", "error": "",
                                       "split": batch[0]["split"], "samples": batch})
            manifest.extend(batch)
            scene_id, batch = scene_id + 1, []

    for split in SPLITS:
        path = src / split / f"{split}_records.json"
        if not path.is_file():
            continue
        try:
            rows = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise DatasetError(f"{path}: not JSON ({e})") from None
        if not isinstance(rows, list):
            raise DatasetError(f"{path}: expected a JSON list of image records")
        for i, rec in enumerate(rows):
            try:
                record = _import_record(src, out, rec, split, i, scene_id)
            except RECORD_ERRORS as e:
                raise DatasetError(f"{path} record {i}: malformed ({type(e).__name__}: "
                                   f"{e})") from None
            except SPError as e:
                raise DatasetError(f"{path} record {i}: {e}") from None
            batch.append(record)
            if len(batch) == IMPORT_SCENE_SIZE:
                flush()
        flush()
    write_manifest(out, manifest)
    return len(manifest)


def _import_record(src: Path, out: Path, rec: dict, split: str, i: int, scene_id: int) -> dict:
    """Write one record's sample files under `out`; its manifest record."""
    if not isinstance(rec, dict):
        raise DatasetError("expected a JSON object")
    rgb = cv2.imread(str(_resolve(src, rec["img_path"])), cv2.IMREAD_COLOR)
    if rgb is None:
        raise DatasetError(f"cannot read image {rec['img_path']}")
    rgb = cv2.cvtColor(rgb, cv2.COLOR_BGR2RGB)
    h, w = rgb.shape[:2]
    depth = np.full((h, w), np.inf, np.float32)
    if rec.get("depth_img_path"):
        depth = np.load(str(_resolve(src, rec["depth_img_path"])) + ".npy",
                        allow_pickle=False).astype(np.float32)
        if depth.shape != (h, w) or np.isnan(depth).any():
            raise DatasetError(f"depth {rec['depth_img_path']} is {depth.shape} or holds "
                               f"NaN, expected ({h}, {w}) metres")
    category, maps = _record_maps(rec, (h, w))
    effects = rec.get("camera_effects")
    if effects is not None:
        effects = CameraEffects.from_dict(effects).as_dict()
    sample_id = str(rec.get("id", f"{split}-{i:07d}"))
    if not SAFE_ID.fullmatch(sample_id):
        raise DatasetError(f"id {sample_id!r}: expected letters, digits, '_', '-' or '.' "
                           "(it names the sample's files)")
    files = sample_files(scene_id, sample_id)
    write_sample_files(out, files, {"rgb": rgb, "depth": depth,
                                    "labels": np.zeros((h, w), np.int32), **maps})
    f = 0.5 * h / np.tan(np.radians(29.0))  # unknown camera: a 58 deg vertical field
    return {
        "id": sample_id, "scene_id": scene_id, "split": split, "view_kind": "imported",
        "category": category, "category_id": OBJECT_CATEGORIES.index(category),
        "files": files, "width": w, "height": h, "has_labels": False,
        "camera_effects": effects,
        "intrinsics": {"fx": f, "fy": f, "cx": (w - 1) / 2, "cy": (h - 1) / 2},
        "X_WC": np.eye(4).tolist(),
        "target_instances": sorted(int(v) for v in np.unique(maps["target"]) if v),
        "target_pixels": int((maps["target"] > 0).sum()),
        "surface_pixels": int((maps["surfaces"] > 0).sum())}
