"""The SP perception system: a Drake LeafSystem that runs any SP method on the head
camera's frames at a fixed period and publishes the prediction with what is needed to
put it on a map (depth, camera pose, intrinsics).

A frame it cannot use (NaN depth, an SP method that raises SPError) is published with
`error` set instead of a prediction, so the policy can end the episode with a named
failure rather than crash the simulation.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I, ImageRgba8U

from sp_drake.errors import SPError
from sp_drake.sim.render.cameras import Intrinsics
from sp_drake.sim.render.renderer import clean_depth


@dataclass
class SPFrame:
    """One processed head-camera frame. `prob` float32 H x W; depth float32 metres with
    inf = no return; `index` counts frames from 0 (-1: none yet)."""

    index: int = -1
    time: float = -math.inf
    prob: np.ndarray | None = None
    rgb: np.ndarray | None = None
    depth: np.ndarray | None = None
    X_WC: RigidTransform = field(default_factory=RigidTransform)
    intrinsics: Intrinsics | None = None
    error: str = ""
    # The simulator's label image: for the episode's ground-truth figures (what came into
    # view when), never for the policy, which sees what a robot would.
    labels: np.ndarray | None = None
    render_s: float = 0.0  # wall time spent rendering this frame
    predict_s: float = 0.0  # wall time of the SP method

    @property
    def ready(self) -> bool:
        return self.index >= 0 and not self.error


def camera_frame(rgba: np.ndarray, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """RGB and cleaned depth from Drake image arrays, and "" or why the frame is unusable."""
    raw = np.asarray(depth, dtype=np.float32)
    if np.isnan(raw).any():
        return np.asarray(rgba)[..., :3].copy(), raw, "nan_depth: the depth frame has NaN pixels"
    return np.array(np.asarray(rgba)[..., :3], dtype=np.uint8), clean_depth(raw), ""


class SPPerception(LeafSystem):
    """Inputs ``rgb_image``, ``depth_image``, ``label_image`` (the simulator's segmentation,
    handed to methods that model a detector or an oracle) and ``camera_pose`` (X_WC);
    output ``sp_frame`` (SPFrame), refreshed every `period` seconds. Pixels of `self_labels`
    (the robot's own body, the object in its hand) get no depth return, as a real robot
    filters itself out of its point cloud with its kinematic model."""

    def __init__(self, *, method, category: str, intrinsics: Intrinsics, period: float = 0.5,
                 self_labels=()):
        super().__init__()
        self.method, self.category, self.intrinsics = method, category, intrinsics
        self.self_labels = np.asarray(list(self_labels), dtype=np.int32)
        w, h = intrinsics.width, intrinsics.height
        self._rgb = self.DeclareAbstractInputPort("rgb_image", AbstractValue.Make(ImageRgba8U(w, h)))
        self._depth = self.DeclareAbstractInputPort("depth_image",
                                                    AbstractValue.Make(ImageDepth32F(w, h)))
        self._labels = self.DeclareAbstractInputPort("label_image",
                                                     AbstractValue.Make(ImageLabel16I(w, h)))
        self._pose = self.DeclareAbstractInputPort("camera_pose",
                                                   AbstractValue.Make(RigidTransform()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(SPFrame()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("sp_frame", self._state)

    def _update(self, context, state) -> None:
        previous = context.get_abstract_state(self._state).get_value()
        start = time.perf_counter()
        rgb, depth, error = camera_frame(self._rgb.Eval(context).data,
                                         self._depth.Eval(context).data[..., 0])
        labels = np.asarray(self._labels.Eval(context).data[..., 0], dtype=np.int32)
        if len(self.self_labels):
            depth = np.where(np.isin(labels, self.self_labels), np.float32(np.inf), depth)
        X_WC = self._pose.Eval(context)
        rendered = time.perf_counter()
        frame = SPFrame(index=previous.index + 1, time=context.get_time(), rgb=rgb,
                        depth=depth, X_WC=X_WC, intrinsics=self.intrinsics, error=error,
                        labels=labels, render_s=rendered - start)
        if not error:
            try:
                frame.prob = np.asarray(self.method.predict(
                    rgb, self.category, labels=labels, depth=depth,
                    intrinsics=self.intrinsics, X_WC=X_WC), dtype=np.float32)
            except SPError as e:
                frame.error = f"sp_method: {e}"
        frame.predict_s = time.perf_counter() - rendered
        state.get_mutable_abstract_state(int(self._state)).set_value(frame)
