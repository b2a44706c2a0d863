"""The station diagram: ports, simulation with the robot in a sampled home, cameras."""

import math

import numpy as np
import pytest
from pydrake.geometry import StartMeshcat
from pydrake.systems.analysis import Simulator

from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.sim.scene.free_space import free_spots
from sp_drake.sim.truth.labels import decode_label, encode_label
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.station import StationConfig, WorldCamera, build_station
from sp_drake.sim.robot.stretch import StretchConfig

SCENE = sample_scene(7, "living_room")
SPOTS = free_spots(SCENE, clearance=0.5)
START = SPOTS[len(SPOTS) // 2]
EYE = min(SPOTS, key=lambda p: abs(math.dist(p, START) - 2.0))
LOOK = [EYE[0], EYE[1], 1.4, math.degrees(math.atan2(START[1] - EYE[1], START[0] - EYE[0])),
        -15.0]


@pytest.fixture(scope="module")
def station():
    config = StationConfig(
        time_step=0.005,
        stretch=StretchConfig(initial_positions={"joint_base_x": START[0],
                                                 "joint_base_y": START[1]}),
        head_camera=CameraSpec(width=72, height=128, fov_y_deg=69.0, near=0.1, far=10.0),
        world_cameras=[WorldCamera(name="overview", pose=LOOK,
                                   camera=CameraSpec(width=96, height=72))])
    return build_station(SCENE, config=config)


def test_exported_ports(station):
    d = station.diagram
    assert d.HasInputPort("stretch.desired_state")
    for name in ("stretch.state", "plant.state", "body_poses", "query_object",
                 "contact_results"):
        assert d.HasOutputPort(name), name
    for cam in ("head_camera", "overview"):
        for port in ("rgb_image", "depth_image", "label_image", "body_pose"):
            assert d.HasOutputPort(f"{cam}.{port}")


def test_robot_drives_and_lifts_in_the_scene(station):
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    target = {"joint_base_x": START[0] + 0.3, "joint_base_y": START[1],
              "joint_base_theta": 0.4, "joint_lift": 0.9, "arm": 0.2, "joint_head_pan": -0.5}
    station.diagram.GetInputPort("stretch.desired_state").FixValue(
        context, station.stretch.desired_state(target))
    simulator.AdvanceTo(1.5)
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    for name, value in station.stretch.positions(target).items():
        joint = plant.GetJointByName(name, station.stretch.model)
        assert joint.GetOnePosition(plant_context) == pytest.approx(value, abs=0.015), name
    # The scene's objects did not move while the robot worked.
    for name in station.scene.object_names:
        pose = plant.EvalBodyPoseInWorld(plant_context, station.scene.bodies[name])
        spec = next(o for o in SCENE.objects if o.name == name)
        assert np.linalg.norm(pose.translation() - spec.xyz) < 0.01, name


def test_cameras_see_robot_and_scene_with_labels(station):
    context = station.diagram.CreateDefaultContext()
    station.diagram.GetInputPort("stretch.desired_state").FixValue(
        context, station.stretch.desired_state({}))
    overview = station.diagram.GetOutputPort("overview.label_image").Eval(context).data[..., 0]
    assert (overview == encode_label("robot", 1)).sum() > 20
    head = station.diagram.GetOutputPort("head_camera.label_image").Eval(context).data[..., 0]
    assert head.shape == (128, 72)  # upright portrait
    roles = {decode_label(v).role for v in np.unique(head)}
    assert roles & {"receptacle", "structure"}
    depth = station.diagram.GetOutputPort("head_camera.depth_image").Eval(context).data
    assert depth.dtype == np.float32 and np.isfinite(depth).mean() > 0.5


def test_meshcat_shows_the_station():
    meshcat = StartMeshcat()
    station = build_station(SCENE, config=StationConfig(with_robot=False), meshcat=meshcat)
    context = station.diagram.CreateDefaultContext()
    station.diagram.ForcedPublish(context)
    assert meshcat.HasPath("/drake/visualizer")
