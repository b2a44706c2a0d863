"""Exploration and navigation phases of the eSP policy: a panoramic turn, frontiers
with head sweeps, then the best SP instance on the map, reached with the OMPL planner
and the differential-drive follower (replanning when the map shows the path blocked); a
goal that cannot be reached or placed on gives way to the next."""

import math

import numpy as np

from sp_drake.perception.semantic_map import SemanticMap
from sp_drake.planning.base_controller import DiffDriveFollower, wrap
from sp_drake.planning.base_planner import START_SNAP_DISTANCE, goal_poses, inflate, plan_path
from sp_drake.planning.frontiers import (choose_frontier, frontier_clusters, frontier_mask,
                                         goal_near_frontier)
from sp_drake.esp.policy_memory import CARRY_POSE, start_follower

# m around the robot that a blocked-path check ignores: the robot may stand this deep in
# the inflated fringe of an obstacle (the planner starts from the nearest valid cell)
BLOCK_CHECK_SKIP = START_SNAP_DISTANCE + 0.05
FAILED_FRONTIER_RADIUS = 0.5  # m: frontiers this close to one that failed are skipped
# On the way to the goal: replans of a path the map showed blocked (obstacles only add up,
# so these end; the cap is a safety net), and times the base may stick and back out.
MAX_REPLANS = 20
MAX_STUCK = 3


class ExploreAndNavigate:
    """Mixed into `EspPolicy`: needs its `config`, `floor_object`, `_dt`, `_enter`, `_fail`,
    and the place phases' `_arm_at_goal`, `_arm_stalled`."""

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
            start_follower(m, DiffDriveFollower.turn_to(obs.base, m.headings.pop(0),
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
        if m.follower is not None and not m.backing_off and self._path_blocked(m, obs):
            m.follower = None  # the map grew across the path: choose again
            m.events.append((round(obs.t, 2), "replan", "frontier path blocked"))
            return
        if self._follow(m, obs) and m.follower is None:
            m.sweep = [budget.sweep_pan, -budget.sweep_pan, 0.0]
            m.frontier_fails = 0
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
        # A frontier that could not be reached is not tried again from elsewhere.
        clusters = [c for c in clusters if not any(
            np.hypot(*(c.centroid_xy - xy)) < FAILED_FRONTIER_RADIUS for xy in m.failed_frontiers)]
        while clusters and m.frontier_fails < self.config.explore.max_frontier_tries:
            frontier = choose_frontier(clusters, obs.base[:2], grid=grid)
            if frontier is None:
                return None
            clusters = [c for c in clusters if c is not frontier]
            goal_xy = goal_near_frontier(frontier, valid, grid, obs.base[:2])
            if goal_xy is not None:
                heading = math.atan2(frontier.centroid_xy[1] - goal_xy[1],
                                     frontier.centroid_xy[0] - goal_xy[0])
                if self._plan_to(m, obs, valid, np.array([[*goal_xy, heading]])):
                    m.frontiers.append(tuple(map(float, frontier.centroid_xy)))
                    return goal_xy
            m.frontier_fails += 1
            m.failed_frontiers.append(tuple(map(float, frontier.centroid_xy)))
        return None

    def _phase_select_goal(self, m, obs) -> None:
        """The SP regions on the map, best first by the map's `goal_order` (by default their
        area weighted by how consistently the views marked them); with none, those over
        the map's fallback threshold: the likeliest places seen, where a robot that must
        place the object goes rather than give up."""
        min_height = None if self.floor_object else self.config.place.min_height
        config = obs.map.config
        for threshold in dict.fromkeys((config.sp_threshold, config.fallback_sp_threshold)):
            if threshold <= 0:
                continue
            ranked = obs.map.ranked_sp_instances(min_height=min_height, threshold=threshold)
            if ranked:
                m.candidates = [region for region, _ in ranked]
                m.candidate_stats = [stats for _, stats in ranked]
                m.goal_threshold = threshold
                note = "" if threshold == config.sp_threshold else f"fallback at {threshold}"
                return self._enter(m, obs, "plan_goal", note)
        self._fail(m, obs, "wrong_sp", "no_sp: the SP map is empty after exploring")

    def _phase_plan_goal(self, m, obs) -> None:
        """A path to a pose within the navigation margin of an SP region, best first;
        with none, within the far margin (the arm then reaches in, pulling the point in
        along the surface when its middle is too far)."""
        valid = self._valid(obs.map)
        near = self.config.planner.robot_radius + self.config.navigation_margin
        far = self.config.planner.robot_radius + self.config.navigation_far_margin
        for reach in dict.fromkeys((near, max(near, far))):
            for k, region in enumerate(m.candidates):
                if k in m.tried_goals:
                    continue
                goals = goal_poses(region, valid, obs.map.grid, max_distance=reach,
                                   robot_xy=obs.base[:2])
                if len(goals) and self._plan_to(m, obs, valid, goals):
                    m.goal_region, m.goal_reach = region, reach
                    m.tried_goals.append(k)
                    return self._enter(m, obs, "navigate", "" if reach == near
                                       else f"from up to {reach:.2f} m")
                m.events.append((round(obs.t, 2), "goal_unreachable",
                                 f"{int(region.sum())} cells within {reach:.2f} m: "
                                 + ("no pose" if not len(goals) else m.last_plan_failure)))
        if m.goal_failures:  # no other region reachable: the last goal's failure stands
            return self._fail(m, obs, *m.goal_failures[-1])
        self._fail(m, obs, "navigation", "no_path: no SP instance can be reached")

    def _next_goal(self, m, obs, mode: str, reason: str) -> bool:
        """Give up the goal on the way to it or placing there (the object still held) and
        go to the next SP region, up to `max_goals`; False when the failure stands."""
        if (mode not in ("navigation", "place") or m.release
                or not (m.phase == "navigate" or m.phase.startswith("place"))
                or len(m.tried_goals) >= self.config.max_goals
                or len(m.tried_goals) >= len(m.candidates)):
            return False
        m.goal_failures.append((mode, reason))
        m.events.append((round(obs.t, 2), "goal_given_up", f"{mode}: {reason}"))
        m.follower, m.base_hold = None, tuple(map(float, obs.base))
        m.backing_off, m.back_off_drive = False, 0.0
        m.replans = m.stuck_count = m.turns = 0
        m.closed_in = m.facing = m.facing_done = m.approached = False
        m.place_point, m.overhang, m.sweep_top = None, math.inf, 0.0
        m.head = (0.0, self.config.explore.head_tilt)
        note = f"to SP region {len(m.tried_goals) + 1}"
        passed = len(m.arm_route) - len(m.arm_plan) - 1
        if passed < 0:  # the arm never left the carrying pose
            m.arm_plan = []
            self._enter(m, obs, "plan_goal", note)
            return True
        # Back the way the arm went out, waypoint by waypoint, to the carrying pose.
        m.arm_plan = [*reversed(m.arm_route[:passed]), dict(CARRY_POSE)]
        m.arm_route = []
        m.arm_goal, m.arm_waypoint_start = m.arm_plan.pop(0), obs.t
        self._enter(m, obs, "leave_goal", note)
        return True

    def _phase_leave_goal(self, m, obs) -> None:
        """Fold the arm back, then plan to the next SP region. A waypoint counts as passed
        once the arm is there, has come to rest (it may press on what blocked it, and the
        folded object on the base), or has had its time."""
        stalled = self._arm_stalled(m, obs)
        timed_out = obs.t - m.arm_waypoint_start > self.config.place.waypoint_timeout
        if not (self._arm_at_goal(m, obs) or stalled or timed_out):
            return
        if m.arm_plan:
            m.arm_goal, m.arm_waypoint_start = m.arm_plan.pop(0), obs.t
            return
        self._enter(m, obs, "plan_goal", "the arm folded")

    def _phase_navigate(self, m, obs) -> None:
        """Follow the path to the goal, planning again when the growing map shows it
        blocked (the planner takes unexplored cells as free, so a long path through rooms
        not yet seen is often blocked several times) or after backing out of where the base
        stuck."""
        if m.follower is not None and not m.backing_off and self._path_blocked(m, obs):
            m.follower, m.replans = None, m.replans + 1
            if m.replans > MAX_REPLANS:
                return self._fail(m, obs, "navigation", f"blocked: replanned {MAX_REPLANS} times")
            m.events.append((round(obs.t, 2), "replan", "goal path blocked"))
        if m.follower is None:
            if m.stuck_count > MAX_STUCK:
                return self._fail(m, obs, "navigation", f"stuck {MAX_STUCK + 1} times on the way")
            valid = self._valid(obs.map)
            goals = goal_poses(m.goal_region, valid, obs.map.grid, max_distance=m.goal_reach,
                               robot_xy=obs.base[:2])
            if not len(goals) or not self._plan_to(m, obs, valid, goals):
                return self._fail(m, obs, "navigation", "no_path: the goal became unreachable")
            return
        if self._follow(m, obs) and m.follower is None:
            m.head = (0.0, self.config.place.head_tilt)
            self._enter(m, obs, "place_find")

    def _valid(self, semantic_map: SemanticMap) -> np.ndarray:
        """Cells the base centre may occupy: not within the robot radius of an obstacle.
        Memoised on the map's state: the map changes at each SP frame, the blocked-path
        check asks at every control update (the inflation was ~8% of an episode)."""
        key = (semantic_map.last_frame, semantic_map.grid.shape,
               tuple(semantic_map.grid.origin), int(semantic_map.obstacle_hits.sum()))
        cached = getattr(self, "_valid_memo", None)
        if cached is None or cached[0] != key:
            valid = ~inflate(semantic_map.occupied(), semantic_map.grid,
                             self.config.planner.robot_radius)
            valid.flags.writeable = False
            self._valid_memo = cached = (key, valid)
        return cached[1]

    def _plan_to(self, m, obs, valid, goals) -> bool:
        result = plan_path(valid, obs.map.grid, obs.base, goals, self.config.planner)
        m.planning_s += result.planning_time
        if result.path is None:
            m.last_plan_failure = result.reason
            return False
        m.plans.append(result.path)
        m.goal_pose = result.path[-1]
        start_follower(m, DiffDriveFollower(obs.base, result.path, self.config.follower))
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
            probes = np.linspace(a, b, n)
            # The robot may stand on an inflated fringe (it started or stopped there).
            probes = probes[np.hypot(*(probes - obs.base[:2]).T) > BLOCK_CHECK_SKIP]
            cells = obs.map.grid.cells(probes)
            inside = obs.map.grid.inside(cells)
            if not np.all(valid[cells[inside, 0], cells[inside, 1]]):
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
            if m.phase not in ("navigate", "explore", "panorama"):
                self._fail(m, obs, "place" if m.phase.startswith("place") else "navigation",
                           "base_stuck")
                return False
            if m.backing_off and m.back_off_drive:  # it could not turn back: drive anyway
                self._back_off_drive(m, obs)
                return False
            if not m.backing_off:
                if m.phase == "navigate":
                    m.stuck_count += 1
                else:
                    m.frontier_fails += 1
                if self.config.back_off > 0:
                    self._back_off(m, obs)
                    return False
            m.follower, m.backing_off = None, False  # plan again (or choose) from here
            return False
        if m.follower.done:
            m.follower, m.base_hold = None, tuple(m.base_command.q)
            if m.backing_off:
                if m.back_off_drive:
                    self._back_off_drive(m, obs)
                else:
                    m.backing_off = False  # out of where it stuck: plan again from here
                return False
        return True

    def _back_off(self, m, obs) -> None:
        """Retrace the way the base came by `back_off`: turn back to the line it arrived
        along, then drive back down it (that floor was free a moment ago; a base that
        turned in a doorway and stuck cannot drive along its new heading). With no such
        line yet, drive straight back, or ahead where the map shows more obstacles behind."""
        distance = self.config.back_off
        here = np.asarray(obs.base[:2])
        came = next((p[1:3] for p in reversed(m.trace)
                     if np.hypot(p[1] - here[0], p[2] - here[1]) >= distance), None)
        if came is not None:
            travel = math.atan2(here[1] - came[1], here[0] - came[0])
            forwards = abs(wrap(travel - obs.base[2])) <= math.pi / 2
            heading = travel if forwards else wrap(travel + math.pi)
            start_follower(m, DiffDriveFollower.turn_to(obs.base, heading, self.config.follower))
            m.back_off_drive = -distance if forwards else distance
            how = "retracing"
        else:
            heading = np.array([math.cos(obs.base[2]), math.sin(obs.base[2])])
            reach = distance + self.config.planner.robot_radius
            steps = np.linspace(0.05, reach, max(2, int(reach / 0.05)))

            def blocked(sign: float) -> int:
                cells = obs.map.grid.cells(here + sign * steps[:, None] * heading)
                cells = cells[obs.map.grid.inside(cells)]
                return int(obs.map.occupied()[cells[:, 0], cells[:, 1]].sum())

            m.back_off_drive = distance if blocked(-1.0) > blocked(1.0) else -distance
            how = "ahead" if m.back_off_drive > 0 else "back"
            self._back_off_drive(m, obs)
        m.backing_off = True
        m.events.append((round(obs.t, 2), "base_stuck", f"{m.phase}: {how} {distance:.2f} m"))

    def _back_off_drive(self, m, obs) -> None:
        start_follower(m, DiffDriveFollower.drive_forward(obs.base, m.back_off_drive,
                                                          self.config.follower))
        m.back_off_drive = 0.0
