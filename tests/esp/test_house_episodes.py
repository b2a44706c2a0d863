"""House episodes: far starts, the shortest path and SPL, the per-rooms tables, the replay's
view, and a short two-room episode end to end through a door."""

import base64
import math
import re

import numpy as np
import pytest
import yaml

from sp_drake.errors import ConfigError
from sp_drake.esp.batch import make_esp_method, run_and_write
from sp_drake.esp.config import EspConfig, ExploreConfig
from sp_drake.esp.episodes import (Episode, episode_scene, load_episodes, make_house_episodes,
                                   save_episodes)
from sp_drake.esp.meshcat_view import house_view
from sp_drake.esp.path_metrics import shortest_placement_path, spl
from sp_drake.esp.summary import markdown, summarize
from sp_drake.perception.surface_oracle import placeable_kinds
from sp_drake.sim.scene.house_sampler import sample_house
from sp_drake.sim.scene.house_spec import room_at
from sp_drake.sim.scene.sampler import sample_scene


@pytest.fixture(scope="module")
def house_episodes():
    return make_house_episodes(houses=3, per_house=3, split="val", seed=1, rooms=(2, 3))


def test_house_episodes_start_far_from_every_valid_receptacle(house_episodes, tmp_path):
    episodes = house_episodes.episodes
    assert len(episodes) == 9 and len({e.episode_id for e in episodes}) == 9
    assert [e.house_rooms for e in episodes][::3] == [2, 3, 2]
    assert sum(e.far_start for e in episodes) >= len(episodes) / 2
    for e in episodes:
        scene, _ = episode_scene(e)
        start_room = room_at(scene.rooms, *e.start[:2])
        assert start_room is not None and start_room.name == e.start_room
        kinds = set(placeable_kinds(e.category))
        in_start_room = [f for f in scene.furniture if f.kind in kinds
                         and room_at(scene.rooms, *f.xy).name == e.start_room]
        assert (not in_start_room) == e.far_start
    path = save_episodes(house_episodes, tmp_path / "ep.yaml")
    assert load_episodes(path) == house_episodes


def test_version_1_episode_files_still_load(tmp_path):
    path = tmp_path / "v1.yaml"
    path.write_text(yaml.safe_dump({"version": 1, "episodes": [
        {"episode_id": "a", "scene_id": 3, "scene_seed": 3, "room_type": "kitchen",
         "category": "toaster", "start": [1.0, 1.0, 0.0]}]}))
    (episode,) = load_episodes(path).episodes
    assert episode.house_rooms == 0 and not episode.far_start


def test_bad_house_requests_are_refused():
    with pytest.raises(ConfigError, match="house sizes"):
        make_house_episodes(houses=1, per_house=1, rooms=(1,))
    with pytest.raises(ConfigError, match="at least one house"):
        make_house_episodes(houses=0, per_house=1)


def test_shortest_path_goes_round_walls_and_spl_weighs_it():
    house = sample_house(5, 2)
    kinds = set(placeable_kinds("toaster"))
    counter = next(f for f in house.furniture if f.kind in kinds)
    other = next(r for r in house.rooms if r.name != room_at(house.rooms, *counter.xy).name)
    start = ((other.bounds[0] + other.bounds[2]) / 2, (other.bounds[1] + other.bounds[3]) / 2)
    shortest = shortest_placement_path(house, "toaster", start, robot_radius=0.28, margin=0.2)
    nearest = min(math.dist(start, f.xy) - max(f.size[:2]) / 2 - 0.48
                  for f in house.furniture if f.kind in kinds)
    assert math.isfinite(shortest) and shortest >= nearest - 0.05
    assert shortest_placement_path(house, "trash can", start, robot_radius=0.28,
                                   margin=0.2) == 0.0
    no_counter = sample_scene(1, "bedroom")
    assert shortest_placement_path(no_counter, "toaster", (1, 1), robot_radius=0.28,
                                   margin=0.2) == math.inf
    assert spl(True, 2.0, 8.0) == 0.25 and spl(True, 2.0, 1.5) == 1.0
    assert spl(False, 2.0, 2.0) == 0.0 and spl(True, math.inf, 3.0) == 0.0


def test_summary_has_spl_and_a_row_per_number_of_rooms():
    def record(rooms, success, spl_value):
        return {"method": "oracle", "scene_id": rooms, "category": "vase", "success": success,
                "failure": "" if success else "navigation", "wall_time": 10.0,
                "sim_time": 30.0, "steps": 50, "path_length": 4.0, "coverage_m2": 20.0,
                "room_area_m2": 40.0, "timings": {}, "house_rooms": rooms, "spl": spl_value,
                "shortest_path": 2.0, "far_start": True, "first_sight_step": 4}

    summary = summarize([record(2, True, 0.5), record(2, False, 0.0), record(4, True, 0.25)])
    oracle = summary["methods"]["oracle"]
    assert oracle["spl"] == pytest.approx(0.25)
    assert oracle["per_rooms"]["2"]["success_rate"] == 0.5
    assert oracle["per_rooms"]["4"]["spl"] == 0.25
    text = markdown(summary)
    assert "per number of rooms" in text and "| 2 rooms | 4 rooms |" in text


def test_the_replay_looks_at_the_whole_house_from_above():
    house = sample_house(2, 4)
    camera, target = house_view(house)
    assert target[0] == pytest.approx(house.room.width / 2)
    assert camera[2] > max(house.room.width, house.room.depth) * 0.9
    assert camera[1] < target[1]  # from the front, at a slant: walls read


@pytest.mark.slow
def test_a_two_room_episode_explores_through_the_door(tmp_path):
    episodes = make_house_episodes(houses=1, per_house=2, split="val", seed=4, rooms=(2,),
                                   categories=("toaster",))
    episode = next(e for e in episodes.episodes if e.far_start)
    config = EspConfig(max_sim_time=150.0, explore=ExploreConfig(max_steps=140))
    record = run_and_write(episode, make_esp_method("oracle"), method_name="oracle",
                           out=tmp_path, config=config)
    assert record["failure"] != "error", record["reason"]
    assert record["success"], record["reason"]
    assert record["house_rooms"] == 2 and record["far_start"]
    assert 0 < record["spl"] <= 1 and record["shortest_path"] > 0
    assert record["path_length"] >= record["shortest_path"] * record["spl"] - 1e-6
    assert record["first_sight_step"] >= 0
    curve = np.array(record["coverage_curve"])
    assert (np.diff(curve[:, 1]) >= -1e-6).all() and curve[-1, 1] > 0.5 * record["room_area_m2"]
    scene, _ = episode_scene(episode)
    rooms = {room_at(scene.rooms, *record["placement"]["position"][:2]).name,
             episode.start_room}
    assert len(rooms) == 2  # it placed the toaster in the other room


def _decoded_html(path) -> bytes:
    """The messages a static Meshcat page carries (base64-encoded msgpack)."""
    chunks = re.findall(r"[A-Za-z0-9+/=]{200,}", path.read_text())
    out = []
    for chunk in chunks:
        try:
            out.append(base64.b64decode(chunk))
        except ValueError:
            continue
    return b"".join(out)


def test_a_meshcat_replay_sets_and_keys_the_view(house_episodes, tmp_path):
    from pydrake.geometry import StartMeshcat

    episode = house_episodes.episodes[0]
    run_and_write(episode, make_esp_method("oracle"), method_name="oracle", out=tmp_path,
                  config=EspConfig(max_sim_time=3.0), meshcat=StartMeshcat())
    html = tmp_path / "meshcat" / "oracle" / f"{episode.episode_id}.html"
    assert _decoded_html(html).count(b"/Cameras/default") >= 2  # the pose, then its keys
