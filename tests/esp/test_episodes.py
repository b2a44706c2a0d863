"""Episodes: held-out scenes, feasible categories, free start poses, a file that round-trips."""

import pytest

from sp_drake.data.config import DatasetConfig
from sp_drake.data.scene_samples import split_of
from sp_drake.errors import CategoryError, ConfigError
from sp_drake.esp.episodes import (ESP_CATEGORIES, episode_scene, load_episodes,
                                   make_episodes, save_episodes)
from sp_drake.sim.scene.footprints import Rect, overlaps


@pytest.fixture(scope="module")
def episodes():
    return make_episodes(scenes=2, per_scene=3, split="test", seed=0)


def test_episodes_come_from_held_out_scenes_and_repeat(episodes):
    dataset = DatasetConfig()
    assert len(episodes.episodes) == 6
    assert len({e.scene_id for e in episodes.episodes}) == 2
    assert all(split_of(dataset, e.scene_id) == "test" for e in episodes.episodes)
    again = make_episodes(scenes=2, per_scene=3, split="test", seed=0)
    assert again == episodes
    other = make_episodes(scenes=2, per_scene=3, split="test", seed=1)
    assert other != episodes


def test_the_carried_category_is_out_of_the_scene_and_the_start_is_free(episodes):
    assert "trash can" not in ESP_CATEGORIES and len(ESP_CATEGORIES) == 8
    for e in episodes.episodes:
        scene, carried = episode_scene(e)
        assert carried.category == e.category
        assert all(o.category != e.category for o in scene.objects)
        for f in scene.furniture:
            probe = Rect(e.start[0], e.start[1], 0.0, 1e-3, 1e-3)
            assert not overlaps(probe, Rect(f.xy[0], f.xy[1], f.yaw, f.size[0], f.size[1]), 0.6)


def test_file_round_trip_and_bad_files(episodes, tmp_path):
    path = save_episodes(episodes, tmp_path / "episodes.yaml")
    assert load_episodes(path) == episodes
    bad = tmp_path / "bad.yaml"
    bad.write_text("episodes: [{episode_id: a, category: cushion, start: [1, 2]}]\n")
    with pytest.raises(ConfigError, match="start"):
        load_episodes(bad)
    bad.write_text("episodes: [{episode_id: a, category: spaceship}]\n")
    with pytest.raises(CategoryError):
        load_episodes(bad)
    bad.write_text("episodes: [{episode_id: a, colour: red}]\n")
    with pytest.raises(ConfigError):
        load_episodes(bad)
    with pytest.raises(ConfigError):
        load_episodes(tmp_path / "missing.yaml")


def test_too_many_scenes_is_refused():
    with pytest.raises(ConfigError, match="usable scenes"):
        make_episodes(scenes=50, per_scene=1, split="test",
                      dataset=DatasetConfig(scenes=20))
