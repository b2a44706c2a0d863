"""What a model marks on real photographs: one row per photo, one column per object name,
the placement mask (probability > 0.5, the metrics' threshold) over the photo, captioned
with the share of the image marked. Each photo is centre-cropped to the 4:3 landscape frame
the model was trained on and resized to 320x240, so nothing is stretched.

    .venv/bin/python scripts/real_photos.py --images photos/ [--objects cushion vase ...]
        [--checkpoint runs/sp_default/best] [--scale 0.5] --out docs/images/real_photos.png

Also writes OUT with the suffix .json: the marked share per photo and object.
"""

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from sp_drake.files import atomic_write_text, write_png
from sp_drake.image_io import read_rgb
from sp_drake.overlay import captioned, overlay
from sp_drake.perception.placer import SemanticPlacer

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
FRAME = (240, 320)  # H, W
DEFAULT_OBJECTS = ("cushion", "potted plant", "vase", "book", "table lamp", "laptop")


def landscape_frame(rgb: np.ndarray) -> np.ndarray:
    """The largest centred 4:3 (W:H) crop, resized to FRAME."""
    h, w = rgb.shape[:2]
    ch, cw = (h, h * 4 // 3) if w * 3 >= h * 4 else (w * 3 // 4, w)
    top, left = (h - ch) // 2, (w - cw) // 2
    crop = rgb[top:top + ch, left:left + cw]
    return cv2.resize(crop, FRAME[::-1], interpolation=cv2.INTER_AREA)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", required=True, help="folder of photos (jpg, png)")
    parser.add_argument("--objects", nargs="+", default=list(DEFAULT_OBJECTS))
    parser.add_argument("--checkpoint", help="a saved model (default: the shipped one)")
    parser.add_argument("--scale", type=float, default=1.0, help="resize the sheet by this")
    parser.add_argument("--out", required=True, help="PNG to write")
    args = parser.parse_args()
    photos = sorted(p for p in Path(args.images).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not photos:
        raise SystemExit(f"{args.images}: no {'/'.join(IMAGE_SUFFIXES)} files")
    placer = SemanticPlacer.load(args.checkpoint)
    rows, shares = [], {}
    for photo in photos:
        frame = landscape_frame(read_rgb(photo))
        probs = placer.predict_batch([frame] * len(args.objects), args.objects)
        tiles = [captioned(frame, photo.stem)]
        shares[photo.name] = {}
        for name, prob in zip(args.objects, probs):
            mask = prob > 0.5
            shares[photo.name][name] = round(float(mask.mean()), 4)
            tiles.append(captioned(overlay(frame, mask, color=(40, 220, 40)),
                                   f"{name}: {100 * mask.mean():.1f}%"))
        rows.append(np.concatenate(tiles, axis=1))
    out = Path(args.out)
    sheet = np.concatenate(rows, axis=0)
    if args.scale != 1.0:
        sheet = cv2.resize(sheet, None, fx=args.scale, fy=args.scale, interpolation=cv2.INTER_AREA)
    write_png(out, sheet)
    atomic_write_text(out.with_suffix(".json"), json.dumps(
        {"checkpoint": args.checkpoint or "the shipped model", "objects": args.objects, "marked_share": shares},
        indent=2) + "\n")
    print(f"wrote {out} and {out.with_suffix('.json')} ({len(photos)} photos)")


if __name__ == "__main__":
    main()
