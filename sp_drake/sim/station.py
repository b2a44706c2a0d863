"""The station diagram: MultibodyPlant (scene + optional Stretch), SceneGraph with
RenderEngineVtk, and RGB-D + label cameras, with named exported ports.

Exported ports (names are the interface other diagrams wire to):
- inputs:  ``stretch.desired_state`` (when the robot is present: actuated joint positions
  then velocities, in `Stretch.actuated_joints` order)
- outputs: ``stretch.state``, ``plant.state``, ``body_poses``, ``query_object``,
  ``contact_results``, and for every camera NAME: ``NAME.rgb_image``,
  ``NAME.depth_image`` (float32 metres), ``NAME.label_image``, ``NAME.body_pose``.
The head camera is called ``head_camera``; world cameras carry the names their config gives.
"""

import math
from dataclasses import dataclass, field, replace

from pydrake.geometry import (MakeRenderEngineVtk, MeshcatVisualizer, MeshcatVisualizerParams,
                              Role)
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import RgbdSensor

from sp_drake.errors import ConfigError
from sp_drake.sim.render.cameras import CameraSpec, look_from, render_cameras
from sp_drake.sim.render.lights import render_params
from sp_drake.sim.robot.carried_object import CarriedObject, CarriedObjectSpec, add_carried_object
from sp_drake.sim.scene.free_space import free_spots
from sp_drake.sim.render.llvm_guard import load_triton_first
from sp_drake.sim.scene.scene_builder import SceneHandles, add_scene
from sp_drake.sim.scene.scene_spec import SceneSpec
from sp_drake.sim.robot.stretch import (HEAD_CAMERA, Stretch, StretchConfig, add_stretch,
                                  head_camera_mount)

RENDERER = "vtk"


@dataclass
class WorldCamera:
    """A camera fixed in the world at ``pose`` = [x, y, z, yaw_deg, pitch_deg]."""

    name: str = "scene_camera"
    pose: list[float] = field(default_factory=lambda: [0.5, 0.5, 1.3, 45.0, -20.0])
    camera: CameraSpec = field(default_factory=CameraSpec)


@dataclass
class StationConfig:
    time_step: float = 0.002
    discrete_contact_approximation: str = "sap"
    with_robot: bool = True
    stretch: StretchConfig = field(default_factory=StretchConfig)
    # Stretch head camera (upright portrait image, D435 colour field of view).
    head_camera: CameraSpec = field(default_factory=lambda: replace(HEAD_CAMERA))
    with_head_camera: bool = True
    world_cameras: list[WorldCamera] = field(default_factory=list)
    # Weld the scene's objects where they rest (see `add_scene`).
    static_objects: bool = False
    # An object held in the gripper (needs the robot); None: empty-handed.
    carried: CarriedObjectSpec | None = None


@dataclass
class Station:
    """The built diagram and the handles a user needs to drive it."""

    diagram: object
    plant: object
    scene_graph: object
    scene: SceneHandles
    stretch: Stretch | None
    sensors: dict[str, RgbdSensor]
    carried: CarriedObject | None = None


def _add_sensor(builder, scene_graph, name: str, parent_frame_id, X_PB, spec):
    color, depth = render_cameras(spec, RENDERER)
    sensor = builder.AddSystem(RgbdSensor(parent_id=parent_frame_id, X_PB=X_PB,
                                          color_camera=color, depth_camera=depth))
    sensor.set_name(name)
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    builder.ExportOutput(sensor.color_image_output_port(), f"{name}.rgb_image")
    builder.ExportOutput(sensor.depth_image_32F_output_port(), f"{name}.depth_image")
    builder.ExportOutput(sensor.label_image_output_port(), f"{name}.label_image")
    builder.ExportOutput(sensor.body_pose_in_world_output_port(), f"{name}.body_pose")
    return sensor


def robot_start(scene: SceneSpec) -> tuple[float, float]:
    """The free floor spot nearest the room centre, with room to turn (0.45 m clearance)."""
    centre = (scene.room.width / 2, scene.room.depth / 2)
    spots = free_spots(scene, clearance=0.45) or [centre]
    return min(spots, key=lambda p: math.dist(p, centre))


def _placed(stretch: StretchConfig, scene: SceneSpec) -> StretchConfig:
    """`stretch`, with the base put at `robot_start` unless the config places it."""
    if {"joint_base_x", "joint_base_y"} & set(stretch.initial_positions):
        return stretch
    x, y = robot_start(scene)
    return replace(stretch, initial_positions={"joint_base_x": x, "joint_base_y": y,
                                               **stretch.initial_positions})


def build_station(scene: SceneSpec, *, config: StationConfig | None = None,
                  meshcat=None) -> Station:
    """Build the station for `scene`; with `meshcat`, the illustration geometry is shown.
    Unless the Stretch config says where, the robot starts at `robot_start(scene)`."""
    config = config or StationConfig()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.time_step,
                             discrete_contact_approximation=config.discrete_contact_approximation),
        builder)
    scene_handles = add_scene(plant, scene, static_objects=config.static_objects)
    stretch = (add_stretch(plant, scene_graph, config=_placed(config.stretch, scene))
               if config.with_robot else None)
    if config.carried is not None and stretch is None:
        raise ConfigError("a carried object needs the robot (with_robot: true)")
    carried = (add_carried_object(plant, scene_graph, stretch, config.carried)
               if config.carried is not None else None)
    plant.Finalize()
    load_triton_first()
    scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(render_params(scene.lighting)))

    sensors = {}
    if stretch is not None and config.with_head_camera:
        parent_id, X_PB = head_camera_mount(plant, stretch)
        sensors["head_camera"] = _add_sensor(builder, scene_graph, "head_camera",
                                             parent_id, X_PB, config.head_camera)
    for cam in config.world_cameras:
        sensors[cam.name] = _add_sensor(builder, scene_graph, cam.name,
                                        scene_graph.world_frame_id(), look_from(*cam.pose),
                                        cam.camera)

    if stretch is not None:
        builder.ExportInput(plant.get_desired_state_input_port(stretch.model),
                            "stretch.desired_state")
        builder.ExportOutput(plant.get_state_output_port(stretch.model),
                             "stretch.state")
    builder.ExportOutput(plant.get_state_output_port(), "plant.state")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                       MeshcatVisualizerParams(role=Role.kIllustration))
    diagram = builder.Build()
    diagram.set_name("sp_drake_station")
    return Station(diagram=diagram, plant=plant, scene_graph=scene_graph, scene=scene_handles,
                   stretch=stretch, sensors=sensors, carried=carried)
