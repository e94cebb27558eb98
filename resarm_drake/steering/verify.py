"""Re-simulate a steering result independently and say whether it holds."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..arms.simulate import Simulation, resimulate
from .common import GOAL_TOLERANCE, goal_distance

#: The re-simulation's largest DOP853 step without obstacles [s] (fast), and its step with
#: obstacles and in the confirmation of a failing verdict [s]: a friction event that only
#: grazes (an axis's speed touching zero and leaving it again within one step) can be
#: stepped over at the longer step, and the re-simulated end then misses a goal that the
#: path does reach.  The export (``resarm_drake.export``) re-simulates at the fine step.
RESIM_STEP = 0.01
RESIM_STEP_FINE = 1e-3


@dataclass(frozen=True)
class Verification:
    """The independent re-simulation's verdict on a path (``check_segments``, ``verify``).

    ``verified``: the re-simulated end lies within ``tolerance`` of the goal, the
    joint limits and the velocity limits hold and, with obstacles, nothing collides.  ``simulation`` is
    the re-simulation itself (None when it failed or was dropped to keep the
    verdict small, ``without_simulation``); ``to_json`` is the one JSON
    form, the verdict without the simulation.
    """

    verified: bool
    tolerance: float | None
    resim_goal_error: float
    within_joint_limits: bool
    collision_free: bool
    #: with obstacles: the smallest clearance at the samples [m] (closed form, or Drake's
    #: signed distance where that is smaller)
    min_clearance_m: float | None = None
    error: str | None = None  # why nothing could be verified
    resim_vs_steering: float | None = None  # verify(): re-simulated end vs the steering's own
    max_step: float | None = None  # the re-simulation's largest step [s]
    #: with obstacles: a lower bound on the clearance everywhere between the samples [m]
    certified_clearance_m: float | None = None
    #: every re-simulated joint speed within the arm's velocity limits
    within_velocity_limits: bool = True
    peak_speeds: list | None = None  # the largest |speed| of each joint [rad/s]
    simulation: Simulation | None = field(default=None, repr=False, compare=False)

    #: The keys of ``to_json``, in order.
    JSON_KEYS = ("verified", "resim_goal_error", "within_joint_limits", "within_velocity_limits",
                 "peak_speeds", "collision_free", "min_clearance_m", "certified_clearance_m",
                 "tolerance", "max_step")

    @classmethod
    def failed(cls, reason: str, tolerance: float | None = None) -> Verification:
        """Nothing verified: no path, or the reference integration gave up."""
        return cls(False, tolerance, float("inf"), False, False, None, reason,
                   within_velocity_limits=False)

    def without_simulation(self) -> Verification:
        return replace(self, simulation=None)

    @property
    def final_state(self):
        """The re-simulated end state (None without a simulation)."""
        return None if self.simulation is None else self.simulation.final_state

    def to_json(self) -> dict:
        """The verdict as JSON: ``JSON_KEYS`` (and ``error`` when set)."""
        out = {k: getattr(self, k) for k in self.JSON_KEYS}
        if self.error is not None:
            out["error"] = self.error
        return out


def check_segments(arm, x_from, x_to, segments, tolerance: float = GOAL_TOLERANCE,
                   obstacles=None) -> Verification:
    """Re-simulate ``segments`` from ``x_from`` (DOP853 on the plant) and judge them against ``x_to``.

    The re-simulation takes steps of at most ``RESIM_STEP`` (10 ms); with
    obstacles, of at most ``RESIM_STEP_FINE`` (1 ms), and the clearance is certified
    between the samples (``certified_clearance``: closed form, with Drake's SceneGraph
    as a second check).
    A path that the 10 ms re-simulation finds off the goal or beyond a joint limit is
    re-simulated at 1 ms before that verdict is given (a grazing friction event can fall
    between two 10 ms steps); one whose speeds its 10 ms samples do not prove within the
    velocity limits, at 1 ms with its dense output (``certified_within_velocity_limits``).
    """
    dense = bool(obstacles)
    for step in (RESIM_STEP_FINE,) if obstacles else (RESIM_STEP, RESIM_STEP_FINE):
        try:
            sim = resimulate(arm, x_from, segments, max_step=step, dense=dense)
        except RuntimeError as exc:  # the reference integration gave up: nothing is verified
            return Verification.failed(f"re-simulation failed: {exc}", tolerance)
        err = goal_distance(sim.final_state, x_to)
        if step == RESIM_STEP and len(_speeds_unproved(arm, sim)[0]):
            # a speed near its limit is judged on the fine samples and their dense output
            # (between 10 ms samples the bound on a speed's rise is ten times as loose)
            dense = True
            continue
        within = arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
        if within:  # the samples are within: so is every instant between them?
            within, sim = certified_within_joint_limits(arm, sim, segments)
        speeds, sim = certified_within_velocity_limits(arm, sim, segments)
        if err <= tolerance and within and speeds:
            break
    free = True
    clearance = certified = None
    if obstacles:
        clearance, certified = certified_clearance(arm, sim, segments, obstacles)
        free = bool(certified >= 0.0)
    return Verification(bool(err <= tolerance and within and free and speeds), tolerance, err,
                        bool(within), free, clearance, max_step=step, simulation=sim,
                        certified_clearance_m=certified, within_velocity_limits=bool(speeds),
                        peak_speeds=np.max(np.abs(sim.states[:, arm.ndof:]), axis=0).tolist())


#: Sub-steps into which an interval between two samples is sampled again where the bound
#: between its samples does not prove it clear, and how often that is repeated.
REFINE = 16
REFINE_DEPTH = 2
#: Intervals whose bound falls more than this below the smallest sampled clearance [m] are
#: refined: a close pass is certified near its true clearance, not only as clear.
REFINE_SLACK = 2.5e-4
#: Of many obstacles, Drake's second check of the clearance takes those within this much [m]
#: of the exact clearance's smallest value along the path (``certified_clearance``).
DRAKE_NEAR_M = 0.05


def _link_speed_bounds(arm, states, dt, accel):
    """The largest |speed| of each link's absolute angle over an interval of length ``dt``
    whose end states are ``states`` (2, 2n): the larger end speed plus the largest
    acceleration times half the interval (the speed cannot rise faster from either end)."""
    w = np.abs(states[:, arm.ndof:])
    if arm.ndof == 2:
        w_abs = np.column_stack([w[:, 0], np.abs(states[:, 2] + states[:, 3])])
        a_abs = np.array([accel[0], accel[2]])
    else:
        w_abs, a_abs = w, np.atleast_1d(accel)[:1]
    return np.max(w_abs, axis=0) + 0.5 * dt * a_abs


def acceleration_bounds(arm) -> np.ndarray:
    """Bounds on |acceleration| over the joint and velocity limits at any admissible torque
    [rad/s^2]: (q1,) for a one-dof arm, the steering's
    ``max_acceleration`` plus 1 %; (q1, q2, q1 + q2) for
    the two-dof arm (``two_dof_acceleration_bounds``)."""
    from ..arms.fast import FastArm
    from .common import max_acceleration
    bound = max_acceleration(arm, FastArm(arm.params))
    return bound if arm.ndof == 2 else np.array([1.01 * bound])


#: A joint limit is certified between two samples down to steps this many times shorter
#: (10 ms / 16^4: the bound's slack A dt^2 / 8 is then below 1e-11 rad, under the limits'
#: tolerance of 1e-9 rad).
JOINT_REFINE_DEPTH = 4


def certified_within_joint_limits(arm, sim, segments, tol: float = 1e-9):
    """(whether every joint stays within its limits at every instant, the simulation).

    The samples alone can miss a joint's turn between two of them.  Where its
    acceleration is bounded by A (``acceleration_bounds``), a joint lies at most
    A dt^2 / 8 above the higher of two samples dt apart (and below the lower): that
    proves most intervals at once.  One it cannot prove is sampled again from the
    integrator's dense output (DOP853's own interpolant) in ``REFINE`` sub-steps, up to
    ``JOINT_REFINE_DEPTH`` times; a sample beyond a limit, or an interval still
    unproved at that depth, fails.  A ``sim`` without its dense output is integrated
    again with it when some interval needs it (and returned)."""
    n = arm.ndof
    A = np.asarray(acceleration_bounds(arm), dtype=float)[:n]
    lo = np.asarray(arm.joint_lower, dtype=float) - tol
    hi = np.asarray(arm.joint_upper, dtype=float) + tol

    def unproved(times, states):
        q = states[:, :n]
        slack = A[None, :] * np.diff(times)[:, None] ** 2 / 8.0
        top = np.maximum(q[:-1], q[1:]) + slack
        bottom = np.minimum(q[:-1], q[1:]) - slack
        return np.nonzero(np.any((top > hi) | (bottom < lo), axis=1))[0]

    def proved(times, states, depth):
        if not arm.within_joint_limits(states[:, :n], tol):
            return False
        for i in unproved(times, states):
            if depth >= JOINT_REFINE_DEPTH:
                return False
            sub_t, sub_x = sim.states_between(float(times[i]), float(times[i + 1]), REFINE)
            if not proved(sub_t, sub_x, depth + 1):
                return False
        return True

    if not np.all(np.isfinite(A)):  # no bound on this arm's accelerations: the samples' verdict
        return arm.within_joint_limits(sim.states[:, :n], tol), sim
    if not len(unproved(sim.times, sim.states)):
        return True, sim
    if sim.pieces is None:  # the same integration with its dense output
        sim = resimulate(arm, sim.states[0], segments, max_step=sim.max_step, dense=True)
    return proved(sim.times, sim.states, 0), sim


def _interpolant_coefficients(interp, j) -> np.ndarray:
    """Component ``j`` of one DOP853 step's dense output as the coefficients (lowest degree
    first) of a polynomial in the step's local time x in [0, 1] (scipy's
    ``Dop853DenseOutput``: y_old + F nested in x and 1 - x), in plain arrays: numpy's
    ``Polynomial`` objects cost milliseconds each, and a motion held at a top speed asks
    for thousands."""
    c = np.zeros(len(interp.F) + 1)
    for i, f in enumerate(reversed(interp.F)):
        c[0] += float(f[j])
        shifted = np.r_[0.0, c[:-1]]  # times x
        c = shifted if i % 2 == 0 else c - shifted  # times x, or times 1 - x
    c[0] += float(interp.y_old[j])
    return c


def dense_extremes(sim, t0: float, t1: float, j: int) -> tuple[float, float]:
    """(smallest, largest) value of state component ``j`` over [t0, t1] on the
    integration's continuous extension (its dense output, ``Simulation.pieces``): each
    DOP853 step's interpolant is a polynomial of degree 7, whose extremes over the part of
    the step within [t0, t1] lie at its ends or at real roots of its derivative."""
    from numpy.polynomial import polynomial as P
    from scipy.integrate._ivp.rk import Dop853DenseOutput
    lo, hi = math.inf, -math.inf
    for a, b, sol in sim.pieces:
        if b < t0 or a > t1:
            continue
        # the steps that overlap [t0, t1] (``sol.ts``: the steps' ends, in time's order)
        first, last = 0, len(sol.interpolants)
        if sol.ascending:
            first = max(int(np.searchsorted(sol.ts, t0, side="right")) - 2, 0)
            last = int(np.searchsorted(sol.ts, t1, side="left")) + 1
        for interp in sol.interpolants[first:last]:
            ta, tb = sorted((interp.t_old, interp.t))
            if tb < t0 or ta > t1 or interp.h == 0.0:
                continue
            if not isinstance(interp, Dop853DenseOutput):
                raise ValueError("the re-simulation's dense output is not DOP853's")
            c = _interpolant_coefficients(interp, j)
            xa, xb = sorted(((max(ta, t0, a) - interp.t_old) / interp.h,
                             (min(tb, t1, b) - interp.t_old) / interp.h))
            d = np.trim_zeros(P.polyder(c), "b")
            roots = P.polyroots(d) if len(d) > 1 else np.empty(0)
            xs = [xa, xb] + [float(r.real) for r in roots
                             if abs(r.imag) < 1e-12 and xa < r.real < xb]
            v = P.polyval(np.array(xs), c)
            lo, hi = min(lo, float(v.min())), max(hi, float(v.max()))
    return lo, hi


def certified_within_velocity_limits(arm, sim, segments, tol: float = 1e-9):
    """(whether every joint speed stays within the velocity limits at every instant, the
    simulation).

    A speed can peak between two samples (where its acceleration changes sign).  With
    |acceleration| at most A (``acceleration_bounds``) it lies at most A dt / 2 above the
    higher of two samples dt apart: that proves the intervals far from a limit.  On one it
    does not prove (a motion held at its top speed, a peak near it), the speed's exact
    extremes over the integration's continuous extension decide (``dense_extremes``).  A
    ``sim`` without its dense output is integrated again with it when some interval needs
    it (and returned)."""
    n = arm.ndof
    if not arm.within_velocity_limits(sim.states, tol):
        return False, sim
    open_, unproved = _speeds_unproved(arm, sim, tol)
    if not len(open_):
        return True, sim
    if sim.pieces is None:  # the same integration with its dense output
        sim = resimulate(arm, sim.states[0], segments, max_step=sim.max_step, dense=True)
        return certified_within_velocity_limits(arm, sim, segments, tol)
    lo = np.asarray(arm.velocity_lower, dtype=float) - tol
    hi = np.asarray(arm.velocity_upper, dtype=float) + tol
    for i in open_:
        for j in np.nonzero(unproved[i])[0]:
            vmin, vmax = dense_extremes(sim, float(sim.times[i]), float(sim.times[i + 1]),
                                        n + int(j))
            if vmax > hi[j] or vmin < lo[j]:
                return False, sim
    return True, sim


def _speeds_unproved(arm, sim, tol: float = 1e-9):
    """(indices of the intervals between samples where the acceleration bound does not
    prove every speed within its limits, per interval and joint whether it does not)."""
    n = arm.ndof
    lo = np.asarray(arm.velocity_lower, dtype=float) - tol
    hi = np.asarray(arm.velocity_upper, dtype=float) + tol
    A = np.asarray(acceleration_bounds(arm), dtype=float)[:n]
    v = sim.states[:, n:]
    slack = (A[None, :] if np.all(np.isfinite(A)) else np.inf) * np.diff(sim.times)[:, None] / 2
    unproved = (np.maximum(v[:-1], v[1:]) + slack > hi) | (np.minimum(v[:-1], v[1:]) - slack < lo)
    return np.nonzero(np.any(unproved, axis=1))[0], unproved


def certified_clearance(arm, sim, segments, obstacles):
    """(smallest sampled clearance, a certified lower bound on the clearance everywhere) [m].

    The clearance is exact, in closed form (``
    FastCollisionChecker``: the links as the arm file gives them, capsules of their length
    and radius, against each obstacle grown by the safety margin); Drake's signed distance
    on the URDF's geometry (``DrakeCollisionChecker``) is a
    second check that may only lower both numbers.  Between two samples the clearance can
    fall no faster than the fastest point of the links moves (it is the smallest distance
    of those points to an obstacle, so its rate is bounded by their speed), which is at
    most sum_k L_k |omega_k| over the links' absolute angles, with the speeds bounded over
    the interval by ``_link_speed_bounds``: the clearance there is at least
    (c_i + c_{i+1} - v dt) / 2.  Where that does not prove an interval clear (or falls
    more than ``REFINE_SLACK`` below the smallest sampled clearance), the interval
    is sampled again from the integrator's dense output (DOP853's own interpolant, as
    accurate as its steps) in enough sub-steps, from ``REFINE`` to
    REFINE ** REFINE_DEPTH, that the bound loses a quarter of its clearance, and again
    where that is not enough, up to ``REFINE_DEPTH`` times.  A ``sim`` without its
    dense output is integrated again with it.
    """
    from ..collision import DrakeCollisionChecker, FastCollisionChecker, Obstacle, near_obstacles
    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    exact = FastCollisionChecker(arm, obstacles)
    n = arm.ndof
    accel = acceleration_bounds(arm)
    L = np.array([link.length for link in arm.params.links])
    if sim.pieces is None:  # the samples alone: the same integration with its dense output
        sim = resimulate(arm, sim.states[0], segments, max_step=sim.max_step, dense=True)

    def bound(times, states, depth, c=None):
        c = exact.clearance(states) if c is None else c
        low = float(c.min())
        for i in range(len(times) - 1):
            dt = float(times[i + 1] - times[i])
            if dt <= 0.0 or min(c[i], c[i + 1]) < 0.0:
                continue
            v = float(L @ _link_speed_bounds(arm, states[i:i + 2], dt, accel))
            lower = 0.5 * (c[i] + c[i + 1] - v * dt)
            # refined where the bound does not prove the interval clear, or falls more than
            # REFINE_SLACK below the smallest sampled clearance (the certified number then
            # lies within that of the true one)
            if (lower < 0.0 or lower < target) and depth < REFINE_DEPTH:
                # as many sub-steps as make the bound's loss (v dt' / 2) a quarter of the
                # interval's clearance: one refinement where 16 x 16 would take 17
                c_end = max(min(c[i], c[i + 1]), 1e-9)
                k = int(np.clip(np.ceil(2.0 * v * dt / c_end), REFINE, REFINE ** REFINE_DEPTH))
                sub_t, sub_x = sim.states_between(float(times[i]), float(times[i + 1]), k)
                lower = bound(sub_t, sub_x, depth + 1)
            low = min(low, lower)
        return low

    c0 = exact.clearance(sim.states)
    target = float(c0.min()) - REFINE_SLACK
    # of many obstacles, those the exact clearance finds within DRAKE_NEAR_M of its smallest
    # value: Drake's geometry is the arm file's (checked at load), so a farther one cannot
    # lower it, and a scene graph of a thousand obstacles costs seconds to build
    drake = DrakeCollisionChecker(arm, near_obstacles(arm, obstacles, sim.states,
                                                      within=float(c0.min()) + DRAKE_NEAR_M))
    # only pairs nearer than the exact clearance can lower it: Drake's broad phase skips the
    # rest (inf where no pair is nearer)
    on_drake = min(drake.distance(x[:n], max_distance=float(c))
                   for x, c in zip(sim.states, c0))
    return min(float(c0.min()), on_drake), min(bound(sim.times, sim.states, 0, c0), on_drake)


def verify(arm, result, tolerance: float = GOAL_TOLERANCE, check=None) -> Verification:
    """Re-simulate ``result.segments`` from ``result.x_from`` (DOP853 on the plant).

    As ``check_segments``, with ``resim_vs_steering``: the distance between
    the re-simulated end state and the steering's own.  ``check``: that verification,
    made already with its simulation at this tolerance (e.g. by the polish that found the
    segments); only ``resim_vs_steering`` is added to it.
    """
    if not result.segments:
        return Verification.failed("no trajectory", tolerance)
    out = check if check is not None and check.simulation is not None \
        and check.tolerance == tolerance \
        else check_segments(arm, result.x_from, result.x_to, result.segments, tolerance)
    if out.simulation is None:
        return out
    return replace(out, resim_vs_steering=goal_distance(out.simulation.final_state,
                                                        result.final_state))
