"""`study results` on answers stored through the real server: the unblinded figures,
the files, and the token-free CLI path."""

import csv
import io
import json

from sp_drake.cli import main
from sp_drake.study.layout import load_key
from sp_drake.study.results import write_results
from sp_drake.study.store import Store
from tests.study.conftest import METHODS
from tests.study.web_client import post_answer, start_participant


def _rank_methods(server, study, order, participants=3):
    """Scripted participants who always put the methods in `order` (not a human result)."""
    key = load_key(study.root)
    for _ in range(participants):
        pid = start_participant(server.url)
        for item in Store(study).assigned(pid):
            letter = {m: c for c, m in key["items"][item]["candidates"].items()}
            assert post_answer(server.url, pid, item, [letter[m] for m in order])[0] == 200


def test_the_method_always_ranked_first_gets_100_percent(server, tiny_study, tmp_path):
    order = ["methodgamma", "methodalpha", "methodbeta"]
    _rank_methods(server, tiny_study, order)
    written = write_results(tiny_study.root, tmp_path / "res", n_resamples=200)
    data = written["data"]
    assert data["answers"] == 9 and data["participants"] == 3
    assert data["ranked_best"]["methodgamma"] == {"share": 1.0, "ci95": [1.0, 1.0]}
    assert [data["mean_rank"][m] for m in order] == [1.0, 2.0, 3.0]
    assert data["kendalls_w"]["overall"] == 1.0
    table = (tmp_path / "res" / "results.md").read_text()
    assert "| methodgamma | 100.0 | 100.0–100.0 | 1.00 |" in table
    assert json.loads((tmp_path / "res" / "results.json").read_text())["answers"] == 9
    assert (tmp_path / "res" / "hp.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader(io.StringIO((tmp_path / "res" / "answers.csv").read_text())))
    assert len(rows) == 9 and all([r["rank_1"], r["rank_2"], r["rank_3"]] == order
                                  for r in rows)
    assert {r["object"] for r in rows} == {"cushion"}


def test_results_cli_writes_into_the_study(server, tiny_study, capsys):
    _rank_methods(server, tiny_study, list(METHODS), participants=1)
    assert main(["study", "results", str(tiny_study.root), "--resamples", "100"]) == 0
    out = capsys.readouterr().out
    assert "| methodalpha | 100.0 |" in out
    assert (tiny_study.root / "results" / "answers.csv").is_file()


def test_results_of_a_folder_that_is_no_study_is_one_line(tmp_path, capsys):
    assert main(["study", "results", str(tmp_path)]) == 2
    assert "not a study folder" in capsys.readouterr().err
