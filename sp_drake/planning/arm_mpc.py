"""Model-predictive control of the Stretch's lift, arm and wrist joints (OSQP).

The IK gives joint targets; driving the PD actuators straight to them would jerk the arm and
swing a carried object. This controller plans a short trajectory per joint, a double
integrator in position and velocity driven by acceleration, that stays inside position,
velocity and acceleration limits, and hands back the first planned step as the next setpoint.

The QP is built once and P and A never change (OSQP silently skips a matrix update whose
sparsity pattern differs, so none is attempted). Each step only rewrites the linear cost
(the target) and the bounds (the measured state), and warm starts from the previous plan
shifted by one step.
"""

import time
from dataclasses import dataclass, field

import numpy as np
import osqp
import scipy.sparse as sp

from sp_drake.errors import ConfigError


# Re-estimate OSQP's step size every this many iterations. Measured on a 0.3 m / pi rad move:
# warm-started solves drop from 400-600 to 25-250 iterations, and polishing then succeeds,
# keeping the plan inside its limits to ~1e-8 instead of ~1e-5.
_RHO_INTERVAL = 25


def _default_velocity_limits() -> dict[str, float]:
    return {
        "joint_lift": 0.3,
        "arm": 0.3,
        "joint_wrist_yaw": 1.5,
        "joint_wrist_pitch": 1.5,
        "joint_wrist_roll": 1.5,
    }


def _default_acceleration_limits() -> dict[str, float]:
    return {
        "joint_lift": 1.0,
        "arm": 1.0,
        "joint_wrist_yaw": 5.0,
        "joint_wrist_pitch": 5.0,
        "joint_wrist_roll": 5.0,
    }


@dataclass
class MPCConfig:
    """Horizon, limits keyed by joint name (m/s, rad/s; m/s^2, rad/s^2) and cost weights.

    The cost per joint is the sum over the horizon of tracking * (q_k - target)^2 (terminal
    instead of tracking at the last step), velocity * v_k^2 and acceleration * a_k^2."""

    dt: float = 0.05  # s
    horizon: int = 10  # steps
    velocity_limits: dict[str, float] = field(default_factory=_default_velocity_limits)
    acceleration_limits: dict[str, float] = field(default_factory=_default_acceleration_limits)
    tracking_weight: float = 100.0
    velocity_weight: float = 1.0
    acceleration_weight: float = 0.1
    terminal_weight: float = 1000.0
    warm_start: bool = True
    eps: float = 1e-4  # OSQP absolute and relative tolerance (the solution is then polished)
    max_iterations: int = 4000


@dataclass(frozen=True)
class MPCStep:
    """The first planned step; on a failed solve, hold position at zero velocity."""

    q_next: np.ndarray
    v_next: np.ndarray
    status: str  # OSQP's status, "solved" when the plan is valid
    iterations: int
    solve_time: float  # s, wall time of the OSQP solve


class ArmMPC:
    """Per-joint double-integrator MPC over `joint_names`, with position limits lower/upper."""

    def __init__(self, joint_names, lower, upper, config: MPCConfig | None = None):
        self.config = config or MPCConfig()
        self.joint_names = tuple(joint_names)
        self.velocity_limits, self.acceleration_limits = check_mpc_config(self.config,
                                                                          self.joint_names)
        self.lower, self.upper = _check_limits(self.joint_names, lower, upper)
        n, N = len(self.joint_names), self.config.horizon
        self._n, self._N = n, N
        # Variables: positions q_0..q_N, velocities v_0..v_N, accelerations a_0..a_{N-1},
        # each a block of time steps of n joints.
        self._blocks = (N + 1, N + 1, N)
        self._size = (3 * N + 2) * n
        # Constraint rows: position dynamics, velocity dynamics, then a bound per variable;
        # the bounds of q_0 and v_0 pin the measured state.
        self._row_blocks = (N, N, *self._blocks)
        bounds = 2 * N * n
        self._q0_rows = slice(bounds, bounds + n)
        self._v0_rows = slice(bounds + (N + 1) * n, bounds + (N + 2) * n)
        self._tracking = np.concatenate(
            [np.zeros(n)]
            + [np.full(n, self.config.tracking_weight)] * (N - 1)
            + [np.full(n, self.config.terminal_weight)]
        )
        P = self._cost_matrix()
        A = self._constraint_matrix()
        self._l, self._u = self._bounds()
        self._solver = osqp.OSQP()
        self._solver.setup(
            P, np.zeros(self._size), A, self._l, self._u,
            eps_abs=self.config.eps, eps_rel=self.config.eps, polishing=True,
            max_iter=self.config.max_iterations, warm_starting=self.config.warm_start,
            adaptive_rho_interval=_RHO_INTERVAL, verbose=False,
        )  # fmt: skip
        self._previous: tuple[np.ndarray, np.ndarray] | None = None

    def step(self, q, v, q_target) -> MPCStep:
        """Plan from the measured state (q, v) towards `q_target` (clipped to the limits)."""
        q, v = self._vector(q, "q"), self._vector(v, "v")
        target = np.clip(self._vector(q_target, "q_target"), self.lower, self.upper)
        n, steps = self._n, self._N + 1
        linear = np.zeros(self._size)
        linear[: steps * n] = -2.0 * self._tracking * np.tile(target, steps)
        self._l[self._q0_rows] = self._u[self._q0_rows] = q
        self._l[self._v0_rows] = self._u[self._v0_rows] = v
        self._solver.update(q=linear, l=self._l, u=self._u)
        if self.config.warm_start and self._previous is not None:
            self._solver.warm_start(x=self._previous[0], y=self._previous[1])
        start = time.perf_counter()
        result = self._solver.solve(raise_error=False)
        solve_time = time.perf_counter() - start
        status, iterations = str(result.info.status), int(result.info.iter)
        if result.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
            self._previous = None
            return MPCStep(q.copy(), np.zeros(n), status, iterations, solve_time)
        x, y = np.array(result.x), np.array(result.y)
        self._previous = (self._shift(x, self._blocks), self._shift(y, self._row_blocks))
        # OSQP meets the bounds to its tolerance (~1e-5 when polishing fails); the setpoint
        # handed on must meet them exactly.
        return MPCStep(
            q_next=np.clip(x[n : 2 * n], self.lower, self.upper),
            v_next=np.clip(
                x[(steps + 1) * n : (steps + 2) * n], -self.velocity_limits, self.velocity_limits
            ),
            status=status,
            iterations=iterations,
            solve_time=solve_time,
        )

    def _shift(self, vector: np.ndarray, blocks: tuple[int, ...]) -> np.ndarray:
        """Advance each time block by one step, repeating its last step."""
        parts, offset = [], 0
        for steps in blocks:
            block = vector[offset : offset + steps * self._n].reshape(steps, self._n)
            parts.append(np.vstack([block[1:], block[-1:]]).ravel())
            offset += steps * self._n
        return np.concatenate(parts)

    def _cost_matrix(self) -> sp.csc_matrix:
        """Diagonal P (OSQP minimises 1/2 z'Pz + c'z, hence the factors of 2)."""
        n, N = self._n, self._N
        velocity = np.concatenate([np.zeros(n), np.full(N * n, self.config.velocity_weight)])
        acceleration = np.full(N * n, self.config.acceleration_weight)
        diagonal = 2.0 * np.concatenate([self._tracking, velocity, acceleration])
        return sp.csc_matrix(
            (diagonal, (np.arange(self._size), np.arange(self._size))),
            shape=(self._size, self._size),
        )

    def _constraint_matrix(self) -> sp.csc_matrix:
        """Dynamics rows, then an identity row per variable for its bounds."""
        n, N, dt = self._n, self._N, self.config.dt
        shift = sp.eye(N, N + 1, k=1) - sp.eye(N, N + 1)  # x_{k+1} - x_k
        first = sp.eye(N, N + 1)  # picks x_k
        # q_{k+1} - q_k - dt v_k - dt^2/2 a_k = 0 and v_{k+1} - v_k - dt a_k = 0.
        position = sp.hstack([shift, -dt * first, -dt**2 / 2 * sp.eye(N)])
        velocity = sp.hstack([sp.csr_matrix((N, N + 1)), shift, -dt * sp.eye(N)])
        dynamics = sp.kron(sp.vstack([position, velocity]), sp.eye(n))
        return sp.vstack([dynamics, sp.eye(self._size)]).tocsc()

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Zero for the dynamics; limits for the variables (the first state is set per step)."""
        N = self._N
        lower = np.concatenate([
            np.tile(self.lower, N + 1), np.tile(-self.velocity_limits, N + 1),
            np.tile(-self.acceleration_limits, N),
        ])  # fmt: skip
        upper = np.concatenate([
            np.tile(self.upper, N + 1), np.tile(self.velocity_limits, N + 1),
            np.tile(self.acceleration_limits, N),
        ])  # fmt: skip
        dynamics = np.zeros(2 * N * self._n)
        return np.concatenate([dynamics, lower]), np.concatenate([dynamics, upper])

    def _vector(self, value, name: str) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.shape != (self._n,) or not np.all(np.isfinite(array)):
            raise ConfigError(
                f"MPC {name} must be {self._n} finite values for {self.joint_names}; got {value!r}"
            )
        return array


def _check_limits(names: tuple[str, ...], lower, upper) -> tuple[np.ndarray, np.ndarray]:
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"ArmMPC needs distinct joint names; got {names}")
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.shape != (len(names),) or upper.shape != (len(names),):
        raise ConfigError(
            f"ArmMPC needs one lower and one upper limit per joint of {names};"
            f" got {lower.shape} and {upper.shape}"
        )
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))) or np.any(lower > upper):
        raise ConfigError(
            f"ArmMPC limits must be finite with lower <= upper; got lower {lower}, upper {upper}"
        )
    return lower, upper


def _per_joint(limits: dict[str, float], names: tuple[str, ...], kind: str) -> np.ndarray:
    missing = [name for name in names if name not in limits]
    if missing:
        raise ConfigError(f"MPCConfig has no {kind} limit for {missing}; it has {sorted(limits)}")
    values = np.array([float(limits[name]) for name in names])
    if not np.all(values > 0) or not np.all(np.isfinite(values)):
        raise ConfigError(f"MPCConfig {kind} limits must be finite and > 0; got {limits}")
    return values


def check_mpc_config(config: MPCConfig, joint_names) -> tuple[np.ndarray, np.ndarray]:
    """ConfigError unless `config` can drive `joint_names` (so a configuration file is
    refused when it is loaded, not when a controller is first built); returns the velocity
    and acceleration limits in joint order."""
    _check_config(config)
    names = tuple(joint_names)
    return (_per_joint(config.velocity_limits, names, "velocity"),
            _per_joint(config.acceleration_limits, names, "acceleration"))


def _check_config(config: MPCConfig) -> None:
    weights = (config.tracking_weight, config.velocity_weight, config.acceleration_weight,
               config.terminal_weight)  # fmt: skip
    valid = config.dt > 0 and config.horizon >= 1 and config.eps > 0
    if not valid or config.max_iterations < 1:
        raise ConfigError(
            f"MPCConfig needs dt > 0, horizon >= 1, eps > 0 and max_iterations >= 1; got {config}"
        )
    if min(weights) < 0 or config.terminal_weight <= 0:
        raise ConfigError(f"MPCConfig weights must be >= 0 and terminal_weight > 0; got {config}")
