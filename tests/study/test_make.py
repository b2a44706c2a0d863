"""`study make` from real evaluation reports and from plain photos, and what it refuses."""

import json

import cv2
import numpy as np
import pytest

from sp_drake.cli import main
from sp_drake.data.dataset import SPDataset
from sp_drake.errors import ConfigError
from sp_drake.study.layout import KEY_FILE, load_key, load_study
from sp_drake.study.make import NEUTRAL_COLOR
from tests.study.conftest import METHODS, make_tiny_study, synthetic_images


@pytest.fixture(scope="module")
def reports(tiny_dataset, tmp_path_factory):
    """Real `sp-drake eval` reports of three methods on the tiny dataset's val split."""
    root, _ = tiny_dataset
    out = tmp_path_factory.mktemp("reports")
    for name, method in (("oracle", "oracle"), ("middle", "center"), ("noise", "random")):
        assert main(["eval", "--data", str(root), "--split", "val", "--method", method,
                     "--out", str(out / name), "--quiet"]) == 0
    return root, [out / n for n in ("oracle", "middle", "noise")]


def test_study_from_reports_predicts_the_reports_masks_again(reports, tmp_path, capsys):
    root, dirs = reports
    n = len(SPDataset(root, "val"))
    out = tmp_path / "study"
    assert main(["study", "make", "--reports", *map(str, dirs), "--images", str(n),
                 "--per-participant", "2", "--seed", "3", "--out", str(out), "--quiet"]) == 0
    assert f"wrote a study of {n} images x 3 methods" in capsys.readouterr().out
    study, key = load_study(out), load_key(out)
    assert key["methods"] == ["oracle", "middle", "noise"] and len(study.items) == n
    assert all(s["score_mismatches"] == 0 for s in key["sources"]["methods"].values())
    dataset = SPDataset(root, "val")
    samples = {r["id"]: i for i, r in enumerate(dataset.records)}
    checked = 0
    for item_id, entry in key["items"].items():
        sample = dataset.raw(samples[entry["source"]])
        oracle = next(c for c, m in entry["candidates"].items() if m == "oracle")
        shown = cv2.cvtColor(cv2.imread(str(out / "media" / item_id / f"{oracle}.jpg")),
                             cv2.COLOR_BGR2RGB).astype(int)
        tinted = np.abs(shown - NEUTRAL_COLOR).sum(axis=2) < 120
        if (sample.target > 0).sum() > 20:  # the oracle's candidate shows the target
            assert (tinted & (sample.target > 0)).sum() > 0.5 * (sample.target > 0).sum()
            checked += 1
    assert checked >= 1


def test_reports_on_different_splits_are_refused(reports, tmp_path):
    root, dirs = reports
    other = tmp_path / "test_split"
    assert main(["eval", "--data", str(root), "--split", "test", "--method", "center",
                 "--out", str(other), "--quiet"]) == 0
    from sp_drake.study.reports import images_from_reports

    with pytest.raises(ConfigError, match="different data"):
        images_from_reports([dirs[0], other], images=1, seed=0)
    with pytest.raises(ConfigError, match="not an evaluation report"):
        images_from_reports([dirs[0], tmp_path], images=1, seed=0)


def test_study_from_photos(tmp_path, capsys):
    photos = tmp_path / "photos"
    photos.mkdir()
    rng = np.random.default_rng(0)
    for name in ("kitchen.jpg", "den.png"):
        cv2.imwrite(str(photos / name), rng.integers(0, 255, (60, 80, 3), dtype=np.uint8))
    (photos / "notes.txt").write_text("not a photo")
    out = tmp_path / "study"
    assert main(["study", "make", "--images-dir", str(photos), "--methods", "center,random",
                 "--objects", "cushion", "book", "--images", "4", "--per-participant", "2",
                 "--out", str(out), "--quiet"]) == 0
    key = load_key(out)
    assert sorted((e["source"], e["object"]) for e in key["items"].values()) == [
        ("den.png", "book"), ("den.png", "cushion"), ("kitchen.jpg", "book"),
        ("kitchen.jpg", "cushion")]
    assert (cv2.imread(str(out / "media" / "i0001" / "A.jpg")).shape == (60, 80, 3))


@pytest.mark.parametrize("args, message", [
    (["--methods", "oracle,center"], "need simulator ground truth"),
    ([], "needs --methods"),
    (["--methods", "center,random", "--images", "99"], "only 2 are available"),
    (["--methods", "center,random", "--per-participant", "5", "--images", "2"],
     "more than the study's 2 images"),
    (["--methods", "center,center"], "distinct names"),
])
def test_bad_study_requests_are_one_line_and_exit_2(tmp_path, capsys, args, message):
    photos = tmp_path / "photos"
    photos.mkdir()
    cv2.imwrite(str(photos / "a.png"), np.zeros((20, 20, 3), np.uint8))
    argv = ["study", "make", "--images-dir", str(photos), "--objects", "cushion", "book",
            "--out", str(tmp_path / "study"), "--quiet"]
    if "--images" not in args:
        argv += ["--images", "2"]
    if "--per-participant" not in args:
        argv += ["--per-participant", "1"]
    assert main(argv + args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_an_existing_study_is_never_overwritten(tmp_path):
    study = make_tiny_study(tmp_path / "study")
    before = (study.root / KEY_FILE).read_bytes()
    with pytest.raises(ConfigError, match="not an empty folder"):
        make_tiny_study(study.root)
    assert (study.root / KEY_FILE).read_bytes() == before


def test_candidates_are_shuffled_per_item_and_named_by_letters(tmp_path):
    from sp_drake.study.make import write_study

    study = write_study(synthetic_images(12), tmp_path / "s", methods=list(METHODS),
                        sources={}, per_participant=2, seed=5)
    key = load_key(study.root)
    orders = {tuple(e["candidates"].values()) for e in key["items"].values()}
    assert len(orders) > 1  # not the same method behind "A" every time
    items = json.loads((study.root / "items.json").read_text())["items"]
    assert all(i["candidates"] == ["A", "B", "C"] for i in items)
