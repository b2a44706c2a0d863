"""The pictures: masks tinted and outlined where they are, captions in the corner only."""

import numpy as np
import pytest

from sp_drake.errors import ImageError
from sp_drake.overlay import captioned, overlay


def test_overlay_tints_the_mask_and_nothing_else():
    rgb = np.full((20, 30, 3), 100, np.uint8)
    mask = np.zeros((20, 30), bool)
    mask[5:15, 10:20] = True
    out = overlay(rgb, mask, color=(0, 255, 0))
    assert out[10, 15, 1] > 100 and out[10, 15, 0] < 100  # inside: green
    assert (out[0:3, 0:3] == 100).all()  # far outside: untouched
    assert (rgb == 100).all()  # the input is not changed
    with pytest.raises(ImageError, match="differ in size"):
        overlay(rgb, mask[:10])


def test_a_caption_writes_in_the_top_left_corner_of_a_copy():
    rgb = np.full((40, 120, 3), 200, np.uint8)
    out = captioned(rgb, "seed 3")
    band = out[:18, :8 + 7 * 6]
    assert (band == 0).any() and (band == 255).any()  # black band, white letters
    assert (out[20:] == 200).all() and (out[:, 60:] == 200).all()
    assert (rgb == 200).all()
