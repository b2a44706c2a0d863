"""Adds a `SceneSpec` to a MultibodyPlant: floor and walls, welded furniture, free objects.

Every body's geometry carries the render label of its instance, and `SceneHandles` keeps
the label table so any mask can be recovered from a label image.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from sp_drake.sim.truth.labels import LabelInfo, decode_label, encode_label
from sp_drake.sim.models.parts import Part, add_parts, rgba_tuple, spatial_inertia
from sp_drake.sim.scene.scene_checks import check_scene_geometry
from sp_drake.sim.scene.spec_models import object_model, receptacle_model
from sp_drake.sim.scene.scene_spec import SceneSpec, validate_scene

FLOOR_THICKNESS = 0.1


@dataclass
class SceneHandles:
    """What `add_scene` made: model instance, bodies by name, the label of every instance."""

    model_instance: object
    bodies: dict[str, object] = field(default_factory=dict)  # name -> RigidBody
    labels: dict[str, int] = field(default_factory=dict)  # instance name -> render label
    categories: dict[str, str] = field(default_factory=dict)  # instance name -> category
    object_names: list[str] = field(default_factory=list)
    furniture_names: list[str] = field(default_factory=list)

    def label_info(self, label: int) -> LabelInfo:
        return decode_label(label)

    def names_of(self, category: str) -> list[str]:
        return [n for n, c in self.categories.items() if c == category]


def scene_labels(spec: SceneSpec) -> dict[str, int]:
    """Render label of every furniture piece and object: numbered per category in order."""
    counts: dict[str, int] = {}
    labels = {}
    for name, category in ([(f.name, f.kind) for f in spec.furniture]
                           + [(o.name, o.category) for o in spec.objects]):
        counts[category] = counts.get(category, 0) + 1
        labels[name] = encode_label(category, counts[category])
    return labels


def _pose(xyz, yaw: float) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(float(yaw)), np.asarray(xyz, float))


def _room_parts(spec: SceneSpec) -> tuple[list[Part], list[Part]]:
    room = spec.room
    w, d, h, t = room.width, room.depth, room.height, room.wall_thickness
    floor = [Part("box", (w + 2 * t, d + 2 * t, FLOOR_THICKNESS),
                  (w / 2, d / 2, -FLOOR_THICKNESS / 2), rgba=rgba_tuple(room.floor_color),
                  material=room.floor_material)]
    wall = dict(rgba=rgba_tuple(room.wall_color), material=room.wall_material)
    walls = [
        Part("box", (w + 2 * t, t, h), (w / 2, d + t / 2, h / 2), **wall),
        Part("box", (w + 2 * t, t, h), (w / 2, -t / 2, h / 2), **wall),
        Part("box", (t, d, h), (w + t / 2, d / 2, h / 2), **wall),
        Part("box", (t, d, h), (-t / 2, d / 2, h / 2), **wall),
    ]
    return floor, walls


def add_scene(plant, spec: SceneSpec, *, name: str = "scene",
              static_objects: bool = False) -> SceneHandles:
    """Add the room, furniture (welded) and objects (free bodies at their poses; welded
    where they rest with `static_objects`, which makes a contact step ~10x cheaper for
    simulations where nothing is meant to move them)."""
    check_scene_geometry(validate_scene(spec))
    instance = plant.AddModelInstance(name)
    handles = SceneHandles(model_instance=instance)
    labels = scene_labels(spec)
    world = plant.world_body()
    floor, walls = _room_parts(spec)
    add_parts(plant, world, floor, label=encode_label("floor", 1), name=f"{name}/floor",
              texture_seed=spec.room.texture_seed)
    add_parts(plant, world, walls, label=encode_label("wall", 1), name=f"{name}/walls",
              texture_seed=spec.room.texture_seed + 1)
    for f in spec.furniture:
        model = receptacle_model(f)
        body = plant.AddRigidBody(f.name, instance, spatial_inertia(model))
        add_parts(plant, body, model.parts, label=labels[f.name], name=f"{name}/{f.name}",
                  texture_seed=f.texture_seed)
        plant.WeldFrames(world.body_frame(), body.body_frame(), _pose([*f.xy, 0.0], f.yaw))
        handles.bodies[f.name] = body
        handles.furniture_names.append(f.name)
        handles.categories[f.name] = f.kind
    for o in spec.objects:
        model = object_model(o)
        body = plant.AddRigidBody(o.name, instance, spatial_inertia(model))
        add_parts(plant, body, model.parts, label=labels[o.name], name=f"{name}/{o.name}",
                  texture_seed=o.texture_seed)
        if static_objects:
            plant.WeldFrames(world.body_frame(), body.body_frame(), _pose(o.xyz, o.yaw))
        else:
            plant.SetDefaultFloatingBaseBodyPose(body, _pose(o.xyz, o.yaw))
        handles.bodies[o.name] = body
        handles.object_names.append(o.name)
        handles.categories[o.name] = o.category
    handles.labels = labels
    return handles
