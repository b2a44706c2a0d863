"""eSP speed on this CPU, one process, nothing else running: wall time per episode, the
simulation's real-time factor (simulated / wall seconds) and wall time per component
(render, SP method, mapping, planning, the policy's control updates, and the rest: physics,
events and diagram overhead), as medians over episodes of held-out scenes, for each SP
method asked for. Writes benchmarks/results/esp.json.

With --rooms, the same figures against the size of the home instead: for each number of
rooms (1: the one-room scenes; more: houses of that many rooms, episodes starting far from
the goal where the house allows), with the first method; writes
benchmarks/results/esp_houses.json.

    .venv/bin/python benchmarks/esp.py [--episodes 6] [--methods oracle clip-unet]
    .venv/bin/python benchmarks/esp.py --rooms 1 2 4 6 --episodes 3 --methods oracle
"""

import argparse
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.esp.batch import make_esp_method  # noqa: E402
from sp_drake.esp.config import EspConfig  # noqa: E402
from sp_drake.esp.episode_run import run_episode  # noqa: E402
from sp_drake.esp.episodes import make_episodes, make_house_episodes  # noqa: E402

COMPONENTS = ("render", "sp", "mapping", "planning", "control")


def _median(values) -> float:
    return round(statistics.median(values), 4)


def measure(method_name: str, episodes, config: EspConfig) -> dict:
    method = make_esp_method(method_name)
    rows = []
    for episode in episodes:
        result = run_episode(episode, method, method_name=method_name, config=config).result
        timings = dict(result.timings)
        timings["physics_and_rest"] = timings["total"] - timings.get("build", 0.0) - sum(
            timings.get(k, 0.0) for k in COMPONENTS)
        rows.append({"episode": result.episode_id, "success": result.success,
                     "sim_s": result.sim_time, "wall_s": result.wall_time,
                     "steps": result.steps, "timings": timings})
        print(f"  {method_name} {result.episode_id}: {result.wall_time:.1f} s wall, "
              f"{result.sim_time:.1f} s simulated, {'ok' if result.success else result.failure}",
              flush=True)
    return {
        "episodes": len(rows),
        "median_wall_s_per_episode": _median(r["wall_s"] for r in rows),
        "median_sim_s_per_episode": _median(r["sim_s"] for r in rows),
        "median_real_time_factor": _median(r["sim_s"] / r["wall_s"] for r in rows),
        "median_wall_ms_per_step": _median(1e3 * r["wall_s"] / max(r["steps"], 1) for r in rows),
        "median_wall_s_per_component": {
            k: _median(r["timings"].get(k, 0.0) for r in rows)
            for k in ("build", *COMPONENTS, "physics_and_rest")},
        "per_episode": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--methods", nargs="+", default=["oracle", "clip-unet"])
    parser.add_argument("--rooms", type=int, nargs="+", default=None,
                        help="figures per number of rooms (e.g. 1 2 4 6) instead of per method")
    parser.add_argument("--out", default=None, help="default results/esp.json "
                        "(results/esp_houses.json with --rooms)")
    args = parser.parse_args()
    results = Path(__file__).parent / "results"
    config = EspConfig()
    if args.rooms:
        return by_rooms(args, config, Path(args.out or results / "esp_houses.json"))
    args.out = args.out or str(results / "esp.json")
    episodes = make_episodes(scenes=args.episodes, per_scene=1, split="test", seed=0).episodes
    figures = {}
    for name in args.methods:
        figures[name] = measure(name, episodes, config)
        f = figures[name]
        print(f"{name}: {f['median_wall_s_per_episode']} s wall / episode, real-time factor "
              f"{f['median_real_time_factor']}, {f['median_wall_ms_per_step']} ms / step; "
              f"per component (s): {f['median_wall_s_per_component']}", flush=True)
    out = {"benchmark": "esp", "machine": machine_info(),
           "camera": [config.camera.width, config.camera.height],
           "perception_period_s": config.perception_period,
           "control_period_s": config.control_period, "time_step_s": config.time_step,
           "methods": figures}
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


def by_rooms(args, config: EspConfig, out: Path) -> None:
    method = args.methods[0]
    figures = {}
    for rooms in args.rooms:
        if rooms == 1:
            episodes = make_episodes(scenes=args.episodes, per_scene=1, split="test",
                                     seed=0).episodes
        else:
            episodes = make_house_episodes(houses=args.episodes, per_house=1, split="test",
                                           seed=0, rooms=(rooms,)).episodes
        figures[str(rooms)] = f = measure(method, episodes, config)
        print(f"{rooms} room(s): {f['median_wall_s_per_episode']} s wall / episode, real-time "
              f"factor {f['median_real_time_factor']}, {f['median_wall_ms_per_step']} ms / "
              f"step; per component (s): {f['median_wall_s_per_component']}", flush=True)
    record = {"benchmark": "esp_houses", "machine": machine_info(), "method": method,
              "camera": [config.camera.width, config.camera.height],
              "explore_max_steps": config.explore.max_steps, "rooms": figures}
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
