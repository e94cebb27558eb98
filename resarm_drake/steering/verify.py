"""Re-simulate a steering result independently and say whether it holds."""

from __future__ import annotations

from ..arms.simulate import resimulate
from .common import GOAL_TOLERANCE, goal_distance


def check_segments(arm, x_from, x_to, segments, tolerance: float = GOAL_TOLERANCE,
                   obstacles=None) -> dict:
    """Re-simulate ``segments`` from ``x_from`` (DOP853 on the plant) and judge them against ``x_to``.

    Returns ``verified`` (end within ``tolerance`` of ``x_to``, joint limits
    respected and, with ``obstacles``, no collision), ``resim_goal_error``,
    ``within_joint_limits``, ``collision_free`` and the
    :class:`~resarm_drake.arms.simulate.Simulation` as ``simulation``.  With
    obstacles the re-simulation takes steps of at most 1 ms and every state is
    checked with Drake's SceneGraph (:class:`~resarm_drake.collision.DrakeCollisionChecker`).
    """
    try:
        sim = resimulate(arm, x_from, segments, max_step=1e-3 if obstacles else 0.01)
    except RuntimeError as exc:  # the reference integration gave up: nothing is verified
        return {"verified": False, "tolerance": tolerance, "resim_goal_error": float("inf"),
                "within_joint_limits": False, "collision_free": False, "min_clearance_m": None,
                "simulation": None, "error": f"re-simulation failed: {exc}"}
    err = goal_distance(sim.final_state, x_to)
    within = arm.within_joint_limits(sim.q_min) and arm.within_joint_limits(sim.q_max)
    free = True
    clearance = None
    if obstacles:
        from ..collision import DrakeCollisionChecker
        drake = DrakeCollisionChecker(arm, obstacles)
        clearance = min(drake.distance(x[:arm.ndof]) for x in sim.states)
        free = bool(clearance >= 0.0)
    return {"verified": bool(err <= tolerance and within and free), "tolerance": tolerance,
            "resim_goal_error": err, "within_joint_limits": bool(within),
            "collision_free": free, "min_clearance_m": clearance, "simulation": sim}


def verify(arm, result, tolerance: float = GOAL_TOLERANCE) -> dict:
    """Re-simulate ``result.segments`` from ``result.x_from`` (DOP853 on the plant).

    Returns a dict: ``verified`` (goal reached within ``tolerance`` and joint
    limits respected), ``resim_goal_error`` (scaled distance of the
    re-simulated end state from the goal), ``resim_vs_steering`` (distance
    between the re-simulated end state and the steering's own), the
    re-simulated ``final_state`` and the joint extrema.
    """
    if not result.segments:
        return {"verified": False, "reason": "no trajectory"}
    out = check_segments(arm, result.x_from, result.x_to, result.segments, tolerance)
    sim = out["simulation"]
    if sim is None:
        return out
    out.update({
        "resim_vs_steering": goal_distance(sim.final_state, result.final_state),
        "final_state": sim.final_state.tolist(),
        "q_min": sim.q_min.tolist(),
        "q_max": sim.q_max.tolist(),
        "friction_events": len(sim.events),
    })
    return out
