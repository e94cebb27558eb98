"""The optimal motion between two states with nothing in the way, verified: what ``resarm
optimal`` prints (``rd.optimal``).

The steering function's answer (``rd.make_steering``) is re-simulated independently on the
plant (``steering.verify``); a one-dof bang-bang answer is checked against Pontryagin's
necessary conditions; a two-dof answer is classified (push or pull) and, with
``all_optima``, every distinct local optimum the steering reached comes with it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

#: Random starts of the two-dof steering when every local optimum is asked for.
ALL_MULTISTART = 16
#: Rounds of the polish that brings a two-dof optimum within the arm's top speeds: each may
#: insert a hold where a speed limit binds (a few to become feasible, more to refine).
SPEED_LIMIT_ROUNDS = 10
#: Knots and major iterations of the collocation under the top speeds (``within_top_speeds``).
TOP_SPEED_KNOTS = 61
TOP_SPEED_ITERATIONS = 3000
#: Polish rounds of the collocation's held input: the first reaches the goal exactly on the
#: true model; a second (its holds grown) gains hundredths of a percent for seconds more.
TOP_SPEED_ROUNDS = 1


@dataclass
class OptimalResult:
    """``rd.optimal``'s answer: the steering's result, its verification and the record
    ``resarm optimal --json`` prints (``to_json()``)."""

    result: object  # SteerResult
    check: object  # Verification
    steering: str
    goal_tolerance: float
    wall_s: float  # [s] of the steering call
    local_optima: list = field(default_factory=list)  # with all_optima: each a dict
    extra: dict = field(default_factory=dict)  # motion class, conditions, certificate

    @property
    def status(self):
        return self.result.status

    @property
    def duration(self) -> float:
        return self.result.duration

    @property
    def segments(self):
        return self.result.segments

    @property
    def approximate(self) -> bool:
        """True for an approximate steering, which reports its model error instead of
        reaching the goal on the plant."""
        return "model_error" in self.result.info

    @property
    def verified(self) -> bool:
        return bool(self.check.verified)

    @property
    def success(self) -> bool:
        """A path found that the plant's re-simulation confirms (an approximate steering's
        path: found)."""
        return self.result.success and (self.verified or self.approximate)

    def to_json(self, arm) -> dict:
        r, check = self.result, self.check
        out = {
            "arm": arm.name, "steering": self.steering,
            "start": np.asarray(r.x_from).tolist(), "goal": np.asarray(r.x_to).tolist(),
            "status": r.status.value,
            "duration": None if math.isnan(r.duration) else r.duration,
            "segments": r.segments_json(),
            "final_state": None if not r.segments else r.final_state.tolist(),
            "goal_error": None if not r.segments else r.goal_error,
            "switch_times": r.info.get("switch_times", []),
            "switch_states": r.info.get("switch_states", []),
            "wall_s": self.wall_s,
            "verified": check.verified,
            "resim_final_state": None if check.final_state is None
            else check.final_state.tolist(),
            "resim_goal_error": None if check.simulation is None else check.resim_goal_error,
            "goal_tolerance": self.goal_tolerance,
        }
        out.update(self.extra)
        if self.local_optima:
            out["local_optima"] = [{k: v for k, v in o.items() if k != "_result"}
                                   for o in self.local_optima]
        return out


def two_dof_summary(result) -> dict:
    """A two-dof answer's motion class, switch structure and peak speeds."""
    from .motion import classify_motion, peak_speeds
    return {"motion": classify_motion(result.times, result.states),
            "signs": result.info.get("signs"), "switches": result.info.get("switches"),
            "peak_speeds": peak_speeds(result.states)}


def local_optima(arm, steer, start, goal, best, should_stop=lambda: False) -> list:
    """Every distinct reached candidate, re-simulated and classified, fastest first
    (``should_stop()`` is asked between two: True ends the list)."""
    from .steering.verify import verify
    out = []
    for cand in best.info.get("local_optima", []):
        if should_stop():
            break
        res = steer.candidate_result(start, goal, cand)
        check = verify(arm, res)
        entry = {"duration": res.duration, "signs": cand["signs"], "switches": cand["switches"],
                 "segments": res.segments_json(), "verified": check.verified,
                 "resim_goal_error": check.resim_goal_error, "_result": res}
        entry.update({k: v for k, v in two_dof_summary(res).items()
                      if k in ("motion", "peak_speeds")})
        out.append(entry)
    return out


def within_top_speeds(arm, steer, start, goal, should_stop=None, budget=None):
    """A two-dof arm whose top speeds (``velocity_limits``) the steering's three-switch
    answers all exceed: the minimum-time collocation under those speeds (compiled,
    ``TOP_SPEED_KNOTS`` knots, from a straight line), its input held piecewise
    constant (``polish.hold_segments``: the bang arcs at the limits, the holds inside them),
    then polished (``TOP_SPEED_ROUNDS``) on the true model (``resarm_drake.polish``: each
    segment's speed extrema bounded, a hold inserted where a speed limit binds), and where
    that fails, the unlimited optimum polished the same way.  A SteerResult (None where the
    limits are not what failed, or nothing verifies) with how it was found in
    ``info["held"]``, verified to the polish's goal tolerance (``info["goal_tolerance"]``).
    ``budget``: a ``resarm_drake.scene.Budget`` past whose deadline no polish program
    starts."""
    from .collocation import linear_guess
    from .fast_collocation import fast_collocate
    from .polish import POLISH_TOLERANCE, hold_segments, polish
    from .steering import make_steering
    stop = should_stop or (lambda: False)
    free = make_steering(arm, "bang-bang", enforce_limits=False)(start, goal)
    if not free.success or arm.within_velocity_limits(free.states):
        return None
    tries = []
    ts, xs = linear_guess(start, goal, TOP_SPEED_KNOTS)
    col = fast_collocate(arm, start, goal, ts, xs, max_iterations=TOP_SPEED_ITERATIONS)
    if col.success and not stop():
        tries.append(("collocation, holds kept", hold_segments(col.times, col.inputs,
                                                                arm.torque_limits),
                      TOP_SPEED_ROUNDS))
    tries.append(("unlimited optimum, holds inserted", free.segments, SPEED_LIMIT_ROUNDS))
    for source, segments, rounds in tries:
        if stop():
            return None
        res = polish(arm, start, goal, segments, feasible_input=False, rounds=rounds,
                     fast=steer.fast, should_stop=stop, budget=budget)
        if res.verified:
            torques = np.array([t for t, _d in res.segments])
            held = {"source": source, "unlimited_duration": free.duration,
                    "collocation_duration": col.duration if col.success else None,
                    "segments": len(res.segments), "rounds": len(res.rounds),
                    "wall_s": res.wall_s}
            # the polish's verification of the answer, its simulation kept: ``optimal``
            # reports it instead of re-simulating the same segments
            info = {"goal_tolerance": POLISH_TOLERANCE, "held": held,
                    "verification": res.check}
            return steer.make_result(start, goal, torques, [d for _t, d in res.segments], info)
    return None


def optimal(arm, start=None, goal=None, steering: str = "bang-bang", *,
            all_optima: bool = False, steer=None, should_stop=None) -> OptimalResult:
    """The steering function's optimal motion from ``start`` to ``goal`` (default: the arm's
    pick and place), verified on the plant.

    ``arm``: an ``ArmModel`` or a name or arm file; ``steering``: a name of
    ``rd.make_steering`` (or ``steer``, a steering built already); ``all_optima``: the
    two-dof arm's every local optimum too (``local_optima``); ``should_stop()`` True ends
    that list early.  Bad input raises a ``ResarmError``; an answer not found is the
    result's status (``infeasible`` carries its certificate in ``extra``).
    """
    from .arms import ArmModel, load_arm
    from .errors import ParameterError
    from .steering import make_steering
    from .steering.common import require_distinct
    from .steering.verify import verify
    arm = arm if isinstance(arm, ArmModel) else load_arm(arm)
    start = arm.check_state(arm.default_start if start is None else start, "start state")
    goal = arm.check_state(arm.default_goal if goal is None else goal, "goal state")
    if all_optima and arm.ndof != 2:
        raise ParameterError("all_optima lists the local optima of a two-dof arm")
    require_distinct(start, goal)
    if steer is None:
        options = {"all_optima": True, "multistart": ALL_MULTISTART} if all_optima else {}
        steer = make_steering(arm, steering, **options)
    stop = should_stop or (lambda: False)
    t0 = time.perf_counter()
    result = steer(start, goal)
    if arm.ndof == 2 and not result.success and steer.name == "bang-bang" and not stop():
        held = within_top_speeds(arm, steer, start, goal, stop)
        result = held if held is not None else result
    wall = time.perf_counter() - t0
    # a polished answer states the polish's goal tolerance (as the planner's do)
    tolerance = result.info.get("goal_tolerance", steer.goal_tolerance)
    check = verify(arm, result, tolerance, check=result.info.pop("verification", None))
    extra = {}
    if "model_error" in result.info:
        extra["model_error"] = result.info["model_error"]
    if "certificate" in result.info:  # "infeasible" carries its proof
        extra["certificate"] = result.info["certificate"]
    if result.info.get("multi_switch"):
        extra["multi_switch"] = True
    if "held" in result.info:  # found under the top speeds by the polish, not the steering
        extra["held_at_top_speeds"] = result.info["held"]
    if arm.ndof == 1 and result.success and steer.name == "bang-bang":
        from .steering.necessary import check_switching_function
        extra["necessary_conditions"] = check_switching_function(steer, result)
    optima = []
    if arm.ndof == 2 and result.segments:
        extra.update(two_dof_summary(result))
        if all_optima:
            optima = local_optima(arm, steer, start, goal, result, stop)
    return OptimalResult(result=result, check=check, steering=steer.name,
                         goal_tolerance=tolerance, wall_s=wall,
                         local_optima=optima, extra=extra)


__all__ = ["ALL_MULTISTART", "SPEED_LIMIT_ROUNDS", "OptimalResult", "local_optima", "optimal",
           "two_dof_summary", "within_top_speeds"]
