"""The Stretch plant: loads, rests without self-contact, tracks targets, sees upright."""

import os
import pathlib
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.geometry import (
    Box,
    GeometryInstance,
    MakeRenderEngineVtk,
    PerceptionProperties,
    RenderEngineVtkParams,
    RenderLabel,
    Rgba,
    Role,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.sensors import RgbdSensor

from sp_drake.errors import ConfigError
from sp_drake.sim.render.cameras import camera_info, render_cameras
from sp_drake.sim.robot.stretch import (
    ACTUATED_JOINTS,
    ARM_SEGMENTS,
    ROBOT_LABEL,
    StretchConfig,
    add_stretch,
    head_camera_mount,
    HEAD_CAMERA,
)
from sp_drake.sim.robot.stretch_meshes import BASE_CLEARANCE, FINGER_JOINTS, stretch_urdf

TIME_STEP = 0.005
# Marker boxes 2 m ahead of the robot (world +x), for the upright-image check.
TALL, LEFT, LOW = 1, 2, 3
MARKERS = {TALL: ((0.1, 0.1, 2.0), (2.0, 0.0, 1.0)), LEFT: ((0.1, 0.1, 0.1), (2.0, 0.6, 1.3)),
           LOW: ((0.1, 0.1, 0.1), (2.0, 0.0, 0.1))}  # fmt: skip


@dataclass
class Station:
    diagram: object
    plant: object
    scene_graph: object
    stretch: object
    source: object
    camera: object
    floor: object


@pytest.fixture(scope="module")
def station() -> Station:
    """Robot, a floor with its top at z = 0, marker boxes and an upright head camera."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation="sap"), builder
    )
    stretch = add_stretch(plant, scene_graph)
    floor = plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.05]), Box(20, 20, 0.1), "floor",
        CoulombFriction(0.8, 0.6),
    )  # fmt: skip
    for label, (size, xyz) in MARKERS.items():
        geometry = GeometryInstance(RigidTransform(xyz), Box(*size), f"marker{label}")
        perception = PerceptionProperties()
        perception.AddProperty("label", "id", RenderLabel(label))
        perception.AddProperty("phong", "diffuse", Rgba(1, 0, 0, 1))
        geometry.set_perception_properties(perception)
        plant.RegisterVisualGeometry(plant.world_body(), geometry)
    plant.Finalize()
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    color, depth = render_cameras(replace(HEAD_CAMERA, width=90, height=160), "vtk")
    camera = builder.AddSystem(RgbdSensor(*head_camera_mount(plant, stretch), color, depth))
    builder.Connect(scene_graph.get_query_output_port(), camera.query_object_input_port())
    source = builder.AddSystem(ConstantVectorSource(stretch.desired_state({})))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(stretch.model))
    return Station(builder.Build(), plant, scene_graph, stretch, source, camera, floor)


def _contacts(station: Station, context) -> set[tuple[str, str]]:
    query = station.scene_graph.get_query_output_port().Eval(
        station.scene_graph.GetMyContextFromRoot(context)
    )
    inspector = query.inspector()

    def name(geometry_id):
        if geometry_id == station.floor:
            return "floor"
        return station.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()

    return {(name(p.id_A), name(p.id_B)) for p in query.ComputePointPairPenetration()}


def test_plant_has_the_actuated_joints_and_frames(station):
    plant, stretch = station.plant, station.stretch
    assert stretch.actuated_joints == ACTUATED_JOINTS
    assert plant.get_desired_state_input_port(stretch.model).size() == 2 * len(ACTUATED_JOINTS)
    assert plant.num_actuators() == len(ACTUATED_JOINTS)
    assert stretch.grasp_frame.name() == "link_grasp_center"
    assert stretch.head_camera_frame.name() == "camera_color_optical_frame"
    names = {body.name() for body in stretch.bodies}
    assert {"base_link", "link_lift", "link_gripper_s3_body"} <= names


def test_base_stands_on_the_floor(station):
    context = station.diagram.CreateDefaultContext()
    plant_context = station.plant.GetMyContextFromRoot(context)
    base = station.plant.GetBodyByName("base_link").EvalPoseInWorld(plant_context)
    assert base.translation()[2] == pytest.approx(0.0)
    query = station.scene_graph.get_query_output_port().Eval(
        station.scene_graph.GetMyContextFromRoot(context)
    )
    base_link = station.plant.GetBodyByName("base_link")
    (base_box,) = station.plant.GetCollisionGeometriesForBody(base_link)
    gap = query.ComputeSignedDistancePairClosestPoints(base_box, station.floor).distance
    assert gap == pytest.approx(BASE_CLEARANCE, abs=1e-4)


@pytest.mark.parametrize(
    "pose",
    [
        {},  # the default pose
        {"joint_lift": 0.2},  # low, gripper stowed over the base
        {"joint_lift": 0.0, "arm": 0.52, "joint_wrist_yaw": 0.0},  # low, reaching out
        {"joint_lift": 1.1, "joint_wrist_yaw": 0.0},  # high, retracted
        {"joint_lift": 1.1, "arm": 0.52, "joint_wrist_yaw": 0.0, "joint_head_tilt": -1.2},
        {"joint_lift": 0.5, "arm": 0.3, "joint_wrist_yaw": 0.0, "joint_wrist_pitch": -1.5},
        {"joint_head_pan": -1.6, "joint_head_tilt": -1.0, "joint_gripper_finger_left": 0.5},
    ],
)
def test_no_contact_at_rest_in_typical_poses(station, pose):
    context = station.diagram.CreateDefaultContext()
    station.stretch.set_pose(station.plant, station.plant.GetMyContextFromRoot(context), pose)
    assert _contacts(station, context) == set()


def test_self_collisions_are_kept_where_parts_do_not_overlap(station):
    context = station.diagram.CreateDefaultContext()
    pose = {"joint_lift": 0.2, "joint_wrist_yaw": np.pi, "joint_wrist_pitch": -1.57}
    station.stretch.set_pose(station.plant, station.plant.GetMyContextFromRoot(context), pose)
    assert any("base_link" in pair and "link_gripper_finger_left" in pair
               for pair in _contacts(station, context))  # fmt: skip


@pytest.mark.parametrize(
    "targets",
    [
        {"joint_base_x": 0.5, "joint_base_y": -0.3, "joint_base_theta": 0.7, "joint_lift": 0.9,
         "arm": 0.4, "joint_wrist_yaw": 0.5, "joint_wrist_pitch": -0.5, "joint_wrist_roll": 0.8,
         "joint_head_pan": -0.6, "joint_head_tilt": -0.5, "joint_gripper_finger_left": 0.4},
        {"joint_base_x": -0.4, "joint_base_theta": -1.2, "joint_lift": 0.3, "arm": 0.1,
         "joint_wrist_yaw": 2.0, "joint_wrist_pitch": 0.3, "joint_wrist_roll": -1.0,
         "joint_head_pan": 0.8, "joint_head_tilt": 0.2, "joint_gripper_finger_left": 0.0},
    ],
)  # fmt: skip
def test_every_actuated_joint_tracks_its_target(station, targets):
    plant, stretch = station.plant, station.stretch
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    station.source.get_mutable_source_value(station.source.GetMyContextFromRoot(context)).set_value(
        stretch.desired_state(targets)
    )
    simulator.AdvanceTo(1.5)
    plant_context = plant.GetMyContextFromRoot(context)
    q = plant.GetPositions(plant_context)

    def position(name):
        return q[plant.GetJointByName(name).position_start()]

    wanted = stretch.positions(targets)
    for name in ACTUATED_JOINTS:
        prismatic = name in ("joint_base_x", "joint_base_y", "joint_lift", "joint_arm_l0")
        tolerance = 0.01 if prismatic else np.radians(1.0)
        assert position(name) == pytest.approx(wanted[name], abs=tolerance), name
    segments = [position(name) for name in ARM_SEGMENTS]
    assert np.ptp(segments) < 1e-3
    assert sum(segments) == pytest.approx(targets["arm"], abs=0.01)
    assert position(FINGER_JOINTS[1]) == pytest.approx(position(FINGER_JOINTS[0]), abs=1e-3)
    base = plant.GetBodyByName("base_link").EvalPoseInWorld(plant_context).translation()
    assert base[:2] == pytest.approx([wanted["joint_base_x"], wanted["joint_base_y"]], abs=0.01)
    assert base[2] == pytest.approx(0.0, abs=1e-9)


def test_robot_perception_geometry_carries_the_robot_label(station):
    inspector = station.scene_graph.model_inspector()
    count = 0
    for body in station.stretch.bodies:
        frame_id = station.plant.GetBodyFrameIdIfExists(body.index())
        for geometry_id in inspector.GetGeometries(frame_id, Role.kPerception) if frame_id else ():
            properties = inspector.GetPerceptionProperties(geometry_id)
            assert properties.GetProperty("label", "id") == RenderLabel(ROBOT_LABEL)
            count += 1
    assert count > 30


def test_head_camera_image_is_upright(station):
    context = station.diagram.CreateDefaultContext()
    station.stretch.set_pose(
        station.plant, station.plant.GetMyContextFromRoot(context),
        {"joint_head_pan": 0.0, "joint_head_tilt": 0.0},
    )  # fmt: skip
    labels = station.camera.label_image_output_port().Eval(
        station.camera.GetMyContextFromRoot(context)
    ).data[:, :, 0]
    assert labels.shape == (160, 90)

    def extent(label):
        rows, cols = np.nonzero(labels == label)
        assert rows.size, f"marker {label} not in view"
        return rows, cols

    rows, cols = extent(TALL)
    assert np.ptp(rows) > 5 * np.ptp(cols)  # a tall box stands up in the image
    assert extent(LOW)[0].mean() > rows.mean()  # low in the world is low in the image
    assert extent(LEFT)[1].mean() < labels.shape[1] / 2  # the robot's left is image left
    # Looking down at its own arm, the robot sees itself with the robot label.
    station.stretch.set_pose(
        station.plant, station.plant.GetMyContextFromRoot(context),
        {"joint_head_pan": -1.57, "joint_head_tilt": -1.0},
    )  # fmt: skip
    labels = station.camera.label_image_output_port().Eval(
        station.camera.GetMyContextFromRoot(context)
    ).data
    assert (labels == ROBOT_LABEL).sum() > 100


def test_head_camera_intrinsics_are_portrait():
    info = camera_info(HEAD_CAMERA)
    assert (info.width(), info.height()) == (360, 640)
    assert np.degrees(info.fov_y()) == pytest.approx(69.0)
    assert np.degrees(info.fov_x()) == pytest.approx(42.0, abs=1.0)
    assert info.focal_x() == pytest.approx(info.focal_y())
    with pytest.raises(ConfigError):
        camera_info(replace(HEAD_CAMERA, width=0))
    with pytest.raises(ConfigError):
        render_cameras(replace(HEAD_CAMERA, near=1.0, far=0.5), "vtk")


def test_config_loads_from_yaml_and_bad_config_raises():
    config = yaml_load_typed(
        schema=StretchConfig,
        data="variant: sg3\ninitial_positions: {joint_lift: 0.3}\n"
        "gains: {joint_lift: {kp: 5.0e4, kd: 2.0e3, effort_limit: 150.0}}\n",
        defaults=StretchConfig(),
    )
    assert config.initial_positions["joint_lift"] == 0.3
    assert config.gains["joint_lift"].kp == 5e4
    assert config.gains["joint_head_pan"].kp == StretchConfig().gains["joint_head_pan"].kp
    assert yaml_load_typed(schema=StretchConfig, data=yaml_dump_typed(config)) == config
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation="sap"), builder
    )
    with pytest.raises(ConfigError, match="variant"):
        add_stretch(plant, scene_graph, config=StretchConfig(variant="re1"))
    with pytest.raises(ConfigError, match="joint_elbow"):
        add_stretch(plant, scene_graph, config=StretchConfig(initial_positions={"joint_elbow": 1}))
    continuous, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    with pytest.raises(ConfigError, match="discrete"):
        add_stretch(continuous, scene_graph)


_BUILD = (
    "import logging; logging.basicConfig(level=logging.INFO);"
    "from sp_drake.sim.robot.stretch_meshes import stretch_urdf; print(stretch_urdf())"
)


def test_mesh_cache_is_idempotent_and_race_safe(tmp_path, monkeypatch):
    env = dict(os.environ, SP_DRAKE_CACHE=str(tmp_path))
    racers = [
        subprocess.Popen(
            [sys.executable, "-c", _BUILD], env=env, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        for _ in range(2)
    ]
    outputs = [racer.communicate(timeout=120) for racer in racers]
    assert [racer.returncode for racer in racers] == [0, 0]
    assert outputs[0][0] == outputs[1][0]
    lost = ["another process built" in err for _, err in outputs]
    assert sorted(lost) == [False, True]  # both built, one lost the rename and used the other's
    urdf = pathlib.Path(outputs[0][0].strip())
    assert urdf.is_file() and urdf.is_relative_to(tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == [urdf.parent.name]  # no temp leftovers
    meshes = sorted((urdf.parent / "meshes").iterdir())
    assert meshes and all(p.suffix == ".obj" for p in meshes)
    assert "\nvn " in meshes[0].read_text()
    filenames = [mesh.get("filename") for mesh in ET.parse(urdf).getroot().iter("mesh")]
    assert filenames and all(name.endswith(".obj") for name in filenames)
    monkeypatch.setenv("SP_DRAKE_CACHE", str(tmp_path))
    stamp = urdf.stat().st_mtime_ns
    start = time.perf_counter()
    assert stretch_urdf() == urdf
    assert time.perf_counter() - start < 0.1
    assert urdf.stat().st_mtime_ns == stamp
