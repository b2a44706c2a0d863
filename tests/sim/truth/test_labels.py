import numpy as np
import pytest

from sp_drake.errors import SceneError
from sp_drake.sim.truth.labels import category_mask, decode_label, encode_label
from sp_drake.vocabulary import OBJECT_CATEGORIES, RECEPTACLE_CATEGORIES


def test_every_category_round_trips_and_fits_drake_labels():
    for category in OBJECT_CATEGORIES + RECEPTACLE_CATEGORIES + ("floor", "wall", "robot"):
        for instance in (1, 999):
            label = encode_label(category, instance)
            assert 0 < label < 32763  # Drake reserves 32763..32767
            info = decode_label(label)
            assert (info.category, info.instance) == (category, instance)
    assert decode_label(encode_label("vase", 3)).role == "object"
    assert decode_label(encode_label("couch", 1)).role == "receptacle"
    assert decode_label(32766).role == "background"


def test_bad_labels_rejected():
    with pytest.raises(SceneError):
        encode_label("vase", 0)
    with pytest.raises(SceneError):
        encode_label("spaceship", 1)


def test_category_mask_selects_only_the_category():
    labels = np.array([[encode_label("vase", 1), encode_label("vase", 2)],
                       [encode_label("couch", 1), 32766]])
    assert category_mask(labels, ["vase"]).tolist() == [[True, True], [False, False]]
