"""Evaluation of SP methods over samples, and the report files; on hand-made samples and
on a tiny rendered scene."""

import json
from dataclasses import dataclass

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from sp_drake.errors import ConfigError, ImageError
from sp_drake.evaluation import FIGURES, evaluate
from sp_drake.perception.methods import make_method
from sp_drake.report import compare, write_report
from sp_drake.sim.render.cameras import CameraSpec, Intrinsics
from sp_drake.sim.truth.ground_truth import instance_map
from sp_drake.sim.truth.labels import encode_label
from sp_drake.vocabulary import valid_receptacles

H, W = 48, 64
FLOOR, TABLE, SHELVES, BED = (encode_label(k, 1) for k in ("floor", "table", "shelves", "bed"))
TARGETS = {"book": (slice(20, 22), slice(6, 12)), "vase": (slice(4, 6), slice(30, 34)),
           "trash can": (slice(40, 46), slice(4, 10))}


@dataclass
class Sample:
    sample_id: str
    category: str
    rgb: np.ndarray
    target: np.ndarray
    receptacles: np.ndarray
    surfaces: np.ndarray
    labels: np.ndarray
    depth: np.ndarray
    intrinsics: Intrinsics


def make_sample(sample_id: str, category: str, seed: int = 0) -> Sample:
    """A 48x64 view: a table, shelves and a bed on the floor; their top rows are the
    upward surfaces; the target is where one instance of `category` stood."""
    labels = np.full((H, W), FLOOR, np.int32)
    top = np.zeros((H, W), bool)
    labels[20:35, 2:23], top[20:24, 2:23] = TABLE, True
    labels[4:35, 26:41], top[4:7, 26:41], top[18:21, 26:41] = SHELVES, True, True
    labels[30:45, 44:63], top[30:34, 44:63] = BED, True
    receptacles = instance_map(labels, valid_receptacles(category))
    target = np.zeros((H, W), np.int32)
    target[TARGETS[category]] = encode_label(category, 1)
    rgb = np.random.default_rng(seed).integers(0, 256, (H, W, 3), dtype=np.uint8)
    return Sample(sample_id, category, rgb, target, receptacles,
                  np.where(top, receptacles, 0).astype(np.int32), labels,
                  np.full((H, W), 2.0, np.float32), Intrinsics(W, H, 50.0, 50.0, W / 2, H / 2))


def _samples():
    return [make_sample(f"{c}-{i}", c, seed=i) for i in range(3)
            for c in ("book", "vase", "trash can")]


def test_oracle_scores_perfect_target_figures():
    ev = evaluate(make_method("oracle"), _samples())
    fig = ev.figures()
    assert fig["TrP"] == {"mean": 1.0, "n": 9, "ci95": [1.0, 1.0]}
    assert fig["target recall"]["mean"] == 1.0
    assert fig["RSP"]["n"] == 6 and fig["receptacle recall"]["n"] == 6  # trash can left out
    assert fig["RSP"]["mean"] == 1.0  # the book and vase targets lie on surfaces
    assert fig["RSR"]["mean"] == pytest.approx(0.5)  # one of two valid receptacles
    assert len(ev.examples) == 8 and ev.examples[0].prediction.dtype == bool


def test_official_mode_scores_a_single_component_as_zero():
    ev = evaluate(make_method("oracle"), _samples(), mode="official")
    assert ev.mode == "official" and ev.figures()["TrP"]["mean"] == 0.0


def test_prior_detector_figures_follow_from_the_prior_table():
    ev = evaluate(make_method("prior-detector"), [make_sample("b", "book")])
    (result,) = ev.results
    # book prior: table, shelves, bed (+ absent kinds); evaluation: table, shelves, ...
    assert (result.receptacles.tp, result.receptacles.fp) == (2, 1)
    assert result.receptacles.precision == pytest.approx(2 / 3)
    assert result.target.precision == 0.0  # whole receptacles: the book covers little
    vase = evaluate(make_method("prior-detector"), [make_sample("v", "vase")]).results[0]
    assert vase.receptacles.tp == 2 and vase.receptacles.fp == 0  # vase prior: table, shelf


def test_sanity_baselines_give_numbers_in_range_with_counts():
    samples = _samples()
    for name in ("random", "center"):
        fig = evaluate(make_method(name), samples).figures()
        for key, f in fig.items():
            assert f["mean"] is None or 0.0 <= f["mean"] <= 1.0, (name, key)
        assert fig["RSR"]["n"] == 6 and fig["target recall"]["n"] == 9


def test_per_category_tables():
    per = evaluate(make_method("oracle"), _samples()).per_category()
    assert list(per) == ["book", "trash can", "vase"]
    assert per["trash can"]["images"] == 3 and per["trash can"]["RSP"]["n"] == 0
    assert per["book"]["TrP"]["mean"] == 1.0


def test_a_prediction_of_the_wrong_size_is_an_error():
    class Broken:
        name = "broken"

        def predict(self, image, category, **context):
            return np.zeros((3, 3), np.float32)

    with pytest.raises(ImageError, match="broken"):
        evaluate(Broken(), _samples())


def test_report_files_and_comparison(tmp_path):
    samples = _samples()
    for name in ("oracle", "center"):
        method = make_method(name)
        paths = write_report(evaluate(method, samples, n_examples=4), tmp_path / name,
                             config=method.config(), n_resamples=200)
        assert sorted(paths) == ["chart", "examples", "markdown", "metrics"]
    data = json.loads((tmp_path / "oracle" / "metrics.json").read_text(),
                      parse_constant=lambda c: pytest.fail(f"{c} in metrics.json"))
    assert data["method"] == "oracle" and data["images"] == 9
    assert data["figures"]["TrP"]["mean"] == 1.0 and len(data["per_image"]) == 9
    assert data["per_image"][2]["surfaces"] is None  # a trash can
    md = (tmp_path / "oracle" / "report.md").read_text()
    assert "| TrP | 100.0 | 100.0–100.0 | 9 |" in md and "## Per category" in md
    grid = cv2.imread(str(tmp_path / "oracle" / "examples.png"))
    assert grid.shape[0] > 4 * 200 and grid.shape[1] > 4 * 320
    assert cv2.imread(str(tmp_path / "center" / "figures.png")) is not None
    table = compare([tmp_path / "oracle", tmp_path / "center"])
    lines = table.strip().splitlines()
    assert len(lines) == 4 and all(name in lines[0] for name in FIGURES)
    assert lines[2].startswith("| oracle | oracle | paper | 9 | 100.0 [100.0–100.0]")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="empty"):
        compare([tmp_path / "empty"])


def test_rendered_scene_end_to_end():
    """A table with a book, seen from above: a tiny generated dataset of one sample."""
    from sp_drake.sim.render.renderer import SceneRenderer
    from sp_drake.sim.scene.scene_spec import FurnitureSpec, ObjectSpec, RoomSpec, SceneSpec
    from sp_drake.sim.truth.view_ground_truth import render_with_ground_truth

    scene = SceneSpec(
        room_type="kitchen", room=RoomSpec(width=4.0, depth=4.0),
        furniture=[FurnitureSpec(name="table_1", kind="table", xy=[2.0, 2.0],
                                 size=[1.2, 0.8, 0.75])],
        objects=[ObjectSpec(name="book_1", category="book", xyz=[2.25, 2.0, 0.75],
                            size=[0.2, 0.28, 0.03], support="table_1", surface="top")])
    renderer = SceneRenderer(scene, camera=CameraSpec(width=80, height=60, fov_y_deg=60))
    X_WC = RigidTransform(RotationMatrix(np.diag([1.0, -1.0, -1.0])), [2.0, 2.0, 2.5])
    view = render_with_ground_truth(renderer, X_WC, ["book"])
    free, truth = view.categories["book"].frame_free, view.categories["book"].truth
    sample = Sample("render-0", "book", free.rgb, truth.target, truth.receptacles,
                    truth.surfaces, free.labels, free.depth, free.intrinsics)
    assert (truth.target > 0).any()
    oracle = evaluate(make_method("oracle"), [sample]).figures()
    assert oracle["TrP"]["mean"] == 1.0
    prior = evaluate(make_method("prior-detector"), [sample]).results[0]
    assert prior.surfaces.precision == 1.0 and prior.surfaces.recall == 1.0  # the table top
    assert prior.target.precision == 0.0  # the whole table is far more than the book
