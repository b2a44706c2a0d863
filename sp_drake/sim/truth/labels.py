"""Render labels that encode instance, category and role, so any mask comes from a render.

A label is ``code * 1000 + instance`` where ``code`` names the category (objects 1-9,
receptacles 10-19, floor, wall, robot) and ``instance`` counts 1..999 within it. Drake's
reserved labels (empty = 32766, etc.) decode to the "background" role.
"""

from dataclasses import dataclass

import numpy as np

from sp_drake.errors import SceneError
from sp_drake.vocabulary import OBJECT_CATEGORIES, RECEPTACLE_CATEGORIES

_STRUCTURE = ("floor", "wall", "robot")
_CODES: dict[str, int] = {}
for _i, _name in enumerate(OBJECT_CATEGORIES):
    _CODES[_name] = 1 + _i
for _i, _name in enumerate(RECEPTACLE_CATEGORIES):
    _CODES[_name] = 10 + _i
for _i, _name in enumerate(_STRUCTURE):
    _CODES[_name] = 20 + _i
_NAMES = {code: name for name, code in _CODES.items()}

INSTANCES_PER_CATEGORY = 999
MAX_CODE = max(_CODES.values())


@dataclass(frozen=True)
class LabelInfo:
    """What one label value stands for."""

    label: int
    category: str  # object/receptacle category, "floor", "wall", "robot" or "background"
    role: str  # "object", "receptacle", "structure", "robot" or "background"
    instance: int


def encode_label(category: str, instance: int) -> int:
    """The render label of instance `instance` (1-based) of `category`."""
    if category not in _CODES:
        raise SceneError(f"cannot label unknown category {category!r}")
    if not 1 <= instance <= INSTANCES_PER_CATEGORY:
        raise SceneError(
            f"instance {instance} of {category!r} out of range 1..{INSTANCES_PER_CATEGORY}"
        )
    return _CODES[category] * 1000 + instance


def role_of(category: str) -> str:
    if category in OBJECT_CATEGORIES:
        return "object"
    if category in RECEPTACLE_CATEGORIES:
        return "receptacle"
    if category == "robot":
        return "robot"
    return "structure"


def decode_label(label: int) -> LabelInfo:
    """Inverse of `encode_label`; anything else decodes to the background."""
    code, instance = divmod(int(label), 1000)
    name = _NAMES.get(code)
    if name is None or instance == 0:
        return LabelInfo(int(label), "background", "background", 0)
    return LabelInfo(int(label), name, role_of(name), instance)


def category_codes(labels: np.ndarray) -> np.ndarray:
    """Per-pixel category code (0 where the label is background or reserved)."""
    labels = np.asarray(labels).astype(np.int64)
    code = labels // 1000
    valid = (code >= 1) & (code <= MAX_CODE) & (labels % 1000 != 0)
    return np.where(valid, code, 0)


def category_mask(labels: np.ndarray, categories) -> np.ndarray:
    """Bool mask of pixels whose label belongs to any of `categories`."""
    wanted = [_CODES[c] for c in categories]
    return np.isin(category_codes(labels), wanted)
