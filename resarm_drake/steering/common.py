"""Pieces shared by the steering functions: the goal metric and result assembly."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..arms.fast import FastArm
from ..arms.model import ArmModel
from ..errors import ParameterError
from .result import SteerResult, SteerStatus

#: Velocity weight of the scaled Euclidean metric, eq. 4.28.
VELOCITY_WEIGHT = 0.1
#: Default goal tolerance of every steering function, in the scaled metric of
#: eq. 4.28 (rad; a velocity error counts one tenth).  Solvers aim two orders
#: tighter so that an accurate re-simulation also lands within it.
GOAL_TOLERANCE = 1e-6
#: Largest RK4 step of the compiled integrator [s].  At 1 ms the end state of
#: a 0.6 s, three-switch ra1 trajectory differs from DOP853 at rtol 1e-13 by
#: 3e-8 rad/s (5e-7 at 2 ms); on the default problem by < 1e-9.
H_MAX = 1e-3
#: A stiffer spring needs a shorter step: at most this phase [rad] of the arm's fastest
#: small oscillation about the spring (sqrt(max |dTs/dq| / smallest inertia)) per step.
#: The thesis's arms (14.2 and 9.4 rad/s) keep H_MAX; ra1 with a 6000 N/m spring (79 rad/s)
#: gets 0.19 ms, where 1 ms left its end 2.7e-6 from the goal on the plant (tolerance 1e-6).
STEP_PHASE = 0.015


def stiffness_step(arm, fast, grid: int = 2001) -> float:
    """The largest RK4 step [s] for the arm's spring: ``STEP_PHASE`` over its fastest
    small-oscillation frequency (inf without a spring)."""
    from ..arms.fast import mass_matrix, spring_torque_and_slope
    lo, hi = arm.angle_span
    q1 = np.linspace(lo[0], hi[0], grid)
    slope = max(abs(spring_torque_and_slope(float(t), fast.P)[1]) for t in q1)
    if slope == 0.0:
        return float("inf")
    if arm.ndof == 1:
        inv = 1.0 / float(mass_matrix(np.zeros(1), fast.P)[0, 0])
    else:
        inv = max(float(np.linalg.inv(mass_matrix(np.array([0.0, q2]), fast.P))[0, 0])
                  for q2 in np.linspace(lo[1], hi[1], 201))
    return STEP_PHASE / math.sqrt(slope * inv)


def require_distinct(start, goal):
    """Start == goal (within the goal tolerance) is bad input: there is nothing to move."""
    if goal_distance(start, goal) <= GOAL_TOLERANCE:
        raise ParameterError("the start and goal states are the same (within the goal "
                             f"tolerance {GOAL_TOLERANCE:g}): nothing to move")


def state_scale(ndof: int, velocity_weight: float = VELOCITY_WEIGHT) -> np.ndarray:
    """Per-component weights of the scaled metric: 1 for angles, w for speeds."""
    return np.concatenate([np.ones(ndof), np.full(ndof, velocity_weight)])


def goal_distance(x, goal, velocity_weight: float = VELOCITY_WEIGHT) -> float:
    """Scaled Euclidean distance of eq. 4.28 between two states."""
    x = np.asarray(x, dtype=float)
    d = (x - np.asarray(goal, dtype=float)) * state_scale(x.size // 2, velocity_weight)
    return float(np.sqrt(d @ d))


@njit(cache=True)
def _double_integrator_time(th0, w0, th1, w1, accel):
    """``double_integrator_min_time`` of one pair (the same operations, in the same
    order, as the array version it replaced: the same bits)."""
    best = math.inf
    for s in (1.0, -1.0):
        v2 = s * accel * (th1 - th0) + 0.5 * (w0 * w0 + w1 * w1)
        if v2 >= 0:
            v = s * math.sqrt(v2)
            t1 = s * (v - w0) / accel
            t2 = s * (v - w1) / accel
            if t1 >= -1e-12 and t2 >= -1e-12 and t1 + t2 < best:
                best = t1 + t2
    return best


@njit(cache=True)
def _double_integrator_times(A, B, accel, n):
    """Rows of A (n, 2) or (1, 2) against rows of B (n, 2) or (1, 2)."""
    out = np.empty(n)
    for i in range(n):
        a = A[i if A.shape[0] > 1 else 0]
        b = B[i if B.shape[0] > 1 else 0]
        out[i] = _double_integrator_time(a[0], a[1], b[0], b[1], accel)
    return out


@njit(cache=True)
def _two_dof_time_bounds(A, B, a1, a2, a12, slack, n):
    """``SteeringBase.time_lower_bound`` of the two-dof arm for rows of A (n, 4) or
    (1, 4) against rows of B (m, 4) or (1, 4): one compiled loop instead of some thirty
    small numpy operations (about 0.35 ms per standalone steering call, which asks for the
    bound of its pair)."""
    out = np.empty(n)
    for i in range(n):
        a = A[i if A.shape[0] > 1 else 0]
        b = B[i if B.shape[0] > 1 else 0]
        t = max(_double_integrator_time(a[0], a[2], b[0], b[2], a1),
                _double_integrator_time(a[1], a[3], b[1], b[3], a2))
        t = max(t, _double_integrator_time(a[0] + a[1], a[2] + a[3], b[0] + b[1], b[2] + b[3],
                                           a12))
        out[i] = max(t - slack, 0.0)
    return out


def _rows(x, width):
    """x as a C-contiguous float (rows, width) array; ParameterError when its rows cannot be
    states of that size."""
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(x, dtype=float)))
    if a.ndim != 2 or a.shape[1] != width:
        raise ParameterError(f"states of size {width} expected, got shape {np.shape(x)}")
    return a


def _broadcast_rows(A, B):
    """The number of rows A and B broadcast to (numpy's rule); ParameterError if they do not."""
    if A.shape[0] != B.shape[0] and 1 not in (A.shape[0], B.shape[0]):
        raise ParameterError(f"{A.shape[0]} start rows do not broadcast against "
                             f"{B.shape[0]} goal rows")
    return 0 if 0 in (A.shape[0], B.shape[0]) else max(A.shape[0], B.shape[0])


def double_integrator_min_time(x_from, X_to, accel):
    """Minimum time of a double integrator with |acceleration| <= accel, vectorized.

    ``x_from`` and ``X_to`` are states (2,) or stacks (m, 2) that broadcast
    against each other; returns (m,) times (thesis eq. 4.22-4.27, both
    sequences).  Any one-dof arm whose acceleration never exceeds ``accel``
    in magnitude needs at least this long, so it is an admissible lower bound
    for pruning in the planner.
    """
    A, B = _rows(x_from, 2), _rows(X_to, 2)
    return _double_integrator_times(A, B, float(accel), _broadcast_rows(A, B))


#: The two-dof time bound is lowered by this much [s]: a steering answer ends within the
#: goal tolerance of its target, not on it.
BOUND_SLACK = 1e-4


_ACCELERATION_BOUNDS = {}  # (arm parameters, grid) -> bounds: computed once per arm


def two_dof_acceleration_bounds(arm, fast, grid: int = 4001) -> np.ndarray:
    """Largest |acceleration| of q1, q2 and q1 + q2 [rad/s^2] of the two-dof arm.

    Over the joint limits (q2 on a grid, plus 1 % for the grid's gaps), every
    torque within the motor limits, Coulomb and viscous friction at the
    largest motor-axis speed, the largest spring torque over q1, and the
    Coriolis terms at the corners of the arm's velocity bounds (their
    extremes): each term's largest contribution is added, so the sum bounds
    every combination.  It holds while the speeds stay within the velocity
    bounds (+-15 / +-20 rad/s for ra2); ``tests/test_lower_bound.py`` checks
    the resulting time bound on random reachable pairs.  The grid takes about
    0.17 s: it is computed once per set of arm parameters (every steering
    function of that arm shares it).
    """
    key = (arm.params, grid)
    if key not in _ACCELERATION_BOUNDS:
        _ACCELERATION_BOUNDS[key] = _two_dof_acceleration_bounds(arm, fast, grid)
    return _ACCELERATION_BOUNDS[key].copy()


def _two_dof_acceleration_bounds(arm, fast, grid):
    from ..arms.fast import bias_term, mass_matrix, motor_jacobian
    from ..arms.fast.layout import gravity_bound
    P = fast.P
    gravity = gravity_bound(P)
    J = motor_jacobian(P)
    vmax = np.maximum(np.abs(arm.velocity_lower), np.abs(arm.velocity_upper))
    ymax = np.abs(J) @ vmax
    axis = np.asarray(arm.torque_limits) + np.asarray(arm.coulomb) \
        + np.asarray(arm.viscous) * ymax
    lo, hi = arm.angle_span
    q1 = np.linspace(lo[0], hi[0], 2001)
    ts = 1.001 * max(abs(fast.spring_torque(t)) for t in q1)
    S = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])  # q1, q2, q1 + q2
    best = np.zeros(3)
    for q2 in np.linspace(lo[1], hi[1], grid):
        q = np.array([0.0, q2])
        Mi = S @ np.linalg.inv(mass_matrix(q, P))
        acc = np.abs(Mi @ J.T) @ axis + np.abs(Mi[:, 0]) * ts + np.abs(Mi) @ gravity
        cor = np.zeros(3)
        for s0 in (-1.0, 1.0):
            for s1 in (-1.0, 1.0):
                c = bias_term(q, np.array([s0 * vmax[0], s1 * vmax[1]]), P)
                cor = np.maximum(cor, np.abs(Mi @ c))
        best = np.maximum(best, acc + cor)
    return 1.01 * best


def max_acceleration(arm, fast):
    """Bound on |acceleration| within the joint limits [rad/s^2]: a float for a one-dof
    arm; for the two-dof arm an array of three, for q1, q2 (relative) and q1 + q2 (the
    absolute angle of link 2), see ``two_dof_acceleration_bounds``."""
    if arm.ndof == 2:
        return two_dof_acceleration_bounds(arm, fast)
    if arm.ndof != 1:
        return float("inf")
    th = np.linspace(*(b[0] for b in arm.angle_span), 2001)
    ts = max(abs(fast.spring_torque(t)) for t in th)
    w = 4.0 * float(np.max(np.abs([arm.velocity_lower, arm.velocity_upper])))
    torque = arm.torque_limits[0] + ts * 1.001 + arm.coulomb[0] + arm.viscous[0] * w
    return float(torque / arm.mass_matrix([0.0])[0, 0])


class SteeringBase:
    """Validation and result assembly shared by every steering function.

    Subclasses implement ``_steer`` on validated float arrays.
    ``exact_connections`` says whether an edge ends exactly on its target
    state (analytic steering) or within the goal tolerance (numerical), in
    which case a planner re-applies the controls of child edges after a
    rewire (thesis 5.5.2).
    """

    name = "base"
    exact_connections = False

    def __init__(self, arm: ArmModel, goal_tolerance: float = GOAL_TOLERANCE,
                 h_max: float = H_MAX, check_bounds: bool = True):
        self.arm = arm
        self.fast = FastArm(arm.params)
        self.goal_tolerance = float(goal_tolerance)
        self.h_max = min(float(h_max), stiffness_step(arm, self.fast))
        self.check_bounds = check_bounds
        self.max_acceleration = self._max_acceleration()

    def _max_acceleration(self):
        """``max_acceleration`` of this steering's arm."""
        return max_acceleration(self.arm, self.fast)

    def time_lower_bound(self, x_from, X_to) -> np.ndarray:
        """Admissible lower bound on the steering time between states (rows broadcast).

        One dof: the double integrator with the arm's largest acceleration.  Two
        dof: the largest of the double-integrator times of q1, q2 and q1 + q2,
        each with its largest acceleration over the joint limits and the arm's
        velocity bounds (``two_dof_acceleration_bounds``), less
        ``BOUND_SLACK`` for the goal tolerance.
        """
        if self.arm.ndof == 1:
            return double_integrator_min_time(x_from, X_to, self.max_acceleration)
        if self.arm.ndof != 2:
            return np.zeros(max(len(np.atleast_2d(x_from)), len(np.atleast_2d(X_to))))
        A, B = _rows(x_from, 4), _rows(X_to, 4)
        a1, a2, a12 = (float(a) for a in self.max_acceleration)
        return _two_dof_time_bounds(A, B, a1, a2, a12, BOUND_SLACK, _broadcast_rows(A, B))

    def estimate(self, x_from, x_to) -> float:
        """A cheap estimate of the steering time; the default is the admissible bound."""
        return float(self.time_lower_bound(x_from, np.atleast_2d(x_to))[0])

    def prescreen(self, x_from, X_to, max_durations=None) -> int:
        """Prepare several calls from ``x_from`` at once (the planner's batched rewiring):
        nothing to prepare by default (0 pairs); see the two-dof bang-bang steering."""
        return 0

    def clear_prescreen(self) -> None:
        """Forget what ``prescreen`` prepared (nothing by default)."""

    def propagate(self, x_from, torques, durations, with_states: bool = False):
        """Re-apply an edge's controls from another start: (end state, q_min, q_max[, states]).

        Raises ParameterError for durations that are negative or not finite, or
        torques that are not finite.
        """
        tq = np.asarray(torques, dtype=float)
        du = np.asarray(durations, dtype=float)
        if not np.all(np.isfinite(du)) or np.any(du < 0):
            raise ParameterError(f"segment durations must be finite and >= 0, got {du.tolist()}")
        if not np.all(np.isfinite(tq)):
            raise ParameterError(f"torques must be finite, got {tq.tolist()}")
        r = self.simulate(x_from, tq, du, record=with_states)
        lo, hi = np.atleast_1d(r.qmin), np.atleast_1d(r.qmax)
        if with_states:
            return r.xf, lo, hi, r.states
        return r.xf, lo, hi

    #: Whether ``__call__`` takes ``max_duration`` (give up on trajectories longer than it).
    accepts_budget = False

    def __call__(self, x_from, x_to, max_duration=None) -> SteerResult:
        """Steer from ``x_from`` to ``x_to``; raises InvalidStateError on bad input.

        ``max_duration`` [s], for steering functions with ``accepts_budget``:
        a trajectory longer than it is of no use to the caller, and the
        steering may stop early and report none (``info["beyond_budget"]``).
        """
        a, b = self._checked_pair(x_from, x_to)
        if max_duration is not None and self.accepts_budget:
            return self._steer(a, b, max_duration=float(max_duration))
        return self._steer(a, b)

    steer = __call__

    def _checked_pair(self, x_from, x_to):
        """The start and goal as float arrays, checked (InvalidStateError) when
        ``check_bounds``."""
        if self.check_bounds:
            return (self.arm.check_state(x_from, "start state"),
                    self.arm.check_state(x_to, "goal state"))
        return (np.asarray(x_from, dtype=float).reshape(-1),
                np.asarray(x_to, dtype=float).reshape(-1))

    def _steer(self, x_from, x_to) -> SteerResult:  # pragma: no cover - abstract
        raise NotImplementedError

    # ------------------------------------------------------------------ helpers
    def simulate(self, x_from, torques, durations, record=False, smooth_end=False):
        """Compiled integration: (end state, d end / d durations, q_min, q_max, t, x)."""
        return self.fast.simulate(x_from, torques, durations, h_max=self.h_max, record=record,
                                  smooth_end=smooth_end)

    def limits_ok(self, qmin, qmax) -> bool:
        tol = 1e-9
        return bool(np.all(np.atleast_1d(qmin) >= self.arm.joint_lower - tol)
                    and np.all(np.atleast_1d(qmax) <= self.arm.joint_upper + tol))

    def speed_check(self, x_from, torques, durations):
        """(whether the motion stays within the arm's velocity limits (its top speeds) on
        the compiled integrator's samples, that recorded simulation): the simulation is the
        one ``make_result`` takes as ``sim``."""
        r = self.simulate(x_from, torques, durations, record=True)
        return self.arm.within_velocity_limits(r.states), r

    def make_result(self, x_from, x_to, torques, durations, info, sim=None) -> SteerResult:
        """A SUCCESS result with states sampled by the compiled integrator.

        ``sim``: the recorded simulation of exactly these controls from ``x_from`` at
        ``h_max`` without end smoothing (``simulate`` with ``record=True``; a steering
        that checked its answer that way already), used instead of simulating again.
        """
        torques = np.asarray(torques, dtype=float).reshape(len(durations), -1)
        r = sim if sim is not None else self.simulate(x_from, torques, durations, record=True)
        xf, t, xs = r.xf, r.times, r.states
        segs = [(torques[i].copy(), float(d)) for i, d in enumerate(durations)]
        info = dict(info)
        # the integrator's segment end states (the same steps as simulating each prefix)
        info["switch_states"] = [x.tolist() for x in r.segment_ends[:-1]]
        info["switch_times"] = np.cumsum(durations)[:-1].tolist()
        return SteerResult(SteerStatus.SUCCESS, float(np.sum(durations)), segs, t, xs, xf,
                           goal_distance(xf, x_to), x_from, x_to, info)
