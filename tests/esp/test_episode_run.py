"""End to end: the whole eSP diagram, one short episode in a tiny room, with the oracle."""

import json

import pytest

from sp_drake.esp.batch import make_esp_method, result_path, run_and_write
from sp_drake.esp.config import EspConfig
from sp_drake.esp.episodes import Episode
from sp_drake.esp.summary import write_summary
from sp_drake.sim.scene.scene_spec import FurnitureSpec, ObjectSpec, RoomSpec, SceneSpec, save_scene


@pytest.fixture(scope="module")
def tiny_room(tmp_path_factory):
    """A 3 x 3 m room with a table; the vase on it is what the robot will hold."""
    scene = SceneSpec(room=RoomSpec(width=3.0, depth=3.0), furniture=[
        FurnitureSpec(name="table_1", kind="table", xy=[1.5, 2.3], size=[1.0, 0.6, 0.75])],
        objects=[ObjectSpec(name="vase_1", category="vase", xyz=[1.5, 2.3, 0.75],
                            size=[0.12, 0.12, 0.25], support="table_1", surface="top")])
    return save_scene(scene, tmp_path_factory.mktemp("room") / "room.yaml")


@pytest.mark.slow
def test_oracle_episode_in_a_tiny_room_succeeds(tiny_room, tmp_path):
    episode = Episode(episode_id="tiny-vase", category="vase", start=[1.5, 0.9, 0.0],
                      scene_file=str(tiny_room))
    config = EspConfig(max_sim_time=60.0)
    record = run_and_write(episode, make_esp_method("oracle"), method_name="oracle",
                           out=tmp_path, config=config)
    assert record["success"], record["reason"]
    assert record["failure"] == ""
    assert "table_1" in record["placement"]["supports"]
    assert abs(record["placement"]["position"][2] - 0.75) < 0.03  # resting on the top
    assert record["steps"] > 10 and record["path_length"] > 0.1
    chosen = [c for c in record["goal_candidates"] if c["chosen"]]
    assert len(chosen) == 1 and chosen[0]["valid"] and chosen[0]["kinds"] == ["table"]
    assert chosen[0]["cells"] >= 5 and 0.5 < chosen[0]["peak"] <= 1.0
    assert chosen[0]["attempt"] == 0  # the first region gone to
    assert all(c["attempt"] is None for c in record["goal_candidates"] if not c["chosen"])
    assert json.loads(result_path(tmp_path, "oracle", "tiny-vase").read_text()) == record
    assert (tmp_path / "maps" / "oracle" / "tiny-vase.png").stat().st_size > 1000
    summary, table = write_summary(tmp_path)
    assert summary["methods"]["oracle"]["success_rate"] == 1.0
    assert "| oracle | 1 | 1 | 100.0% |" in table


def test_a_method_that_sees_nothing_fails_as_wrong_sp(tiny_room, tmp_path):
    class Blind:
        name = "blind"

        def predict(self, image, category, **context):
            import numpy as np
            return np.zeros(image.shape[:2], np.float32)

    episode = Episode(episode_id="tiny-blind", category="vase", start=[1.5, 0.9, 0.0],
                      scene_file=str(tiny_room))
    record = run_and_write(episode, Blind(), method_name="blind", out=tmp_path,
                           config=EspConfig(max_sim_time=30.0))
    assert not record["success"]
    assert record["failure"] == "wrong_sp" and record["reason"].startswith("no_sp")


def test_a_broken_scene_file_is_an_error_episode_not_a_crash(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("room: {width: -1}\n")
    episode = Episode(episode_id="broken", category="vase", scene_file=str(bad))
    record = run_and_write(episode, make_esp_method("oracle"), method_name="oracle",
                           out=tmp_path, config=EspConfig(max_sim_time=5.0))
    assert record["failure"] == "error" and "SceneError" in record["reason"]
