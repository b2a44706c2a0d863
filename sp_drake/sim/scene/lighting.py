"""The lights of a scene, as typed data in the scene YAML.

An empty `lights` list is the look of version 1 scenes: a sun-like directional light from
above and a headlight (`sp_drake.sim.render` turns either form into VTK lights).
"""

from dataclasses import dataclass, field

from sp_drake.errors import SceneError


@dataclass
class LightSpec:
    """One light in world coordinates: "point" (bulb) or "spot" (downlight)."""

    type: str = "point"
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 2.4])
    direction: list[float] = field(default_factory=lambda: [0.0, 0.0, -1.0])  # spot only
    cone_angle_deg: float = 60.0  # spot only
    color: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    intensity: float = 1.0
    attenuation: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])  # c, l, q


@dataclass
class LightingSpec:
    lights: list[LightSpec] = field(default_factory=list)


def validate_lighting(lighting: LightingSpec, room) -> None:
    """Raise SceneError naming the light and field that a renderer could not use."""
    for i, light in enumerate(lighting.lights):
        if light.type not in ("point", "spot"):
            raise SceneError(f"lighting.lights[{i}].type {light.type!r}: expected point or spot")
