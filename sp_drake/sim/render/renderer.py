"""Render a scene from any camera pose without simulating, with objects hidden at will.

One station diagram is built once; each render moves the free camera through the sensor's
context parameters and hides objects by moving their free bodies far below the floor, so
the object-free image of a category is the same view re-rendered (the paper removes
objects programmatically from its simulated scenes the same way).
"""

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from sp_drake.sim.render.cameras import CameraSpec, Intrinsics, camera_info
from sp_drake.sim.scene.scene_spec import SceneSpec
from sp_drake.sim.station import StationConfig, WorldCamera, build_station

CAMERA = "render_camera"
HIDDEN_POSE = RigidTransform([0.0, 0.0, -100.0])


@dataclass
class Frame:
    """One rendered view: RGB uint8 (H, W, 3); depth float32 metres, ``inf`` = no return;
    labels int32 render labels; the intrinsics and pose X_WC of the camera."""

    rgb: np.ndarray
    depth: np.ndarray
    labels: np.ndarray
    intrinsics: Intrinsics
    X_WC: RigidTransform


def clean_depth(depth: np.ndarray) -> np.ndarray:
    """Drake reports too-far as inf and too-near as 0; both become ``inf`` (no return)."""
    depth = np.asarray(depth, dtype=np.float32).copy()
    depth[~np.isfinite(depth) | (depth <= 0)] = np.inf
    return depth


class SceneRenderer:
    """Colour, depth and labels of a scene from arbitrary poses (optionally with the robot)."""

    def __init__(self, scene: SceneSpec, *, camera: CameraSpec | None = None,
                 with_robot: bool = False, station_config: StationConfig | None = None):
        self.camera = (camera or CameraSpec()).check()
        config = station_config or StationConfig()
        config.with_robot = with_robot
        config.with_head_camera = False
        config.world_cameras = [WorldCamera(name=CAMERA, camera=self.camera)]
        self.station = build_station(scene, config=config)
        self.intrinsics = Intrinsics.from_camera_info(camera_info(self.camera))
        diagram = self.station.diagram
        self.context = diagram.CreateDefaultContext()
        self._plant_context = self.station.plant.GetMyMutableContextFromRoot(self.context)
        self._sensor = self.station.sensors[CAMERA]
        self._sensor_context = self._sensor.GetMyMutableContextFromRoot(self.context)
        self._ports = {k: diagram.GetOutputPort(f"{CAMERA}.{k}")
                       for k in ("rgb_image", "depth_image", "label_image")}
        plant = self.station.plant
        self._home = {name: plant.GetFreeBodyPose(self._plant_context, body)
                      for name, body in self.station.scene.bodies.items()
                      if name in self.station.scene.object_names}

    @property
    def plant_context(self):
        return self._plant_context

    def set_hidden(self, names) -> None:
        """Hide exactly the objects in `names`; every other object goes back home."""
        names = set(names)
        unknown = names - set(self._home)
        if unknown:
            raise KeyError(f"no object named {sorted(unknown)} in this scene")
        plant, bodies = self.station.plant, self.station.scene.bodies
        for name, X_WB in self._home.items():
            plant.SetFreeBodyPose(self._plant_context, bodies[name],
                                  HIDDEN_POSE if name in names else X_WB)

    def render_labels(self, X_WC: RigidTransform, *, hidden=()) -> np.ndarray:
        """Only the label image (a third of a full render's cost), int32."""
        self.set_hidden(hidden)
        self._sensor.SetX_PB(self._sensor_context, X_WC)
        return np.array(self._ports["label_image"].Eval(self.context).data[..., 0],
                        dtype=np.int32)

    def render(self, X_WC: RigidTransform, *, hidden=()) -> Frame:
        self.set_hidden(hidden)
        self._sensor.SetX_PB(self._sensor_context, X_WC)
        rgba = self._ports["rgb_image"].Eval(self.context).data
        depth = self._ports["depth_image"].Eval(self.context).data[..., 0]
        labels = self._ports["label_image"].Eval(self.context).data[..., 0]
        return Frame(rgb=np.array(rgba[..., :3], dtype=np.uint8), depth=clean_depth(depth),
                     labels=np.array(labels, dtype=np.int32), intrinsics=self.intrinsics,
                     X_WC=X_WC)
