"""Render throughput: colour + depth + label frames per second in a sampled living room
with the Stretch in view, at 640x480 and 320x240 (world camera), for the upright 360x640
head camera, and for the same 640x480 view without the robot (its cost, as a ratio).
The 320x240 view is also rendered in the version 1 look (`classic_look`: flat colours, sun
+ headlight, the same shapes), the two looks taking turns frame by frame, for the cost of
textures and indoor lights as a ratio measured in one run.
Writes benchmarks/results/render.json.

    .venv/bin/python benchmarks/render.py [--frames 30]
"""

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.sim.render.cameras import CameraSpec, look_at  # noqa: E402
from sp_drake.sim.scene.appearance import classic_look  # noqa: E402
from sp_drake.sim.scene.free_space import free_spots  # noqa: E402
from sp_drake.sim.truth.labels import encode_label  # noqa: E402
from sp_drake.sim.scene.sampler import sample_scene  # noqa: E402
from sp_drake.sim.station import (StationConfig, WorldCamera, build_station,  # noqa: E402
                                  robot_start)

PORTS = ("rgb_image", "depth_image", "label_image")


def _camera_on_robot(scene):
    """A camera on a free spot ~2 m from where the robot starts, looking at it."""
    robot = robot_start(scene)
    cam = min(free_spots(scene), key=lambda p: abs(math.dist(p, robot) - 2.0))
    return look_at([cam[0], cam[1], 1.3], [robot[0], robot[1], 0.7])


def time_camera(station, context, name: str, frames: int, X_WC: RigidTransform | None):
    """Median seconds per colour+depth+label frame; each frame moves the camera (or the
    head) a little so nothing is served from the cache."""
    diagram = station.diagram
    sensor = station.sensors[name]
    sensor_context = sensor.GetMyMutableContextFromRoot(context)
    plant_context = station.plant.GetMyMutableContextFromRoot(context)
    ports = [diagram.GetOutputPort(f"{name}.{p}") for p in PORTS]
    times = []
    for i in range(frames + 2):  # the first two frames warm the renderer up
        if X_WC is not None:
            jitter = RigidTransform([0.002 * (i % 2), 0.0, 0.0])
            sensor.SetX_PB(sensor_context, X_WC @ jitter)
        else:
            station.stretch.set_pose(station.plant, plant_context,
                                     {"joint_head_pan": 0.01 * (i % 2)})
        t0 = time.perf_counter()
        for port in ports:
            port.Eval(context)
        times.append(time.perf_counter() - t0)
    return times[2:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "render.json"))
    args = parser.parse_args()

    scene = sample_scene(7, "living_room")
    X_WC = _camera_on_robot(scene)
    results = {}
    for width, height in ((640, 480), (320, 240)):
        config = StationConfig(world_cameras=[
            WorldCamera(name="bench", camera=CameraSpec(width=width, height=height))])
        station = build_station(scene, config=config)
        context = station.diagram.CreateDefaultContext()
        label = station.diagram.GetOutputPort("bench.label_image")
        station.sensors["bench"].SetX_PB(station.sensors["bench"].GetMyMutableContextFromRoot(
            context), X_WC)
        robot_px = int((label.Eval(context).data == encode_label("robot", 1)).sum())
        times = time_camera(station, context, "bench", args.frames, X_WC)
        results[f"world_{width}x{height}"] = _summary(times, robot_px)
        if (width, height) == (640, 480):
            head = station.sensors["head_camera"]
            info = head.default_color_render_camera().core().intrinsics()
            times = time_camera(station, context, "head_camera", args.frames, None)
            results[f"head_{info.width()}x{info.height()}"] = _summary(times, None)
    results.update(compare_looks(scene, X_WC, args.frames))
    config = StationConfig(with_robot=False, world_cameras=[
        WorldCamera(name="bench", camera=CameraSpec(width=640, height=480))])
    station = build_station(scene, config=config)
    context = station.diagram.CreateDefaultContext()
    results["world_640x480_room_only"] = _summary(
        time_camera(station, context, "bench", args.frames, X_WC), None)
    for key, r in results.items():
        if not isinstance(r, dict):
            print(f"{key}: {r}")
            continue
        print(f"{key:18s} median {r['median_ms']:7.1f} ms/frame  {r['fps']:5.1f} frames/s "
              f"(colour+depth+label, {r['frames']} frames)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "render", "machine": machine_info(),
                               "scene": "living_room seed 7, Stretch in view",
                               "results": results}, indent=2) + "\n")
    print(f"wrote {out}")


def compare_looks(scene, X_WC, frames: int) -> dict:
    """The 320x240 robot-in-view frame in the classic look and in the scene's own, timed in
    turns so load on the machine falls on both alike."""
    config = StationConfig(world_cameras=[
        WorldCamera(name="bench", camera=CameraSpec(width=320, height=240))])
    runs = {}
    for look, spec in (("classic", classic_look(scene)), ("new", scene)):
        station = build_station(spec, config=config)
        runs[look] = (station, station.diagram.CreateDefaultContext())
    times = {look: [] for look in runs}
    for _ in range(frames):
        for look, (station, context) in runs.items():
            times[look] += time_camera(station, context, "bench", 1, X_WC)
    out = {f"world_320x240_{look}_look": _summary(t, None) for look, t in times.items()}
    ratio = statistics.median(times["new"]) / statistics.median(times["classic"])
    out["new_vs_classic_look_320x240"] = round(ratio, 3)
    return out


def _summary(times, robot_px) -> dict:
    median = statistics.median(times)
    out = {"frames": len(times), "median_ms": round(1e3 * median, 2), "fps": round(1 / median, 2),
           "p90_ms": round(1e3 * float(np.percentile(times, 90)), 2)}
    if robot_px is not None:
        out["robot_pixels"] = robot_px
    return out


if __name__ == "__main__":
    main()
