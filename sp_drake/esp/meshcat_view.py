"""Where a Meshcat replay of an episode looks: from above the house, at a slant so the
walls read, and then after the robot. Meshcat's default view (from (1, 1, 1) m at the
world origin) puts a house's first view inside a wall."""

import numpy as np
from pydrake.math import RigidTransform

CAMERA_PATH = "/Cameras/default"  # moving it moves the view with its target


def house_view(scene) -> tuple[np.ndarray, np.ndarray]:
    """(camera, target) in the world: high enough above the house's middle to see it all."""
    centre = np.array([scene.room.width / 2, scene.room.depth / 2, 0.0])
    height = 0.9 * max(scene.room.width, scene.room.depth) + 2.0
    return centre + [0.0, -0.45 * height, height], centre


def frame_house(meshcat, scene) -> None:
    camera, target = house_view(scene)
    meshcat.SetCameraPose(camera, target)


def follow_robot(meshcat, scene, base_xy, t: float) -> None:
    """Key the view in the recording at time `t` so that it centres on the robot (the
    view's offset from the house's middle; it glides between keys)."""
    recording = meshcat.get_mutable_recording()
    _, target = house_view(scene)
    offset = np.array([base_xy[0] - target[0], base_xy[1] - target[1], 0.0]) / 2
    recording.SetTransform(recording.frame(t), CAMERA_PATH, RigidTransform(offset))
