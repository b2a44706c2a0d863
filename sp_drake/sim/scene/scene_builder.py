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
from sp_drake.sim.scene.house_spec import DOOR_HEIGHT
from sp_drake.sim.scene.scene_spec import SceneSpec, validate_scene

FLOOR_THICKNESS = 0.1


@dataclass
class SceneHandles:
    """What `add_scene` made: model instance, bodies by name, the label of every instance."""

    model_instance: object
    bodies: dict[str, object] = field(default_factory=dict)  # free object name -> RigidBody
    labels: dict[str, int] = field(default_factory=dict)  # instance name -> render label
    categories: dict[str, str] = field(default_factory=dict)  # instance name -> category
    object_names: list[str] = field(default_factory=list)
    furniture_names: list[str] = field(default_factory=list)
    # Collision geometry -> the furniture or object it belongs to: furniture (and static
    # objects) are anchored to the world, with no body of their own.
    owners: dict = field(default_factory=dict)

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


def _house_parts(spec: SceneSpec) -> tuple[list[Part], list[Part]]:
    """A floor slab under each room (reaching under its walls) and the listed walls, each
    cut at its doors with a lintel above every door."""
    room = spec.room
    h, t = room.height, room.wall_thickness
    floors = []
    for r in spec.rooms:
        x0, y0, x1, y1 = r.bounds
        floors.append(Part("box", (x1 - x0 + 2 * t, y1 - y0 + 2 * t, FLOOR_THICKNESS),
                           ((x0 + x1) / 2, (y0 + y1) / 2, -FLOOR_THICKNESS / 2),
                           rgba=rgba_tuple(r.floor_color), material=r.floor_material))
    look = dict(rgba=rgba_tuple(room.wall_color), material=room.wall_material)
    walls = []
    for wall in spec.walls:
        start = np.asarray(wall.start, float)
        direction = (np.asarray(wall.end, float) - start) / wall.length
        # Solid pieces between the doors, lintels over them; the wall runs a half thickness
        # past both ends to close the corners.
        pieces, cursor = [], -t / 2
        for a, b in sorted(wall.doors):
            pieces += [(cursor, a, 0.0, h), (a, b, DOOR_HEIGHT, h)]
            cursor = b
        pieces.append((cursor, wall.length + t / 2, 0.0, h))
        for a, b, z0, z1 in pieces:
            if b - a < 1e-6:
                continue
            cx, cy = start + direction * (a + b) / 2
            size = (b - a, t, z1 - z0) if wall.along_x else (t, b - a, z1 - z0)
            walls.append(Part("box", size, (float(cx), float(cy), (z0 + z1) / 2), **look))
    return floors, walls


def add_scene(plant, spec: SceneSpec, *, name: str = "scene",
              static_objects: bool = False) -> SceneHandles:
    """Add the room, furniture (anchored) and objects (free bodies at their poses; anchored
    where they rest with `static_objects`, which makes a contact step ~10x cheaper for
    simulations where nothing is meant to move them). `bodies` holds the free objects."""
    check_scene_geometry(validate_scene(spec))
    instance = plant.AddModelInstance(name)
    handles = SceneHandles(model_instance=instance)
    labels = scene_labels(spec)
    world = plant.world_body()
    floor, walls = _house_parts(spec) if spec.is_house else _room_parts(spec)
    add_parts(plant, world, floor, label=encode_label("floor", 1), name=f"{name}/floor",
              texture_seed=spec.room.texture_seed)
    add_parts(plant, world, walls, label=encode_label("wall", 1), name=f"{name}/walls",
              texture_seed=spec.room.texture_seed + 1)
    # Furniture never moves: its geometry is anchored to the world rather than put on a
    # body welded there, which SceneGraph would re-pose at every step.
    for f in spec.furniture:
        model = receptacle_model(f)
        ids = add_parts(plant, world, model.parts, label=labels[f.name], name=f"{name}/{f.name}",
                        texture_seed=f.texture_seed, X_BM=_pose([*f.xy, 0.0], f.yaw))
        handles.owners.update(dict.fromkeys(ids, f.name))
        handles.furniture_names.append(f.name)
        handles.categories[f.name] = f.kind
    for o in spec.objects:
        model = object_model(o)
        if static_objects:
            ids = add_parts(plant, world, model.parts, label=labels[o.name],
                            name=f"{name}/{o.name}", texture_seed=o.texture_seed,
                            X_BM=_pose(o.xyz, o.yaw))
        else:
            body = plant.AddRigidBody(o.name, instance, spatial_inertia(model))
            ids = add_parts(plant, body, model.parts, label=labels[o.name],
                            name=f"{name}/{o.name}", texture_seed=o.texture_seed)
            plant.SetDefaultFloatingBaseBodyPose(body, _pose(o.xyz, o.yaw))
            handles.bodies[o.name] = body
        handles.owners.update(dict.fromkeys(ids, o.name))
        handles.object_names.append(o.name)
        handles.categories[o.name] = o.category
    handles.labels = labels
    return handles
