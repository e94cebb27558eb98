"""One two-dof planning run as a self-contained job (for studies and benchmarks on Dask)."""

from __future__ import annotations

import time

from ..controls import Controls
from ..files import SCHEMA_VERSION, versions
from ..sweep import stop_requested
from .presets import REGION_6_9_FREE, REGION_6_9_OBSTACLES, PlannerConfig
from .scenario import Scenario

#: The obstacle cases of thesis 6.9 (centre x, y and radius [m], before the 0.05 m margin)
#: with the thesis's best time [s] (None: not reported).
THESIS_OBSTACLES = {"(0.8, 0)": ((0.8, 0.0, 0.2), 0.9209), "(0.9, 0)": ((0.9, 0.0, 0.2), 0.6416),
                    "(0.8, 0.2)": ((0.8, 0.2, 0.2), 0.7513), "(0.8, -0.2)": ((0.8, -0.2, 0.2), None)}


#: ``ra2_scenario(cutoff=...)`` default: 1.0 for the standard variant (thesis 6.5, 6.9), none
#: for greedy (6.6; its earlier behaviour here, when greedy ignored the cutoff).
AUTO = "auto"


def ra2_scenario(seed: int, budget_s: float | None, obstacles=(), neighbors: int = 50,
                 cutoff=AUTO, metric: str = "simple-penalty", variant: str = "standard",
                 connect: str = "k-nearest", goal_bias: float = 0.1, region=None,
                 iterations=None, velocity_weight: float = 0.1,
                 path_bias: float = 0.0) -> Scenario:
    """The benchmark's ra2 scenario: default start and goal, the thesis 6.9 regions, no polish.

    ``budget_s``: wall-clock seconds (ignored when ``iterations`` is given).
    """
    if region is None:
        region = REGION_6_9_OBSTACLES if obstacles else REGION_6_9_FREE
    if cutoff == AUTO:
        cutoff = None if variant == "greedy" else 1.0
    config = PlannerConfig(
        steering="bang-bang", iterations=iterations,
        time_budget=None if iterations else budget_s, neighbors=neighbors, cutoff=cutoff,
        goal_bias=goal_bias, velocity_weight=velocity_weight, region=region, metric=metric,
        variant=variant, connect=connect, path_bias=path_bias, polish=False, seed=seed,
        preset="benchmark")
    return Scenario("ra2", None, None, obstacles, config)


def tree_job(scenario) -> dict:
    """One RRT* run of a scenario (a Scenario or its JSON form), without polish; JSON-ready.

    The tree's best path is re-simulated on the plant (DOP853, 1 ms steps) and, with
    obstacles, checked with Drake's geometry; its motion is classified push/pull
    (two dof).  The result holds the scenario's JSON form.
    """
    from ..arms import load_arm
    from ..motion import classify_motion
    from .runner import verify_plan

    if not isinstance(scenario, Scenario):
        scenario = Scenario.from_json(scenario)
    arm = load_arm(scenario.arm)
    scenario = scenario.resolved(arm)
    c = scenario.config
    obstacles = list(scenario.obstacles)
    p = scenario.planner(arm)
    t0 = time.perf_counter()
    res = p.run(should_stop=stop_requested)  # a stoppable sweep's Ctrl-C ends it early
    wall = time.perf_counter() - t0
    out = {"seed": c.seed, "budget_s": c.time_budget, "obstacles": [[o.x, o.y, o.r] for o in obstacles],
           "neighbors": c.neighbors, "cutoff": c.cutoff, "metric": c.metric, "variant": c.variant,
           "connect": c.connect, "path_bias": c.path_bias, "best_s": res.duration,
           "history": res.history, "iterations": res.iterations, "vertices": res.vertices,
           "wall_s": wall, "counters": res.counters, "segments": Controls.json_of(res.segments),
           "scenario": scenario.to_json(), "schema_version": SCHEMA_VERSION,
           "versions": versions(), "interrupted": stop_requested()}
    chk = verify_plan(scenario.scene(arm), p)
    if chk is not None:
        out.update(verified=chk.verified, collision_free=chk.collision_free,
                   min_clearance_m=chk.min_clearance_m)
        if chk.simulation is not None and arm.ndof == 2:
            out["motion"] = classify_motion(chk.simulation.times, chk.simulation.states)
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
