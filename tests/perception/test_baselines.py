"""Oracle, random and center SP methods, the factory, and the checks of their inputs."""

import numpy as np
import pytest

from sp_drake.errors import CategoryError, ConfigError, ImageError
from sp_drake.perception.methods import METHOD_NAMES, make_method

H, W = 48, 64


def _image(seed=0):
    return np.random.default_rng(seed).integers(0, 256, (H, W, 3), dtype=np.uint8)


def test_oracle_predicts_the_target_regions():
    target = np.zeros((H, W), np.int32)
    target[5:10, 5:10], target[20:30, 40:50] = 1001, 1002
    prob = make_method("oracle").predict(_image(), "book", target=target)
    assert prob.dtype == np.float32 and prob.shape == (H, W)
    assert np.array_equal(prob > 0.5, target > 0)


def test_oracle_without_target_names_what_is_missing():
    with pytest.raises(ImageError, match="target"):
        make_method("oracle").predict(_image(), "book")
    with pytest.raises(ImageError, match="target"):
        make_method("oracle").predict(_image(), "book", target=np.zeros((H, W + 1), np.int32))


def test_random_is_seeded_per_image_and_covers_about_what_it_says():
    method = make_method("random", seed=4, coverage=0.2, blobs=2)
    a = method.predict(_image(1), "vase")
    assert np.array_equal(a, make_method("random", seed=4, coverage=0.2, blobs=2)
                          .predict(_image(1), "vase"))
    assert not np.array_equal(a, method.predict(_image(2), "vase"))
    assert not np.array_equal(a, make_method("random", seed=5, coverage=0.2, blobs=2)
                              .predict(_image(1), "vase"))
    covered = [method.predict(_image(s), "vase").mean() for s in range(20)]
    assert 0.08 < np.mean(covered) <= 0.22
    assert set(np.unique(a)) <= {0.0, 1.0}


def test_center_is_a_centred_box_of_the_given_size():
    prob = make_method("center", size=0.5).predict(_image(), "toaster")
    rows, cols = np.nonzero(prob)
    assert (rows.min(), rows.max() + 1, cols.min(), cols.max() + 1) == (12, 36, 16, 48)
    assert prob.mean() == pytest.approx(0.25)


@pytest.mark.parametrize("name", ["random", "center", "oracle"])
def test_bad_image_or_category(name):
    method = make_method(name)
    target = np.zeros((H, W), np.int32)
    with pytest.raises(ImageError, match="image"):
        method.predict(_image().astype(np.float32), "book", target=target)
    with pytest.raises(ImageError, match="image"):
        method.predict(_image()[..., 0], "book", target=target)
    with pytest.raises(CategoryError, match="spoon"):
        method.predict(_image(), "spoon", target=target)


def test_factory_rejects_unknown_names_and_options():
    with pytest.raises(ConfigError, match="clip-magic"):
        make_method("clip-magic")
    with pytest.raises(ConfigError, match="random"):
        make_method("random", colour="red")
    with pytest.raises(ConfigError, match="coverage"):
        make_method("random", coverage=0.0)
    with pytest.raises(ConfigError, match="size"):
        make_method("center", size=2.0)
    assert {make_method(n).name for n in METHOD_NAMES if n != "vlm"} == \
        set(METHOD_NAMES) - {"vlm"}
