"""Arm MPC: closed loop reaches targets inside position, velocity and acceleration limits;
warm starts pay; bad limits are refused."""

import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.planning.arm_mpc import ArmMPC, MPCConfig

NAMES = ("joint_lift", "arm", "joint_wrist_yaw", "joint_wrist_pitch", "joint_wrist_roll")
LOWER = np.array([0.0, 0.0, -1.75, -1.57, -3.14])
UPPER = np.array([1.1, 0.52, 4.0, 0.56, 3.14])
REST = np.array([0.6, 0.0, np.pi, 0.0, 0.0])  # the robot's default pose: gripper folded in
PLACE = np.array([0.9, 0.45, 0.0, -1.57, 0.0])  # arm out, gripper down
SLACK = 1e-6


def closed_loop(mpc, q, target, steps):
    """Apply each first planned step as the next state; stop once settled."""
    v = np.zeros_like(q)
    trace = []
    for _ in range(steps):
        step = mpc.step(q, v, target)
        assert step.status == "solved"
        trace.append(step)
        q, v = step.q_next, step.v_next
        if np.abs(q - np.clip(target, LOWER, UPPER)).max() < 1e-3 and np.abs(v).max() < 1e-3:
            break
    return q, v, trace


def check_limits(mpc, trace):
    dt = mpc.config.dt
    v_previous = np.zeros(len(NAMES))
    for step in trace:
        assert np.all(step.q_next >= LOWER - SLACK) and np.all(step.q_next <= UPPER + SLACK)
        assert np.all(np.abs(step.v_next) <= mpc.velocity_limits + SLACK)
        acceleration = (step.v_next - v_previous) / dt
        assert np.all(np.abs(acceleration) <= mpc.acceleration_limits + 1e-4)
        v_previous = step.v_next


def test_closed_loop_reaches_the_placing_pose_within_limits():
    mpc = ArmMPC(NAMES, LOWER, UPPER)
    q, v, trace = closed_loop(mpc, REST.copy(), PLACE, steps=120)
    np.testing.assert_allclose(q, PLACE, atol=1e-3)  # 1 mm, 1 mrad
    assert len(trace) < 100  # the yaw's pi rad at 1.5 rad/s alone takes 42 steps
    check_limits(mpc, trace)
    # The lift moves 0.3 m: it needs at least a second at 0.3 m/s.
    assert len(trace) * mpc.config.dt > 0.3 / 0.3
    assert all(step.solve_time < 0.05 for step in trace)  # inside the 20 Hz control period


def test_fast_move_saturates_at_the_velocity_limit():
    mpc = ArmMPC(NAMES, LOWER, UPPER)
    start = np.array([0.05, 0.0, 0.0, -1.5, -3.0])
    target = np.array([1.05, 0.5, 3.5, 0.5, 3.0])
    _, _, trace = closed_loop(mpc, start, target, steps=200)
    check_limits(mpc, trace)
    peak = np.abs([step.v_next for step in trace]).max(axis=0)
    np.testing.assert_allclose(peak, mpc.velocity_limits, atol=1e-3)
    # The plan tracks its own dynamics: positions integrate the velocities.
    dt = mpc.config.dt
    q_previous, v_previous = start, np.zeros(len(NAMES))
    for step in trace:
        np.testing.assert_allclose(
            step.q_next, q_previous + dt * (v_previous + step.v_next) / 2, atol=1e-5
        )
        q_previous, v_previous = step.q_next, step.v_next


def test_target_beyond_the_limits_converges_to_the_limit():
    mpc = ArmMPC(NAMES, LOWER, UPPER)
    target = np.array([1.5, 0.8, 0.0, -3.0, 0.0])
    q, _, trace = closed_loop(mpc, REST.copy(), target, steps=120)
    np.testing.assert_allclose(q, [1.1, 0.52, 0.0, -1.57, 0.0], atol=1e-3)
    check_limits(mpc, trace)


def test_warm_start_cuts_iterations():
    def iterations(warm_start):
        mpc = ArmMPC(NAMES, LOWER, UPPER, MPCConfig(warm_start=warm_start))
        q, v = REST.copy(), np.zeros(len(NAMES))
        counts = []
        for _ in range(60):
            step = mpc.step(q, v, PLACE)
            counts.append(step.iterations)
            q, v = step.q_next, step.v_next
        return np.array(counts)

    warm, cold = iterations(True), iterations(False)
    assert warm[0] == cold[0]  # the first solve has nothing to start from
    assert warm.sum() < 0.5 * cold.sum()
    assert np.all(warm[1:] <= warm[0])


def test_failed_solve_holds_position():
    # Pinned at the lift's top and moving up at full speed, the next step must leave the
    # limits: the QP is infeasible.
    mpc = ArmMPC(NAMES, LOWER, UPPER)
    q = np.array([1.1, 0.2, 0.0, 0.0, 0.0])
    v = np.array([0.3, 0.0, 0.0, 0.0, 0.0])
    step = mpc.step(q, v, q)
    assert step.status != "solved"
    np.testing.assert_array_equal(step.q_next, q)
    np.testing.assert_array_equal(step.v_next, np.zeros(len(NAMES)))
    # It recovers from a feasible state.
    assert mpc.step(q, np.zeros(len(NAMES)), q).status == "solved"


@pytest.mark.parametrize(
    "lower, upper, match",
    [
        (UPPER, LOWER, "lower <= upper"),
        (LOWER[:4], UPPER, "one lower and one upper"),
        (LOWER, np.append(UPPER, 1.0), "one lower and one upper"),
        (np.array([0.0, 0.0, -1.75, -1.57, np.nan]), UPPER, "finite"),
    ],
)
def test_bad_limits_raise_config_error(lower, upper, match):
    with pytest.raises(ConfigError, match=match):
        ArmMPC(NAMES, lower, upper)


def test_bad_config_and_inputs_raise_config_error():
    with pytest.raises(ConfigError, match="velocity limit"):
        ArmMPC(("joint_elbow",), [0.0], [1.0])
    with pytest.raises(ConfigError, match="dt > 0"):
        ArmMPC(NAMES, LOWER, UPPER, MPCConfig(dt=0.0))
    mpc = ArmMPC(NAMES, LOWER, UPPER)
    with pytest.raises(ConfigError, match="q_target"):
        mpc.step(REST, np.zeros(5), REST[:3])
