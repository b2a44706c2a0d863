"""Batch jobs on a real Ray started on 127.0.0.1 by the test: a 3-scene dataset and a
2-episode eSP batch give the same outputs as the local executor, and a Ray worker killed
with SIGKILL mid-generation is retried into a complete, valid dataset."""

import json
import signal
import threading
import time

import psutil
import pytest

from sp_drake.data.format import read_manifest
from sp_drake.data.generate import generate_dataset
from sp_drake.data.validate import validate_dataset
from sp_drake.esp.batch import run_batch
from sp_drake.esp.config import EspConfig
from sp_drake.esp.episodes import Episode, EpisodeSet
from sp_drake.executor import Executor
from sp_drake.sim.scene.scene_spec import FurnitureSpec, ObjectSpec, RoomSpec, SceneSpec, save_scene
from tests.conftest import tiny_config

ray = pytest.importorskip("ray")

RAY = Executor(kind="ray", workers=2)


@pytest.fixture(scope="module")
def local_ray():
    """One Ray for the module (starting one costs seconds): 2 CPUs, no dashboard."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _files(root):
    return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.name != "dataset.json"}


def test_a_dataset_generated_on_ray_is_the_local_one(local_ray, tiny_dataset, tmp_path):
    local_root, local_records = tiny_dataset
    records = generate_dataset(tmp_path / "sp", tiny_config(), executor=RAY, progress=False)
    assert records == local_records
    assert _files(tmp_path / "sp") == _files(local_root)


def _kill_one_ray_task(killed: list, stop: threading.Event) -> None:
    """SIGKILL the first Ray worker seen running a task (Ray titles it ray::_call)."""
    while not stop.is_set() and not killed:
        for proc in psutil.process_iter(["pid", "cmdline"]):
            if any("ray::_call" in part for part in proc.info["cmdline"] or []):
                time.sleep(0.5)  # mid-task: it has started writing its scene
                proc.send_signal(signal.SIGKILL)
                killed.append(proc.info["pid"])
                return
        time.sleep(0.05)


def test_a_ray_worker_killed_mid_run_is_retried(local_ray, tiny_dataset, tmp_path):
    killed, stop = [], threading.Event()
    killer = threading.Thread(target=_kill_one_ray_task, args=(killed, stop), daemon=True)
    killer.start()
    try:
        records = generate_dataset(tmp_path / "sp", tiny_config(), executor=RAY,
                                   progress=False)
    finally:
        stop.set()
        killer.join(timeout=5)
    assert killed, "no Ray worker was seen running a task"
    assert records == tiny_dataset[1]  # every scene there, none recorded as failed
    assert validate_dataset(tmp_path / "sp") == []
    assert read_manifest(tmp_path / "sp") == records


def _room(tmp_path):
    scene = SceneSpec(room=RoomSpec(width=3.0, depth=3.0), furniture=[
        FurnitureSpec(name="table_1", kind="table", xy=[1.5, 2.3], size=[1.0, 0.6, 0.75])],
        objects=[ObjectSpec(name="vase_1", category="vase", xyz=[1.5, 2.3, 0.75],
                            size=[0.12, 0.12, 0.25], support="table_1", surface="top")])
    return save_scene(scene, tmp_path / "room.yaml")


def _outcome(out, episode_id):
    """An episode's JSON without its wall-clock timings."""
    record = json.loads((out / "episodes" / "oracle" / f"{episode_id}.json").read_text())
    return {k: v for k, v in record.items() if k not in ("wall_time", "timings")}


def test_an_esp_batch_on_ray_is_the_local_one(local_ray, tmp_path):
    room = str(_room(tmp_path))
    episodes = EpisodeSet(episodes=[
        Episode(episode_id=f"e{k}", category="vase", start=[1.5, 0.9, yaw],
                scene_file=room) for k, yaw in enumerate((0.0, 1.5))])
    config = EspConfig(max_sim_time=4.0)
    run_batch(episodes, method_name="oracle", out=tmp_path / "local", config=config,
              progress=False)
    run_batch(episodes, method_name="oracle", out=tmp_path / "ray", config=config,
              executor=RAY, progress=False)
    for e in episodes.episodes:
        assert _outcome(tmp_path / "ray", e.episode_id) == \
            _outcome(tmp_path / "local", e.episode_id)
        assert (tmp_path / "ray" / "maps" / "oracle" / f"{e.episode_id}.png").is_file()
