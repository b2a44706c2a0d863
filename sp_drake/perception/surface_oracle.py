"""The embodied oracle: SP = the upward-facing surfaces of every receptacle valid for the
category (the floor for floor objects), read off the simulator's labels and depth.

The image oracle (`oracle.py`) needs the dataset's target regions, which exist only where
an instance of the category already stood; a robot placing the only one has none, so in
the embodied task the oracle is the evaluation table itself made visible.
"""

import numpy as np

from sp_drake.perception.sp_method import check_inputs, context_map
from sp_drake.sim.truth.ground_truth import backproject, instance_map, surface_normals, upward_mask
from sp_drake.vocabulary import FLOOR_OBJECTS, valid_receptacles


def placeable_kinds(category: str) -> tuple[str, ...]:
    """What `category` may rest on: its valid receptacles, or the floor."""
    return ("floor",) if category in FLOOR_OBJECTS else valid_receptacles(category)


class SurfaceOracle:
    name = "oracle"

    def predict(self, image, category: str, **context) -> np.ndarray:
        """Needs context `labels`, `depth`, `intrinsics` and `X_WC` of the image."""
        image, category = check_inputs(image, category)
        labels = context_map(context, "labels", image.shape[:2], method=self.name)
        kinds = instance_map(labels, placeable_kinds(category)) > 0
        if not kinds.any():
            return np.zeros(image.shape[:2], np.float32)
        points = backproject(context["depth"], context["intrinsics"], context["X_WC"])
        up = upward_mask(surface_normals(points, context["depth"]))
        return (kinds & up).astype(np.float32)

    def config(self) -> dict:
        return {"method": self.name, "truth": "valid receptacle surfaces"}
