"""The whole eSP diagram: the station (Stretch, scene, head RGB-D camera, the carried
object) + SP perception + mapping + the task policy, wired by port name.

    head_camera.* --> SPPerception --sp_frame--> SPMapping --map--> EspPolicy
                                     \\-----------------------------/    |
    stretch.state ----------------------------------------------------> |
    stretch.desired_state <-------------------------- desired_state ----/

Exported: ``sp_frame``, ``map``, ``status`` (PolicyMemory), ``release``, and the station's
outputs under their own names.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from sp_drake.esp.config import EspConfig
from sp_drake.esp.policy import EspPolicy
from sp_drake.esp.policy_memory import CARRY_POSE
from sp_drake.perception.grid import GridSpec
from sp_drake.perception.mapping_system import SPMapping
from sp_drake.perception.sp_system import SPPerception
from sp_drake.sim.render.cameras import Intrinsics, camera_info
from sp_drake.sim.robot.carried_object import CarriedObjectSpec
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.scene.scene_spec import SceneSpec
from sp_drake.sim.station import Station, StationConfig, build_station
from sp_drake.sim.robot.stretch import ARM_SEGMENTS, ROBOT_LABEL, StretchConfig

_STATION_OUTPUTS = ("stretch.state", "plant.state", "body_poses", "query_object",
                    "contact_results", "head_camera.rgb_image", "head_camera.depth_image",
                    "head_camera.label_image", "head_camera.body_pose")


@dataclass
class EspDiagram:
    diagram: object
    station: Station
    perception: SPPerception
    mapping: SPMapping
    policy: EspPolicy
    initial_positions: dict[str, float]

    def initialize(self, context) -> None:
        """Put the object in the robot's hand and make the policy hold the start pose."""
        plant = self.station.plant
        self.station.carried.put_in_hand(plant, plant.GetMyMutableContextFromRoot(context))
        self.policy.set_initial_command(self.policy.GetMyMutableContextFromRoot(context),
                                        self.initial_positions)


def start_positions(start) -> dict[str, float]:
    """Actuated joint positions at the start: the base at `start` = (x, y, theta), the arm
    in the carry pose, the head looking ahead and down."""
    x, y, theta = start
    carry = {k: v for k, v in CARRY_POSE.items() if k != "arm"}
    return {"joint_base_x": float(x), "joint_base_y": float(y),
            "joint_base_theta": float(theta), **carry,
            ARM_SEGMENTS[-1]: CARRY_POSE["arm"] / len(ARM_SEGMENTS)}


def map_grid(scene: SceneSpec, start, config) -> GridSpec:
    """The map's grid: a square of `config.size` centred on the start, or for a house its
    bounding box with a margin (the extent is memory, not knowledge: the map starts
    unexplored; a square round the start would need up to 6x the cells)."""
    if not scene.is_house:
        return GridSpec.around(np.asarray(start)[:2], size=config.size,
                               resolution=config.resolution)
    margin = scene.room.wall_thickness + 0.5
    shape = (int(np.ceil((scene.room.depth + 2 * margin) / config.resolution)),
             int(np.ceil((scene.room.width + 2 * margin) / config.resolution)))
    return GridSpec(origin=(-margin, -margin), resolution=config.resolution, shape=shape)


def build_esp_diagram(scene: SceneSpec, *, category: str, carried: CarriedObjectSpec, start,
                      method, config: EspConfig | None = None, meshcat=None) -> EspDiagram:
    """The eSP diagram for placing `carried` (of `category`) in `scene`, the robot starting
    at `start` = (x, y, theta), perceiving with SP `method`. Scene objects are static."""
    config = (config or EspConfig()).check()
    positions = start_positions(start)
    station = build_station(scene, meshcat=meshcat, config=StationConfig(
        time_step=config.time_step, static_objects=True, carried=carried,
        head_camera=config.camera, stretch=StretchConfig(initial_positions=positions)))
    builder = DiagramBuilder()
    plant_diagram = builder.AddSystem(station.diagram)
    intrinsics = Intrinsics.from_camera_info(camera_info(config.camera))
    perception = builder.AddSystem(SPPerception(
        method=method, category=category, intrinsics=intrinsics,
        period=config.perception_period,
        self_labels=(ROBOT_LABEL, encode_label(category, 1))))
    grid = map_grid(scene, start, config.map)
    mapping = builder.AddSystem(SPMapping(grid=grid, config=config.map,
                                          period=config.perception_period))
    policy = builder.AddSystem(EspPolicy(plant=station.plant, stretch=station.stretch,
                                         category=category, hang=station.carried.hang,
                                         object_height=float(carried.size[2]),
                                         object_radius=max(carried.size[:2]) / 2,
                                         config=config))
    for port in ("rgb_image", "depth_image", "label_image"):
        builder.Connect(plant_diagram.GetOutputPort(f"head_camera.{port}"),
                        perception.GetInputPort(port))
    builder.Connect(plant_diagram.GetOutputPort("head_camera.body_pose"),
                    perception.GetInputPort("camera_pose"))
    builder.Connect(perception.GetOutputPort("sp_frame"), mapping.GetInputPort("sp_frame"))
    builder.Connect(perception.GetOutputPort("sp_frame"), policy.GetInputPort("sp_frame"))
    builder.Connect(mapping.GetOutputPort("map"), policy.GetInputPort("map"))
    builder.Connect(plant_diagram.GetOutputPort("stretch.state"),
                    policy.GetInputPort("stretch_state"))
    builder.Connect(policy.GetOutputPort("desired_state"),
                    plant_diagram.GetInputPort("stretch.desired_state"))
    builder.ExportOutput(perception.GetOutputPort("sp_frame"), "sp_frame")
    builder.ExportOutput(mapping.GetOutputPort("map"), "map")
    builder.ExportOutput(policy.GetOutputPort("status"), "status")
    builder.ExportOutput(policy.GetOutputPort("release"), "release")
    for name in _STATION_OUTPUTS:
        builder.ExportOutput(plant_diagram.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("esp")
    return EspDiagram(diagram=diagram, station=station, perception=perception, mapping=mapping,
                      policy=policy, initial_positions=positions)
