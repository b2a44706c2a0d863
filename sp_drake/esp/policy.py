"""The eSP task policy as a Drake LeafSystem: explore -> choose the SP goal -> navigate ->
place, driving the Stretch through its desired-state input.

The policy sees only what the robot would: its joint state, the SP frames of its head
camera and the maps built from them. Its memory (phase, plans, followers, trace) lives in
the system's abstract state; the solvers (IK, MPC) are tools held by the system. A goal
that cannot be reached or placed on gives way to the next SP region (`max_goals`); every
other failure ends the episode with a named mode and reason (`esp.judge` turns it into the
episode's failure mode), never an exception: ``navigation`` (no path, stuck, goal out of
reach), ``place`` (no placement point in view, IK unreachable, arm blocked), ``wrong_sp``
(the SP method gave nothing to go to), ``perception`` (a frame that cannot be used, such
as NaN depth).
"""

import logging
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from sp_drake.esp.config import EspConfig
from sp_drake.esp.explore_phases import ExploreAndNavigate
from sp_drake.esp.place_phases import Place
from sp_drake.esp.policy_memory import (ARM_JOINTS, GRIPPER_CLOSED, GRIPPER_OPEN, Observation,
                                        PolicyMemory, unwrapped)
from sp_drake.perception.grid import GridSpec
from sp_drake.perception.semantic_map import SemanticMap
from sp_drake.perception.sp_system import SPFrame
from sp_drake.planning.arm_ik import GRIPPER_LEVEL, ArmIK
from sp_drake.planning.arm_mpc import ArmMPC
from sp_drake.planning.base_controller import wrap
from sp_drake.sim.robot.stretch import ARM_SEGMENTS, Stretch
from sp_drake.vocabulary import FLOOR_OBJECTS

logger = logging.getLogger(__name__)

class EspPolicy(ExploreAndNavigate, Place, LeafSystem):
    """Inputs ``stretch_state``, ``sp_frame``, ``map``; outputs ``desired_state`` (for the
    station's ``stretch.desired_state``), ``release`` (1 once the object is to be let go)
    and ``status`` (PolicyMemory)."""

    def __init__(self, *, plant, stretch: Stretch, category: str, hang: float,
                 object_height: float, object_radius: float, config: EspConfig):
        super().__init__()
        self.config, self.category, self.hang = config, category, hang
        self.stretch = stretch
        self.floor_object = category in FLOOR_OBJECTS
        self.ik = ArmIK()
        self.object_height = object_height  # of the held object, whose bottom is `hang` below
        self.object_radius = object_radius  # half its larger horizontal extent
        # How far out from the base the grasp centre is with the arm in and the wrist out.
        self.retracted_reach = float(-self.ik.forward({**GRIPPER_LEVEL, "joint_lift": 0.5})[1])
        # The highest surface the held object can be lowered onto (lift at its top).
        lift_top = self.ik.limits()["joint_lift"][1]
        grasp_top = self.ik.forward({**GRIPPER_LEVEL, "joint_lift": lift_top})[2]
        self.reach_height = grasp_top - max(config.place.release_clearance,
                                            hang + config.place.object_clearance)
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
    def set_initial_command(self, context, positions: dict[str, float]) -> None:
        """Hold the robot at its initial `positions` until the first update."""
        context.get_mutable_discrete_state(self._command).SetFromVector(
            self.stretch.desired_state(positions))

    def _release(self, context, output: BasicVector) -> None:
        memory = context.get_abstract_state(self._memory).get_value()
        output.SetFromVector([1.0 if memory.release else 0.0])

    def _update(self, context, state) -> None:
        start = time.perf_counter()
        memory = state.get_mutable_abstract_state(int(self._memory)).get_value()
        x = self._state_in.Eval(context)
        scale = np.array([1.0, len(ARM_SEGMENTS), 1.0, 1.0])  # one segment -> the extension
        base = x[self._index["base"]]
        obs = Observation(t=context.get_time(), heading=float(base[2]),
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
    def _step(self, m: PolicyMemory, obs: "Observation") -> None:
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
        if self._next_goal(m, obs, mode, reason):
            return
        m.failure, m.reason, m.done, m.follower = mode, reason, True, None
        m.base_hold = tuple(map(float, obs.base))
        m.events.append((round(obs.t, 2), "failed", f"{mode}: {reason}"))

    # --- helpers ----------------------------------------------------------------------
    def _command_vector(self, m: PolicyMemory, obs) -> np.ndarray:
        """Desired [q; v] of every actuated joint: base from the follower (or hold), arm from
        the MPC toward the arm goal, head and gripper as set."""
        targets, rates = {}, {}
        if m.follower is not None and m.base_command is not None and not m.done:
            command = m.base_command
            targets.update(joint_base_x=command.q[0], joint_base_y=command.q[1],
                           joint_base_theta=unwrapped(command.q[2], obs.heading))
            rates.update(joint_base_x=command.v[0], joint_base_y=command.v[1],
                         joint_base_theta=command.v[2])
        else:
            hold = m.base_hold if m.base_hold is not None else obs.base
            targets.update(joint_base_x=hold[0], joint_base_y=hold[1],
                           joint_base_theta=unwrapped(hold[2], obs.heading))
        goal = np.array([m.arm_goal[n] for n in ARM_JOINTS])
        step = self.mpc.step(obs.arm, obs.arm_v, goal)
        for name, q, v in zip(ARM_JOINTS, step.q_next, step.v_next):
            targets[name], rates[name] = q, v
        targets["joint_wrist_roll"] = GRIPPER_LEVEL["joint_wrist_roll"]
        targets["joint_head_pan"], targets["joint_head_tilt"] = m.head
        targets["joint_gripper_finger_left"] = GRIPPER_OPEN if m.release else GRIPPER_CLOSED
        return _desired(self.stretch, targets, rates)


def _desired(stretch: Stretch, targets: dict, rates: dict) -> np.ndarray:
    positions = stretch.positions(targets)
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
