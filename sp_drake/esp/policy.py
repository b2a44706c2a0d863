"""The eSP task policy as a Drake LeafSystem: explore -> choose the SP goal -> navigate ->
place, driving the Stretch through its desired-state input.

The policy sees only what the robot would: its joint state, the SP frames of its head
camera and the maps built from them. Its memory (phase, plans, followers, trace) lives in
the system's abstract state; the solvers (IK, MPC) are tools held by the system. Every
failure ends the episode with a named mode and reason (see `esp.outcome`), never an
exception: ``navigation`` (no path, stuck, goal out of reach), ``place`` (no placement
point in view, IK unreachable, arm blocked), ``wrong_sp`` (the SP method gave nothing to go
to), ``perception`` (a frame that cannot be used, such as NaN depth).
"""

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from sp_drake.esp.config import EspConfig
from sp_drake.esp.place_geometry import (base_from_world, free_run, grasp_target, obstacle_top,
                                         scene_points_world, sp_points_world, world_from_base)
from sp_drake.perception.grid import GridSpec
from sp_drake.perception.semantic_map import SemanticMap
from sp_drake.perception.sp_system import SPFrame
from sp_drake.planning.arm_ik import GRIPPER_LEVEL, ArmIK
from sp_drake.planning.arm_mpc import ArmMPC
from sp_drake.planning.base_controller import DiffDriveFollower, wrap
from sp_drake.planning.base_planner import goal_poses, inflate, plan_path
from sp_drake.planning.frontiers import choose_frontier, frontier_clusters, frontier_mask, goal_near_frontier
from sp_drake.planning.placement_point import height_filter, largest_slab_point
from sp_drake.sim.stretch import ARM_SEGMENTS, Stretch
from sp_drake.vocabulary import FLOOR_OBJECTS

logger = logging.getLogger(__name__)

ARM_JOINTS = ("joint_lift", "arm", "joint_wrist_yaw", "joint_wrist_pitch")
# Carrying: arm in, gripper level and folded over the base (yaw pi), so the object rides
# inside the robot's footprint.
CARRY_POSE = {"joint_lift": 0.85, "arm": 0.0, **GRIPPER_LEVEL, "joint_wrist_yaw": math.pi}
GRIPPER_CLOSED, GRIPPER_OPEN = 0.0, 0.5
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
    frontier_fails: int = 0
    replans: int = 0
    turns: int = 0
    goal_region: np.ndarray | None = None  # map cells of the chosen SP instance
    goal_pose: np.ndarray | None = None
    candidates: list = field(default_factory=list)  # other SP instances, largest first
    place_point: np.ndarray | None = None  # world (3,)
    sweep_top: float = 0.0  # m, tallest point seen between the robot and the place point
    arm_still_since: float = 0.0
    approached: bool = False
    trace: list = field(default_factory=list)  # (t, x, y, theta)
    plans: list = field(default_factory=list)  # every planned path (N, 3)
    planning_s: float = 0.0  # wall time planning paths
    control_s: float = 0.0  # wall time of the policy's updates
    events: list = field(default_factory=list)


class EspPolicy(LeafSystem):
    """Inputs ``stretch_state``, ``sp_frame``, ``map``; outputs ``desired_state`` (for the
    station's ``stretch.desired_state``), ``release`` (1 once the object is to be let go)
    and ``status`` (PolicyMemory)."""

    def __init__(self, *, plant, stretch: Stretch, category: str, hang: float,
                 config: EspConfig):
        super().__init__()
        self.config, self.category, self.hang = config, category, hang
        self.stretch = stretch
        self.floor_object = category in FLOOR_OBJECTS
        self.ik = ArmIK()
        limits = self.ik.limits()
        lower = [limits[n][0] for n in ARM_JOINTS]
        upper = [limits[n][1] for n in ARM_JOINTS]
        self.mpc = ArmMPC(ARM_JOINTS, lower, upper, config.mpc)
        self._index = _state_indices(plant, stretch)
        n = plant.num_positions(stretch.model) + plant.num_velocities(stretch.model)
        self._state_in = self.DeclareVectorInputPort("stretch_state", n)
        self._frame_in = self.DeclareAbstractInputPort("sp_frame", AbstractValue.Make(SPFrame()))
        self._map_in = self.DeclareAbstractInputPort("map", AbstractValue.Make(
            SemanticMap(_placeholder_grid(config), config.map)))
        self._memory = self.DeclareAbstractState(AbstractValue.Make(PolicyMemory()))
        self._command = self.DeclareDiscreteState(2 * len(stretch.actuated_joints))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.control_period, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._command)
        self.DeclareVectorOutputPort("release", 1, self._release)
        self.DeclareStateOutputPort("status", self._memory)
        self._dt = config.control_period

    # --- Drake plumbing ---------------------------------------------------------------
    def initial_command(self, positions: dict[str, float]) -> np.ndarray:
        """The desired state that holds the robot at its initial `positions`."""
        return self.stretch.desired_state(positions)

    def set_initial_command(self, context, positions: dict[str, float]) -> None:
        context.get_mutable_discrete_state(self._command).SetFromVector(
            self.initial_command(positions))

    def _release(self, context, output: BasicVector) -> None:
        memory = context.get_abstract_state(self._memory).get_value()
        output.SetFromVector([1.0 if memory.release else 0.0])

    def _update(self, context, state) -> None:
        start = time.perf_counter()
        memory = state.get_mutable_abstract_state(int(self._memory)).get_value()
        x = self._state_in.Eval(context)
        scale = np.array([1.0, len(ARM_SEGMENTS), 1.0, 1.0])  # one segment -> the extension
        base = x[self._index["base"]]
        obs = _Observation(t=context.get_time(), heading=float(base[2]),
                           base=np.array([base[0], base[1], wrap(base[2])]),
                           arm=x[self._index["arm_q"]] * scale,
                           arm_v=x[self._index["arm_v"]] * scale,
                           frame=self._frame_in.Eval(context), map=self._map_in.Eval(context))
        if not memory.done:
            self._step(memory, obs)
        command = self._command_vector(memory, obs)
        state.get_mutable_discrete_state(int(self._command)).SetFromVector(command)
        memory.control_s += time.perf_counter() - start

    # --- the task ---------------------------------------------------------------------
    def _step(self, m: PolicyMemory, obs: "_Observation") -> None:
        m.trace.append((obs.t, *map(float, obs.base)))
        if obs.frame.index >= 0 and obs.frame.error:
            return self._fail(m, obs, "perception", obs.frame.error)
        m.frames_seen = max(m.frames_seen, obs.frame.index + 1)
        handler = getattr(self, f"_phase_{m.phase}")
        handler(m, obs)

    def _enter(self, m: PolicyMemory, obs, phase: str, note: str = "") -> None:
        m.phase, m.phase_start, m.frame_mark = phase, obs.t, obs.frame.index
        m.events.append((round(obs.t, 2), phase, note))
        logger.debug("t=%.2f -> %s %s", obs.t, phase, note)

    def _fail(self, m: PolicyMemory, obs, mode: str, reason: str) -> None:
        m.failure, m.reason, m.done, m.follower = mode, reason, True, None
        m.base_hold = tuple(map(float, obs.base))
        m.events.append((round(obs.t, 2), "failed", f"{mode}: {reason}"))

    def _phase_start(self, m, obs) -> None:
        m.head = (0.0, self.config.explore.head_tilt)
        theta = float(obs.base[2])
        m.headings = [theta + k * 2 * math.pi / 3 for k in (1, 2, 3)]
        self._enter(m, obs, "panorama")

    def _phase_panorama(self, m, obs) -> None:
        """A full turn in place, a third at a time (a turn takes the short way)."""
        if not self._follow(m, obs) or m.follower is not None:
            return
        if m.headings:
            _start(m, DiffDriveFollower.turn_to(obs.base, m.headings.pop(0),
                                                self.config.follower))
            return
        self._enter(m, obs, "explore")

    def _phase_explore(self, m, obs) -> None:
        budget = self.config.explore
        if m.frames_seen >= budget.max_steps:
            return self._enter(m, obs, "select_goal", "step budget spent")
        if m.follower is None:
            goal = self._frontier_goal(m, obs)
            if goal is None:
                return self._enter(m, obs, "select_goal", "no frontier left")
            return
        if self._follow(m, obs) and m.follower is None:
            m.sweep = [budget.sweep_pan, -budget.sweep_pan, 0.0]
            self._enter(m, obs, "sweep")

    def _phase_sweep(self, m, obs) -> None:
        if obs.t - m.phase_start < 0.5 or obs.frame.index <= m.frame_mark:
            return
        if m.sweep:
            m.head = (m.sweep.pop(0), m.head[1])
            m.phase_start, m.frame_mark = obs.t, obs.frame.index
            return
        self._enter(m, obs, "explore")

    def _frontier_goal(self, m, obs):
        semantic_map = obs.map
        grid = semantic_map.grid
        valid = self._valid(semantic_map)
        clusters = frontier_clusters(frontier_mask(semantic_map.explored(), semantic_map.free()),
                                     grid, min_size=self.config.explore.min_frontier_cells)
        while clusters and m.frontier_fails < self.config.explore.max_frontier_tries:
            frontier = choose_frontier(clusters, obs.base[:2], grid=grid)
            if frontier is None:
                return None
            clusters = [c for c in clusters if c is not frontier]
            goal_xy = goal_near_frontier(frontier, valid, grid, obs.base[:2])
            if goal_xy is None:
                m.frontier_fails += 1
                continue
            heading = math.atan2(frontier.centroid_xy[1] - goal_xy[1],
                                 frontier.centroid_xy[0] - goal_xy[0])
            if self._plan_to(m, obs, valid, np.array([[*goal_xy, heading]])):
                return goal_xy
            m.frontier_fails += 1
        return None

    def _phase_select_goal(self, m, obs) -> None:
        min_height = None if self.floor_object else self.config.place.min_height
        instances = obs.map.sp_instances(min_height=min_height)
        ids, counts = np.unique(instances[instances > 0], return_counts=True)
        if not len(ids):
            return self._fail(m, obs, "wrong_sp", "no_sp: the SP map is empty after exploring")
        m.candidates = [instances == i for i in ids[np.argsort(-counts)]]
        self._enter(m, obs, "plan_goal")

    def _phase_plan_goal(self, m, obs) -> None:
        valid = self._valid(obs.map)
        reach = self.config.planner.robot_radius + self.config.navigation_margin
        while m.candidates:
            region = m.candidates.pop(0)
            goals = goal_poses(region, valid, obs.map.grid, max_distance=reach,
                               robot_xy=obs.base[:2])
            if len(goals) and self._plan_to(m, obs, valid, goals):
                m.goal_region = region
                return self._enter(m, obs, "navigate")
            m.events.append((round(obs.t, 2), "goal_unreachable", f"{int(region.sum())} cells"))
        self._fail(m, obs, "navigation", "no_path: no SP instance can be reached")

    def _phase_navigate(self, m, obs) -> None:
        if m.follower is not None and self._path_blocked(m, obs):
            m.follower = None
        if m.follower is None:
            m.replans += 1
            if m.replans > 3:
                return self._fail(m, obs, "navigation", "blocked: replanned 3 times")
            valid = self._valid(obs.map)
            reach = self.config.planner.robot_radius + self.config.navigation_margin
            goals = goal_poses(m.goal_region, valid, obs.map.grid, max_distance=reach,
                               robot_xy=obs.base[:2])
            if not len(goals) or not self._plan_to(m, obs, valid, goals):
                return self._fail(m, obs, "navigation", "no_path: the goal became unreachable")
            return
        if self._follow(m, obs) and m.follower is None:
            m.head = (0.0, self.config.place.head_tilt)
            self._enter(m, obs, "place_find")

    def _phase_place_find(self, m, obs) -> None:
        if m.follower is not None:
            self._follow(m, obs)
            return
        # A frame taken after the head and base have settled.
        if obs.t - m.phase_start < 0.6 or obs.frame.index <= m.frame_mark + 1:
            return
        point = self._placement_point(obs)
        if point is not None:
            m.place_point = point
            m.sweep_top = obstacle_top(scene_points_world(obs.frame), obs.base[:2], point[:2],
                                       radius=self.config.place.sweep_radius)
            return self._enter(m, obs, "place_approach" if not m.approached else "place_plan")
        m.turns += 1
        if m.turns > self.config.place.max_turns:
            return self._fail(m, obs, "place", "no_placement_point: no valid SP in a full turn")
        step = math.radians(self.config.place.turn_step_deg)
        _start(m, DiffDriveFollower.turn_to(obs.base, obs.base[2] + step, self.config.follower))
        m.phase_start, m.frame_mark = obs.t, obs.frame.index

    def _phase_place_approach(self, m, obs) -> None:
        if m.follower is None:
            dx, dy = m.place_point[:2] - obs.base[:2]
            heading = math.atan2(dy, dx)
            _start(m, DiffDriveFollower.turn_to(obs.base, heading, self.config.follower))
            m.arm_plan = ["forward"]
            return
        if not self._follow(m, obs) or m.follower is not None:
            return
        if m.arm_plan == ["forward"]:
            m.arm_plan = []
            distance = float(np.hypot(*(m.place_point[:2] - obs.base[:2])))
            wanted = distance - self.config.place.approach_distance
            blocked = inflate(obs.map.occupied(), obs.map.grid,
                              self.config.planner.robot_radius - 0.05)
            run = free_run(blocked, obs.map.grid, obs.base, max(0.0, wanted))
            if run > 0.02:
                _start(m, DiffDriveFollower.drive_forward(obs.base, run, self.config.follower))
                return
        m.approached = True
        self._enter(m, obs, "place_find", "re-estimate after closing in")

    def _phase_place_plan(self, m, obs) -> None:
        """Check the IK for the pose the base will turn to (the arm, along the base's -y,
        facing the point), then turn with the gripper still folded over the base."""
        dx, dy = m.place_point[:2] - obs.base[:2]
        m.goal_pose = np.array([obs.base[0], obs.base[1], wrap(math.atan2(dy, dx) + math.pi / 2)])
        result = self._solve_ik(m, obs, m.goal_pose)
        if not result.success:
            return self._fail(m, obs, "place", f"ik_unreachable: {result.reason}")
        _start(m, DiffDriveFollower.turn_to(obs.base, m.goal_pose[2], self.config.follower))
        self._enter(m, obs, "place_turn")

    def _phase_place_turn(self, m, obs) -> None:
        """Once turned, re-solve from where the base really is, and plan the arm: lift above
        the surface, swing the wrist out (through pointing ahead, along the receptacle's
        edge, not into it), reach out high, lower."""
        if not self._follow(m, obs) or m.follower is not None:
            return
        result = self._solve_ik(m, obs, obs.base)
        if not result.success:
            return self._fail(m, obs, "place", f"ik_unreachable: {result.reason}")
        goal = {n: result.joints[n] for n in ARM_JOINTS}
        high = self._reach_lift(m, goal["joint_lift"], result.target)
        folded = {**m.arm_goal, "joint_lift": min(high, FOLDED_LIFT_MAX)}
        ahead = {**folded, "joint_wrist_yaw": math.pi / 2}
        out = {**ahead, "joint_lift": high, "joint_wrist_yaw": goal["joint_wrist_yaw"],
               "joint_wrist_pitch": goal["joint_wrist_pitch"]}
        m.arm_plan = [ahead, {**ahead, "joint_lift": high}, out, {**goal, "joint_lift": high},
                      goal]
        m.arm_goal, m.arm_waypoint_start = folded, obs.t
        self._enter(m, obs, "place_arm")

    def _reach_lift(self, m, goal_lift: float, target_B) -> float:
        """The lift to reach out at: `reach_lift` above the goal, and high enough that the
        object's bottom clears the tallest thing seen between the robot and the point."""
        place = self.config.place
        bottom = float(target_B[2]) - self.hang
        needed = max(place.reach_lift, m.sweep_top + place.object_clearance - bottom)
        lift_max = self.ik.limits()["joint_lift"][1] - 1e-3
        return max(min(goal_lift + needed, lift_max), goal_lift)

    def _solve_ik(self, m, obs, base_pose):
        place = self.config.place
        point_B = base_from_world(m.place_point[None], base_pose)[0]
        target = grasp_target(point_B, self.hang, release_clearance=place.release_clearance,
                              object_clearance=place.object_clearance)
        result = self.ik.solve(target, wrist="level", initial=PLACE_START,
                               limits={"joint_wrist_yaw": PLACE_YAW_RANGE})
        m.events.append((round(obs.t, 2), "ik", f"target {np.round(target, 3).tolist()}, "
                                     f"error {result.error:.4f} m"))
        return _Solved(result.success, result.joints, result.reason, target)

    def _arm_at_goal(self, m, obs, slack: float = 1.0) -> bool:
        """Lift, extension and yaw within tolerance and still; the wrist pitch only roughly
        (it sags under a heavy object, which does not matter for letting go)."""
        place = self.config.place
        error = np.abs(obs.arm - [m.arm_goal[n] for n in ARM_JOINTS])
        tolerance = slack * np.array([place.joint_tolerance] * 3 + [place.pitch_tolerance])
        return bool(np.all(error < tolerance) and np.all(np.abs(obs.arm_v) < 0.05))

    def _arm_stalled(self, m, obs) -> bool:
        """Still for a second and more than half a second into the waypoint."""
        moving = np.abs(obs.arm_v).max() > 0.01
        if moving or obs.t - m.arm_waypoint_start < 0.5:
            m.arm_still_since = obs.t
        return obs.t - m.arm_still_since >= 1.0

    def _check_arm_time(self, m, obs) -> None:
        if obs.t - m.arm_waypoint_start > self.config.place.waypoint_timeout:
            error = np.abs(obs.arm - [m.arm_goal[n] for n in ARM_JOINTS])
            waypoint = len(m.arm_plan)
            self._fail(m, obs, "place", f"arm_blocked: {waypoint} waypoints before the goal, "
                                        f"joint errors {np.round(error, 3).tolist()}")

    def _phase_place_arm(self, m, obs) -> None:
        lowering = not m.arm_plan
        stalled = self._arm_stalled(m, obs)
        # Lowering onto the surface may end in contact before the goal: that is placing.
        # Elsewhere a joint held a little off its goal (a heavy object, a light touch) is
        # close enough once the arm has come to rest.
        if (self._arm_at_goal(m, obs) or (lowering and stalled)
                or (stalled and self._arm_at_goal(m, obs, slack=3.0))):
            if m.arm_plan:
                m.arm_goal = m.arm_plan.pop(0)
                m.arm_waypoint_start = obs.t
                return
            m.release = True
            return self._enter(m, obs, "release")
        self._check_arm_time(m, obs)

    def _phase_release(self, m, obs) -> None:
        if obs.t - m.phase_start >= self.config.place.settle_time:
            m.arm_goal = {**m.arm_goal, "arm": 0.0}
            self._enter(m, obs, "retract")

    def _phase_retract(self, m, obs) -> None:
        if abs(obs.arm[1] - m.arm_goal["arm"]) < 0.02 or obs.t - m.phase_start > 5.0:
            m.done = True
            self._enter(m, obs, "done")

    # --- helpers ----------------------------------------------------------------------
    def _valid(self, semantic_map: SemanticMap) -> np.ndarray:
        """Cells the base centre may occupy: not within the robot radius of an obstacle."""
        return ~inflate(semantic_map.occupied(), semantic_map.grid,
                        self.config.planner.robot_radius)

    def _plan_to(self, m, obs, valid, goals) -> bool:
        result = plan_path(valid, obs.map.grid, obs.base, goals, self.config.planner)
        m.planning_s += result.planning_time
        if result.path is None:
            return False
        m.plans.append(result.path)
        m.goal_pose = result.path[-1]
        _start(m, DiffDriveFollower(obs.base, result.path, self.config.follower))
        return True

    def _path_blocked(self, m, obs) -> bool:
        """Whether the rest of the path now crosses an obstacle seen since planning."""
        remaining = m.follower.remaining()
        if len(remaining) == 0:
            return False
        valid = self._valid(obs.map)
        points = np.vstack([obs.base[None, :2], remaining[:, :2]])
        for a, b in zip(points[:-1], points[1:]):
            n = max(2, int(np.hypot(*(b - a)) / 0.05) + 1)
            cells = obs.map.grid.cells(np.linspace(a, b, n))
            inside = obs.map.grid.inside(cells)
            if not np.all(valid[cells[inside, 0], cells[inside, 1]][1:]):
                return True
        return False

    def _follow(self, m, obs) -> bool:
        """Advance the base follower; False (and a failure) when the base is stuck."""
        if m.follower is None:
            return True
        if m.base_command is None:  # a new follower: it gets its own time and a margin
            m.follow_deadline = obs.t + 1.5 * m.follower.duration + 3.0
        m.base_command = m.follower.update(obs.base, self._dt)
        overran = obs.t > m.follow_deadline and not m.follower.done
        if (overran or m.follower.stuck) and m.phase.startswith("place"):
            # Near a receptacle the base may touch it while turning or closing in; where it
            # stopped is good enough, as the next step measures where the base is.
            m.follower, m.base_hold = None, tuple(map(float, obs.base))
            m.events.append((round(obs.t, 2), "base_stopped_short", m.phase))
            return True
        if m.follower.stuck or overran:
            m.base_hold = tuple(map(float, obs.base))
            if m.phase == "navigate":
                m.follower = None  # replan from here
                return False
            if m.phase in ("explore", "panorama"):
                m.follower, m.frontier_fails = None, m.frontier_fails + 1
                return False
            self._fail(m, obs, "place" if m.phase.startswith("place") else "navigation",
                       "base_stuck")
            return False
        if m.follower.done:
            m.follower, m.base_hold = None, tuple(m.base_command.q)
        return True

    def _placement_point(self, obs) -> np.ndarray | None:
        place = self.config.place
        points_W = sp_points_world(obs.frame)
        if not len(points_W):
            return None
        points_B = base_from_world(points_W, obs.base)
        if self.floor_object:
            points_B = height_filter(points_B, -0.05, 0.05)
        else:
            points_B = height_filter(points_B, place.min_height, place.max_height)
        near = np.hypot(points_B[:, 0], points_B[:, 1]) <= place.max_distance
        points_B = points_B[near]
        if len(points_B) < place.min_points:
            return None
        slab = largest_slab_point(points_B, xy_radius=place.slab_xy_radius, z_tol=place.slab_z_tol)
        if slab is None:
            return None
        return world_from_base(slab.point[None], obs.base)[0]

    def _command_vector(self, m: PolicyMemory, obs) -> np.ndarray:
        """Desired [q; v] of every actuated joint: base from the follower (or hold), arm from
        the MPC toward the arm goal, head and gripper as set."""
        targets, rates = {}, {}
        if m.follower is not None and m.base_command is not None and not m.done:
            command = m.base_command
            targets.update(joint_base_x=command.q[0], joint_base_y=command.q[1],
                           joint_base_theta=_unwrapped(command.q[2], obs.heading))
            rates.update(joint_base_x=command.v[0], joint_base_y=command.v[1],
                         joint_base_theta=command.v[2])
        else:
            hold = m.base_hold if m.base_hold is not None else obs.base
            targets.update(joint_base_x=hold[0], joint_base_y=hold[1],
                           joint_base_theta=_unwrapped(hold[2], obs.heading))
        goal = np.array([m.arm_goal[n] for n in ARM_JOINTS])
        step = self.mpc.step(obs.arm, obs.arm_v, goal)
        for name, q, v in zip(ARM_JOINTS, step.q_next, step.v_next):
            targets[name], rates[name] = q, v
        targets["joint_wrist_roll"] = GRIPPER_LEVEL["joint_wrist_roll"]
        targets["joint_head_pan"], targets["joint_head_tilt"] = m.head
        targets["joint_gripper_finger_left"] = GRIPPER_OPEN if m.release else GRIPPER_CLOSED
        return _desired(self.stretch, targets, rates)


@dataclass
class _Solved:
    success: bool
    joints: dict
    reason: str
    target: np.ndarray  # the grasp-centre target in the base frame


@dataclass
class _Observation:
    t: float
    heading: float  # the base joint's angle as measured (unbounded)
    base: np.ndarray  # (x, y, theta), theta wrapped to (-pi, pi]
    arm: np.ndarray  # ARM_JOINTS positions
    arm_v: np.ndarray
    frame: SPFrame
    map: SemanticMap


def _unwrapped(theta: float, measured: float) -> float:
    """`theta` moved by whole turns to within half a turn of the measured heading: the base's
    revolute joint is unbounded, and a target a turn away would spin it the long way."""
    return float(measured + wrap(theta - measured))


def _start(m: PolicyMemory, follower: DiffDriveFollower) -> None:
    m.follower, m.base_command = follower, None


def _desired(stretch: Stretch, targets: dict, rates: dict) -> np.ndarray:
    positions = stretch.positions({k: v for k, v in targets.items()})
    names = stretch.actuated_joints
    q = np.array([positions[n] for n in names])
    arm_rate = rates.get("arm", 0.0) / len(ARM_SEGMENTS)
    v = np.array([arm_rate if n == "joint_arm_l0" else rates.get(n, 0.0) for n in names])
    return np.concatenate([q, v])


def _state_indices(plant, stretch: Stretch) -> dict[str, np.ndarray]:
    """Where the base pose and the arm joints sit in the Stretch's state vector."""
    nq = plant.num_positions()
    model_q = plant.GetPositionsFromArray(stretch.model, np.arange(nq, dtype=float)).astype(int)
    nv = plant.num_velocities()
    model_v = plant.GetVelocitiesFromArray(stretch.model, np.arange(nv, dtype=float)).astype(int)
    nq_model = len(model_q)

    def q_of(name):
        return int(np.flatnonzero(model_q == plant.GetJointByName(name, stretch.model)
                                  .position_start())[0])

    def v_of(name):
        return nq_model + int(np.flatnonzero(model_v == plant.GetJointByName(name, stretch.model)
                                             .velocity_start())[0])

    names = ("joint_lift", ARM_SEGMENTS[0], "joint_wrist_yaw", "joint_wrist_pitch")
    return {"base": np.array([q_of(n) for n in ("joint_base_x", "joint_base_y", "joint_base_theta")]),
            "arm_q": np.array([q_of(n) for n in names]),
            "arm_v": np.array([v_of(n) for n in names])}


def _placeholder_grid(config: EspConfig) -> GridSpec:
    return GridSpec.around((0.0, 0.0), size=1.0, resolution=config.map.resolution)
