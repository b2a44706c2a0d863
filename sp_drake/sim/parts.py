"""Rigid shapes built from primitives: the common currency of furniture and objects.

A model is a list of `Part`s in the model's own frame (origin at the centre of its
footprint on the floor / on its support, z up) plus the `Surface`s where things can be
put. `add_parts` turns the parts into visual, collision and perception geometry of one
body, with the body's render label.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    Cylinder,
    Ellipsoid,
    GeometryInstance,
    IllustrationProperties,
    PerceptionProperties,
    ProximityProperties,
    RenderLabel,
    Rgba,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import CoulombFriction

SHAPES = ("box", "cylinder", "sphere", "ellipsoid")


@dataclass(frozen=True)
class Part:
    """One primitive. `size`: box (x, y, z); cylinder (radius, length along z);
    sphere (radius,); ellipsoid (a, b, c). `xyz`/`rpy` place it in the model frame."""

    shape: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    collision: bool = True

    def pose(self) -> RigidTransform:
        return RigidTransform(RollPitchYaw(*self.rpy), np.asarray(self.xyz, float))

    def drake_shape(self):
        s = self.size
        if self.shape == "box":
            return Box(*s)
        if self.shape == "cylinder":
            return Cylinder(s[0], s[1])
        if self.shape == "sphere":
            return Sphere(s[0])
        if self.shape == "ellipsoid":
            return Ellipsoid(*s)
        raise ValueError(f"unknown part shape {self.shape!r}; expected one of {SHAPES}")


@dataclass(frozen=True)
class Surface:
    """A horizontal rectangle things can rest on, in the model frame.

    `center` is the middle of the rectangle at the surface height; `size` its extent along
    the model's x (width) and y (depth) axes. The model's front faces -y, so v = +1 is the
    back edge. `clearance` is the free height above it (inf for an open top)."""

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float]
    clearance: float = float("inf")


@dataclass
class Model:
    """Parts and surfaces of one parametric thing, with its footprint and height."""

    parts: list[Part]
    footprint: tuple[float, float]  # extent along model x and y
    height: float
    surfaces: list[Surface] = field(default_factory=list)
    mass: float = 1.0


def rgba_tuple(color, alpha: float = 1.0) -> tuple[float, float, float, float]:
    c = tuple(float(v) for v in color)
    return c + (alpha,) if len(c) == 3 else c


def visual_instance(shape, pose: RigidTransform, name: str, rgba, label: int) -> GeometryInstance:
    """A geometry with illustration and perception roles; perception carries `label`."""
    instance = GeometryInstance(pose, shape, name)
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", Rgba(*rgba))
    perception = PerceptionProperties()
    perception.AddProperty("phong", "diffuse", Rgba(*rgba))
    perception.AddProperty("label", "id", RenderLabel(int(label)))
    instance.set_illustration_properties(illustration)
    instance.set_perception_properties(perception)
    return instance


def add_parts(plant, body, parts: list[Part], *, label: int, name: str,
              friction: float = 0.6) -> None:
    """Register every part of a model on `body`: illustration + perception (render label
    `label`), and proximity for the parts with `collision`."""
    friction_model = CoulombFriction(friction, friction)
    for i, part in enumerate(parts):
        shape = part.drake_shape()
        pose = part.pose()
        part_name = f"{name}/part{i}"
        plant.RegisterVisualGeometry(
            body, visual_instance(shape, pose, part_name + "/visual", part.rgba, label))
        if part.collision:
            props = ProximityProperties()
            AddContactMaterial(friction=friction_model, properties=props)
            plant.RegisterCollisionGeometry(body, pose, shape, part_name + "/collision", props)
