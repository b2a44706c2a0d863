"""The VLM baselines (LLaVA / GPT4V in the paper): ask a chat model for boxes, fill them."""

import logging

import numpy as np

from sp_drake.perception.sp_method import check_inputs
from sp_drake.perception.vlm_client import ChatClient
from sp_drake.perception.vlm_prompts import boxes_to_mask, make_prompt, parse_boxes

log = logging.getLogger(__name__)


class VLMMethod:
    """Prompts `client` with the image and the `prompt` style ("gpt4v" or "llava") and
    predicts the union of the boxes in its reply (nothing for NONE or an unusable reply)."""

    name = "vlm"

    def __init__(self, client: ChatClient, *, prompt: str = "gpt4v"):
        make_prompt(prompt, "book")  # fail on an unknown style now, not at the first image
        self.client, self.prompt = client, prompt

    def predict(self, image, category: str, **context) -> np.ndarray:
        image, category = check_inputs(image, category)
        reply = self.client.complete(make_prompt(self.prompt, category), image)
        boxes = parse_boxes(reply)
        log.debug("VLM reply for %r: %d boxes from %.200r", category, len(boxes), reply)
        return boxes_to_mask(boxes, image.shape[:2]).astype(np.float32)

    def config(self) -> dict:
        return {"method": self.name, "prompt": self.prompt, **self.client.describe()}
