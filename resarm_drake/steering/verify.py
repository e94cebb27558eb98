"""Re-simulate a steering result independently and say whether it holds."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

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
    joint limits hold and, with obstacles, nothing collides.  ``simulation`` is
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
    simulation: Simulation | None = field(default=None, repr=False, compare=False)

    #: The keys of :meth:`to_json`, in order.
    JSON_KEYS = ("verified", "resim_goal_error", "within_joint_limits", "collision_free",
                 "min_clearance_m", "tolerance", "max_step")

    @classmethod
    def failed(cls, reason: str, tolerance: float | None = None) -> Verification:
        """Nothing verified: no path, or the reference integration gave up."""
        return cls(False, tolerance, float("inf"), False, False, None, reason)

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
        if err <= tolerance and within:
            break
    free = True
    clearance = None
    if obstacles:
        from ..collision import DrakeCollisionChecker
        drake = DrakeCollisionChecker(arm, obstacles)
        clearance = min(drake.distance(x[:arm.ndof]) for x in sim.states)
        free = bool(clearance >= 0.0)
    return Verification(bool(err <= tolerance and within and free), tolerance, err, bool(within),
                        free, clearance, max_step=step, simulation=sim)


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
