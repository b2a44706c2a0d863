import math

import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.planning.base_controller import DiffDriveFollower, FollowerConfig, wrap

DT = 0.01
CONFIG = FollowerConfig()


def follow(follower, start, steps=5000):
    """Perfect tracking: the measured pose is always the previous reference."""
    measured, commands = np.asarray(start, dtype=float), []
    for _ in range(steps):
        command = follower.update(measured, DT)
        commands.append(command)
        measured = command.q
        if follower.done:
            break
    return commands


def test_l_shaped_path_is_followed_without_sideways_motion_or_speeding():
    start = (0.0, 0.0, 0.0)
    waypoints = np.array([[2.0, 0.0, 0.0], [2.0, 1.5, math.pi / 2], [2.0, 1.5, math.pi]])
    follower = DiffDriveFollower(start, waypoints, CONFIG)
    assert len(follower.remaining()) == 3
    commands = follow(follower, start)
    assert follower.done and not follower.stuck
    assert len(commands) <= follower.duration / DT + 10
    final = commands[-1].q
    assert np.linalg.norm(final[:2] - waypoints[-1, :2]) <= CONFIG.position_tolerance
    assert abs(wrap(final[2] - math.pi)) <= CONFIG.heading_tolerance
    assert len(follower.remaining()) == 0
    q = np.array([start] + [c.q for c in commands])
    step, heading = np.diff(q[:, :2], axis=0), q[1:, 2]
    lateral = -step[:, 0] * np.sin(heading) + step[:, 1] * np.cos(heading)
    assert np.abs(lateral).max() < 1e-6
    turn = np.abs([wrap(a) for a in np.diff(q[:, 2])])
    assert np.linalg.norm(step, axis=1).max() <= CONFIG.max_speed * DT + 1e-9
    assert turn.max() <= CONFIG.max_turn_rate * DT + 1e-9
    v = np.array([c.v for c in commands])
    assert np.linalg.norm(v[:, :2], axis=1).max() <= CONFIG.max_speed + 1e-9
    assert np.abs(v[:, 2]).max() <= CONFIG.max_turn_rate + 1e-9
    assert np.abs(-v[:, 0] * np.sin(q[1:, 2]) + v[:, 1] * np.cos(q[1:, 2])).max() < 1e-9
    assert np.linalg.norm(q[:, :2] - (1.0, 0.0), axis=1).min() < 0.01  # along the L's legs
    assert np.linalg.norm(q[:, :2] - (2.0, 0.75), axis=1).min() < 0.01


def test_turning_takes_the_short_way():
    start = (0.0, 0.0, math.radians(170))
    follower = DiffDriveFollower.turn_to(start, math.radians(-170), CONFIG)
    commands = follow(follower, start)
    assert follower.done
    unwrapped = np.unwrap([start[2]] + [c.q[2] for c in commands])
    assert math.degrees(unwrapped[-1] - unwrapped[0]) == pytest.approx(20.0, abs=2.0)
    assert np.all(np.diff(unwrapped) >= 0)
    assert all(-math.pi < c.q[2] <= math.pi for c in commands)
    assert np.allclose([c.q[:2] for c in commands], 0.0)


def test_drive_forward_moves_the_distance_along_the_heading():
    start = (1.0, 2.0, math.radians(30))
    follower = DiffDriveFollower.drive_forward(start, 0.5, CONFIG)
    commands = follow(follower, start)
    assert follower.done
    end = commands[-1].q
    expected = np.array(start[:2]) + 0.5 * np.array([math.cos(start[2]), math.sin(start[2])])
    np.testing.assert_allclose(end[:2], expected, atol=1e-9)
    assert end[2] == pytest.approx(start[2])
    back = DiffDriveFollower.drive_forward(end, -0.5, CONFIG)
    np.testing.assert_allclose(follow(back, end)[-1].q, start, atol=1e-9)


def test_a_base_that_never_moves_gets_stuck_after_stuck_time():
    start = np.array([0.0, 0.0, 0.0])
    follower = DiffDriveFollower.drive_forward(start, 2.0, CONFIG)
    lag_since, stuck_at = None, None
    for k in range(1, 1000):
        command = follower.update(start, DT)
        if lag_since is None and np.linalg.norm(command.q[:2]) > CONFIG.stuck_distance:
            lag_since = k * DT
        if follower.stuck:
            stuck_at = k * DT
            break
    assert lag_since is not None and stuck_at is not None
    assert CONFIG.stuck_time - 2 * DT <= stuck_at - lag_since <= CONFIG.stuck_time + 2 * DT
    assert not follower.done
    held = follower.update(start, DT)
    assert np.linalg.norm(held.q[:2]) < CONFIG.stuck_distance + CONFIG.max_speed * DT
    assert np.all(held.v == 0)


def test_bad_input_raises_config_error():
    with pytest.raises(ConfigError, match="waypoints"):
        DiffDriveFollower((0, 0, 0), np.zeros((0, 3)))
    with pytest.raises(ConfigError, match="max_speed"):
        DiffDriveFollower((0, 0, 0), [[1, 0, 0]], FollowerConfig(max_speed=0))
    with pytest.raises(ConfigError, match="dt"):
        DiffDriveFollower((0, 0, 0), [[1, 0, 0]]).update((0, 0, 0), 0.0)
