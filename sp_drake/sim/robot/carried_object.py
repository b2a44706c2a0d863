"""The object the Stretch carries: a free body held in the gripper by a weld constraint.

Drake cannot change a plant's topology during a simulation, so "holding" is a SAP weld
constraint between the gripper and the object, active while held and switched off to let
go; from then on the object is an ordinary free body that falls and comes to rest. The
object never collides with the robot (it sits in the hand and, once dropped, falls away).
"""

from dataclasses import dataclass, field

from pydrake.geometry import CollisionFilterDeclaration
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity

from sp_drake.sim.models.materials import FLAT
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.models.objects import build_object
from sp_drake.sim.models.parts import add_parts, spatial_inertia
from sp_drake.sim.scene.scene_spec import ObjectSpec
from sp_drake.sim.robot.stretch import Stretch
from sp_drake.vocabulary import check_object_category

CARRIED_NAME = "carried_object"
# Where the gripper holds an object of a category, as a fraction of its height from the
# bottom (default: halfway). A potted plant is held by its pot: its foliage is light and
# wide, and held halfway up a tall plant hangs too far below the hand to reach a worktop.
GRIP_HEIGHTS = {"potted plant": 0.2}


@dataclass
class CarriedObjectSpec:
    """What the robot holds. The gripper holds it level (approach axis horizontal, so the
    grasp frame's z axis is up and the object stands upright in it) by its side, with the
    grasp centre `grip_height` of the way up from its bottom."""

    category: str = "vase"
    size: list[float] = field(default_factory=lambda: [0.12, 0.12, 0.25])
    color: list[float] = field(default_factory=lambda: [0.2, 0.4, 0.7])
    accent: list[float] = field(default_factory=lambda: [0.9, 0.9, 0.9])
    variant: str = ""
    material: str = FLAT
    accent_material: str = FLAT
    texture_seed: int = 0
    grip_height: float = 0.5

    @staticmethod
    def like(obj: ObjectSpec) -> "CarriedObjectSpec":
        return CarriedObjectSpec(category=obj.category, size=list(obj.size),
                                 color=list(obj.color), accent=list(obj.accent),
                                 variant=obj.variant, material=obj.material,
                                 accent_material=obj.accent_material,
                                 texture_seed=obj.texture_seed,
                                 grip_height=GRIP_HEIGHTS.get(obj.category, 0.5))


@dataclass(frozen=True)
class CarriedObject:
    """Handle to the carried object in a finalized plant."""

    spec: CarriedObjectSpec
    body: object  # RigidBody
    constraint_id: object  # MultibodyConstraintId of the grasp weld
    grasp_frame: object  # the Stretch's grasp frame
    X_GO: RigidTransform  # object frame (bottom centre, z up) in the grasp frame

    @property
    def hang(self) -> float:
        """How far the object's bottom hangs below the grasp centre, metres."""
        return float(-self.X_GO.translation()[2])

    def put_in_hand(self, plant, plant_context) -> None:
        """Place the object where the grasp holds it and make the grasp active."""
        X_WG = plant.CalcRelativeTransform(plant_context, plant.world_frame(), self.grasp_frame)
        plant.SetFreeBodyPose(plant_context, self.body, X_WG @ self.X_GO)
        plant.SetFreeBodySpatialVelocity(plant_context, self.body, SpatialVelocity.Zero())
        plant.SetConstraintActiveStatus(plant_context, self.constraint_id, True)

    def release(self, plant, plant_context) -> None:
        plant.SetConstraintActiveStatus(plant_context, self.constraint_id, False)

    def is_held(self, plant, plant_context) -> bool:
        return bool(plant.GetConstraintActiveStatus(plant_context, self.constraint_id))

    def pose(self, plant, plant_context) -> RigidTransform:
        return plant.EvalBodyPoseInWorld(plant_context, self.body)


def add_carried_object(plant, scene_graph, stretch: Stretch,
                       spec: CarriedObjectSpec) -> CarriedObject:
    """Add the object as a free body with the grasp weld (plant not yet finalized)."""
    category = check_object_category(spec.category)
    model = build_object(category, spec.size, spec.color, spec.accent, variant=spec.variant,
                         material=spec.material, accent_material=spec.accent_material)
    instance = plant.AddModelInstance(CARRIED_NAME)
    body = plant.AddRigidBody(CARRIED_NAME, instance, spatial_inertia(model))
    add_parts(plant, body, model.parts, label=encode_label(category, 1), name=CARRIED_NAME,
              texture_seed=spec.texture_seed)
    X_GO = RigidTransform([0.0, 0.0, -spec.grip_height * float(spec.size[2])])
    frame = stretch.grasp_frame
    constraint_id = plant.AddWeldConstraint(
        body_A=frame.body(), X_AP=frame.GetFixedPoseInBodyFrame() @ X_GO,
        body_B=body, X_BQ=RigidTransform())
    robot = plant.CollectRegisteredGeometries(list(stretch.bodies))
    held = plant.CollectRegisteredGeometries([body])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(robot, held))
    return CarriedObject(spec=spec, body=body, constraint_id=constraint_id,
                         grasp_frame=frame, X_GO=X_GO)
