"""Typed configuration of the embodied task: the camera, rates, budgets and the constants
of the explore -> navigate -> place policy (defaults follow the paper's appendix and
HomeRobot's place heuristic where they give a number)."""

from dataclasses import dataclass, field

from sp_drake.errors import ConfigError
from sp_drake.esp.policy_memory import ARM_JOINTS
from sp_drake.perception.semantic_map import MapConfig
from sp_drake.planning.arm_mpc import MPCConfig, check_mpc_config
from sp_drake.planning.base_controller import FollowerConfig
from sp_drake.planning.base_planner import PlannerConfig
from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.typed_yaml import check_finite, expect, load_typed_yaml


@dataclass
class ExploreConfig:
    """Frontier exploration: a panoramic turn first, then frontiers until the step budget
    (SP frames; the paper's 250 policy steps) is spent or none is left; a head-pan sweep at
    every frontier reached."""

    max_steps: int = 250
    head_tilt: float = -0.55  # rad while exploring and driving
    sweep_pan: float = 1.2  # rad each side of ahead
    min_frontier_cells: int = 6
    max_frontier_tries: int = 3


@dataclass
class PlaceConfig:
    """The place heuristic (HomeRobot): find SP points near the robot, take the centre of
    the largest flat slab, face it, close in, turn the arm to it, IK above it, drop."""

    head_tilt: float = -0.85
    min_points: int = 30
    max_distance: float = 1.3  # m from the base, SP points farther are ignored
    min_height: float = 0.1  # m; SP points lower are the floor (except floor objects)
    max_height: float = 1.4
    slab_xy_radius: float = 0.20
    slab_z_tol: float = 0.015
    # Drive to this distance from the point before turning the arm to it. HomeRobot's 0.385
    # m suits its gripper-down pose; held level by its side, the object is 0.415 m out from
    # the base with the arm retracted, so the arm reaches from a little farther.
    approach_distance: float = 0.47
    ik_shifts: list[float] = field(default_factory=lambda: [0.0, 0.08, -0.08])  # m, base x
    # m towards the base along the receptacle's surface, tried when its middle is too far
    pull_in: list[float] = field(default_factory=lambda: [0.05, 0.1, 0.15, 0.2, 0.25, 0.3])
    release_clearance: float = 0.15  # grasp centre above the point (at least)
    object_clearance: float = 0.04  # the object's bottom above the point (at least)
    reach_lift: float = 0.08  # m higher while reaching out, lowered at the end
    sweep_radius: float = 0.25  # m around the place point where an overhang counts
    # The base's footprint radius for the last metre to the placing pose: its box is 0.34 m
    # wide, so the planner's circle (robot_radius) is loose this close to furniture.
    placing_radius: float = 0.22
    max_reach: float = 0.45  # m of arm extension a placing pose may count on (of 0.52)
    overhang_radius: float = 0.08  # m; a placement point needs free space this wide above
    side_clearance: float = 0.03  # m between the placed object's side and a wall beside it
    turn_step_deg: float = 30.0
    max_turns: int = 12
    joint_tolerance: float = 0.02  # m or rad, lift, arm and wrist yaw at a waypoint
    pitch_tolerance: float = 0.15  # rad, wrist pitch at a waypoint
    waypoint_timeout: float = 8.0  # s per arm waypoint
    settle_time: float = 2.0  # s after release before judging


@dataclass
class EspConfig:
    # The head camera defaults to the SP dataset's camera so learned SP methods see images
    # like those they were trained on; CameraSpec(360, 640, 69) is the real D435 portrait.
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(width=320, height=240))
    perception_period: float = 0.5  # s between SP frames (one "step")
    control_period: float = 0.1  # s between policy updates
    time_step: float = 0.01  # s, plant (SAP)
    max_sim_time: float = 300.0  # s, then the episode times out (250 frames are 125 s)
    navigation_margin: float = 0.2  # m from the SP region to the robot's footprint
    # m: a region no pose within navigation_margin reaches is tried again from this far
    navigation_far_margin: float = 0.5
    # m the base backs away (or drives ahead where the map shows the back occupied) when it
    # is stuck while exploring or navigating, before it plans again: a base wedged against
    # furniture cannot turn where it stands (0: plan again from where it is)
    back_off: float = 0.25
    # SP regions the robot goes to in turn, best first: when it cannot reach one or cannot
    # place there (before letting go), it folds the arm and takes the next region on the
    # map (1: the episode fails at the first)
    max_goals: int = 3
    map: MapConfig = field(default_factory=MapConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    mpc: MPCConfig = field(default_factory=lambda: MPCConfig(dt=0.1))  # = control_period
    explore: ExploreConfig = field(default_factory=ExploreConfig)
    place: PlaceConfig = field(default_factory=PlaceConfig)

    def check(self) -> "EspConfig":
        check_finite(self, "")
        self.camera.check()
        for name in ("perception_period", "control_period", "time_step", "max_sim_time"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"esp config: {name} must be > 0, got {getattr(self, name)}")
        if self.control_period < self.time_step:
            raise ConfigError("esp config: control_period must be at least time_step")
        expect(self.navigation_margin >= 0, "navigation_margin", self.navigation_margin,
               ">= 0 m")
        expect(self.navigation_far_margin >= self.navigation_margin, "navigation_far_margin",
               self.navigation_far_margin, f">= navigation_margin ({self.navigation_margin})")
        expect(self.back_off >= 0, "back_off", self.back_off, ">= 0 m")
        expect(self.max_goals >= 1, "max_goals", self.max_goals, ">= 1")
        self.map.check()
        self.planner.check()
        self.follower.check()
        check_mpc_config(self.mpc, ARM_JOINTS)
        _check_explore(self.explore)
        _check_place(self.place)
        return self


def _check_explore(c: ExploreConfig) -> None:
    for name in ("max_steps", "min_frontier_cells", "max_frontier_tries"):
        expect(getattr(c, name) >= 1, f"explore.{name}", getattr(c, name), ">= 1")
    expect(c.sweep_pan >= 0, "explore.sweep_pan", c.sweep_pan, ">= 0 rad")


def _check_place(c: PlaceConfig) -> None:
    """Distances, tolerances and times are positive; the height band is not empty."""
    for name in ("max_distance", "slab_xy_radius", "slab_z_tol", "approach_distance",
                 "release_clearance", "object_clearance", "sweep_radius", "placing_radius",
                 "max_reach", "overhang_radius", "side_clearance", "turn_step_deg",
                 "joint_tolerance", "pitch_tolerance", "waypoint_timeout"):
        expect(getattr(c, name) > 0, f"place.{name}", getattr(c, name), "> 0")
    for name in ("min_points", "max_turns"):
        expect(getattr(c, name) >= 1, f"place.{name}", getattr(c, name), ">= 1")
    for name in ("reach_lift", "settle_time"):
        expect(getattr(c, name) >= 0, f"place.{name}", getattr(c, name), ">= 0")
    expect(c.min_height < c.max_height, "place.max_height", c.max_height,
           f"above place.min_height {c.min_height}")
    expect(len(c.ik_shifts) >= 1, "place.ik_shifts", c.ik_shifts, "at least one base shift")
    expect(all(d > 0 for d in c.pull_in), "place.pull_in", c.pull_in,
           "distances in metres, each > 0 (empty: never pull in)")


def load_esp_config(path) -> EspConfig:
    """An EspConfig from a YAML file of its fields (missing ones keep their defaults)."""
    return load_typed_yaml(path, EspConfig, "eSP config")
