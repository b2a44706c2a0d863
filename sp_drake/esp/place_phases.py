"""Place phases of the eSP policy (HomeRobot's heuristic, made to work with a Stretch
holding an object level by its side): turn until a valid SP prediction is in view (after a
full turn with none, take the SP the map holds for the goal), take the centre of the largest
flat slab, face it, close in, turn the arm to it (pulling the point in along the surface
when the middle is out of reach), lift the object over what is in the way, swing the wrist
out, reach, lower until contact, let go."""

import math

import numpy as np

from sp_drake.esp.place_geometry import (base_from_world, edge_distance, free_above, free_run,
                                         grasp_target, obstacle_top, overhang_height,
                                         placing_poses, pull_in_points, scene_points_world,
                                         snap_to_surface, sp_points_world, with_room_beside,
                                         world_from_base)
from sp_drake.esp.policy_memory import (ARM_JOINTS, FOLDED_LIFT_MAX, PLACE_START,
                                        PLACE_YAW_RANGE, Solved, start_follower)
from sp_drake.planning.base_controller import DiffDriveFollower, wrap
from sp_drake.planning.base_planner import inflate
from sp_drake.planning.placement_point import height_filter, largest_slab_point


class Place:
    """Mixed into `EspPolicy`: needs its `config`, `ik`, `hang`, `floor_object`, `_follow`,
    `_enter`, `_fail`."""

    def _phase_place_find(self, m, obs) -> None:
        if m.follower is not None:
            self._follow(m, obs)
            return
        # A frame taken after the head and base have settled.
        if obs.t - m.phase_start < 0.6 or obs.frame.index <= m.frame_mark + 1:
            return
        point = self._placement_point(m, obs, sp_points_world(obs.frame,
                                                           threshold=m.goal_threshold),
                                      min_points=self.config.place.min_points)
        if point is None and m.turns >= self.config.place.max_turns and not m.approached:
            point = self._placement_point(m, obs, self._map_sp_points(m, obs),
                                          min_points=obs.map.config.min_sp_cells)
            if point is not None:
                m.events.append((round(obs.t, 2), "map_placement_point",
                                 "none in view in a full turn: the map's SP for the goal"))
        if point is not None:
            m.place_point = point
            return self._enter(m, obs, "place_goto" if not m.approached else "place_plan")
        if m.approached:  # the re-estimate saw nothing new: keep the point found before
            return self._enter(m, obs, "place_plan", "kept the first placement point")
        m.turns += 1
        if m.turns > self.config.place.max_turns:
            return self._fail(m, obs, "place", "no_placement_point: no valid SP in a full turn")
        step = math.radians(self.config.place.turn_step_deg)
        start_follower(m, DiffDriveFollower.turn_to(obs.base, obs.base[2] + step, self.config.follower))
        m.phase_start, m.frame_mark = obs.t, obs.frame.index

    def _phase_place_goto(self, m, obs) -> None:
        """Plan to a pose square to the receptacle's edge with the arm facing the point, at
        `approach_distance` (or a little farther); then look to the arm's side and estimate
        the point again. If no such pose can be reached, close in straight instead."""
        if m.follower is None and not m.closed_in:
            m.closed_in = True
            place = self.config.place
            free = obs.map.free()
            # Stand back far enough that the wrist, swinging out with the arm in, holds the
            # object over free floor; the arm then reaches straight in over the edge.
            edge = edge_distance(m.place_point[:2], free, obs.map.grid)
            d = self.retracted_reach + min(edge, 0.4) + self.object_radius + 0.05
            d = min(max(d, place.approach_distance), self.retracted_reach + place.max_reach)
            poses = placing_poses(m.place_point[:2], free, obs.map.grid,
                                  distances=(d, d + 0.05, d - 0.05))
            valid = ~inflate(obs.map.occupied(), obs.map.grid, place.placing_radius)
            if not len(poses) or not self._plan_to(m, obs, valid, poses):
                m.events.append((round(obs.t, 2), "no_placing_pose", "closing in straight"))
                return self._enter(m, obs, "place_approach")
            return
        if not self._follow(m, obs) or m.follower is not None:
            return
        m.approached = True
        m.head = (-math.pi / 2, self.config.place.head_tilt)
        self._enter(m, obs, "place_find", "re-estimate from the placing pose")

    def _phase_place_approach(self, m, obs) -> None:
        """Face the point, then drive straight (forward or back, as far as the map shows
        free) until it is `approach_distance` away: where the arm, once turned to it,
        reaches it best."""
        if m.follower is None and not m.facing:
            dx, dy = m.place_point[:2] - obs.base[:2]
            start_follower(m, DiffDriveFollower.turn_to(obs.base, math.atan2(dy, dx),
                                                        self.config.follower))
            m.facing = True
            return
        if not self._follow(m, obs) or m.follower is not None:
            return
        if not m.facing_done:
            m.facing_done = True
            distance = float(np.hypot(*(m.place_point[:2] - obs.base[:2])))
            wanted = distance - self.config.place.approach_distance
            blocked = inflate(obs.map.occupied(), obs.map.grid,
                              self.config.planner.robot_radius - 0.05)
            x, y, theta = obs.base
            direction = (x, y, theta if wanted >= 0 else theta + math.pi)
            run = free_run(blocked, obs.map.grid, direction, abs(wanted))
            if run > 0.02:
                start_follower(m, DiffDriveFollower.drive_forward(
                    obs.base, math.copysign(run, wanted), self.config.follower))
                return
        m.approached = True
        self._enter(m, obs, "place_find", "re-estimate after closing in")

    def _phase_place_plan(self, m, obs) -> None:
        """Check the IK for the pose the base will turn to (the arm, along the base's -y,
        facing the point), then turn with the gripper still folded over the base."""
        dx, dy = m.place_point[:2] - obs.base[:2]
        m.goal_pose = np.array([obs.base[0], obs.base[1], wrap(math.atan2(dy, dx) + math.pi / 2)])
        # What the object will pass over on its way in, from the latest look at it.
        cloud = scene_points_world(obs.frame)
        m.overhang = overhang_height(cloud, m.place_point, radius=self.config.place.sweep_radius)
        m.sweep_top = obstacle_top(cloud, obs.base[:2], m.place_point[:2],
                                   radius=self.object_radius + 0.05,
                                   max_height=min(m.overhang, 1.4) - 0.01)
        result = self._solve_ik(m, obs, m.goal_pose, cloud)
        if not result.success:
            return self._fail(m, obs, "place", f"ik_unreachable: {result.reason}")
        start_follower(m, DiffDriveFollower.turn_to(obs.base, m.goal_pose[2], self.config.follower))
        self._enter(m, obs, "place_turn")

    def _phase_place_turn(self, m, obs) -> None:
        """Once turned, re-solve from where the base really is, and plan the arm: lift above
        the surface, swing the wrist out (through pointing ahead, along the receptacle's
        edge, not into it), reach out high, lower."""
        if not self._follow(m, obs) or m.follower is not None:
            return
        result = self._solve_ik(m, obs, obs.base, scene_points_world(obs.frame))
        if not result.success:
            return self._fail(m, obs, "place", f"ik_unreachable: {result.reason}")
        goal = {n: result.joints[n] for n in ARM_JOINTS}
        high = self._reach_lift(m, goal["joint_lift"], result.target)
        # The wrist turns ahead as high as the folded gripper may go, over beds and tables.
        folded = {**m.arm_goal, "joint_lift": max(FOLDED_LIFT_MAX, float(obs.arm[0]))}
        ahead = {**folded, "joint_wrist_yaw": math.pi / 2}
        out = {**ahead, "joint_lift": high, "joint_wrist_yaw": goal["joint_wrist_yaw"],
               "joint_wrist_pitch": goal["joint_wrist_pitch"]}
        m.arm_plan = [ahead, {**ahead, "joint_lift": high}, out, {**goal, "joint_lift": high},
                      goal]
        m.arm_route = [folded, *m.arm_plan]
        m.arm_goal, m.arm_waypoint_start = folded, obs.t
        self._enter(m, obs, "place_arm")

    def _reach_lift(self, m, goal_lift: float, target_B) -> float:
        """The lift to reach out at: `reach_lift` above the goal, and high enough that the
        object's bottom clears the tallest thing seen between the robot and the point."""
        place = self.config.place
        bottom = float(target_B[2]) - self.hang
        needed = max(place.reach_lift, m.sweep_top + place.object_clearance - bottom)
        # ... but under whatever hangs over the point (a shelf board), top and all.
        room = m.overhang - place.object_clearance - (bottom + self.object_height)
        lift_max = self.ik.limits()["joint_lift"][1] - 1e-3
        return max(min(goal_lift + needed, goal_lift + room, lift_max), goal_lift)

    def _solve_ik(self, m, obs, base_pose, cloud):
        """IK above the placement point; if it is out of reach, above points of the same
        surface pulled in towards the base (seen in `cloud`), the first one reached
        becoming the placement point."""
        result, target = self._ik_above(m.place_point, base_pose)
        if not result.success:
            for point in pull_in_points(m.place_point, base_pose[:2], cloud,
                                        distances=self.config.place.pull_in,
                                        margin=self.object_radius + 0.03):
                result, target = self._ik_above(point, base_pose)
                if result.success:
                    pull = float(np.hypot(*(point[:2] - m.place_point[:2])))
                    m.events.append((round(obs.t, 2), "pulled_in",
                                     f"{pull:.2f} m towards the base"))
                    m.place_point = point
                    break
        m.events.append((round(obs.t, 2), "ik", f"target {np.round(target, 3).tolist()}, "
                                                f"error {result.error:.4f} m"))
        return Solved(result.success, result.joints, result.reason, target)

    def _ik_above(self, point, base_pose):
        """IK for the grasp centre above world `point`; if it is just out of reach, above a
        point a little along the base's x (the slab extends `slab_xy_radius` around its
        centre). Returns (the IK result, its base-frame target)."""
        place = self.config.place
        point_B = base_from_world(np.asarray(point)[None], base_pose)[0]
        for shift in place.ik_shifts:
            target = grasp_target(point_B + [shift, 0.0, 0.0], self.hang,
                                  release_clearance=place.release_clearance,
                                  object_clearance=place.object_clearance)
            result = self.ik.solve(target, wrist="level", initial=PLACE_START,
                                   limits={"joint_wrist_yaw": PLACE_YAW_RANGE})
            if result.success:
                break
        return result, target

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

    def _map_sp_points(self, m, obs) -> np.ndarray:
        """The SP the map holds over the goal region (voxel centres), set on the surfaces
        the latest frame measures there."""
        min_height = None if self.floor_object else self.config.place.min_height
        points = obs.map.sp_points(m.goal_region, min_height=min_height,
                                   threshold=m.goal_threshold)
        vh = obs.map.config.voxel_height
        return snap_to_surface(points, scene_points_world(obs.frame, stride=2),
                               xy_radius=obs.map.config.resolution, dz=vh)

    def _placement_point(self, m, obs, points_W, *, min_points: int) -> np.ndarray | None:
        """The centre of the largest flat slab of SP points (N, 3, world) in reach, with
        room for the object above it, moved to the nearest SP point with room beside it
        when something stands within the object's radius and one has; None when fewer
        than `min_points` are left."""
        place = self.config.place
        if not len(points_W):
            return None
        points_B = base_from_world(points_W, obs.base)
        if self.floor_object:
            points_B = height_filter(points_B, -0.05, 0.05)
        else:
            points_B = height_filter(points_B, place.min_height,
                                     min(place.max_height, self.reach_height))
        near = np.hypot(points_B[:, 0], points_B[:, 1]) <= place.max_distance
        points_B = points_B[near]
        # Only where the object fits: nothing seen above the point up to its height.
        scene_B = base_from_world(scene_points_world(obs.frame, stride=2), obs.base)
        points_B = points_B[free_above(points_B, scene_B, height=self.object_height + 0.05,
                                       radius=place.overhang_radius)]
        if len(points_B) < min_points:
            return None
        slab = largest_slab_point(points_B, xy_radius=place.slab_xy_radius, z_tol=place.slab_z_tol)
        if slab is None:
            return None
        # The object's own width clear of walls and things beside the point, where it can be.
        radius = self.object_radius + place.side_clearance
        point = with_room_beside(slab.point, points_B, scene_B, radius=radius,
                                 height=self.object_height + 0.05, z_tol=place.slab_z_tol)
        if not np.array_equal(point, slab.point):
            m.events.append((round(obs.t, 2), "no_room_beside",
                             f"moved {np.hypot(*(point - slab.point)[:2]):.2f} m"))
        return world_from_base(point[None], obs.base)[0]
