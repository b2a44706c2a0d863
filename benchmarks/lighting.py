"""Indoor lighting: are walls lit, and what does it cost? The version 1 look (sun +
headlight, the scene's `lighting.lights` emptied) against the scene's own lamps, on the
same views in the same run. Writes benchmarks/results/lighting.json.

The bar, over dataset views (looking-at-object views kept by coverage, then random views,
as the dataset samples them, at the dataset camera): the 5th percentile of wall-pixel
luminance (0.299 R + 0.587 G + 0.114 B, walls from the label image) >= 40/255, and no view
with more than 10% of its pixels below 15/255. Scenes are rendered with whatever materials
the sampler gives them; only the lights differ between the two looks.

Cost: median colour + depth + label frame at 320x240 with the Stretch in view, the looks
taking turns frame by frame so load on the machine hits all alike; also the most lamps a
room gets (4 bulbs, 4 downlights), and with `--knobs` shadows, ambient occlusion, tone
mapping, forced PBR and an environment map on top of the 4 downlights.

    .venv/bin/python benchmarks/lighting.py [--scenes 20] [--views 100] [--knobs]
"""

import argparse
import json
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from PIL import Image
from pydrake.geometry import EnvironmentMap, EquirectangularMap, SsaoParameter
from pydrake.math import RigidTransform

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402
from render import PORTS, _camera_on_robot  # noqa: E402

import sp_drake.sim.station as station_module  # noqa: E402
from sp_drake.data.config import DatasetConfig  # noqa: E402
from sp_drake.data.viewpoints import coverage, object_candidates, random_viewpoints  # noqa: E402
from sp_drake.sim.render.cameras import CameraSpec  # noqa: E402
from sp_drake.sim.render.lights import render_params  # noqa: E402
from sp_drake.sim.render.renderer import SceneRenderer  # noqa: E402
from sp_drake.sim.scene.lighting import LightingSpec  # noqa: E402
from sp_drake.sim.scene.sampler import sample_scene  # noqa: E402
from sp_drake.sim.scene.scene_spec import ROOM_TYPES  # noqa: E402
from sp_drake.sim.station import StationConfig, WorldCamera, build_station  # noqa: E402
from sp_drake.sim.truth.labels import category_mask  # noqa: E402

WALL_P5_MIN = 40 / 255
DARK = 15 / 255
DARK_FRACTION_MAX = 0.10
OBJECT_VIEWS_PER_SCENE = 3  # the rest of a scene's views are random ones
FIRST_SEED = 100


def old_look(scene):
    return replace(scene, lighting=LightingSpec())


def luminance(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=np.float64) / 255.0
    return 0.299 * rgb[..., 0] + 0.587 * rgb[..., 1] + 0.114 * rgb[..., 2]


def dataset_views(scene, renderer: SceneRenderer, config: DatasetConfig, n: int, rng) -> list:
    """Up to `OBJECT_VIEWS_PER_SCENE` kept looking-at-object views, then random ones, `n`
    in all (the dataset's own filters: admissible candidates, minimum coverage)."""
    v = config.views
    labels_of = renderer.station.scene.labels
    views = []
    for i in rng.permutation(len(scene.objects)):
        obj = scene.objects[int(i)]
        for candidate in object_candidates(scene, obj, v, rng)[:v.candidates_per_object]:
            if coverage(renderer.render_labels(candidate.X_WC), labels_of[obj.name]) \
                    >= v.min_coverage:
                views.append(candidate)
                break
        if len(views) >= min(OBJECT_VIEWS_PER_SCENE, n):
            break
    return views + random_viewpoints(scene, v, n - len(views), rng)


def measure_bar(scenes: int, views: int) -> dict:
    """Wall luminance and dark pixels of both looks over the same dataset views."""
    config = DatasetConfig()
    per_scene = [views // scenes + (i < views % scenes) for i in range(scenes)]
    walls = {"old": [], "new": []}
    dark = {"old": [], "new": []}
    kinds = []
    for i in range(scenes):
        scene = sample_scene(FIRST_SEED + i, ROOM_TYPES[i % len(ROOM_TYPES)])
        renderers = {"old": SceneRenderer(old_look(scene), camera=config.camera),
                     "new": SceneRenderer(scene, camera=config.camera)}
        chosen = dataset_views(scene, renderers["new"], config, per_scene[i],
                               np.random.default_rng([FIRST_SEED, i]))
        kinds += [view.kind for view in chosen]
        for look, renderer in renderers.items():
            for view in chosen:
                frame = renderer.render(view.X_WC)
                lum = luminance(frame.rgb)
                walls[look].append(lum[category_mask(frame.labels, ["wall"])])
                dark[look].append(float((lum < DARK).mean()))
    out = {"views": len(kinds), "object_views": kinds.count("object"),
           "random_views": kinds.count("random"), "scenes": scenes}
    for look in ("old", "new"):
        pooled = np.concatenate(walls[look])
        per_view_p5 = [float(np.percentile(w, 5)) for w in walls[look] if w.size]
        out[look] = {
            "wall_pixels": int(pooled.size),
            "wall_p5": round(255 * float(np.percentile(pooled, 5)), 1),
            "wall_median": round(255 * float(np.median(pooled)), 1),
            "worst_view_wall_p5": round(255 * min(per_view_p5), 1),
            "max_dark_fraction": round(max(dark[look]), 4),
            "views_over_dark_limit": sum(d > DARK_FRACTION_MAX for d in dark[look]),
        }
        out[look]["passes"] = bool(out[look]["wall_p5"] >= 255 * WALL_P5_MIN
                                   and out[look]["views_over_dark_limit"] == 0)
    return out


def _with(**fields):
    """The scene's own lighting with extra engine fields set (a knob to cost)."""
    def params(lighting):
        p = render_params(lighting)
        for k, v in fields.items():
            setattr(p, k, v)
        return p
    return params


def _environment_map(folder: Path) -> EnvironmentMap:
    path = folder / "grey.png"
    Image.fromarray(np.full((32, 64, 3), 160, np.uint8)).save(path)
    return EnvironmentMap(skybox=False, texture=EquirectangularMap(path=str(path)))


def four_lamps(scene, lamp: str):
    """The scene with the most lamps a room gets (2 x 2 over the ceiling), all `lamp`."""
    first, room = scene.lighting.lights[0], scene.room
    lights = [replace(first, type=lamp, cone_angle_deg=75.0,
                      position=[fx * room.width, fy * room.depth, first.position[2]])
              for fx in (0.25, 0.75) for fy in (0.25, 0.75)]
    return replace(scene, lighting=replace(scene.lighting, lights=lights))


def measure_cost(frames: int, knobs: bool, folder: Path) -> tuple[int, dict]:
    """Median ms per colour+depth+label frame at 320x240, Stretch in view. The variants
    take turns frame by frame, so a change in the machine's load hits them alike."""
    scene = sample_scene(7, "living_room")
    X_WC = _camera_on_robot(scene)
    spots = four_lamps(scene, "spot")
    variants = {"old": (old_look(scene), render_params), "new": (scene, render_params),
                "new_4_points": (four_lamps(scene, "point"), render_params),
                "new_4_spots": (spots, render_params)}
    if knobs:
        variants.update({
            "4_spots+shadows_256": (spots, _with(cast_shadows=True, shadow_map_size=256)),
            "4_spots+shadows_1024": (spots, _with(cast_shadows=True, shadow_map_size=1024)),
            "4_spots+ssao": (spots, _with(ssao=SsaoParameter())),
            "4_spots+exposure_1": (spots, _with(exposure=1.0)),
            "4_spots+force_pbr": (spots, _with(force_to_pbr=True)),
            "4_spots+environment_map": (spots, _with(environment_map=_environment_map(folder))),
        })
    stations = {}
    built = station_module.render_params
    try:
        for name, (spec, params) in variants.items():
            station_module.render_params = params
            config = StationConfig(world_cameras=[
                WorldCamera(name="bench", camera=CameraSpec(width=320, height=240))])
            station = build_station(spec, config=config)
            stations[name] = (station, station.diagram.CreateDefaultContext())
    finally:
        station_module.render_params = built
    times = {name: [] for name in stations}
    for i in range(frames + 2):  # the first two frames warm each renderer up
        for name, (station, context) in stations.items():
            seconds = _one_frame(station, context, X_WC @ RigidTransform([0.002 * (i % 2), 0, 0]))
            if i >= 2:
                times[name].append(seconds)
    base = statistics.median(times["old"])
    return len(scene.lighting.lights), {
        name: {"frames": len(t), "median_ms": round(1e3 * statistics.median(t), 2),
               "vs_old": round(statistics.median(t) / base, 3)}
        for name, t in times.items()}


def _one_frame(station, context, X_WC) -> float:
    """Seconds for one colour + depth + label frame from a camera moved to `X_WC` (moving
    it keeps the frame from being served from the cache)."""
    sensor = station.sensors["bench"]
    sensor.SetX_PB(sensor.GetMyMutableContextFromRoot(context), X_WC)
    t0 = time.perf_counter()
    for port in PORTS:
        station.diagram.GetOutputPort(f"bench.{port}").Eval(context)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--views", type=int, default=100)
    parser.add_argument("--frames", type=int, default=40, help="timed frames per variant")
    parser.add_argument("--knobs", action="store_true", help="also cost the optional knobs")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "lighting.json"))
    args = parser.parse_args()

    bar = measure_bar(args.scenes, args.views)
    with tempfile.TemporaryDirectory() as folder:
        lamps, cost = measure_cost(args.frames, args.knobs, Path(folder))
    print(f"{bar['views']} views ({bar['object_views']} looking at an object, "
          f"{bar['random_views']} random) from {bar['scenes']} scenes")
    for look in ("old", "new"):
        r = bar[look]
        print(f"{look}: wall luminance p5 {r['wall_p5']:5.1f}/255 "
              f"(bar >= {255 * WALL_P5_MIN:.0f}), "
              f"median {r['wall_median']:5.1f}, worst view p5 {r['worst_view_wall_p5']:5.1f}; "
              f"max dark fraction {r['max_dark_fraction']:.3f} (bar <= {DARK_FRACTION_MAX}), "
              f"{r['views_over_dark_limit']} views over; {'PASS' if r['passes'] else 'FAIL'}")
    for name, r in cost.items():
        print(f"{name:24s} {r['median_ms']:7.1f} ms/frame  x{r['vs_old']:.2f} "
              f"(colour+depth+label 320x240, Stretch in view, {r['frames']} frames)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "benchmark": "lighting", "machine": machine_info(),
        "bar": {"wall_p5_min": 40, "dark_below": 15, "dark_fraction_max": DARK_FRACTION_MAX,
                "views": "dataset views of sampled scenes (seeds from "
                         f"{FIRST_SEED}, room types cycled), 320x240 dataset camera"},
        "figures": bar,
        "cost": {"scene": f"living_room seed 7 ({lamps} lamps), Stretch "
                          "in view, 320x240; new_4_*: 4 lamps, knobs on top of 4 spots",
                 "results": cost}}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
