"""One two-dof planning run as a self-contained job (for studies and benchmarks on Dask)."""

from __future__ import annotations

import time

import numpy as np

from ..export import segments_to_json
from ..files import SCHEMA_VERSION, versions

#: Sampling regions of thesis 6.9: without obstacles (just above the optimum's peak
#: speeds) and with obstacles.
REGION_FREE = ((-np.pi / 3, -130 * np.pi / 180, -9.0, -11.0), (np.pi / 3, 130 * np.pi / 180, 9.0, 11.0))
REGION_OBSTACLES = ((-np.pi / 3, -130 * np.pi / 180, -5.0, -14.0),
                    (np.pi / 3, 130 * np.pi / 180, 12.0, 14.0))
#: The obstacle cases of thesis 6.9 (centre x, y and radius [m], before the 0.05 m margin)
#: with the thesis's best time [s] (None: not reported).
THESIS_OBSTACLES = {"(0.8, 0)": ((0.8, 0.0, 0.2), 0.9209), "(0.9, 0)": ((0.9, 0.0, 0.2), 0.6416),
                    "(0.8, 0.2)": ((0.8, 0.2, 0.2), 0.7513), "(0.8, -0.2)": ((0.8, -0.2, 0.2), None)}


#: ``plan_ra2(cutoff=...)`` default: 1.0 for the standard variant (thesis 6.5, 6.9), none
#: for greedy (6.6; its earlier behaviour here, when greedy ignored the cutoff).
AUTO = "auto"


def plan_ra2(seed: int, budget_s: float, obstacles=(), neighbors: int = 50, cutoff=AUTO,
             metric: str = "simple-penalty", variant: str = "standard", connect: str = "k-nearest",
             goal_bias: float = 0.1, region=None, iterations=None, velocity_weight: float = 0.1,
             path_bias: float = 0.0):
    """Plan ra2 from the default start to the default goal; returns a JSON-ready dict.

    The best path is re-simulated on the plant (DOP853, 1 ms steps) and, with
    obstacles, checked with Drake's geometry; its motion is classified push/pull.
    """
    import resarm_drake as rd
    from resarm_drake.collision import Obstacle
    from resarm_drake.motion import classify_motion
    from resarm_drake.planning import RRTStarSettings, build_planner
    from resarm_drake.planning.runner import verify_plan
    from resarm_drake.steering import planner_steering

    arm = rd.load_arm("ra2")
    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    steer = planner_steering(arm, "bang-bang")
    if region is None:
        region = REGION_OBSTACLES if obstacles else REGION_FREE
    region = (np.asarray(region[0], float), np.asarray(region[1], float))
    if cutoff == AUTO:
        cutoff = None if variant == "greedy" else 1.0
    s = RRTStarSettings(iterations=iterations, time_budget=None if iterations else budget_s,
                        neighbors=neighbors, cutoff=cutoff, goal_bias=goal_bias, seed=seed,
                        variant=variant, connect=connect, path_bias=path_bias)
    p = build_planner(arm, steer, arm.default_start, arm.default_goal, s, region, velocity_weight,
                      metric, obstacles)
    t0 = time.perf_counter()
    res = p.run()
    wall = time.perf_counter() - t0
    out = {"seed": seed, "budget_s": budget_s, "obstacles": [[o.x, o.y, o.r] for o in obstacles],
           "neighbors": neighbors, "cutoff": cutoff, "metric": metric, "variant": variant,
           "connect": connect, "path_bias": path_bias, "best_s": res.duration, "history": res.history,
           "iterations": res.iterations, "vertices": res.vertices, "wall_s": wall,
           "counters": res.counters, "segments": segments_to_json(res.segments),
           "schema_version": SCHEMA_VERSION, "versions": versions()}
    chk = verify_plan(arm, p, obstacles)
    if chk is not None:
        out.update(verified=chk["verified"], collision_free=chk["collision_free"],
                   min_clearance_m=chk["min_clearance_m"])
        if chk.get("simulation") is not None:
            out["motion"] = classify_motion(chk["simulation"].times, chk["simulation"].states)
    return out


def best_at(history, t):
    """Best cost found within the first t seconds of a run's history (None if none)."""
    vals = [c for w, _i, c in history if w <= t]
    return min(vals) if vals else None


def time_to(history, target):
    """Wall time at which the best cost first came to or below ``target`` (None if never)."""
    for w, _i, c in history:
        if c <= target:
            return w
    return None
