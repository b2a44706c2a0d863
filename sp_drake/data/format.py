"""The on-disk format of an SP dataset (version `FORMAT_VERSION`).

    ROOT/dataset.json                      format name and version, the generating config
    ROOT/manifest.jsonl                    one JSON record per sample (all splits)
    ROOT/parts/<shard>/<scene>.json        per-scene record lists, the unit of completion
    ROOT/samples/<shard>/<scene>/<id>.*    the sample files

A scene's part is written (atomically) only after all of its sample files are complete,
so a sample is in the manifest only when it is whole; `manifest.jsonl` is the union of the
parts, rebuilt atomically when a generation run ends. Shards hold 1000 scenes each.

Per sample `<id>`: `.rgb.png` (object-free RGB, the model input), `.depth.npy` (float16
metres, inf = no return), `.labels.png` (uint16 render labels of the object-free view,
see sp_drake.sim.truth.labels), `.target.png`, `.receptacles.png`, `.surfaces.png` (uint16
instance maps, 0 = background, ids = render labels).

Version 2 adds to every record ``camera_effects`` (the parameters the model input was
recorded with, `camera_effects.CameraEffects`, or null for a clean render) and, for
generated samples, ``scene_file`` (the scene.yaml that holds the view's appearance).
Version 1 datasets still read: their records come back with ``camera_effects: null``.
Writing into one (resuming its generation) is refused.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sp_drake.errors import DatasetError
from sp_drake.files import atomic_write_text, write_npy, write_png
from sp_drake.sim.render.cameras import Intrinsics
from sp_drake.vocabulary import OBJECT_CATEGORIES

FORMAT_NAME = "sp_drake.sp_dataset"
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
SHARD_SIZE = 1000
MAPS = ("labels", "target", "receptacles", "surfaces")
FILES = ("rgb", "depth") + MAPS
SUFFIX = {"rgb": ".rgb.png", "depth": ".depth.npy", **{m: f".{m}.png" for m in MAPS}}


def shard(scene_id: int) -> str:
    return f"{scene_id // SHARD_SIZE:04d}"


def scene_dir(root: Path, scene_id: int) -> Path:
    return Path(root) / "samples" / shard(scene_id) / f"{scene_id:06d}"


def part_path(root: Path, scene_id: int) -> Path:
    return Path(root) / "parts" / shard(scene_id) / f"{scene_id:06d}.json"


def sample_files(scene_id: int, sample_id: str) -> dict[str, str]:
    """Paths of a sample's files, relative to the dataset root."""
    base = f"samples/{shard(scene_id)}/{scene_id:06d}/{sample_id}"
    return {k: base + SUFFIX[k] for k in FILES}


def scene_file(scene_id: int) -> str:
    """The scene.yaml of a generated scene, relative to the dataset root."""
    return f"samples/{shard(scene_id)}/{scene_id:06d}/scene.yaml"


def upgrade_record(record: dict) -> dict:
    """A record as version 2 reads it: one without ``camera_effects`` is a clean render."""
    record.setdefault("camera_effects", None)
    return record


def _integer(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


_RECORD_RULES = (
    ("id", lambda v: isinstance(v, str) and v != "", "a non-empty string"),
    ("scene_id", lambda v: _integer(v) and v >= 0, "an integer >= 0"),
    ("split", lambda v: v in ("train", "val", "test"), "train, val or test"),
    ("category", lambda v: v in OBJECT_CATEGORIES, "an object category"),
    ("category_id", lambda v: _integer(v) and 0 <= v < len(OBJECT_CATEGORIES),
     f"an integer in 0..{len(OBJECT_CATEGORIES) - 1}"),
    ("files", lambda v: isinstance(v, dict) and all(isinstance(v.get(k), str) for k in FILES),
     f"a mapping of the paths {', '.join(FILES)}"),
    ("width", lambda v: _integer(v) and v >= 1, "an integer >= 1"),
    ("height", lambda v: _integer(v) and v >= 1, "an integer >= 1"),
    ("intrinsics", lambda v: isinstance(v, dict)
     and all(_number(v.get(k)) for k in ("fx", "fy", "cx", "cy")), "fx, fy, cx, cy numbers"),
    ("X_WC", lambda v: isinstance(v, list) and len(v) == 4 and all(
        isinstance(row, list) and len(row) == 4 and all(map(_number, row)) for row in v),
     "a 4 x 4 list of numbers"),
    ("target_instances", lambda v: isinstance(v, list) and all(_integer(i) for i in v),
     "a list of integers"),
    ("target_pixels", lambda v: _integer(v) and v >= 0, "an integer >= 0"),
    ("camera_effects", lambda v: v is None or isinstance(v, dict), "a mapping or null"),
)


def check_record(record, where: str) -> dict:
    """A manifest record (upgraded to version 2) with every field the readers index;
    DatasetError naming `where`, the field, its value and what was expected."""
    if not isinstance(record, dict):
        raise DatasetError(f"{where}: not a JSON record")
    upgrade_record(record)
    for name, ok, expected in _RECORD_RULES:
        if not ok(record.get(name)):
            raise DatasetError(f"{where}: {name} {record.get(name)!r}: expected {expected}")
    if not isinstance(record.get("scene_file", ""), str):
        raise DatasetError(f"{where}: scene_file {record['scene_file']!r}: expected a path")
    return record


@dataclass
class SampleArrays:
    """One sample in memory (numpy); what the loader, evaluation and writers exchange."""

    sample_id: str
    category: str
    rgb: np.ndarray  # H x W x 3 uint8, object-free
    depth: np.ndarray  # H x W float32 metres, inf = no return
    labels: np.ndarray  # H x W int32 render labels (object-free view)
    target: np.ndarray  # H x W int32 instance map
    receptacles: np.ndarray  # H x W int32 instance map
    surfaces: np.ndarray  # H x W int32 instance map
    intrinsics: Intrinsics
    X_WC: np.ndarray  # 4 x 4 camera pose in the world
    record: dict


def write_sample_files(root: Path, files: dict[str, str], arrays: dict[str, np.ndarray]) -> None:
    root = Path(root)
    write_png(root / files["rgb"], arrays["rgb"])
    write_npy(root / files["depth"], arrays["depth"].astype(np.float16))
    for m in MAPS:
        ids = arrays[m]
        if ids.min(initial=0) < 0 or ids.max(initial=0) > np.iinfo(np.uint16).max:
            raise DatasetError(f"{files[m]}: instance ids out of uint16 range")
        write_png(root / files[m], ids.astype(np.uint16))


def _read_png(path: Path, *, color: bool) -> np.ndarray:
    flag = cv2.IMREAD_COLOR if color else cv2.IMREAD_UNCHANGED
    image = cv2.imread(str(path), flag)
    if image is None:
        raise DatasetError(f"cannot read {path}: missing or not a PNG")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB) if color else image


def _check_shape(image: np.ndarray, shape: tuple, name: str) -> None:
    if image.shape != shape:
        raise DatasetError(f"{name}: {image.dtype} {image.shape}, expected {shape} as the "
                           "record says")


def read_sample(root: Path, record: dict) -> SampleArrays:
    """Load the files of `record` (a manifest line); DatasetError on a bad file."""
    root = Path(root)
    files = record["files"]
    for key in FILES:
        path = (root / files[key]).resolve()
        if root.resolve() not in path.parents:
            raise DatasetError(f"sample {record.get('id')}: {files[key]} lies outside {root}")
    h, w = record["height"], record["width"]
    rgb = _read_png(root / files["rgb"], color=True)
    _check_shape(rgb, (h, w, 3), files["rgb"])
    try:
        depth = np.load(root / files["depth"], allow_pickle=False)
    except (OSError, ValueError, EOFError) as e:
        raise DatasetError(f"cannot read {root / files['depth']}: {e}") from None
    if depth.dtype.kind not in "fiu" or depth.shape != (h, w) or np.isnan(depth).any():
        raise DatasetError(f"{files['depth']}: {depth.dtype} {depth.shape}, expected "
                           f"({h}, {w}) metres without NaN")
    depth = depth.astype(np.float32)
    maps = {}
    for m in MAPS:
        maps[m] = _read_png(root / files[m], color=False)
        _check_shape(maps[m], (h, w), files[m])
        maps[m] = maps[m].astype(np.int32)
    k = record["intrinsics"]
    intrinsics = Intrinsics(record["width"], record["height"], k["fx"], k["fy"], k["cx"], k["cy"])
    return SampleArrays(sample_id=record["id"], category=record["category"], rgb=rgb,
                        depth=depth, intrinsics=intrinsics,
                        X_WC=np.asarray(record["X_WC"], dtype=np.float64), record=record,
                        **maps)


def write_part(root: Path, scene_id: int, part: dict) -> Path:
    return atomic_write_text(part_path(root, scene_id), json.dumps(part))


def read_parts(root: Path) -> list[dict]:
    parts = []
    for path in sorted((Path(root) / "parts").glob("*/*.json")):
        try:
            part = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise DatasetError(f"corrupt scene part {path}: {e}") from None
        if (not isinstance(part, dict) or not isinstance(part.get("samples"), list)
                or not _integer(part.get("scene_id"))):
            raise DatasetError(f"corrupt scene part {path}: expected an object with "
                               "scene_id and samples")
        for i, record in enumerate(part["samples"]):
            check_record(record, f"{path} sample {i}")
        parts.append(part)
    return parts


def write_manifest(root: Path, records: list[dict]) -> Path:
    text = "".join(json.dumps(r, sort_keys=True) + "\n" for r in records)
    return atomic_write_text(Path(root) / "manifest.jsonl", text)


def read_manifest(root: Path) -> list[dict]:
    path = Path(root) / "manifest.jsonl"
    if not path.is_file():
        raise DatasetError(f"{root} has no manifest.jsonl: not a dataset, or its generation "
                           "did not finish (run the same `sp-drake data generate` again)")
    records = []
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise DatasetError(f"cannot read {path}: {e}") from None
    for i, line in enumerate(lines, 1):
        try:
            record = json.loads(line)
        except ValueError:
            record = None
        records.append(check_record(record, f"{path}:{i}"))
    return records


def read_info(root: Path, *, for_writing: bool = False) -> dict:
    """The dataset's dataset.json; any readable version, or with `for_writing` (adding to
    the dataset) only the current one."""
    path = Path(root) / "dataset.json"
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (FileNotFoundError, NotADirectoryError):
        raise DatasetError(f"{root} is not an SP dataset (no dataset.json)") from None
    except (OSError, ValueError) as e:
        raise DatasetError(f"corrupt {path}: {e}") from None
    if not isinstance(info, dict) or not isinstance(info.get("config"), dict):
        raise DatasetError(f"corrupt {path}: expected a JSON object with a config")
    version = info.get("version")
    if info.get("format") != FORMAT_NAME or version not in READABLE_VERSIONS:
        raise DatasetError(f"{path}: format {info.get('format')} v{version}, expected "
                           f"{FORMAT_NAME} v{' or v'.join(map(str, READABLE_VERSIONS))}")
    if for_writing and version != FORMAT_VERSION:
        raise DatasetError(f"dataset at {root} is format v{version}; this version writes "
                           f"v{FORMAT_VERSION} and cannot add to it: regenerate it into a new "
                           "--out (it still loads as it is for training, evaluation, "
                           "validate and export)")
    return info


def write_info(root: Path, config: dict) -> Path:
    info = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "config": config}
    return atomic_write_text(Path(root) / "dataset.json", json.dumps(info, indent=2))
