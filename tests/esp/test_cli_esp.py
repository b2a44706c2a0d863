"""`sp-drake esp`: episodes written, bad files and options as one line with exit 2."""

from sp_drake.cli import main
from sp_drake.esp.episodes import load_episodes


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
