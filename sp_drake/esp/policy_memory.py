"""What the eSP policy remembers and what it observes each update, shared by its phases."""

import copy
import math
from dataclasses import dataclass, field, fields

import numpy as np

from sp_drake.perception.semantic_map import SemanticMap
from sp_drake.perception.sp_system import SPFrame
from sp_drake.planning.arm_ik import GRIPPER_LEVEL
from sp_drake.planning.base_controller import DiffDriveFollower, wrap

ARM_JOINTS = ("joint_lift", "arm", "joint_wrist_yaw", "joint_wrist_pitch")
# Carrying: arm in, gripper level and folded over the base (yaw pi), so the object rides
# inside the robot's footprint.
CARRY_POSE = {"joint_lift": 0.85, "arm": 0.0, **GRIPPER_LEVEL, "joint_wrist_yaw": math.pi}
GRIPPER_CLOSED, GRIPPER_OPEN = 0.0, 0.5
# Lists only ever appended to, of items never changed: a copy of the memory copies the
# lists but shares their items (Drake copies the state at every update; deep copies of a
# long episode's trace grew with its square).
APPEND_ONLY = ("trace", "plans", "events", "frontiers", "failed_frontiers", "tried_goals",
               "goal_failures")
# Folded over the base (wrist yaw beyond ~2 rad), the gripper hits the head above this lift
# (measured with the plant's collision geometry); pointing ahead or out it clears at 1.1 m.
FOLDED_LIFT_MAX = 1.0
# Placing, the gripper points out from the arm (yaw near 0), never back over the base.
PLACE_YAW_RANGE = (-1.2, 1.2)
PLACE_START = {"joint_wrist_yaw": 0.0}


@dataclass
class PolicyMemory:
    """Everything the policy remembers; also what the runner reads back as the status."""

    phase: str = "start"
    phase_start: float = 0.0
    done: bool = False
    release: bool = False
    failure: str = ""  # "", navigation, place, wrong_sp, perception
    reason: str = ""
    follower: DiffDriveFollower | None = None
    base_command: object = None  # the follower's last BaseCommand
    base_hold: tuple | None = None  # where the base is held while no follower runs
    follow_deadline: float = 0.0  # sim time by which the current follower must be done
    head: tuple[float, float] = (0.0, -0.55)
    arm_goal: dict = field(default_factory=lambda: dict(CARRY_POSE))
    arm_plan: list = field(default_factory=list)  # remaining arm waypoints
    arm_waypoint_start: float = 0.0
    sweep: list = field(default_factory=list)  # remaining head pans of a sweep
    headings: list = field(default_factory=list)  # remaining base headings of a panorama
    frame_mark: int = -1  # frame index a phase waits past
    frames_seen: int = 0
    frontier_fails: int = 0  # failed tries since a frontier was last reached
    frontiers: list = field(default_factory=list)  # (x, y) of each frontier driven to
    failed_frontiers: list = field(default_factory=list)  # (x, y) of those not reachable
    replans: int = 0  # paths to the goal planned again because the map showed them blocked
    stuck_count: int = 0  # times the base stuck on the way to the goal
    backing_off: bool = False  # the follower is backing the base out of where it stuck
    back_off_drive: float = 0.0  # m still to drive (signed) once it has turned back
    last_plan_failure: str = ""  # the planner's reason, the last time it found no path
    turns: int = 0
    goal_region: np.ndarray | None = None  # map cells of the chosen SP instance
    goal_threshold: float = 0.5  # the SP probability the goal region's voxels are over
    goal_reach: float = 0.0  # m, how far from the goal region the goal poses may be
    goal_pose: np.ndarray | None = None
    candidates: list = field(default_factory=list)  # the SP instances, best first
    candidate_stats: list = field(default_factory=list)  # their statistics (dicts), in order
    tried_goals: list = field(default_factory=list)  # indices into candidates, in the order gone to
    goal_failures: list = field(default_factory=list)  # (mode, reason) of each goal given up
    arm_route: list = field(default_factory=list)  # the arm waypoints of this place attempt
    place_point: np.ndarray | None = None  # world (3,)
    sweep_top: float = 0.0  # m, tallest point seen between the robot and the place point
    overhang: float = math.inf  # m, lowest thing seen above the place point
    arm_still_since: float = 0.0
    closed_in: bool = False  # place: planned to the placing pose
    facing: bool = False  # place, closing in straight: turned to face the point
    facing_done: bool = False  # ... and drove to the approach distance
    approached: bool = False
    trace: list = field(default_factory=list)  # (t, x, y, theta)
    plans: list = field(default_factory=list)  # every planned path (N, 3)
    planning_s: float = 0.0  # wall time planning paths
    control_s: float = 0.0  # wall time of the policy's updates
    events: list = field(default_factory=list)

    def __deepcopy__(self, memo) -> "PolicyMemory":
        clone = copy.copy(self)
        for f in fields(self):
            value = getattr(self, f.name)
            setattr(clone, f.name, list(value) if f.name in APPEND_ONLY
                    else copy.deepcopy(value, memo))
        return clone


@dataclass
class Solved:
    success: bool
    joints: dict
    reason: str
    target: np.ndarray  # the grasp-centre target in the base frame


@dataclass
class Observation:
    t: float
    heading: float  # the base joint's angle as measured (unbounded)
    base: np.ndarray  # (x, y, theta), theta wrapped to (-pi, pi]
    arm: np.ndarray  # ARM_JOINTS positions
    arm_v: np.ndarray
    frame: SPFrame
    map: SemanticMap


def unwrapped(theta: float, measured: float) -> float:
    """`theta` moved by whole turns to within half a turn of the measured heading: the base's
    revolute joint is unbounded, and a target a turn away would spin it the long way."""
    return float(measured + wrap(theta - measured))


def start_follower(m: PolicyMemory, follower: DiffDriveFollower) -> None:
    m.follower, m.base_command = follower, None
