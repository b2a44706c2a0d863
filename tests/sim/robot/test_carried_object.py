"""The carried object: held by the grasp weld while the robot moves, a free body once let go."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from sp_drake.errors import ConfigError
from sp_drake.sim.robot.carried_object import CarriedObjectSpec
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.station import StationConfig, build_station
from sp_drake.sim.robot.stretch import StretchConfig

CARRY = {"joint_lift": 0.85, "joint_wrist_yaw": np.pi, "joint_wrist_pitch": 0.0}


@pytest.fixture(scope="module")
def station():
    scene = replace(sample_scene(3, "living_room"), objects=[])
    return build_station(scene, config=StationConfig(
        time_step=0.01, static_objects=True, with_head_camera=False,
        carried=CarriedObjectSpec(category="vase", size=[0.12, 0.12, 0.3]),
        stretch=StretchConfig(initial_positions=CARRY)))


def _grasp_offset(station, plant_context):
    plant, carried = station.plant, station.carried
    X_WG = plant.CalcRelativeTransform(plant_context, plant.world_frame(), carried.grasp_frame)
    return np.linalg.norm((X_WG @ carried.X_GO).translation()
                          - carried.pose(plant, plant_context).translation())


def test_held_while_driving_then_falls_upright_to_the_floor(station):
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    plant = station.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    station.carried.put_in_hand(plant, plant_context)
    start = station.stretch.initial_positions
    station.diagram.GetInputPort("stretch.desired_state").FixValue(
        context, station.stretch.desired_state({**CARRY, "joint_base_x": start["joint_base_x"] + 0.3,
                                                "joint_base_theta": 0.5}))
    simulator.AdvanceTo(1.5)
    assert station.carried.is_held(plant, plant_context)
    assert _grasp_offset(station, plant_context) < 0.01
    station.carried.release(plant, plant_context)
    assert not station.carried.is_held(plant, plant_context)
    simulator.AdvanceTo(3.5)
    X = station.carried.pose(plant, plant_context)
    assert abs(X.translation()[2]) < 0.01  # its bottom on the floor
    assert X.rotation().matrix()[2, 2] > np.cos(np.radians(5))  # upright
    assert station.carried.hang == pytest.approx(0.15)


def test_carrying_needs_the_robot():
    scene = replace(sample_scene(3, "living_room"), objects=[])
    with pytest.raises(ConfigError, match="robot"):
        build_station(scene, config=StationConfig(with_robot=False,
                                                  carried=CarriedObjectSpec()))


def test_a_tall_plant_is_held_by_its_pot_low_enough_to_reach_a_worktop():
    from sp_drake.sim.scene.scene_spec import ObjectSpec

    plant = ObjectSpec(name="p", category="potted plant", size=[0.2, 0.25, 0.7],
                       variant="tall leaves", material="ceramic", texture_seed=4)
    spec = CarriedObjectSpec.like(plant)
    assert spec.variant == "tall leaves" and spec.material == "ceramic"
    # its bottom hangs < 0.27 m below the hand, low enough to go onto a 0.9 m worktop
    assert spec.grip_height * spec.size[2] < 0.27
    assert CarriedObjectSpec.like(replace(plant, category="vase")).grip_height == 0.5
