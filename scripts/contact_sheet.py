"""A contact sheet of sampled rooms: one head-height view per seed, tiled with its seed and
room type, so the variety of the world is seen at a glance.

    .venv/bin/python scripts/contact_sheet.py [--seeds 12] [--classic] --out docs/images/contact_sheet.png

`--classic` renders the same scenes with the look of version 1 scenes (flat colours, sun +
headlight; same shapes).
"""

import argparse

import numpy as np

from sp_drake.files import write_png
from sp_drake.overlay import captioned
from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.appearance import classic_look
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_spec import ROOM_TYPES
from sp_drake.sim.truth.view_ground_truth import default_camera_pose


def tile(scene, camera: CameraSpec) -> np.ndarray:
    rgb = SceneRenderer(scene, camera=camera).render(default_camera_pose(scene)).rgb
    return captioned(rgb, f"seed {scene.seed} {scene.room_type.replace('_', ' ')}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=12)
    parser.add_argument("--columns", type=int, default=4)
    parser.add_argument("--classic", action="store_true")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    camera = CameraSpec(width=320, height=240)
    tiles = []
    for seed in range(args.seeds):
        scene = sample_scene(seed, ROOM_TYPES[seed % len(ROOM_TYPES)])
        tiles.append(tile(classic_look(scene) if args.classic else scene, camera))
    while len(tiles) % args.columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i:i + args.columns]) for i in range(0, len(tiles), args.columns)]
    print(write_png(args.out, np.vstack(rows)))


if __name__ == "__main__":
    main()
