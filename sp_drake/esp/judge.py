"""Success and failure of an eSP episode, from the simulator's ground truth.

Success: the released object is at rest touching a receptacle valid for its category (the
evaluation table) — directly, or through a scene object standing on one — and not touching
the floor; a floor object (trash can) must instead stand upright on the floor.
A failed episode gets one of the paper's modes, checked in this order:
``wrong_sp`` (what the policy went to or placed on is not a valid receptacle, or the SP
method gave nothing for what it saw; an SP map still empty when no valid receptacle ever
came into view is ``navigation``: exploring did not find one), then the mode the policy
reported (``navigation``, ``place``, ``perception``), ``timeout`` (the time budget ran out), else ``place`` (the object was
let go over a valid surface but did not end on it).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from sp_drake.perception.surface_oracle import placeable_kinds
from sp_drake.sim.scene.footprints import Rect, inside
from sp_drake.sim.scene.spec_models import receptacle_model
from sp_drake.sim.scene.scene_spec import FLOOR, SceneSpec

FAILURE_MODES = ("navigation", "place", "wrong_sp", "timeout", "perception")
REST_SPEED = 0.02  # m/s: slower counts as at rest
UPRIGHT_DEG = 20.0
SURFACE_TOLERANCE = 0.05  # m between a point and the surface it is said to lie on
FLOOR_CONTACT_HEIGHT = 0.03  # m


@dataclass
class Placement:
    """Where the object ended: touching `supports` (scene names, "floor", "wall")."""

    position: list[float]
    tilt_deg: float
    speed: float
    supports: list[str] = field(default_factory=list)
    released: bool = False


def carried_object_contacts(station, context) -> list[str]:
    """Names of what the carried object touches: furniture or object names, "floor" or
    "wall" (the room is one body; a contact below FLOOR_CONTACT_HEIGHT is the floor's)."""
    plant, carried = station.plant, station.carried
    results = plant.get_contact_results_output_port().Eval(plant.GetMyContextFromRoot(context))
    inspector = station.scene_graph.model_inspector()
    owners = station.scene.owners  # anchored furniture and objects, by geometry
    names = {body.index(): name for name, body in station.scene.bodies.items()}
    carried_index = carried.body.index()
    touched = set()

    def body_of(geometry_id):
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).index()

    def add(id_a, id_b, height: float) -> None:
        body_a, body_b = body_of(id_a), body_of(id_b)
        if carried_index not in (body_a, body_b):
            return
        other, index = (id_b, body_b) if body_a == carried_index else (id_a, body_a)
        if other in owners:
            touched.add(owners[other])
        elif index in names:
            touched.add(names[index])
        elif index == plant.world_body().index():
            touched.add("floor" if height < FLOOR_CONTACT_HEIGHT else "wall")
        else:
            touched.add(plant.get_body(index).name())

    for i in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(i).contact_surface()
        add(surface.id_M(), surface.id_N(), float(surface.centroid()[2]))
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pair = info.point_pair()
        add(pair.id_A, pair.id_B, float(info.contact_point()[2]))
    return sorted(touched)


def measure_placement(station, context, *, released: bool) -> Placement:
    plant, carried = station.plant, station.carried
    plant_context = plant.GetMyContextFromRoot(context)
    X = plant.EvalBodyPoseInWorld(plant_context, carried.body)
    V = plant.EvalBodySpatialVelocityInWorld(plant_context, carried.body)
    tilt = math.degrees(math.acos(np.clip(X.rotation().matrix()[2, 2], -1.0, 1.0)))
    return Placement(position=X.translation().tolist(), tilt_deg=tilt,
                     speed=float(np.linalg.norm(V.translational())),
                     supports=carried_object_contacts(station, context), released=released)


def is_success(category: str, scene: SceneSpec, placement: Placement) -> bool:
    if not placement.released or placement.speed > REST_SPEED:
        return False
    kinds = placeable_kinds(category)
    if kinds == ("floor",):
        return "floor" in placement.supports and placement.tilt_deg <= UPRIGHT_DEG
    if "floor" in placement.supports:
        return False
    return any(kind_of(scene, name) in kinds for name in placement.supports)


def kind_of(scene: SceneSpec, name: str) -> str | None:
    """Receptacle kind of a furniture name; for an object, the kind it stands on."""
    furniture = scene.furniture_by_name()
    if name in furniture:
        return furniture[name].kind
    for o in scene.objects:
        if o.name == name and o.support != FLOOR:
            return furniture[o.support].kind
    return None


def surface_at(scene: SceneSpec, point) -> str | None:
    """The receptacle kind whose surface `point` (world x, y, z) lies on, "floor", or None."""
    x, y, z = (float(v) for v in point)
    best = None
    for f in scene.furniture:
        model = receptacle_model(f)
        c, s = math.cos(f.yaw), math.sin(f.yaw)
        u, v = c * (x - f.xy[0]) + s * (y - f.xy[1]), -s * (x - f.xy[0]) + c * (y - f.xy[1])
        for surface in model.surfaces:
            cx, cy, h = surface.center
            w, d = surface.size
            if abs(z - h) <= SURFACE_TOLERANCE and inside(Rect(u, v, 0.0, 0.0, 0.0),
                                                          cx - w / 2, cy - d / 2,
                                                          cx + w / 2, cy + d / 2):
                best = f.kind
    if best is None and abs(z) <= SURFACE_TOLERANCE:
        return "floor"
    return best


def region_kinds(scene: SceneSpec, points_xy: np.ndarray) -> set[str]:
    """Receptacle kinds whose footprints contain any of the map points (N, 2)."""
    kinds = set()
    for f in scene.furniture:
        c, s = math.cos(f.yaw), math.sin(f.yaw)
        d = np.asarray(points_xy) - f.xy
        u, v = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        if np.any((np.abs(u) <= f.size[0] / 2 + 0.05) & (np.abs(v) <= f.size[1] / 2 + 0.05)):
            kinds.add(f.kind)
    return kinds


def classify(category: str, scene: SceneSpec, *, success: bool, policy_failure: str,
             timed_out: bool, place_point=None, goal_points_xy=None,
             receptacle_seen: bool = True) -> str:
    """"" for a success, else the failure mode (see the module docstring);
    `receptacle_seen`: whether a valid receptacle was ever in the camera's view."""
    if success:
        return ""
    kinds = set(placeable_kinds(category))
    if policy_failure == "wrong_sp":
        return "wrong_sp" if receptacle_seen else "navigation"
    if place_point is not None and surface_at(scene, place_point) not in kinds:
        return "wrong_sp"
    if (place_point is None and goal_points_xy is not None and len(goal_points_xy)
            and kinds != {"floor"} and not region_kinds(scene, goal_points_xy) & kinds):
        return "wrong_sp"
    if policy_failure:
        return policy_failure
    if timed_out:
        return "timeout"
    return "place"
