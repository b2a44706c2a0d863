"""The Hello Robot Stretch in a MultibodyPlant: a position-controlled planar base and arm.

`add_stretch` parses the real description (see `stretch_meshes`), carries `base_link` on
prismatic x -> prismatic y -> revolute theta joints (a PlanarJoint cannot be actuated; the
differential-drive constraint is the controller's job), keeps the four telescoping arm
segments equal with coupler constraints, and gives every actuated joint one of the plant's
built-in PD controllers, driven through ``plant.get_desired_state_input_port(stretch.model)``.
Couplers need the discrete SAP plant, so the plant must use ``discrete_contact_approximation
="sap"`` (or "lagged"). The default gains are stiff enough to hold the arm against gravity
without feed-forward (measured: lift sags 0.4 mm, wrist pitch 0.25 deg); SAP applies the PD
implicitly, so such gains stay stable at time steps up to at least 10 ms.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    CollisionFilterDeclaration,
    FrameId,
    GeometrySet,
    PerceptionProperties,
    RenderLabel,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
from pydrake.multibody.tree import (
    Frame,
    ModelInstanceIndex,
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    RigidBody,
    SpatialInertia,
)

from sp_drake.errors import ConfigError
from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.robot.stretch_meshes import FINGER_JOINTS, stretch_urdf

BASE_JOINTS = ("joint_base_x", "joint_base_y", "joint_base_theta")
ARM_SEGMENTS = ("joint_arm_l3", "joint_arm_l2", "joint_arm_l1", "joint_arm_l0")
# Actuated joints, in the order of the desired-state input. The arm is driven through its
# outermost segment; couplers make the other three follow.
ACTUATED_JOINTS = (
    *BASE_JOINTS,
    "joint_lift",
    "joint_arm_l0",
    "joint_wrist_yaw",
    "joint_wrist_pitch",
    "joint_wrist_roll",
    "joint_head_pan",
    "joint_head_tilt",
    "joint_gripper_finger_left",
)
# Joints that move together (coupler constraints): the actuated driver, then its followers.
_COUPLED = {"joint_arm_l0": ARM_SEGMENTS, FINGER_JOINTS[0]: FINGER_JOINTS}
_COUPLER_APPROXIMATIONS = (
    DiscreteContactApproximation.kSap,
    DiscreteContactApproximation.kLagged,
)
ROBOT_LABEL = encode_label("robot", 1)
# The D435 colour camera sees ~69 x 42 deg (16:9) in landscape; upright, the long side is
# vertical, so the default image is portrait: 360 wide, 640 high, 69 deg vertical field.
HEAD_CAMERA = CameraSpec(width=360, height=640, fov_y_deg=69.0, near=0.1, far=10.0)
HEAD_CAMERA_FRAME = "camera_color_optical_frame"
GRASP_FRAME = "link_grasp_center"

# Self-collision filter. The base, mast, head, lift and telescoping arm are nested or tightly
# packed parts whose convex hulls (Drake's proximity shape for meshes) overlap in normal use:
# none of them collide with each other, nor the wrist pitch link with the arm. Everything else
# keeps colliding, e.g. the gripper and wrist with the base, mast, arm and head.
_CORE = (
    "base_link", "link_mast", "laser", "base_imu", "link_aruco_left_base",
    "link_aruco_right_base", "respeaker_base", "link_head", "link_head_pan", "link_head_tilt",
    "camera_link", "link_head_nav_cam",
)  # fmt: skip
_ARM = (
    "link_lift", "link_arm_l4", "link_arm_l3", "link_arm_l2", "link_arm_l1", "link_arm_l0",
    "link_aruco_shoulder", "link_aruco_top_wrist", "link_aruco_inner_wrist",
    "link_wrist_yaw", "link_wrist_yaw_bottom",
)  # fmt: skip
_WRIST_PITCH = ("link_wrist_pitch",)


@dataclass
class ActuatorConfig:
    """PD gains (SI: N/m, N s/m or N m/rad, N m s/rad) and effort limit (N or N m)."""

    kp: float = 100.0
    kd: float = 10.0
    effort_limit: float = 100.0


def _default_gains() -> dict[str, ActuatorConfig]:
    return {
        "joint_base_x": ActuatorConfig(kp=2e4, kd=2e3, effort_limit=1000.0),
        "joint_base_y": ActuatorConfig(kp=2e4, kd=2e3, effort_limit=1000.0),
        "joint_base_theta": ActuatorConfig(kp=5e3, kd=300.0, effort_limit=500.0),
        "joint_lift": ActuatorConfig(kp=1e5, kd=4e3, effort_limit=200.0),
        "joint_arm_l0": ActuatorConfig(kp=2e4, kd=1e3, effort_limit=200.0),
        "joint_wrist_yaw": ActuatorConfig(kp=100.0, kd=4.0, effort_limit=20.0),
        "joint_wrist_pitch": ActuatorConfig(kp=400.0, kd=16.0, effort_limit=40.0),
        "joint_wrist_roll": ActuatorConfig(kp=50.0, kd=2.0, effort_limit=20.0),
        "joint_head_pan": ActuatorConfig(kp=50.0, kd=2.0, effort_limit=20.0),
        "joint_head_tilt": ActuatorConfig(kp=50.0, kd=2.0, effort_limit=20.0),
        "joint_gripper_finger_left": ActuatorConfig(kp=10.0, kd=0.2, effort_limit=10.0),
    }


# The rest pose: arm retracted at mid height, gripper folded over the base, head looking
# ahead and a little down. Joints not named here start at 0.
DEFAULT_POSITIONS = {"joint_lift": 0.6, "joint_wrist_yaw": np.pi, "joint_head_tilt": -0.3}


@dataclass
class StretchConfig:
    """How to build the robot. `initial_positions` and `gains` are keyed by actuated joint
    name (see ACTUATED_JOINTS; "joint_arm_l0" is one segment, a quarter of the extension);
    `initial_positions` overrides DEFAULT_POSITIONS joint by joint."""

    variant: str = "sg3"
    initial_positions: dict[str, float] = field(default_factory=dict)
    gains: dict[str, ActuatorConfig] = field(default_factory=_default_gains)


@dataclass(frozen=True)
class Stretch:
    """Handle to a Stretch added to a plant."""

    model: ModelInstanceIndex
    actuated_joints: tuple[str, ...]  # order of the desired-state input
    head_camera_frame: Frame
    grasp_frame: Frame
    bodies: tuple[RigidBody, ...]  # every body of the robot, the two base carriers included
    initial_positions: dict[str, float]  # by actuated joint

    def positions(self, targets: dict[str, float]) -> dict[str, float]:
        """Actuated joint positions: the initial ones, overridden by `targets` (actuated
        joint names, plus "arm": the total extension, i.e. 4 x joint_arm_l0)."""
        positions = dict(self.initial_positions)
        for name, value in targets.items():
            if name == "arm":
                name, value = "joint_arm_l0", value / len(ARM_SEGMENTS)
            if name not in positions:
                raise ConfigError(
                    f"no actuated Stretch joint {name!r}; expected 'arm' or one of"
                    f" {self.actuated_joints}"
                )
            positions[name] = float(value)
        return positions

    def desired_state(self, targets: dict[str, float]) -> np.ndarray:
        """[q_d; v_d] for the desired-state input (see `positions`; v_d = 0)."""
        positions = self.positions(targets)
        q = np.array([positions[name] for name in self.actuated_joints])
        return np.concatenate([q, np.zeros_like(q)])

    def set_pose(self, plant: MultibodyPlant, context, targets: dict[str, float]) -> None:
        """Put the robot at `positions(targets)` in a plant context, coupled joints alike."""
        q = plant.GetPositions(context)
        for name, value in self.positions(targets).items():
            for joint in _COUPLED.get(name, (name,)):
                q[plant.GetJointByName(joint, self.model).position_start()] = value
        plant.SetPositions(context, q)


def add_stretch(
    plant: MultibodyPlant, scene_graph: SceneGraph, *, config: StretchConfig = StretchConfig()
) -> Stretch:
    """Parse the Stretch into `plant` (discrete, SAP or lagged, not yet finalized): planar
    base, couplers, PD actuators, default pose, robot render label, self-collision filter."""
    _check(plant, config)
    model = Parser(plant).AddModels(str(stretch_urdf(config.variant)))[0]
    _add_planar_base(plant, model)
    for driver, followers in _COUPLED.items():
        if plant.HasJointNamed(driver, model):
            for follower in followers:
                if follower != driver:
                    plant.AddCouplerConstraint(
                        plant.GetJointByName(follower, model),
                        plant.GetJointByName(driver, model),
                        gear_ratio=1.0,
                    )
    actuated = tuple(name for name in ACTUATED_JOINTS if plant.HasJointNamed(name, model))
    for name in actuated:
        gains = config.gains[name]
        joint = plant.GetJointByName(name, model)
        actuator = plant.AddJointActuator(name, joint, gains.effort_limit)
        actuator.set_controller_gains(PdControllerGains(p=gains.kp, d=gains.kd))
    start = {**DEFAULT_POSITIONS, **config.initial_positions}
    positions = {name: float(start.get(name, 0.0)) for name in actuated}
    for name, value in positions.items():
        for joint in _COUPLED.get(name, (name,)):
            plant.GetJointByName(joint, model).set_default_positions([value])
    bodies = tuple(plant.get_body(index) for index in plant.GetBodyIndices(model))
    _label_robot(plant, scene_graph, bodies)
    _filter_self_collisions(plant, scene_graph, model)
    return Stretch(
        model=model,
        actuated_joints=actuated,
        head_camera_frame=plant.GetFrameByName(HEAD_CAMERA_FRAME, model),
        grasp_frame=plant.GetFrameByName(GRASP_FRAME, model),
        bodies=bodies,
        initial_positions=positions,
    )


def _check(plant: MultibodyPlant, config: StretchConfig) -> None:
    if plant.is_finalized():
        raise ConfigError("add_stretch needs a plant that is not finalized yet")
    approximation = plant.get_discrete_contact_approximation()
    if plant.time_step() <= 0 or approximation not in _COUPLER_APPROXIMATIONS:
        raise ConfigError(
            "the Stretch's arm couplers need a discrete plant with discrete_contact_approximation"
            f" 'sap' or 'lagged'; got time_step={plant.time_step()} and {approximation}"
        )
    unknown = (set(config.initial_positions) | set(config.gains)) - set(ACTUATED_JOINTS)
    if unknown:
        raise ConfigError(
            f"unknown Stretch joints {sorted(unknown)} in the config; expected {ACTUATED_JOINTS}"
        )
    missing = set(ACTUATED_JOINTS) - set(config.gains)
    if missing:
        raise ConfigError(f"Stretch config has no gains for {sorted(missing)}")


def _add_planar_base(plant: MultibodyPlant, model: ModelInstanceIndex) -> None:
    """world -x-> carrier -y-> carrier -theta-> base_link, the carriers massless."""
    carrier_x = plant.AddRigidBody("base_x_carrier", model, SpatialInertia.Zero())
    carrier_y = plant.AddRigidBody("base_y_carrier", model, SpatialInertia.Zero())
    base = plant.GetBodyByName("base_link", model)
    chain = [
        PrismaticJoint(BASE_JOINTS[0], plant.world_frame(), carrier_x.body_frame(), [1, 0, 0]),
        PrismaticJoint(BASE_JOINTS[1], carrier_x.body_frame(), carrier_y.body_frame(), [0, 1, 0]),
        RevoluteJoint(BASE_JOINTS[2], carrier_y.body_frame(), base.body_frame(), [0, 0, 1]),
    ]
    for joint in chain:
        plant.AddJoint(joint)


def _label_robot(plant: MultibodyPlant, scene_graph: SceneGraph, bodies) -> None:
    """Give every perception geometry of the robot the robot's render label."""
    inspector = scene_graph.model_inspector()
    label = RenderLabel(ROBOT_LABEL)
    for body in bodies:
        frame_id = plant.GetBodyFrameIdIfExists(body.index())
        if frame_id is None:
            continue
        for geometry_id in inspector.GetGeometries(frame_id, Role.kPerception):
            properties = PerceptionProperties(inspector.GetPerceptionProperties(geometry_id))
            properties.UpdateProperty("label", "id", label)
            # SceneGraph cannot replace perception properties in place: remove, then assign.
            scene_graph.RemoveRole(plant.get_source_id(), geometry_id, Role.kPerception)
            scene_graph.AssignRole(plant.get_source_id(), geometry_id, properties)


def _filter_self_collisions(
    plant: MultibodyPlant, scene_graph: SceneGraph, model: ModelInstanceIndex
) -> None:
    def geometries(names) -> GeometrySet:
        bodies = [plant.GetBodyByName(n, model) for n in names if plant.HasBodyNamed(n, model)]
        return plant.CollectRegisteredGeometries(bodies)

    declaration = (
        CollisionFilterDeclaration()
        .ExcludeWithin(geometries(_CORE + _ARM))
        .ExcludeBetween(geometries(_ARM), geometries(_WRIST_PITCH))
    )
    scene_graph.collision_filter_manager().Apply(declaration)


def head_camera_pose() -> RigidTransform:
    """X_PB of the upright head camera B in `camera_color_optical_frame` P.

    P follows Drake's camera convention but the D435 is mounted sideways: with the head level,
    P's x axis (image right) points down in the world. Turning -90 deg about the optical axis
    makes image "up" world-up and image right the robot's right."""
    return RigidTransform(RotationMatrix.MakeZRotation(-np.pi / 2))


def head_camera_mount(plant: MultibodyPlant, stretch: Stretch) -> tuple[FrameId, RigidTransform]:
    """(parent frame id, X_PB) for an `RgbdSensor` that gives upright head-camera images."""
    frame = stretch.head_camera_frame
    parent = plant.GetBodyFrameIdOrThrow(frame.body().index())
    return parent, frame.GetFixedPoseInBodyFrame() @ head_camera_pose()
