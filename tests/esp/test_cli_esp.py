"""`sp-drake esp`: episodes written, bad files and options as one line with exit 2."""

import json

from sp_drake.cli import main
from sp_drake.esp.episodes import load_episodes, save_episodes


def test_esp_episodes_then_bad_runs(tmp_path, capsys):
    path = tmp_path / "episodes.yaml"
    assert main(["esp", "episodes", "--scenes", "1", "--per-scene", "2", "--out", str(path)]) == 0
    assert len(load_episodes(path).episodes) == 2
    assert "2 episodes in 1 test scenes" in capsys.readouterr().out
    bad_config = tmp_path / "esp.yaml"
    bad_config.write_text("max_sim_time: soon\n")
    assert main(["esp", "run", "--episodes", str(path), "--config", str(bad_config),
                 "--out", str(tmp_path / "runs")]) == 2
    assert "eSP config schema" in capsys.readouterr().err
    assert main(["esp", "run", "--episodes", str(tmp_path / "none.yaml"),
                 "--out", str(tmp_path / "runs")]) == 2
    assert "cannot read episodes file" in capsys.readouterr().err
    assert main(["esp", "episodes", "--scenes", "0", "--out", str(path)]) == 2
    assert main(["esp", "episodes", "--categories", "spaceship", "--out", str(path)]) == 2
    assert "unknown object category" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()  # nothing was run or written


def test_esp_summary_of_an_empty_folder(tmp_path, capsys):
    assert main(["esp", "summary", "--out", str(tmp_path)]) == 0
    assert "| method |" in capsys.readouterr().out


def test_esp_summary_of_the_episodes_of_one_file(tmp_path, capsys):
    path = tmp_path / "episodes.yaml"
    assert main(["esp", "episodes", "--scenes", "2", "--per-scene", "2", "--out", str(path)]) == 0
    episodes = load_episodes(path)
    run = tmp_path / "run"
    for i, episode in enumerate(episodes.episodes):  # 1 success in the first 2, 2 in all 4
        record = {"episode_id": episode.episode_id, "scene_id": episode.scene_id,
                  "method": "oracle", "category": episode.category, "success": i in (0, 3),
                  "failure": "" if i in (0, 3) else "place", "wall_time": 1.0,
                  "sim_time": 2.0, "steps": 3, "path_length": 1.0, "coverage_m2": 1.0,
                  "room_area_m2": 2.0, "timings": {}}
        out = run / "episodes" / "oracle" / f"{episode.episode_id}.json"
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(record))
    episodes.episodes = episodes.episodes[:3]
    save_episodes(episodes, tmp_path / "first3.yaml")
    capsys.readouterr()
    assert main(["esp", "summary", "--out", str(run), "--episodes",
                 str(tmp_path / "first3.yaml")]) == 0
    assert "| oracle | 3 |" in capsys.readouterr().out
    part = json.loads((run / "summary.first3.json").read_text())["methods"]["oracle"]
    assert part["episodes"] == 3 and abs(part["success_rate"] - 1 / 3) < 1e-9
    assert main(["esp", "summary", "--out", str(run)]) == 0
    whole = json.loads((run / "summary.json").read_text())["methods"]["oracle"]
    assert whole["episodes"] == 4 and whole["success_rate"] == 0.5
    assert main(["esp", "summary", "--out", str(tmp_path / "nothing")]) == 2
    assert "no run folder" in capsys.readouterr().err
