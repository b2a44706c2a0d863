"""Running many eSP episodes: a process pool, one JSON and one map PNG per episode written
as each finishes, reruns that skip finished episodes, and an optional Meshcat recording.

Layout under the output folder: ``episodes/<method>/<episode id>.json``,
``maps/<method>/<episode id>.png``, ``meshcat/<method>/<episode id>.html``, and the
tables of `esp.summary`.
"""

import json
import logging
import multiprocessing
import os
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from sp_drake.errors import ConfigError
from sp_drake.esp.config import EspConfig
from sp_drake.esp.episode_map import write_episode_figure
from sp_drake.esp.episode_run import run_episode
from sp_drake.esp.episodes import EpisodeSet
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


_WORKER: dict = {}


def _init_worker(method_name: str, options: dict, config: EspConfig, threads: int) -> None:
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass
    _WORKER.update(method=make_esp_method(method_name, **options), name=method_name,
                   config=config)


def _work(args) -> dict:
    episode, out = args
    return run_and_write(episode, _WORKER["method"], method_name=_WORKER["name"], out=out,
                         config=_WORKER["config"])


def run_batch(episodes: EpisodeSet, *, method_name: str, out, method_options=None,
              workers: int = 1, config: EspConfig | None = None,
              progress: bool = True) -> list[dict]:
    """Run every episode not finished yet under `out`; returns the new records."""
    config = (config or EspConfig()).check()
    options = dict(method_options or {})
    make_esp_method(method_name, **options)  # a bad name or option fails before any work
    todo = [e for e in episodes.episodes if not finished(out, method_name, e.episode_id)]
    skipped = len(episodes.episodes) - len(todo)
    if skipped:
        logger.info("%d episodes already finished under %s; skipped", skipped, out)
    records = []
    bar = tqdm(total=len(todo), desc=f"eSP {method_name}", unit="episode",
               disable=not progress)
    threads = max(1, (os.cpu_count() or 1) // max(1, workers))
    if workers <= 1:
        _init_worker(method_name, options, config, threads)
        for episode in todo:
            records.append(_work((episode, out)))
            bar.update()
    else:
        context = multiprocessing.get_context("spawn")
        with context.Pool(workers, initializer=_init_worker,
                          initargs=(method_name, options, config, threads)) as pool:
            for record in pool.imap_unordered(_work, [(e, out) for e in todo]):
                records.append(record)
                bar.update()
    bar.close()
    return records
