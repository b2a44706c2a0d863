"""The task policy system with fixed inputs (FixValue): first moves, and failures by name."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from sp_drake.esp.config import EspConfig
from sp_drake.esp.diagram import start_positions
from sp_drake.esp.explore_phases import MAX_REPLANS
from sp_drake.esp.policy import EspPolicy
from sp_drake.esp.policy_memory import ARM_JOINTS, CARRY_POSE, Observation, PolicyMemory
from sp_drake.perception.semantic_map import SemanticMap
from sp_drake.perception.sp_system import SPFrame
from sp_drake.sim.robot.carried_object import CarriedObjectSpec
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.station import StationConfig, build_station
from sp_drake.sim.robot.stretch import StretchConfig

START = (2.0, 1.5, 0.3)


@pytest.fixture(scope="module")
def station():
    scene = replace(sample_scene(3, "living_room"), objects=[])
    return build_station(scene, config=StationConfig(
        time_step=0.01, static_objects=True, with_head_camera=False,
        carried=CarriedObjectSpec(category="vase"),
        stretch=StretchConfig(initial_positions=start_positions(START))))


def _run(station, frame: SPFrame, seconds: float, semantic_map: SemanticMap | None = None):
    config = EspConfig()
    policy = EspPolicy(plant=station.plant, stretch=station.stretch, category="vase",
                       hang=station.carried.hang, object_height=0.25,
                       object_radius=0.06, config=config)
    context = policy.CreateDefaultContext()
    plant_context = station.plant.CreateDefaultContext()
    state = station.plant.GetPositionsAndVelocities(plant_context, station.stretch.model)
    policy.GetInputPort("stretch_state").FixValue(context, state)
    policy.GetInputPort("sp_frame").FixValue(context, AbstractValue.Make(frame))
    policy.GetInputPort("map").FixValue(context, AbstractValue.Make(
        semantic_map or SemanticMap.centred(START[:2], config.map)))
    policy.set_initial_command(context, start_positions(START))
    Simulator(policy, context).AdvanceTo(seconds)
    return policy, context


def test_the_episode_opens_with_a_turn_in_place(station):
    policy, context = _run(station, SPFrame(), 0.55)
    memory = policy.GetOutputPort("status").Eval(context)
    assert memory.phase == "panorama" and not memory.done
    desired = policy.GetOutputPort("desired_state").Eval(context)
    names = station.stretch.actuated_joints
    q, v = desired[:len(names)], desired[len(names):]
    index = {n: i for i, n in enumerate(names)}
    assert q[index["joint_base_x"]] == pytest.approx(START[0], abs=1e-6)
    assert q[index["joint_base_y"]] == pytest.approx(START[1], abs=1e-6)
    assert q[index["joint_base_theta"]] > START[2] + 0.05  # turning left...
    assert v[index["joint_base_x"]] == pytest.approx(0.0, abs=1e-9)  # ...in place
    assert v[index["joint_base_theta"]] > 0
    assert q[index["joint_lift"]] == pytest.approx(0.85, abs=0.01)  # carrying the object
    assert policy.GetOutputPort("release").Eval(context)[0] == 0.0


@pytest.mark.parametrize("wall_behind", [False, True])
def test_a_stuck_base_backs_off_before_it_goes_on(station, wall_behind):
    """The state input never changes, so the first turn sticks: the base then drives
    straight back, or ahead where the map shows obstacles behind it."""
    semantic_map = SemanticMap.centred(START[:2], EspConfig().map)
    if wall_behind:
        behind = np.array(START[:2]) - 0.4 * np.array([np.cos(START[2]), np.sin(START[2])])
        i, j = semantic_map.grid.cells(behind[None])[0]
        semantic_map.obstacle_hits[i - 2:i + 3, j - 2:j + 3] = 10
    policy, context = _run(station, SPFrame(), 2.6, semantic_map)
    memory = policy.GetOutputPort("status").Eval(context)
    stuck = [e for e in memory.events if e[1] == "base_stuck"]
    assert memory.backing_off and memory.phase == "panorama" and not memory.done
    assert stuck == [stuck[0]] and stuck[0][2] == ("panorama: ahead 0.25 m" if wall_behind
                                                  else "panorama: back 0.25 m")
    desired = policy.GetOutputPort("desired_state").Eval(context)
    names = station.stretch.actuated_joints
    v = desired[len(names):]
    index = {n: i for i, n in enumerate(names)}
    along = (v[index["joint_base_x"]] * np.cos(START[2])
             + v[index["joint_base_y"]] * np.sin(START[2]))
    assert (along > 0) if wall_behind else (along < 0)


def test_a_base_stuck_after_driving_turns_back_to_the_line_it_came_along(station):
    """It drove 0.5 m along +x, then stuck turning: it turns back to heading 0 and will
    drive back down that line, not along the heading it stuck at."""
    policy = EspPolicy(plant=station.plant, stretch=station.stretch, category="vase",
                       hang=station.carried.hang, object_height=0.25, object_radius=0.06,
                       config=EspConfig())
    memory = PolicyMemory(phase="navigate",
                          trace=[(0.0, 2.0, 1.5, 0.0), (1.0, 2.5, 1.5, 0.0)])
    obs = Observation(t=2.0, heading=1.2, base=np.array([2.5, 1.5, 1.2]), arm=np.zeros(4),
                      arm_v=np.zeros(4), frame=SPFrame(),
                      map=SemanticMap.centred(START[:2], EspConfig().map))
    policy._back_off(memory, obs)
    assert memory.backing_off and memory.back_off_drive == pytest.approx(-0.25)
    assert memory.events[-1][1:] == ("base_stuck", "navigate: retracing 0.25 m")
    assert memory.follower.remaining()[-1] == pytest.approx([2.5, 1.5, 0.0])


def test_a_goal_path_the_map_shows_blocked_is_planned_again_up_to_the_cap(station):
    policy = EspPolicy(plant=station.plant, stretch=station.stretch, category="vase",
                       hang=station.carried.hang, object_height=0.25, object_radius=0.06,
                       config=EspConfig())
    semantic_map = SemanticMap.centred(START[:2], EspConfig().map)
    grid = semantic_map.grid
    goal = np.zeros(grid.shape, bool)
    i, j = grid.cells(np.array([[START[0] + 2.5, START[1]]]))[0]
    goal[i - 2:i + 3, j - 2:j + 3] = True
    memory = PolicyMemory(phase="navigate", goal_region=goal, goal_reach=0.48)
    base = np.array(START)
    obs = Observation(t=1.0, heading=START[2], base=base, arm=np.zeros(4), arm_v=np.zeros(4),
                      frame=SPFrame(), map=semantic_map)
    policy._phase_navigate(memory, obs)  # no follower yet: plans straight there
    assert memory.follower is not None and memory.replans == 0
    wall = grid.cells(np.array([[START[0] + 1.2, START[1]]]))[0]
    semantic_map.obstacle_hits[wall[0] - 6:wall[0] + 7, wall[1]:wall[1] + 2] = 10
    semantic_map.last_frame += 1
    policy._phase_navigate(memory, obs)  # blocked: dropped, and planned again at once
    policy._phase_navigate(memory, obs)
    assert memory.replans == 1 and not memory.done and memory.follower is not None
    assert memory.events[-1][1:] == ("replan", "goal path blocked")
    assert not policy._path_blocked(memory, obs)  # the new path goes round the wall
    memory.replans = MAX_REPLANS
    semantic_map.obstacle_hits[wall[0] - 30:wall[0] + 31, wall[1]:wall[1] + 2] = 10
    semantic_map.last_frame += 1
    policy._phase_navigate(memory, obs)
    assert memory.done and memory.failure == "navigation"
    assert memory.reason == f"blocked: replanned {MAX_REPLANS} times"


def test_an_unusable_frame_ends_the_episode_as_a_perception_failure(station):
    policy, context = _run(station, SPFrame(index=0, time=0.0, error="nan_depth: NaN"), 0.25)
    memory = policy.GetOutputPort("status").Eval(context)
    assert memory.done and memory.failure == "perception"
    assert memory.reason.startswith("nan_depth")
    held = policy.GetOutputPort("desired_state").Eval(context)
    assert held[0] == pytest.approx(START[0], abs=1e-6)  # and the robot holds still


def test_esp_config_refuses_a_far_margin_under_the_near_one_and_a_bad_pull_in():
    from sp_drake.errors import ConfigError

    with pytest.raises(ConfigError, match="navigation_far_margin"):
        EspConfig(navigation_margin=0.3, navigation_far_margin=0.1).check()
    config = EspConfig()
    config.place.pull_in = [0.1, 0.0]
    with pytest.raises(ConfigError, match="pull_in"):
        config.check()
    config.place.pull_in = []  # never pull in
    config.check()


def test_the_drivable_cells_are_recomputed_only_when_the_map_changes(station):
    policy = EspPolicy(plant=station.plant, stretch=station.stretch, category="vase",
                       hang=station.carried.hang, object_height=0.25, object_radius=0.06,
                       config=EspConfig())
    semantic_map = SemanticMap.centred(START[:2], EspConfig().map)
    first = policy._valid(semantic_map)
    assert first.all() and policy._valid(semantic_map) is first  # asked again: the memo
    i, j = semantic_map.grid.cells(np.array([START[:2]]))[0]
    semantic_map.obstacle_hits[i, j] += 5
    semantic_map.last_frame += 1
    blocked = policy._valid(semantic_map)
    assert blocked is not first and not blocked[i, j] and blocked.sum() < first.sum()


def _policy(station, **config):
    return EspPolicy(plant=station.plant, stretch=station.stretch, category="vase",
                     hang=station.carried.hang, object_height=0.25, object_radius=0.06,
                     config=EspConfig(**config))


def _region(grid, xy) -> np.ndarray:
    region = np.zeros(grid.shape, bool)
    i, j = grid.cells(np.array([xy]))[0]
    region[i - 2:i + 3, j - 2:j + 3] = True
    return region


def _walled_in(semantic_map, xy) -> None:
    """A closed box of obstacles around `xy`: no pose near it can be reached."""
    i, j = semantic_map.grid.cells(np.array([xy]))[0]
    hits = semantic_map.obstacle_hits
    hits[i - 14:i + 15, j - 14:j + 15] = 10
    hits[i - 12:i + 13, j - 12:j + 13] = 0
    semantic_map.last_frame += 1


@pytest.mark.parametrize("max_goals", [1, 3])
def test_a_goal_that_became_unreachable_gives_way_to_the_next_region(station, max_goals):
    policy = _policy(station, max_goals=max_goals)
    semantic_map = SemanticMap.centred(START[:2], EspConfig().map)
    grid = semantic_map.grid
    first_xy, second_xy = (START[0] + 2.5, START[1]), (START[0] - 2.0, START[1] + 1.0)
    first, second = _region(grid, first_xy), _region(grid, second_xy)
    _walled_in(semantic_map, first_xy)
    memory = PolicyMemory(phase="navigate", candidates=[first, second], tried_goals=[0],
                          goal_region=first, goal_reach=0.48)
    carry = np.array([memory.arm_goal[n] for n in ARM_JOINTS])
    obs = Observation(t=1.0, heading=START[2], base=np.array(START), arm=carry,
                      arm_v=np.zeros(4), frame=SPFrame(), map=semantic_map)
    policy._phase_navigate(memory, obs)
    if max_goals == 1:  # the failure stands
        assert memory.done and memory.failure == "navigation"
        assert memory.reason == "no_path: the goal became unreachable"
        return
    # The arm never left the carrying pose: straight to planning the next goal.
    assert not memory.done and memory.phase == "plan_goal"
    assert memory.goal_failures == [("navigation", "no_path: the goal became unreachable")]
    policy._phase_plan_goal(memory, obs)
    assert memory.phase == "navigate" and memory.tried_goals == [0, 1]
    assert memory.goal_region is second and memory.follower is not None
    # The second region walled in too: nothing else to go to, the last failure stands.
    _walled_in(semantic_map, second_xy)
    memory.follower = None
    policy._phase_navigate(memory, obs)
    assert memory.done and memory.failure == "navigation"
    assert memory.events[-1][1:] == ("failed", "navigation: no_path: the goal became unreachable")


def test_an_arm_blocked_while_placing_folds_back_the_way_it_came_before_the_next_goal(station):
    policy = _policy(station)
    route = [{n: float(k) for n in ARM_JOINTS} for k in range(6)]
    memory = PolicyMemory(phase="place_arm", candidates=[np.zeros(1), np.zeros(1)],
                          tried_goals=[0], arm_route=route, arm_plan=route[3:],
                          arm_goal=route[2])
    obs = Observation(t=30.0, heading=0.0, base=np.array(START), arm=np.zeros(4),
                      arm_v=np.zeros(4), frame=SPFrame(), map=SemanticMap.centred(
                          START[:2], EspConfig().map))
    policy._fail(memory, obs, "place", "arm_blocked: 3 waypoints before the goal")
    assert not memory.done and memory.phase == "leave_goal"
    assert memory.arm_goal == route[1] and memory.arm_plan == [route[0], CARRY_POSE]
    arm = np.array([1.0, 1.0, 1.0, 1.0])  # at route[1]
    for t, phase in ((30.1, "leave_goal"), (30.2, "leave_goal"), (30.3, "plan_goal")):
        policy._phase_leave_goal(memory, replace(obs, t=t, arm=arm))
        arm = np.zeros(4) if memory.arm_goal == route[0] else np.array(
            [memory.arm_goal[n] for n in ARM_JOINTS])
        assert memory.phase == phase
    # An arm that comes to rest short of a waypoint (pressing on what blocked it) goes on.
    memory.phase, memory.arm_plan = "leave_goal", [CARRY_POSE]
    memory.arm_goal, memory.arm_waypoint_start = route[3], 40.0
    for k in range(20):
        policy._phase_leave_goal(memory, replace(obs, t=40.0 + 0.1 * k, arm=arm))
    assert memory.arm_goal == CARRY_POSE and memory.arm_plan == []
    # After letting go there is nothing to take back: a failure then ends the episode.
    memory = PolicyMemory(phase="place_arm", candidates=[np.zeros(1), np.zeros(1)],
                          tried_goals=[0], release=True)
    policy._fail(memory, obs, "place", "arm_blocked")
    assert memory.done and memory.failure == "place"
