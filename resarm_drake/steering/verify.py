"""Re-simulate a steering result independently and say whether it holds."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..arms.simulate import Simulation, resimulate
from .common import GOAL_TOLERANCE, goal_distance

#: The re-simulation's largest DOP853 step without obstacles [s] (fast), and its step with
#: obstacles and in the confirmation of a failing verdict [s]: a friction event that only
#: grazes (an axis's speed touching zero and leaving it again within one step) can be
#: stepped over at the longer step, and the re-simulated end then misses a goal that the
#: path does reach.  The export (:mod:`resarm_drake.export`) re-simulates at the fine step.
RESIM_STEP = 0.01
RESIM_STEP_FINE = 1e-3


@dataclass(frozen=True)
class Verification:
    """The independent re-simulation's verdict on a path (:func:`check_segments`, :func:`verify`).

    ``verified``: the re-simulated end lies within ``tolerance`` of the goal, the
    joint limits and the velocity limits hold and, with obstacles, nothing collides.  ``simulation`` is
    the re-simulation itself (None when it failed or was dropped to keep the
    verdict small, :meth:`without_simulation`); :meth:`to_json` is the one JSON
    form, the verdict without the simulation.
    """

    verified: bool
    tolerance: float | None
    resim_goal_error: float
    within_joint_limits: bool
    collision_free: bool
    min_clearance_m: float | None = None  # with obstacles: Drake's smallest signed distance [m]
    error: str | None = None  # why nothing could be verified
    resim_vs_steering: float | None = None  # verify(): re-simulated end vs the steering's own
    max_step: float | None = None  # the re-simulation's largest step [s]
    #: with obstacles: a lower bound on the clearance everywhere between the samples [m]
    certified_clearance_m: float | None = None
    #: every re-simulated joint speed within the arm's velocity limits
    within_velocity_limits: bool = True
    peak_speeds: list | None = None  # the largest |speed| of each joint [rad/s]
    simulation: Simulation | None = field(default=None, repr=False, compare=False)

    #: The keys of :meth:`to_json`, in order.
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
        """The verdict as JSON: :data:`JSON_KEYS` (and ``error`` when set)."""
        out = {k: getattr(self, k) for k in self.JSON_KEYS}
        if self.error is not None:
            out["error"] = self.error
        return out


def check_segments(arm, x_from, x_to, segments, tolerance: float = GOAL_TOLERANCE,
                   obstacles=None) -> Verification:
    """Re-simulate ``segments`` from ``x_from`` (DOP853 on the plant) and judge them against ``x_to``.

    The re-simulation takes steps of at most :data:`RESIM_STEP` (10 ms); with
    obstacles, of at most :data:`RESIM_STEP_FINE` (1 ms), and every state is checked
    with Drake's SceneGraph (:class:`~resarm_drake.collision.DrakeCollisionChecker`).
    A path that the 10 ms re-simulation finds off the goal or beyond a joint limit is
    re-simulated at 1 ms before that verdict is given (a grazing friction event can fall
    between two 10 ms steps).
    """
    for step in (RESIM_STEP_FINE,) if obstacles else (RESIM_STEP, RESIM_STEP_FINE):
        try:
            sim = resimulate(arm, x_from, segments, max_step=step)
        except RuntimeError as exc:  # the reference integration gave up: nothing is verified
            return Verification.failed(f"re-simulation failed: {exc}", tolerance)
        err = goal_distance(sim.final_state, x_to)
        within = arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
        speeds = arm.within_velocity_limits(sim.states)
        # a speed near its limit is judged on the fine samples: between 10 ms samples it
        # can rise above them by more than between 1 ms ones (about 3e-4 rad/s on ra1)
        near = _near_speed_limit(arm, sim.states)
        if err <= tolerance and within and speeds and not (near and step == RESIM_STEP):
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


#: A sampled speed within this share of its limit is judged on 1 ms samples.
SPEED_NEAR = 0.95


def _near_speed_limit(arm, states) -> bool:
    v = np.asarray(states)[:, arm.ndof:]
    return bool(np.any(v >= SPEED_NEAR * arm.velocity_upper)
                or np.any(v <= SPEED_NEAR * arm.velocity_lower))


#: Sub-steps into which an interval between two samples is re-simulated where the bound
#: between its samples does not prove it clear, and how often that is repeated.
REFINE = 16
REFINE_DEPTH = 2


def _curvature_bound(arm, states, accel, obstacles) -> float:
    """A bound M on |c''| of every point's distance to every obstacle centre over an interval
    whose end states are ``states`` (2, 2n): |p''| + |p'|^2 / f with f at least the grown
    radius, the speeds at most the larger end speed plus half the largest acceleration times
    the interval... (the caller adds that), the accelerations at most ``accel``."""
    L = np.array([link.length for link in arm.params.links])
    w = np.max(np.abs(states[:, arm.ndof:]), axis=0)  # joint speeds [rad/s]
    if arm.ndof == 2:
        w_abs = np.array([w[0], w[0] + w[1]])  # link 1's and link 2's absolute angle
        a_abs = np.array([accel[0], accel[2]])
    else:
        w_abs, a_abs = w, np.atleast_1d(accel)
    v_point = float(L @ w_abs)
    a_point = float(L @ (a_abs + w_abs ** 2))
    f_min = min(o.r for o in obstacles) + _margin()
    return a_point + v_point ** 2 / f_min


def _margin():
    from ..collision import SAFETY_MARGIN
    return SAFETY_MARGIN


def certified_clearance(arm, sim, segments, obstacles):
    """(smallest sampled clearance, a certified lower bound on the clearance everywhere) [m].

    Drake's signed distance at every re-simulated state, and between two samples at most
    ``M dt^2 / 8`` below their linear interpolation (M: :func:`_curvature_bound`, a bound on
    the second derivative of every point's distance, from the largest accelerations of
    :func:`~resarm_drake.steering.common.two_dof_acceleration_bounds`).  Where that bound
    does not prove an interval clear, the interval is re-simulated in :data:`REFINE` steps
    (the same torques), up to :data:`REFINE_DEPTH` times.
    """
    from ..arms.fast import FastArm
    from ..collision import DrakeCollisionChecker, Obstacle
    from .common import two_dof_acceleration_bounds
    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    drake = DrakeCollisionChecker(arm, obstacles)
    n = arm.ndof
    if n == 2:
        accel = two_dof_acceleration_bounds(arm, FastArm(arm.params))
    else:
        accel = np.array([np.inf])
    edges = np.cumsum([float(d) for _t, d in segments])
    torques = [np.atleast_1d(np.asarray(t, dtype=float)) for t, _d in segments]

    def torque_at(t):
        k = min(int(np.searchsorted(edges, t + 1e-12, side="right")), len(torques) - 1)
        return torques[k]

    def bound(times, states, depth):
        c = np.array([drake.distance(x[:n]) for x in states])
        low = float(c.min())
        for i in range(len(times) - 1):
            dt = float(times[i + 1] - times[i])
            if dt <= 0.0 or min(c[i], c[i + 1]) < 0.0:
                continue
            ends = states[i:i + 2].copy()
            ends[:, n:] = np.abs(ends[:, n:]) + 0.5 * dt * accel[:n]
            slack = _curvature_bound(arm, ends, accel, obstacles) * dt * dt / 8.0
            lower = min(c[i], c[i + 1]) - slack
            if lower < 0.0 and depth < REFINE_DEPTH:
                sub = resimulate(arm, states[i], [(torque_at(float(times[i])), dt)],
                                 max_step=dt / REFINE)
                lower = bound(sub.times, sub.states, depth + 1)
            low = min(low, lower)
        return low

    sampled = float(min(drake.distance(x[:n]) for x in sim.states))
    return sampled, bound(sim.times, sim.states, 0)


def verify(arm, result, tolerance: float = GOAL_TOLERANCE) -> Verification:
    """Re-simulate ``result.segments`` from ``result.x_from`` (DOP853 on the plant).

    As :func:`check_segments`, with ``resim_vs_steering``: the distance between
    the re-simulated end state and the steering's own.
    """
    if not result.segments:
        return Verification.failed("no trajectory", tolerance)
    out = check_segments(arm, result.x_from, result.x_to, result.segments, tolerance)
    if out.simulation is None:
        return out
    return replace(out, resim_vs_steering=goal_distance(out.simulation.final_state,
                                                        result.final_state))
