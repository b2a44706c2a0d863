"""`sp-drake demo`: a sampled living room, its ground truth, and the shipped model's
placements for a few categories next to it."""

import logging
from pathlib import Path

import numpy as np

from sp_drake.files import write_png
from sp_drake.overlay import overlay, side_by_side
from sp_drake.perception.placer import SemanticPlacer
from sp_drake.sim.render.render_files import category_dir_name
from sp_drake.sim.truth.view_ground_truth import ViewGroundTruth

logger = logging.getLogger(__name__)
PREFERRED = ("cushion", "book", "vase", "potted plant", "table lamp", "laptop")


def demo_categories(view: ViewGroundTruth, n: int = 3) -> list[str]:
    """Up to `n` categories to predict: those whose targets are in view first."""
    present = list(view.categories)
    seen = [c for c in present if view.categories[c].truth.target.any()]
    ranked = sorted(present, key=lambda c: (c not in seen, PREFERRED.index(c)
                                            if c in PREFERRED else len(PREFERRED)))
    return ranked[:n]


def write_predictions(out, view: ViewGroundTruth, placer: SemanticPlacer,
                      categories: list[str]) -> dict[str, Path]:
    """Per category: `prediction.png` = [ground truth | the model's mask] on the
    object-free image, and `prediction_prob.png`."""
    paths = {}
    for category in categories:
        cv = view.categories[category]
        prob = placer.predict(cv.frame_free.rgb, category)
        d = Path(out) / category_dir_name(category)
        write_png(d / "prediction_prob.png", (np.clip(prob, 0, 1) * 255).astype(np.uint8))
        paths[category] = write_png(d / "prediction.png", side_by_side([
            overlay(cv.frame_free.rgb, cv.truth.target, color=(255, 40, 40)),
            overlay(cv.frame_free.rgb, prob > 0.5, color=(40, 220, 40))]))
        logger.info("%s: predicted %.1f%% of the image", category, 100 * (prob > 0.5).mean())
    return paths
