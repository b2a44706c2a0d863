"""Inverse kinematics of the Stretch arm with the base held still (Pinocchio).

The placing step drives the base so that the arm faces the placement point, then needs lift,
extension and wrist angles that put `link_grasp_center` at a point above it with the gripper
pointing straight down, so that a carried object hangs upright. The model is the project's
URDF with `base_link` as the fixed root, so every position here is in the base frame.

The four telescoping segments are solved as one variable, the total extension "arm", split
equally (the plant's couplers keep them equal). The solver is damped least squares on the
grasp-centre position, clipped to the joint limits each iteration, with seeded random
restarts when a start stalls against a limit.
"""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from sp_drake.errors import ConfigError
from sp_drake.sim.robot.stretch import ARM_SEGMENTS, GRASP_FRAME
from sp_drake.sim.robot.stretch_meshes import stretch_urdf

# The IK's joints, in the order of its internal vector. "arm" is the total extension.
JOINTS = ("joint_lift", "arm", "joint_wrist_yaw", "joint_wrist_pitch", "joint_wrist_roll")
# Wrist angles (rad) that point the grasp frame's approach axis (its x axis) along the base's
# -z, found by forward kinematics: pitch -pi/2 points it exactly down, but the URDF's pitch
# limit is -1.57, 0.8 mrad short of that (0.05 deg off vertical). Yaw 0 keeps the gripper in
# line with the arm; yaw and roll both turn about the vertical once the pitch points down.
GRIPPER_DOWN = {"joint_wrist_yaw": 0.0, "joint_wrist_pitch": -1.57, "joint_wrist_roll": 0.0}
# The grasp frame's axis that points from the wrist out through the fingertips.
APPROACH_AXIS = np.array([1.0, 0.0, 0.0])
# The first start of a free-wrist solve: gripper level and in line with the arm.
_WRIST_OUT = {"joint_wrist_yaw": 0.0, "joint_wrist_pitch": 0.0, "joint_wrist_roll": 0.0}
# Gripper level (approach axis horizontal): how an object is held by its side, upright, with
# the most height to spare (the grasp centre sits ~0.11 m above the lift, ~0.25 m higher than
# pointing down).
GRIPPER_LEVEL = {"joint_wrist_yaw": 0.0, "joint_wrist_pitch": 0.0, "joint_wrist_roll": 0.0}
# Wrist modes of `ArmIK.solve`: the pitch and roll each holds (yaw is always solved).
WRIST_MODES = {"down": GRIPPER_DOWN, "level": GRIPPER_LEVEL, "free": None}
_PROGRESS = 1e-6  # m; a start that improves less than this an iteration has stalled
_FREE = {True: (0, 1, 2), False: (0, 1, 2, 3, 4)}  # solved variables, by wrist held


@dataclass
class IKConfig:
    """Solver settings (SI units: m, rad)."""

    tolerance: float = 0.01  # position residual that counts as reached
    max_iterations: int = 100  # per start
    damping: float = 1e-2  # damped least squares lambda
    restarts: int = 8  # random starts after the first one fails
    seed: int = 0  # restarts are drawn from this seed, so a solve is repeatable
    joint_margin: float = 1e-3  # kept from each limit by the solved joints
    max_step: float = 0.2  # largest change of one variable an iteration (m or rad)
    # Iterations stop early once the residual falls below tolerance * refine_fraction.
    refine_fraction: float = 1e-3
    urdf_variant: str = "sg3"


@dataclass(frozen=True)
class IKResult:
    """`joints` is keyed by JOINTS; on failure it holds the closest configuration found."""

    success: bool
    joints: dict[str, float]
    error: float  # m, distance between the grasp centre and the target
    reason: str  # "ok", or "unreachable: ..." with what was closest
    iterations: int = 0  # over all starts
    starts: int = 0


@dataclass
class _Attempt:
    x: np.ndarray
    error: float
    iterations: int = 0


class ArmIK:
    """Grasp-centre position IK for lift, arm extension and wrist, base fixed."""

    def __init__(self, config: IKConfig | None = None):
        self.config = config or IKConfig()
        _check_config(self.config)
        self._model = pin.buildModelFromUrdf(str(stretch_urdf(self.config.urdf_variant)))
        self._data = self._model.createData()
        if not self._model.existFrame(GRASP_FRAME):
            raise ConfigError(f"the Stretch URDF has no frame {GRASP_FRAME!r}")
        self._frame = self._model.getFrameId(GRASP_FRAME)
        joint = {name: self._model.joints[self._model.getJointId(name)] for name in _pin_joints()}
        self._q_index = {name: j.idx_q for name, j in joint.items()}
        self._v_index = {name: j.idx_v for name, j in joint.items()}
        lower, upper = self._model.lowerPositionLimit, self._model.upperPositionLimit
        segments = [self._q_index[name] for name in ARM_SEGMENTS]
        self.lower = np.array(
            [lower[self._q_index[n]] if n != "arm" else lower[segments].sum() for n in JOINTS]
        )
        self.upper = np.array(
            [upper[self._q_index[n]] if n != "arm" else upper[segments].sum() for n in JOINTS]
        )

    def limits(self) -> dict[str, tuple[float, float]]:
        """(lower, upper) of each of JOINTS, from the URDF ("arm": the total extension)."""
        return {n: (float(lo), float(hi)) for n, lo, hi in zip(JOINTS, self.lower, self.upper)}

    def forward(self, joints: dict[str, float]) -> np.ndarray:
        """Grasp-centre position (3,) in the base frame; missing joints count as 0."""
        self._kinematics(self._vector(joints))
        return self._data.oMf[self._frame].translation.copy()

    def approach(self, joints: dict[str, float]) -> np.ndarray:
        """Unit approach axis (3,) of the grasp frame in the base frame."""
        self._kinematics(self._vector(joints))
        return self._data.oMf[self._frame].rotation @ APPROACH_AXIS

    def solve(
        self,
        target_in_base,
        *,
        wrist: str = "down",
        initial: dict[str, float] | None = None,
        limits: dict[str, tuple[float, float]] | None = None,
    ) -> IKResult:
        """Joints that put the grasp centre at `target_in_base` (3,), m, in the base frame.

        With `wrist` "down" or "level", pitch and roll stay at GRIPPER_DOWN or GRIPPER_LEVEL
        and lift, extension and yaw are solved; with "free" all five are free and only the
        position counts. `initial`
        (keyed by JOINTS, missing ones from GRIPPER_DOWN and mid-range) seeds the first
        start. `limits` narrows joints' ranges (keyed by JOINTS) for this solve. Never raises
        for an unreachable target: it reports success False."""
        target = np.asarray(target_in_base, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ConfigError(
                "IK target must be a finite (3,) position in the base frame;"
                f" got {target_in_base!r}"
            )
        if wrist not in WRIST_MODES:
            raise ConfigError(f"IK wrist mode {wrist!r}; expected one of {sorted(WRIST_MODES)}")
        held = WRIST_MODES[wrist]
        free = np.array(_FREE[held is not None])
        lower, upper = self.lower.copy(), self.upper.copy()
        for name, (lo, hi) in (limits or {}).items():
            if name not in JOINTS or not lo <= hi:
                raise ConfigError(f"IK limits: {name!r}: ({lo}, {hi}); expected lower <= upper "
                                  f"for one of {JOINTS}")
            i = JOINTS.index(name)
            lower[i], upper[i] = max(lower[i], lo), min(upper[i], hi)
        low, high = lower + self.config.joint_margin, upper - self.config.joint_margin
        start = self._start(initial, held)
        rng = np.random.default_rng(self.config.seed)
        best: _Attempt | None = None
        iterations = 0
        for attempt in range(self.config.restarts + 1):
            if attempt > 0:
                start = start.copy()
                start[free] = rng.uniform(low[free], high[free])
            result = self._descend(start, target, free, low, high)
            iterations += result.iterations
            if best is None or result.error < best.error:
                best = result
            if best.error <= self.config.tolerance:
                break
        success = best.error <= self.config.tolerance
        joints = {name: float(value) for name, value in zip(JOINTS, best.x)}
        reason = "ok" if success else (
            f"unreachable: the closest grasp-centre position found is {best.error:.3f} m from"
            f" the target after {attempt + 1} starts (tolerance {self.config.tolerance} m)"
        )
        return IKResult(success, joints, best.error, reason, iterations, attempt + 1)

    def _descend(self, start, target, free, low, high) -> _Attempt:
        """Damped least squares from `start` on the free variables, clipped to the limits;
        returns the best iterate."""
        x = start.copy()
        x[free] = np.clip(x[free], low[free], high[free])
        damping2 = self.config.damping**2
        stop = self.config.tolerance * self.config.refine_fraction
        best = _Attempt(x.copy(), np.inf)
        for iteration in range(1, self.config.max_iterations + 1):
            position, jacobian = self._position_jacobian(x)
            residual = target - position
            error = float(np.linalg.norm(residual))
            progress = best.error - error
            if error < best.error:
                best = _Attempt(x.copy(), error)
            if error < stop or progress < _PROGRESS:
                break
            step = _damped_step(jacobian, residual, free, damping2)
            # A variable held at a limit by the step drops out, so the others make up for it.
            blocked = ((x <= low) & (step < 0)) | ((x >= high) & (step > 0))
            if blocked.any():
                step = _damped_step(jacobian, residual, free[~blocked[free]], damping2)
            step *= min(1.0, self.config.max_step / np.abs(step).max(initial=1e-12))
            x[free] = np.clip(x[free] + step[free], low[free], high[free])
        best.iterations = iteration
        return best

    def _position_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-centre position and its (3, 5) Jacobian with respect to JOINTS."""
        q = self._q_from(x)
        full = pin.computeFrameJacobian(
            self._model, self._data, q, self._frame, pin.LOCAL_WORLD_ALIGNED
        )[:3]
        pin.updateFramePlacement(self._model, self._data, self._frame)
        columns = []
        for name in JOINTS:
            if name == "arm":  # each segment moves a quarter of the extension
                column = sum(full[:, self._v_index[s]] for s in ARM_SEGMENTS) / len(ARM_SEGMENTS)
            else:
                column = full[:, self._v_index[name]]
            columns.append(column)
        return self._data.oMf[self._frame].translation.copy(), np.stack(columns, axis=1)

    def _kinematics(self, x: np.ndarray) -> None:
        pin.framesForwardKinematics(self._model, self._data, self._q_from(x))

    def _q_from(self, x: np.ndarray) -> np.ndarray:
        q = pin.neutral(self._model)
        for name, value in zip(JOINTS, x):
            if name == "arm":
                for segment in ARM_SEGMENTS:
                    q[self._q_index[segment]] = value / len(ARM_SEGMENTS)
            else:
                q[self._q_index[name]] = value
        return q

    def _vector(self, joints: dict[str, float]) -> np.ndarray:
        unknown = set(joints) - set(JOINTS)
        if unknown:
            raise ConfigError(f"unknown arm joints {sorted(unknown)}; expected some of {JOINTS}")
        return np.array([float(joints.get(name, 0.0)) for name in JOINTS])

    def _start(self, initial: dict[str, float] | None, held: dict | None) -> np.ndarray:
        middle = (self.lower + self.upper) / 2
        start = {**dict(zip(JOINTS, middle)), **(held or _WRIST_OUT), **(initial or {})}
        x = self._vector(start)
        for name, value in (held or {}).items():
            if name != "joint_wrist_yaw":
                x[JOINTS.index(name)] = value
        return x


def _damped_step(jacobian, residual, free, damping2) -> np.ndarray:
    """Damped least-squares step (5,) of the `free` variables; the others stay put."""
    step = np.zeros(jacobian.shape[1])
    if len(free):
        J = jacobian[:, free]
        step[free] = J.T @ np.linalg.solve(J @ J.T + damping2 * np.eye(3), residual)
    return step


def _pin_joints() -> tuple[str, ...]:
    return tuple(name for name in JOINTS if name != "arm") + ARM_SEGMENTS


def _check_config(config: IKConfig) -> None:
    positive = {
        "tolerance": config.tolerance,
        "max_iterations": config.max_iterations,
        "damping": config.damping,
        "max_step": config.max_step,
        "refine_fraction": config.refine_fraction,
    }
    bad = {name: value for name, value in positive.items() if not value > 0}
    if bad or config.restarts < 0 or config.joint_margin < 0:
        raise ConfigError(
            "IKConfig needs tolerance, max_iterations, damping, max_step, refine_fraction > 0 and"
            f" restarts, joint_margin >= 0; got {config}"
        )
