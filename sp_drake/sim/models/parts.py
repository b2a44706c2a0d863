"""Rigid shapes built from primitives: the common currency of furniture and objects.

A model is a list of `Part`s in the model's own frame (origin at the centre of its
footprint on the floor / on its support, z up) plus the `Surface`s where things can be
put. `add_parts` turns the parts into visual, collision and perception geometry of one
body, with the body's render label; `spatial_inertia` gives that body its mass properties.

Collision parts get compliant hydroelastic properties: under Drake's default
"hydroelastic_with_fallback" model, box-on-box point contact rests ~4-8 mm deep and on a
single point, while hydroelastic contact rests flat to well under a millimetre. Geometry
without hydroelastic properties (e.g. robot meshes) still falls back to point contact.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    Box,
    Cylinder,
    Ellipsoid,
    GeometryInstance,
    IllustrationProperties,
    Mesh,
    PerceptionProperties,
    ProximityProperties,
    RenderLabel,
    Rgba,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import SpatialInertia, UnitInertia

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT, MATERIAL_TILE_M
from sp_drake.sim.render.textures import texture_path
from sp_drake.sim.render.uv_meshes import uv_mesh_path

SHAPES = ("box", "cylinder", "sphere", "ellipsoid")


@dataclass(frozen=True)
class Part:
    """One primitive. `size`: box (x, y, z); cylinder (radius, length along z);
    sphere (radius,); ellipsoid (a, b, c). `xyz`/`rpy` place it in the model frame.
    `rgba` is the base colour of its `material` (a name of `materials.MATERIALS`).
    `density` is relative to the model's other parts: a hollow lamp shade or light
    foliage weighs less than a solid base (see `spatial_inertia`)."""

    shape: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    collision: bool = True
    density: float = 1.0
    material: str = FLAT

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

    def half_extents(self) -> np.ndarray:
        """Half-size of the part's axis-aligned bounding box in the model frame."""
        R = np.abs(self.pose().rotation().matrix())
        s = self.size
        if self.shape == "box":
            return R @ (np.asarray(s, float) / 2)
        if self.shape == "cylinder":
            axis = R[:, 2]
            return s[0] * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0)) + s[1] / 2 * axis
        if self.shape == "sphere":
            return np.full(3, float(s[0]))
        return np.sqrt((R**2) @ (np.asarray(s, float) ** 2))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners of the part's axis-aligned bounding box."""
        c, e = np.asarray(self.xyz, float), self.half_extents()
        return c - e, c + e

    def volume(self) -> float:
        s = self.size
        if self.shape == "box":
            return float(s[0] * s[1] * s[2])
        if self.shape == "cylinder":
            return float(np.pi * s[0] ** 2 * s[1])
        if self.shape == "sphere":
            return float(4.0 / 3.0 * np.pi * s[0] ** 3)
        return float(4.0 / 3.0 * np.pi * s[0] * s[1] * s[2])

    def unit_inertia(self) -> UnitInertia:
        """Unit inertia of the solid part about its own origin, in its own frame."""
        s = self.size
        if self.shape == "box":
            return UnitInertia.SolidBox(*s)
        if self.shape == "cylinder":
            return UnitInertia.SolidCylinder(s[0], s[1], [0.0, 0.0, 1.0])
        if self.shape == "sphere":
            return UnitInertia.SolidSphere(s[0])
        return UnitInertia.SolidEllipsoid(*s)

    def resolution_hint(self) -> float:
        """Tessellation size for a compliant hydroelastic mesh: about half the part's
        smallest radius, so small round parts stay round and big ones stay cheap."""
        if self.shape == "box":
            return 0.05  # boxes are not tessellated by the hint
        radius = self.size[0] if self.shape == "cylinder" else min(self.size)
        return float(np.clip(0.5 * radius, 0.005, 0.05))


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


def box_between(lo, hi, rgba, collision: bool = True, material: str = FLAT) -> Part:
    """An axis-aligned box spanning the corners `lo` and `hi`: furniture reads as bounds."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return Part("box", tuple(hi - lo), tuple((lo + hi) / 2), rgba=rgba, collision=collision,
                material=material)


def cylinder_between(x: float, y: float, z0: float, z1: float, radius: float, rgba,
                     collision: bool = True, material: str = FLAT) -> Part:
    """An upright cylinder of `radius` at (x, y) from height z0 to z1."""
    return Part("cylinder", (radius, z1 - z0), (x, y, (z0 + z1) / 2), rgba=rgba,
                collision=collision, material=material)


def check_size(what: str, size) -> tuple[float, float, float]:
    """`size` as three positive finite floats, or SceneError naming `what`."""
    try:
        values = tuple(float(v) for v in size)
    except (TypeError, ValueError):
        raise SceneError(f"{what}: size {size!r} must be three numbers (x, y, z) in metres")
    if len(values) != 3 or not all(np.isfinite(v) and v > 0 for v in values):
        raise SceneError(f"{what}: size {size!r} must be three positive finite metres (x, y, z)")
    return values


def check_color(what: str, color) -> tuple[float, float, float]:
    """`color` as an RGB triple in [0, 1], or SceneError naming `what`."""
    try:
        values = tuple(float(v) for v in color)
    except (TypeError, ValueError):
        raise SceneError(f"{what}: colour {color!r} must be three numbers in [0, 1]")
    if len(values) != 3 or not all(0.0 <= v <= 1.0 for v in values):
        raise SceneError(f"{what}: colour {color!r} must be three numbers in [0, 1]")
    return values


def spatial_inertia(model: Model) -> SpatialInertia:
    """Mass properties of `model` about its origin, in its frame: every part a solid of
    uniform (relative) `density`, scaled so the total is `model.mass` (overlaps count
    twice, which is close enough for welded furniture and small rigid objects)."""
    if not model.mass > 0:
        raise SceneError(f"model mass must be positive, got {model.mass!r}")
    weights = [part.density * part.volume() for part in model.parts]
    if not all(w >= 0 for w in weights) or not sum(weights) > 0:
        raise SceneError("model parts need non-negative densities and some positive volume")
    M = SpatialInertia.Zero()
    for part, weight in zip(model.parts, weights):
        X = part.pose()
        m = model.mass * weight / sum(weights)
        M_part = SpatialInertia(m, np.zeros(3), part.unit_inertia())
        M += M_part.ReExpress(X.rotation()).Shift(-X.translation())
    return M


def rgba_tuple(color, alpha: float = 1.0) -> tuple[float, float, float, float]:
    c = tuple(float(v) for v in color)
    return c + (alpha,) if len(c) == 3 else c


def visual_instance(shape, pose: RigidTransform, name: str, rgba, label: int) -> GeometryInstance:
    """A geometry with illustration and perception roles; perception carries `label`."""
    instance = illustration_instance(shape, pose, name, rgba)
    perception = PerceptionProperties()
    perception.AddProperty("phong", "diffuse", Rgba(*rgba))
    perception.AddProperty("label", "id", RenderLabel(int(label)))
    instance.set_perception_properties(perception)
    return instance


def illustration_instance(shape, pose: RigidTransform, name: str, rgba) -> GeometryInstance:
    """A flat-coloured geometry for the illustration role only (what Meshcat shows)."""
    instance = GeometryInstance(pose, shape, name)
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", Rgba(*rgba))
    instance.set_illustration_properties(illustration)
    return instance


def textured_instance(part: Part, name: str, label: int, seed: int,
                      X_BM: RigidTransform | None = None) -> GeometryInstance:
    """The perception-only twin of a textured part: a mesh with texture coordinates in
    metres and its material's texture, the base colour baked in (the renderer multiplies
    the texture by the diffuse colour, so that stays white). Same `label` as flat."""
    if part.material not in MATERIAL_TILE_M:
        raise SceneError(f"{name}: unknown material {part.material!r}; expected one of "
                         f"{sorted(MATERIAL_TILE_M)}")
    mesh = uv_mesh_path(part.shape, part.size, MATERIAL_TILE_M[part.material])
    pose = part.pose() if X_BM is None else X_BM @ part.pose()
    instance = GeometryInstance(pose, Mesh(str(mesh)), name)
    perception = PerceptionProperties()
    perception.AddProperty("phong", "diffuse", Rgba(1.0, 1.0, 1.0, part.rgba[3]))
    perception.AddProperty("phong", "diffuse_map",
                           str(texture_path(part.material, part.rgba[:3], seed)))
    perception.AddProperty("label", "id", RenderLabel(int(label)))
    instance.set_perception_properties(perception)
    return instance


def add_parts(plant, body, parts: list[Part], *, label: int, name: str,
              friction: float = 0.6, hydroelastic_modulus: float = 1e7,
              texture_seed: int = 0, X_BM: RigidTransform | None = None) -> list:
    """Register every part of a model on `body` (its frame at `X_BM` in the body's; the
    world body makes it anchored): illustration + perception (render label `label`), and
    proximity (friction + compliant hydroelastic) for the parts with `collision`. A part
    whose material is not flat is illustrated as its flat primitive and perceived as a
    textured mesh (`textured_instance`, pattern drawn from `texture_seed`), so Meshcat
    stays light and the camera sees the material. Returns the collision geometry ids."""
    friction_model = CoulombFriction(friction, friction)
    collision_ids = []
    for i, part in enumerate(parts):
        shape = part.drake_shape()
        pose = part.pose() if X_BM is None else X_BM @ part.pose()
        part_name = f"{name}/part{i}"
        if part.material == FLAT:
            plant.RegisterVisualGeometry(
                body, visual_instance(shape, pose, part_name + "/visual", part.rgba, label))
        else:
            plant.RegisterVisualGeometry(
                body, illustration_instance(shape, pose, part_name + "/visual", part.rgba))
            plant.RegisterVisualGeometry(
                body, textured_instance(part, part_name + "/texture", label, texture_seed, X_BM))
        if part.collision:
            props = ProximityProperties()
            AddContactMaterial(friction=friction_model, properties=props)
            AddCompliantHydroelasticProperties(part.resolution_hint(), hydroelastic_modulus,
                                               props)
            collision_ids.append(plant.RegisterCollisionGeometry(
                body, pose, shape, part_name + "/collision", props))
    return collision_ids


def add_model_body(plant, model: Model, *, name: str, label: int, model_instance=None,
                   X_WM: RigidTransform | None = None):
    """Add `model` to `plant` as one rigid body (mass properties from `spatial_inertia`,
    geometry from `add_parts`); with `X_WM` the body is welded to the world there."""
    if model_instance is None:
        body = plant.AddRigidBody(name, spatial_inertia(model))
    else:
        body = plant.AddRigidBody(name, model_instance, spatial_inertia(model))
    add_parts(plant, body, model.parts, label=label, name=name)
    if X_WM is not None:
        plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WM)
    return body
