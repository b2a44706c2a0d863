"""Camera models and poses: intrinsics, Drake render cameras, look-from poses.

Drake's camera convention throughout: x right, y down, z forward (optical axis).
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import ClippingRange, ColorRenderCamera, DepthRange, DepthRenderCamera, RenderCameraCore
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraInfo

from sp_drake.errors import ConfigError


@dataclass
class CameraSpec:
    """A pinhole camera; `fov_y_deg` is the vertical field of view."""

    width: int = 640
    height: int = 480
    fov_y_deg: float = 58.0
    near: float = 0.05
    far: float = 12.0

    def check(self) -> "CameraSpec":
        if self.width < 8 or self.height < 8:
            raise ConfigError(f"camera size {self.width}x{self.height} is too small (min 8x8)")
        if not 5.0 <= self.fov_y_deg <= 170.0:
            raise ConfigError(f"camera fov_y_deg {self.fov_y_deg} outside 5..170 degrees")
        if not 0 < self.near < self.far:
            raise ConfigError(f"camera clipping near={self.near}, far={self.far}: need 0<near<far")
        return self


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of an (upright) image, in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_camera_info(info: CameraInfo) -> "Intrinsics":
        return Intrinsics(info.width(), info.height(), info.focal_x(), info.focal_y(),
                          info.center_x(), info.center_y())

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


def camera_info(spec: CameraSpec) -> CameraInfo:
    spec.check()
    return CameraInfo(width=spec.width, height=spec.height, fov_y=math.radians(spec.fov_y_deg))


def render_cameras(spec: CameraSpec, renderer_name: str) -> tuple[ColorRenderCamera,
                                                                  DepthRenderCamera]:
    core = RenderCameraCore(renderer_name, camera_info(spec), ClippingRange(spec.near, spec.far),
                            RigidTransform())
    return ColorRenderCamera(core, False), DepthRenderCamera(core, DepthRange(spec.near,
                                                                              spec.far * 0.999))


def look_from(x: float, y: float, z: float, yaw_deg: float, pitch_deg: float) -> RigidTransform:
    """Camera pose X_WC at (x, y, z) looking along heading `yaw_deg` (0 = world +x,
    counter-clockwise) tilted by `pitch_deg` (negative looks down), image upright."""
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    forward = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch),
                        math.sin(pitch)])
    if abs(forward[2]) > 0.999:
        raise ConfigError(f"camera pitch {pitch_deg} deg looks straight up/down; "
                          "the image 'up' is undefined (use |pitch| < 87 deg)")
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return RigidTransform(RotationMatrix(np.column_stack([right, down, forward])), [x, y, z])


def look_at(eye, target) -> RigidTransform:
    """Camera pose at `eye` with its optical axis through `target`, image upright."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    d = target - eye
    yaw = math.degrees(math.atan2(d[1], d[0]))
    pitch = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    return look_from(*eye, yaw, pitch)


def parse_camera_arg(text: str) -> RigidTransform:
    """Parse the CLI's `x,y,z,yaw,pitch` (metres, degrees) into a pose."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 5 or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"--camera {text!r}: expected five numbers x,y,z,yaw,pitch "
                          "(metres and degrees), e.g. 1.0,2.0,1.3,45,-20")
    return look_from(*values)
