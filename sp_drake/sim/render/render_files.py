"""Writes a rendered view and its per-category ground truth to a folder, atomically.

Layout: ``rgb.png``, ``depth.npy`` (float32 metres, inf = no return), ``labels.png``
(uint16 render labels), ``camera.json`` (intrinsics, X_WC, label table), and per
category ``<category>/`` with ``rgb_free.png`` (object-free input), ``target.png``,
``receptacles.png``, ``surfaces.png`` (uint16 instance maps, 0 = background) and
``overlay.png`` (targets over the scene | surfaces over the object-free image).
"""

import json
from pathlib import Path

import numpy as np

from sp_drake.files import atomic_write_text, write_npy, write_png
from sp_drake.overlay import overlay, side_by_side
from sp_drake.sim.truth.labels import decode_label
from sp_drake.sim.truth.view_ground_truth import ViewGroundTruth


def category_dir_name(category: str) -> str:
    return category.replace(" ", "_")


def camera_record(view: ViewGroundTruth, names_by_label: dict[int, str]) -> dict:
    frame = view.frame
    k = frame.intrinsics
    labels_seen = sorted(int(v) for v in np.unique(frame.labels))
    table = {}
    for label in labels_seen:
        info = decode_label(label)
        if info.role != "background":
            table[str(label)] = {"name": names_by_label.get(label, info.category),
                                 "category": info.category, "role": info.role}
    return {
        "intrinsics": {"width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy,
                       "cx": k.cx, "cy": k.cy},
        "X_WC": frame.X_WC.GetAsMatrix4().tolist(),
        "labels": table,
    }


def write_view(out_dir, view: ViewGroundTruth, names_by_label: dict[int, str]) -> list[Path]:
    """Write every file of the view; returns the paths written."""
    out = Path(out_dir)
    frame = view.frame
    written = [
        write_png(out / "rgb.png", frame.rgb),
        write_npy(out / "depth.npy", frame.depth.astype(np.float32)),
        write_png(out / "labels.png", frame.labels.astype(np.uint16)),
        atomic_write_text(out / "camera.json",
                          json.dumps(camera_record(view, names_by_label), indent=2)),
    ]
    for category, cv in view.categories.items():
        d = out / category_dir_name(category)
        t = cv.truth
        written += [
            write_png(d / "rgb_free.png", cv.frame_free.rgb),
            write_png(d / "target.png", t.target.astype(np.uint16)),
            write_png(d / "receptacles.png", t.receptacles.astype(np.uint16)),
            write_png(d / "surfaces.png", t.surfaces.astype(np.uint16)),
            write_png(d / "overlay.png", side_by_side([
                overlay(frame.rgb, t.target, color=(255, 40, 40)),
                overlay(cv.frame_free.rgb, t.surfaces)])),
        ]
    return written
