"""The oracle SP method: the ground-truth target regions themselves (an upper bound)."""

import numpy as np

from sp_drake.perception.sp_method import check_inputs, context_map


class OracleMethod:
    """Predicts exactly the `target` regions given in the context: TrP = 1 whenever any
    target is visible, and the ceiling every other method is read against."""

    name = "oracle"

    def predict(self, image, category: str, **context) -> np.ndarray:
        image, category = check_inputs(image, category)
        target = context_map(context, "target", image.shape[:2], method=self.name)
        return (target > 0).astype(np.float32)

    def config(self) -> dict:
        return {"method": self.name}
