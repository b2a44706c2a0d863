"""The source images of a build and how each is loaded: photos from a folder, or views of
a simulated dataset re-rendered with their objects (scene.yaml + X_WC), which also gives
the true object-free render for any set of removed instances."""

import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sp_drake.data.format import read_info, read_manifest, scene_dir
from sp_drake.errors import DatasetError
from sp_drake.image_io import read_rgb
from sp_drake.sim.render.cameras import CameraSpec, Intrinsics

PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff")
PHOTO_FOV_Y_DEG = 58.0  # unknown camera: the same assumption as COCO import


@dataclass(frozen=True)
class SourceImage:
    key: str  # stable and unique: the photo's relative path, or "scene-<id>-view-<i>"
    split: str
    path: str = ""  # photos: the file, relative to the images folder
    scene_id: int = -1  # sim: the source scene, view, camera pose and clean samples
    view_index: int = -1
    X_WC: tuple = ()
    samples: tuple = ()


@dataclass
class LoadedImage:
    """A source image with what is known about it. Photos have no labels (None), no
    depth (inf) and an identity pose; sim views have all, and `render_free`."""

    source: SourceImage
    rgb: np.ndarray
    labels: np.ndarray | None
    depth: np.ndarray
    intrinsics: Intrinsics
    X_WC: np.ndarray
    render_free: Callable | None = field(default=None, repr=False)  # ids -> Frame


def key_seed(seed: int, key: str) -> list[int]:
    """Seed words for a source: the same (seed, image) gives the same choices in any run."""
    return [seed, zlib.crc32(key.encode("utf-8"))]


def list_photos(images, *, seed: int = 0, val_fraction: float = 0.0) -> list[SourceImage]:
    folder = Path(images)
    if not folder.is_dir():
        raise DatasetError(f"--images {folder}: not a folder")
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                   if p.suffix.lower() in PHOTO_SUFFIXES and p.is_file())
    if not files:
        raise DatasetError(f"--images {folder}: no images ({', '.join(PHOTO_SUFFIXES)})")
    split = {f: "val" if np.random.default_rng(key_seed(seed, f)).random() < val_fraction
             else "train" for f in files}
    return [SourceImage(key=f, split=split[f], path=f) for f in files]


def list_sim_views(root, splits) -> list[SourceImage]:
    """One source per view of a generated dataset (its samples share the view)."""
    root = Path(root)
    read_info(root)
    views: dict[tuple[int, int], list[dict]] = {}
    for r in read_manifest(root):
        if r["split"] in splits and "view_index" in r:
            views.setdefault((r["scene_id"], r["view_index"]), []).append(r)
    if not views:
        raise DatasetError(f"--from-sim {root}: no simulated views in splits {list(splits)}")
    return [SourceImage(key=f"scene-{s:06d}-view-{v:03d}", split=rs[0]["split"], scene_id=s,
                        view_index=v, X_WC=tuple(map(tuple, rs[0]["X_WC"])),
                        samples=tuple(r["id"] for r in rs))
            for (s, v), rs in sorted(views.items())]


def sim_camera(root) -> CameraSpec:
    config = read_info(root)["config"]
    if "camera" not in config:
        raise DatasetError(f"--from-sim {root}: not a generated simulator dataset "
                           "(its dataset.json has no camera)")
    return CameraSpec(**config["camera"])


class PhotoLoader:
    def __init__(self, images):
        self.images = Path(images)

    def load(self, source: SourceImage) -> LoadedImage:
        rgb = read_rgb(self.images / source.path)
        h, w = rgb.shape[:2]
        f = 0.5 * h / np.tan(np.radians(PHOTO_FOV_Y_DEG / 2))
        return LoadedImage(source, rgb, None, np.full((h, w), np.inf, np.float32),
                           Intrinsics(w, h, f, f, (w - 1) / 2, (h - 1) / 2), np.eye(4))


class SimLoader:
    """Re-renders views of one scene of a generated dataset (one renderer per scene)."""

    def __init__(self, root, scene_id: int):
        from sp_drake.sim.render.renderer import SceneRenderer
        from sp_drake.sim.scene.scene_spec import load_scene

        self.renderer = SceneRenderer(load_scene(scene_dir(root, scene_id) / "scene.yaml"),
                                      camera=sim_camera(root))
        self.names = {label: name for name, label in self.renderer.station.scene.labels.items()}

    def load(self, source: SourceImage) -> LoadedImage:
        from pydrake.math import RigidTransform

        X_WC = RigidTransform(np.asarray(source.X_WC, dtype=np.float64))
        frame = self.renderer.render(X_WC)

        def render_free(instance_ids):
            return self.renderer.render(X_WC, hidden=[self.names[i] for i in instance_ids])

        return LoadedImage(source, frame.rgb, frame.labels, frame.depth, frame.intrinsics,
                           X_WC.GetAsMatrix4(), render_free)
