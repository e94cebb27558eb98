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
#: Knots of the collocation that checks a two-dof answer's switching structure
#: (``refined_structure``): a seed only, snapped to bang-bang and polished on the true model;
#: the second where the first's snapped structure does not polish to a verified motion.
REFINE_KNOTS = (41, 61)
#: Polish rounds of that snapped structure.
REFINE_ROUNDS = 2
#: The least relative gain [-] for which a refined answer replaces the steering's: the
#: polish verifies to a looser goal tolerance (1e-5 against 1e-6), worth ~1e-6 s alone.
REFINE_MIN_GAIN = 1e-5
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


def unlimited_optimum(steer, start, goal, steered=None):
    """The fastest three-switch answer within the joint limits whatever its speeds: the
    fastest such root among ``steered``'s candidates (the same steering's answer for this
    pair, which solved them already), else a call of the steering without its top speeds.
    None where none reaches the goal."""
    from .steering import make_steering
    tried = [] if steered is None else steered.info.get("candidates", [])
    roots = [c for c in tried if c.get("reached") and c.get("within_joint_limits")]
    if roots:
        return steer.candidate_result(start, goal, min(roots, key=lambda c: c["duration"]))
    if steered is not None and tried:
        return None  # its every candidate missed the goal or left the joint limits
    free = make_steering(steer.arm, "bang-bang", enforce_limits=False)(start, goal)
    n = steer.arm.ndof
    return free if free.success and steer.arm.within_joint_limits(free.states[:, :n]) else None


def collocation_guess(arm, result, knots):
    """A collocation's initial guess (knot times, states, inputs) sampled from a steering
    result, its speeds clipped to the arm's top speeds."""
    times = np.asarray(result.times, dtype=float)
    grid = np.linspace(times[0], times[-1], knots)
    states = np.column_stack([np.interp(grid, times, result.states[:, i])
                              for i in range(result.states.shape[1])])
    n = arm.ndof
    states[:, n:] = np.clip(states[:, n:], arm.velocity_lower, arm.velocity_upper)
    ends = np.cumsum([d for _t, d in result.segments])
    which = np.minimum(np.searchsorted(ends, grid, side="right"), len(ends) - 1)
    inputs = np.array([np.asarray(result.segments[i][0], dtype=float) for i in which])
    return grid, states, inputs.reshape(knots, -1)


def within_top_speeds(arm, steer, start, goal, should_stop=None, budget=None, steered=None):
    """A two-dof arm whose top speeds (``velocity_limits``) the steering's fastest
    three-switch answer exceeds: the minimum-time collocation under those speeds
    (compiled, ``TOP_SPEED_KNOTS`` knots, from that answer with its speeds clipped, else
    from a straight line), its input held piecewise constant (``polish.hold_segments``: the
    bang arcs at the limits, the holds inside them), then polished (``TOP_SPEED_ROUNDS``) on
    the true model (``resarm_drake.polish``: each segment's speed extrema bounded, a hold
    inserted where a speed limit binds), and where that fails, the unlimited optimum
    polished the same way.  ``steered``: the steering's own answer for this pair, whose
    candidates give the unlimited optimum without steering again.  A SteerResult (None
    where the limits are not what failed, or nothing verifies) with how it was found in
    ``info["held"]``, verified to the polish's goal tolerance (``info["goal_tolerance"]``).
    ``budget``: a ``resarm_drake.scene.Budget`` past whose deadline no polish program
    starts."""
    from .collocation import linear_guess
    from .fast_collocation import fast_collocate
    from .polish import POLISH_TOLERANCE, hold_segments, polish
    stop = should_stop or (lambda: False)
    free = unlimited_optimum(steer, start, goal, steered)
    if free is None or arm.within_velocity_limits(free.states):
        return None
    tries = []
    col = None
    for guess in (collocation_guess(arm, free, TOP_SPEED_KNOTS),
                  linear_guess(start, goal, TOP_SPEED_KNOTS) + (None,)):
        if stop():
            break
        col = fast_collocate(arm, start, goal, *guess, max_iterations=TOP_SPEED_ITERATIONS)
        if col.success:
            tries.append(("collocation, holds kept", hold_segments(col.times, col.inputs,
                                                                    arm.torque_limits),
                          TOP_SPEED_ROUNDS))
            break
    tries.append(("unlimited optimum, holds inserted", free.segments, SPEED_LIMIT_ROUNDS))
    for source, segments, rounds in tries:
        if stop():
            return None
        res = polish(arm, start, goal, segments, feasible_input=False, rounds=rounds,
                     fast=steer.fast, should_stop=stop, budget=budget)
        if res.verified:
            held = {"source": source, "unlimited_duration": free.duration,
                    "collocation_duration": col.duration if col and col.success else None,
                    "segments": len(res.segments), "rounds": len(res.rounds),
                    "wall_s": res.wall_s}
            torques = np.array([t for t, _d in res.segments])
            # the polish's verification of the answer, its simulation kept: ``optimal``
            # reports it instead of re-simulating the same segments
            info = {"goal_tolerance": POLISH_TOLERANCE, "held": held,
                    "verification": res.check}
            return steer.make_result(start, goal, torques, [d for _t, d in res.segments], info)
    return None


def refined_structure(arm, steer, start, goal, result, should_stop=None):
    """A two-dof bang-bang answer's switching structure checked against a minimum-time
    collocation started from it (compiled, ``REFINE_KNOTS`` knots): the collocation's input
    snapped to the torque limits (``polish.snap_to_bang_bang``: both motors may switch at
    once, and more than three times, which the steering's 32 candidates do not), polished
    on the true model (``REFINE_ROUNDS``); where that polish verifies nothing, the same at
    the next number of knots.  The polished answer (a SteerResult, how it was found in
    ``info["refined"]``, verified to the polish's goal tolerance) where it verifies and is
    faster by ``REFINE_MIN_GAIN``, else None."""
    from .fast_collocation import fast_collocate
    from .polish import POLISH_TOLERANCE, polish, snap_to_bang_bang
    stop = should_stop or (lambda: False)
    for knots in REFINE_KNOTS:
        col = fast_collocate(arm, start, goal, *collocation_guess(arm, result, knots))
        if stop():
            return None
        if not col.success:
            continue
        segments = snap_to_bang_bang(col.times, col.inputs, arm.torque_limits)
        res = polish(arm, start, goal, segments, feasible_input=False, rounds=REFINE_ROUNDS,
                     fast=steer.fast, should_stop=stop)
        if res.verified:
            break
    else:
        return None
    if res.duration >= result.duration * (1.0 - REFINE_MIN_GAIN):
        return None
    refined = {"steering_duration": result.duration, "collocation_duration": col.duration,
               "knots": knots, "snapped_segments": len(segments), "segments": len(res.segments),
               "wall_s": res.wall_s}
    info = {"goal_tolerance": POLISH_TOLERANCE, "refined": refined, "verification": res.check,
            "local_optima": result.info.get("local_optima", [])}  # the steering's, listed
    torques = np.array([t for t, _d in res.segments])
    return steer.make_result(start, goal, torques, [d for _t, d in res.segments], info)


def faster_over_top_speeds(result) -> bool:
    """Whether a two-dof steering answer within the top speeds has a faster candidate that
    reached the goal within the joint limits above them: the optimum under the top speeds
    (``within_top_speeds``), which holds them, may then beat it."""
    from .steering.bang_bang_two_dof import above_top_speeds
    return any(above_top_speeds(c) and c["duration"] < result.duration - 1e-9
               for c in result.info.get("candidates", []))


def optimal(arm, start=None, goal=None, steering: str = "bang-bang", *,
            all_optima: bool = False, steer=None, should_stop=None,
            refine: bool = True) -> OptimalResult:
    """The steering function's optimal motion from ``start`` to ``goal`` (default: the arm's
    pick and place), verified on the plant.

    ``arm``: an ``ArmModel`` or a name or arm file; ``steering``: a name of
    ``rd.make_steering`` (or ``steer``, a steering built already); ``all_optima``: the
    two-dof arm's every local optimum too (``local_optima``); ``should_stop()`` True ends
    that list early.  ``refine``: a two-dof answer's switching structure is checked against
    a collocation (``refined_structure``), whose polished answer replaces it where faster.
    Bad input raises a ``ResarmError``; an answer not found is the result's status
    (``infeasible`` carries its certificate in ``extra``).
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
    two_dof = arm.ndof == 2 and steer.name == "bang-bang"
    if two_dof and not stop() and (not result.success or faster_over_top_speeds(result)):
        held = within_top_speeds(arm, steer, start, goal, stop, steered=result)
        if held is not None and (not result.success or held.duration < result.duration):
            result = held
    if two_dof and refine and result.success and "held" not in result.info and not stop():
        result = refined_structure(arm, steer, start, goal, result, stop) or result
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
    if "refined" in result.info:  # a structure beyond the steering's, found by the polish
        extra["refined_structure"] = result.info["refined"]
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


__all__ = ["ALL_MULTISTART", "SPEED_LIMIT_ROUNDS", "OptimalResult", "collocation_guess",
           "faster_over_top_speeds", "local_optima", "optimal", "refined_structure",
           "two_dof_summary", "unlimited_optimum", "within_top_speeds"]
