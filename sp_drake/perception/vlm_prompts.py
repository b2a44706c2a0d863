"""What the VLM baselines are asked (the paper's two prompts, verbatim) and how a reply
becomes a mask: boxes ``[min x, min y, max x, max y]`` in 0-1 image fractions.

Replies are messy — numbering, prose around the boxes, pixel coordinates, ``NONE`` — so
the parser keeps every well-formed box of four numbers it finds on a line, clips values to
[0, 1], orders the corners, and skips everything else.
"""

import logging
import math
import re

import numpy as np

from sp_drake.errors import ConfigError
from sp_drake.vocabulary import check_object_category

log = logging.getLogger(__name__)

# Paper, appendix "Baseline Details": the LLaVA prompt.
LLAVA_PROMPT = (
    "You are a smart assistive robot tasked with cleaning this house. Localize the area in "
    "image as a bounding box in normalized coordinates to place the <object_category>"
)

# Paper, appendix "Baseline Details": the GPT4V prompt (line breaks as typeset).
GPT4V_PROMPT = (
    "Here is an image of an indoor living environment.\n"
    "We would like to determine all places in the image where one could potentially place "
    "an object of type <object_type> so that environment remains tidy.\n"
    "For example, you should not place a blender on the floor as blenders are not typically "
    "found on the floor.\n"
    "\n"
    "Please respond, in text, with a list of bounding box coordinates of potential locations. "
    "These bounding box coordinates should be of the form\n"
    "\n"
    "[min x, min y, max x, max y]\n"
    "\n"
    "where x and y are 0-1 valued and correspond to the fraction of the image along the width "
    "and height of the image with the top left of the image as the origin.\n"
    "Each set of coordinates should be on a new line. If there are no locations in the image "
    "where a <object_type> could be placed, respond only with 'NONE'.\n"
    "Respond ONLY with these coordinates or NONE, do not include any other text in your "
    "response."
)

PROMPTS = {"llava": (LLAVA_PROMPT, "<object_category>"), "gpt4v": (GPT4V_PROMPT, "<object_type>")}

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_BOX = re.compile(r"[\[(]\s*" + r"\s*,\s*".join([f"({_NUMBER})"] * 4) + r"\s*[\])]")

Box = tuple[float, float, float, float]


def make_prompt(style: str, category: str) -> str:
    """The `style` ("llava" or "gpt4v") prompt with the category filled in."""
    if style not in PROMPTS:
        raise ConfigError(f"VLM prompt {style!r}: expected one of {', '.join(PROMPTS)}")
    template, slot = PROMPTS[style]
    return template.replace(slot, check_object_category(category))


def parse_boxes(reply: str) -> list[Box]:
    """Every well-formed box in `reply`, clipped to [0, 1] with min <= max; boxes of zero
    area after clipping, malformed lines, prose and ``NONE`` give nothing."""
    boxes = []
    for line in str(reply).splitlines():
        found = _BOX.findall(line)
        if not found and line.strip() and line.strip().strip("'\"`.").upper() != "NONE":
            log.debug("VLM reply line without a box skipped: %.80r", line)
        for values in found:
            v = [min(1.0, max(0.0, float(x))) for x in values]
            x0, x1 = sorted((v[0], v[2]))
            y0, y1 = sorted((v[1], v[3]))
            if x1 > x0 and y1 > y0:
                boxes.append((x0, y0, x1, y1))
    return boxes


def boxes_to_mask(boxes, shape: tuple[int, int]) -> np.ndarray:
    """Bool H x W union of the boxes (0-1 fractions, top-left origin); a box covers every
    pixel it touches."""
    h, w = shape
    mask = np.zeros((h, w), bool)
    for x0, y0, x1, y1 in boxes:
        mask[math.floor(y0 * h):math.ceil(y1 * h), math.floor(x0 * w):math.ceil(x1 * w)] = True
    return mask
