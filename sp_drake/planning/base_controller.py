"""Following a waypoint path on the differential-drive base: a reference pose and velocity
that turn in place and drive straight, for the plant's x/y/theta position controllers, which
would otherwise happily slide the base sideways."""

import math
from dataclasses import dataclass

import numpy as np

from sp_drake.errors import ConfigError

HEADING_LAG_LIMIT = 0.3  # rad: a reference this far ahead in heading counts as a lag
REACHED = 1e-6  # metres: a waypoint this close to the current pose needs no driving


def wrap(angle: float) -> float:
    """The angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2 * math.pi)


@dataclass
class FollowerConfig:
    """Speed limits and tolerances of the reference; a large acceleration gives a nearly
    square velocity profile."""

    max_speed: float = 0.4  # m/s
    max_turn_rate: float = 1.2  # rad/s
    max_accel: float = 0.8  # m/s^2
    max_turn_accel: float = 2.4  # rad/s^2
    position_tolerance: float = 0.03  # m
    heading_tolerance: float = 0.03  # rad
    stuck_distance: float = 0.10  # m the reference may run ahead of the measured pose
    stuck_time: float = 1.5  # s of continuous lag before the base counts as stuck

    def check(self) -> "FollowerConfig":
        for name, value in vars(self).items():
            if not (value > 0 and math.isfinite(value)):
                raise ConfigError(f"follower {name} must be finite and > 0, got {value}")
        return self


@dataclass(frozen=True)
class BaseCommand:
    """Reference base pose q = (x, y, theta) and its velocity v = (vx, vy, omega), in world."""

    q: np.ndarray
    v: np.ndarray


@dataclass(frozen=True)
class _Move:
    """One primitive: turn by `length` rad, or drive `length` m along `start`'s heading, on a
    trapezoidal speed profile; `reaches` is the number of waypoints reached at its end."""

    start: tuple[float, float, float]
    turn: bool
    length: float
    speed: float
    accel: float
    reaches: int

    @property
    def ramp(self) -> float:
        """Seconds of acceleration (as many of braking)."""
        return min(self.speed, math.sqrt(abs(self.length) * self.accel)) / self.accel

    @property
    def duration(self) -> float:
        peak = self.ramp * self.accel
        return 2 * self.ramp + (abs(self.length) - peak * self.ramp) / peak if peak > 0 else 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose and velocity `t` seconds in."""
        ramp, total, a = self.ramp, self.duration, self.accel
        t = min(max(t, 0.0), total)
        peak = ramp * a
        if t < ramp:
            s, v = 0.5 * a * t * t, a * t
        elif t <= total - ramp:
            s, v = 0.5 * peak * ramp + peak * (t - ramp), peak
        else:
            s, v = abs(self.length) - 0.5 * a * (total - t) ** 2, a * (total - t)
        s, v = math.copysign(s, self.length), math.copysign(v, self.length)
        x, y, theta = self.start
        if self.turn:
            return np.array([x, y, wrap(theta + s)]), np.array([0.0, 0.0, v])
        c, n = math.cos(theta), math.sin(theta)
        return np.array([x + s * c, y + s * n, theta]), np.array([v * c, v * n, 0.0])


def _pose(pose, name: str) -> np.ndarray:
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ConfigError(f"{name} must be a finite (x, y, theta), got {pose!r}")
    return pose


class DiffDriveFollower:
    """Turns toward each waypoint, drives straight to it, and finally turns to the last
    waypoint's heading (intermediate headings are not used). The reference moves only
    along its own heading. While the measured pose lags the reference by more than
    `stuck_distance` (or 0.3 rad) the reference waits; after `stuck_time` of that, `stuck`
    is set for good and the reference stays where it is."""

    def __init__(self, start_pose, waypoints, config: FollowerConfig | None = None):
        config = (config or FollowerConfig()).check()
        pose = _pose(start_pose, "start_pose")
        waypoints = np.asarray(waypoints, dtype=np.float64)
        if waypoints.ndim != 2 or waypoints.shape[1] != 3 or len(waypoints) == 0 \
                or not np.isfinite(waypoints).all():
            raise ConfigError(f"waypoints must be finite (N >= 1, 3) poses, got shape "
                              f"{waypoints.shape}")
        moves = []
        for k, w in enumerate(waypoints):
            step = w[:2] - pose[:2]
            if np.linalg.norm(step) <= REACHED:
                continue
            heading = math.atan2(step[1], step[0])
            moves.append(self._turn(pose, wrap(heading - pose[2]), k, config))
            moves.append(_Move((pose[0], pose[1], heading), False, float(np.linalg.norm(step)),
                               config.max_speed, config.max_accel, k + 1))
            pose = np.array([w[0], w[1], heading])
        moves.append(self._turn(pose, wrap(waypoints[-1, 2] - pose[2]), len(waypoints), config))
        moves = [m for m in moves if m.length != 0] or moves[-1:]
        self._begin(_pose(start_pose, "start_pose"), moves, waypoints, config)

    @classmethod
    def turn_to(cls, start_pose, theta: float, config: FollowerConfig | None = None
                ) -> "DiffDriveFollower":
        """Turn in place, the short way, to heading `theta`."""
        pose = _pose(start_pose, "start_pose")
        return cls(pose, [[pose[0], pose[1], float(theta)]], config)

    @classmethod
    def drive_forward(cls, start_pose, distance: float, config: FollowerConfig | None = None
                      ) -> "DiffDriveFollower":
        """Drive `distance` metres along the current heading (backwards when negative)."""
        config = (config or FollowerConfig()).check()
        pose = _pose(start_pose, "start_pose")
        if not math.isfinite(distance):
            raise ConfigError(f"drive distance must be finite, got {distance}")
        end = pose + distance * np.array([math.cos(pose[2]), math.sin(pose[2]), 0.0])
        follower = cls.__new__(cls)
        move = _Move(tuple(pose), False, float(distance), config.max_speed, config.max_accel, 1)
        follower._begin(pose, [move], end[None], config)
        return follower

    @staticmethod
    def _turn(pose, angle: float, reaches: int, config: FollowerConfig) -> _Move:
        return _Move(tuple(pose), True, angle, config.max_turn_rate, config.max_turn_accel,
                     reaches)

    def _begin(self, pose, moves, waypoints, config):
        self._config, self._moves, self._waypoints = config, moves, waypoints
        self._index, self._t = 0, 0.0
        self._q, self._v = pose.copy(), np.zeros(3)
        self._end = moves[-1].at(math.inf)[0]
        self._lag_time, self._stuck, self._done = 0.0, False, False

    @property
    def done(self) -> bool:
        """The reference is at the end and the measured pose is within tolerances of it."""
        return self._done

    @property
    def stuck(self) -> bool:
        return self._stuck

    @property
    def duration(self) -> float:
        """Seconds the reference needs for the whole plan when it never waits."""
        return sum(m.duration for m in self._moves)

    def remaining(self) -> np.ndarray:
        """The waypoints the reference has not reached yet, (M, 3)."""
        if self._index >= len(self._moves):
            return self._waypoints[:0].copy()
        finished = self._moves[self._index - 1].reaches if self._index > 0 else 0
        return self._waypoints[finished:].copy()

    def update(self, measured_pose, dt: float) -> BaseCommand:
        """Advance the reference by `dt` seconds (at most to the end of the current turn or
        drive, so each step moves along one heading) unless the base lags behind it."""
        measured = _pose(measured_pose, "measured_pose")
        if not dt > 0:
            raise ConfigError(f"dt must be > 0 s, got {dt}")
        c = self._config
        lag = (np.linalg.norm(measured[:2] - self._q[:2]) > c.stuck_distance
               or abs(wrap(self._q[2] - measured[2])) > HEADING_LAG_LIMIT)
        self._lag_time = self._lag_time + dt if lag else 0.0
        self._stuck = self._stuck or self._lag_time >= c.stuck_time - 1e-9
        if lag or self._stuck or self._index >= len(self._moves):
            self._v = np.zeros(3)
        else:
            move = self._moves[self._index]
            self._t = min(self._t + dt, move.duration)
            self._q, self._v = move.at(self._t)
            if self._t >= move.duration:
                self._index, self._t = self._index + 1, 0.0
        at_end = self._index >= len(self._moves)
        self._done = bool(at_end and np.linalg.norm(measured[:2] - self._end[:2])
                          <= c.position_tolerance
                          and abs(wrap(measured[2] - self._end[2])) <= c.heading_tolerance)
        return BaseCommand(q=self._q.copy(), v=self._v.copy())
