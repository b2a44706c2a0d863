"""Running many eSP episodes: one task per episode on an `Executor` (local processes or
Ray), one JSON and one map PNG per episode written as each finishes, reruns that skip
finished episodes, and an optional Meshcat recording.

Layout under the output folder: ``episodes/<method>/<episode id>.json``,
``maps/<method>/<episode id>.png``, ``meshcat/<method>/<episode id>.html``, and the
tables of `esp.summary`.
"""

import json
import logging
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from sp_drake.errors import ConfigError
from sp_drake.esp.config import EspConfig
from sp_drake.esp.episode_map import write_episode_figure
from sp_drake.esp.episode_run import EpisodeResult, run_episode
from sp_drake.esp.episodes import EpisodeSet
from sp_drake.executor import Executor, TaskCost, run_tasks
from sp_drake.files import atomic_write_text
from sp_drake.perception.methods import METHOD_NAMES, make_method
from sp_drake.perception.surface_oracle import SurfaceOracle

logger = logging.getLogger(__name__)

ESP_METHODS = ("oracle", "prior-detector", "clip-unet", "random", "center")


def make_esp_method(name: str, **options):
    """An SP method for the embodied task; "oracle" is the surface oracle (see
    `surface_oracle`), every other name is `make_method`'s."""
    if name == "oracle":
        return SurfaceOracle()
    if name not in METHOD_NAMES:
        raise ConfigError(f"unknown SP method {name!r}; expected one of {', '.join(ESP_METHODS)}")
    return make_method(name, **options)


def result_path(out, method: str, episode_id: str) -> Path:
    return Path(out) / "episodes" / method / f"{episode_id}.json"


def finished(out, method: str, episode_id: str) -> bool:
    path = result_path(out, method, episode_id)
    try:
        json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return True


def run_and_write(episode, method, *, method_name: str, out, config: EspConfig,
                  meshcat=None) -> dict:
    """Run one episode and write its JSON and map; returns the JSON's content."""
    run = run_episode(episode, method, method_name=method_name, config=config, meshcat=meshcat)
    record = asdict(run.result)
    write_episode_figure(run, Path(out) / "maps" / method_name / f"{episode.episode_id}.png")
    if meshcat is not None:
        atomic_write_text(Path(out) / "meshcat" / method_name / f"{episode.episode_id}.html",
                          meshcat.StaticHtml())
    atomic_write_text(result_path(out, method_name, episode.episode_id),
                      json.dumps(record, indent=1, default=float))
    return record


def record_lost(episode, *, method_name: str, out, reason: str) -> dict:
    """Write `episode` as an ``error`` episode whose task never finished (its worker was
    lost for good, or the task raised); returns the JSON's content."""
    record = asdict(EpisodeResult(
        episode_id=episode.episode_id, scene_id=episode.scene_id, room_type=episode.room_type,
        category=episode.category, method=method_name, failure="error",
        reason=f"task failed: {reason}"))
    atomic_write_text(result_path(out, method_name, episode.episode_id),
                      json.dumps(record, indent=1, default=float))
    return record


# An episode: one core, the Drake diagram with the Stretch's meshes and an SP model; a
# worker is replaced every few episodes, as each keeps some of its diagram's memory.
EPISODE_COST = TaskCost(cpus=1, memory_mb=2500, max_per_worker=5)


def _worker_state(method_name: str, options: dict, config: EspConfig, threads: int) -> dict:
    """Built once per worker process: the SP method (a model loads once)."""
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass
    return {"method": make_esp_method(method_name, **options), "name": method_name,
            "config": config}


def _work(state: dict, job) -> dict:
    episode, out = job
    return run_and_write(episode, state["method"], method_name=state["name"], out=out,
                         config=state["config"])


def run_batch(episodes: EpisodeSet, *, method_name: str, out, method_options=None,
              workers: int = 1, executor: Executor | None = None,
              config: EspConfig | None = None, progress: bool = True) -> list[dict]:
    """Run every episode not finished yet under `out` on `executor` (default: `workers`
    local processes); returns the new records."""
    config = (config or EspConfig()).check()
    executor = (executor or Executor(workers=workers)).check()
    options = dict(method_options or {})
    make_esp_method(method_name, **options)  # a bad name or option fails before any work
    todo = [e for e in episodes.episodes if not finished(out, method_name, e.episode_id)]
    skipped = len(episodes.episodes) - len(todo)
    if skipped:
        logger.info("%d episodes already finished under %s; skipped", skipped, out)
    records = []
    bar = tqdm(total=len(todo), desc=f"eSP {method_name}", unit="episode",
               disable=not progress)
    threads = executor.threads_per_task(EPISODE_COST)

    def lost(job, reason: str) -> None:
        records.append(record_lost(job[0], method_name=method_name, out=out, reason=reason))
        bar.update()

    for _, record in run_tasks(_work, [(e, out) for e in todo], executor=executor,
                               setup=_worker_state,
                               setup_args=(method_name, options, config, threads),
                               on_failure=lost, cost=EPISODE_COST):
        records.append(record)
        bar.update()
    bar.close()
    return records
