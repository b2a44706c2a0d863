"""Object names by meaning: the sentence text encoder, nearest trained categories, the
stored name tables of a saved model, and the predict command's note."""

import cv2
import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file

from sp_drake.cli import main
from sp_drake.errors import CategoryError, SPError
from sp_drake.perception import text_encoders
from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig, read_model, write_model
from sp_drake.perception.placer import SemanticPlacer
from sp_drake.perception.text_encoders import FAR_SIMILARITY, nearest_category, object_name
from sp_drake.vocabulary import OBJECT_ALIASES, OBJECT_CATEGORIES

SIZE = (32, 48)


def _model(text: str) -> CLIPUNet:
    torch.manual_seed(0)
    return CLIPUNet(ModelConfig(encoder="resnet18", text_encoder=text,
                                input_size=SIZE)).eval()


@pytest.fixture(scope="module")
def sentence_model() -> CLIPUNet:
    return _model("sentence")


@pytest.fixture(scope="module")
def image() -> np.ndarray:
    return np.random.default_rng(0).integers(0, 256, (*SIZE, 3), dtype=np.uint8)


def _no_sentence_model(monkeypatch):
    def refuse(*args):
        raise AssertionError("the sentence model was asked for")
    monkeypatch.setattr(text_encoders, "sentence_model", refuse)
    monkeypatch.setattr(text_encoders, "sentence_embeddings", refuse)


@pytest.mark.parametrize("name, category", [
    ("throw pillow", "cushion"), ("desk lamp", "table lamp"), ("houseplant", "potted plant"),
    ("paperback", "book"), ("reading lamp", "table lamp"), ("wine glass", "vase"),
    ("Wall  Clock", "alarm clock"), ("recycling bin", "trash can")])
def test_names_are_nearest_to_the_category_they_mean(name, category):
    nearest, similarity = nearest_category(name)
    assert nearest == category and FAR_SIMILARITY <= similarity <= 1.0


@pytest.mark.parametrize("name", ["quantum chromodynamics", "tax return", "xyzzy"])
def test_unrelated_names_are_far_from_every_category(name):
    assert nearest_category(name)[1] < FAR_SIMILARITY


def test_names_are_normalised_and_empty_names_refused():
    assert object_name("  Throw   PILLOW ") == "throw pillow"
    for bad in ("", "   ", None):
        with pytest.raises(CategoryError, match="object name"):
            object_name(bad)


def test_categories_and_aliases_are_stored_in_the_model(sentence_model):
    text = sentence_model.text
    assert text.table.shape == (len(OBJECT_CATEGORIES), 384)
    assert set(text.stored_aliases()) == set(OBJECT_ALIASES)
    assert text.alias_table.shape == (len(OBJECT_ALIASES), 384)
    assert {"table", "alias_table", "alias_names"} <= {
        k.split(".")[-1] for k in sentence_model.state_dict() if k.startswith("text.")}


def test_a_name_outside_the_table_is_embedded_with_the_prompt(sentence_model):
    live = sentence_model.text.encode(["Wine  Glass"])[0]
    expected = text_encoders.sentence_embeddings(("a photo of a wine glass",))[0]
    torch.testing.assert_close(live, expected)


def test_an_alias_means_what_its_category_means(sentence_model, image):
    pillow, cushion, toaster = sentence_model.text.encode(["pillow", "cushion", "toaster"])
    assert torch.dot(pillow, cushion) > 0.5
    placer = SemanticPlacer(sentence_model, precision="fp32")
    probs = {n: placer.predict(image, n) for n in ("pillow", "cushion", "toaster")}
    assert (np.abs(probs["pillow"] - probs["cushion"]).mean()
            < np.abs(probs["pillow"] - probs["toaster"]).mean())


def test_any_name_gets_a_prediction(sentence_model, image):
    placer = SemanticPlacer(sentence_model, precision="fp32")
    assert placer.open_vocabulary
    batch = placer.predict_batch([image, image], ["wine glass", "quantum chromodynamics"])
    for prob in batch:
        assert prob.shape == SIZE and prob.dtype == np.float32
        assert 0.0 <= prob.min() and prob.max() <= 1.0
    with pytest.raises(CategoryError, match="empty"):
        placer.predict(image, " ")


def test_a_name_outside_the_vocabulary_is_cut_by_its_nearest_category(sentence_model):
    from sp_drake.perception.placer import PEAK_AREAS, PEAK_MARGINS

    placer = SemanticPlacer(sentence_model, precision="fp32")
    assert placer.area_for("paperback") == PEAK_AREAS["book"] != PEAK_AREAS["cushion"]
    assert placer.area_for("throw pillow") == PEAK_AREAS["cushion"]
    margins = SemanticPlacer(sentence_model, precision="fp32", peak_margin=PEAK_MARGINS)
    assert margins.margin_for("paperback") == PEAK_MARGINS["book"] != PEAK_MARGINS["cushion"]


def test_a_saved_model_needs_no_sentence_model_for_trained_names(sentence_model, image,
                                                                 tmp_path, monkeypatch):
    write_model(tmp_path / "m", sentence_model)
    names = ["cushion", "Throw Pillows", "trash cans", "lamp"]
    before = SemanticPlacer(sentence_model, precision="fp32").predict_batch(
        [image] * len(names), names)
    _no_sentence_model(monkeypatch)
    loaded = SemanticPlacer.load(tmp_path / "m", precision="fp32")
    for expected, prob in zip(before, loaded.predict_batch([image] * len(names), names)):
        np.testing.assert_array_equal(expected, prob)


def test_a_checkpoint_without_alias_tables_embeds_aliases_when_asked(sentence_model, tmp_path):
    write_model(tmp_path / "m", sentence_model)
    weights = tmp_path / "m" / "model.safetensors"
    state = load_file(weights)
    save_file({k: v for k, v in state.items() if "alias" not in k}, weights)
    loaded, _ = read_model(tmp_path / "m")
    assert loaded.text.stored_aliases() == ()
    torch.testing.assert_close(loaded.text.encode(["pillow"]),
                               sentence_model.text.encode(["pillow"]))


def test_closed_vocabulary_kinds_take_trained_names_only(image):
    learned = _model("learned")
    assert learned.text.encode(["Pillows", "desk lamp"]).tolist() == [0, 6]
    with pytest.raises(CategoryError, match="unknown object category"):
        learned.text.encode(["wine glass"])
    placer = SemanticPlacer(learned, precision="fp32")
    assert not placer.open_vocabulary
    with pytest.raises(CategoryError, match="empty"):
        placer.predict(image, "")
    with pytest.raises(SPError, match="width"):
        learned.text(torch.zeros(1, 384))


@pytest.fixture(scope="module")
def checkpoint(sentence_model, tmp_path_factory):
    path = tmp_path_factory.mktemp("sentence") / "model"
    write_model(path, sentence_model)
    photo = path.parent / "photo.png"
    cv2.imwrite(str(photo), np.zeros((40, 60, 3), np.uint8))
    return path, photo


@pytest.mark.parametrize("name, note", [
    ("wine glass", "nearest trained category: vase (cosine similarity 0."),
    ("quantum chromodynamics", "far from every trained object (nearest: "),
    ("throw pillow", None), ("Table Lamp", None)])
def test_predict_says_which_category_a_new_name_is_nearest_to(checkpoint, tmp_path, capsys,
                                                              name, note):
    path, photo = checkpoint
    out = tmp_path / "o.png"
    assert main(["predict", "--image", str(photo), "--object", name, "--out", str(out),
                 "--checkpoint", str(path)]) == 0
    captured = capsys.readouterr()
    assert np.load(tmp_path / "o_prob.npy").shape == (40, 60)
    assert captured.out.startswith(" ".join(name.lower().split()) + ":")
    if note is None:
        assert captured.err == ""
    else:
        assert note in captured.err and len(captured.err.strip().splitlines()) == 1
