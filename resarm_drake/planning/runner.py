"""Glue between the command line and the planner: build, resume, checkpoint, report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .checkpoint import load_tree, save_tree
from .metrics import ScaledEuclidean
from .rrt_star import RRTStar, RRTStarSettings
from .sampling import BoxSampler
from .validity import JointLimitValidity

SETTINGS_FILE = "settings.json"
RESULT_FILE = "result.json"


def build_planner(arm, steer, start, goal, settings: RRTStarSettings, region, velocity_weight):
    """An RRT* on ``arm`` with the thesis's sampler, metric and joint-limit validity."""
    rng = np.random.default_rng(settings.seed)
    sampler = BoxSampler(region[0], region[1], goal, settings.goal_bias, rng)
    metric = ScaledEuclidean(arm.ndof, velocity_weight)
    validity = JointLimitValidity(arm.joint_lower, arm.joint_upper)
    return RRTStar(start, goal, steer, metric, sampler, validity, settings)


def default_region(arm):
    """Joint limits x the velocity bounds (thesis eq. 4.29 for one dof: +-12.5 rad/s)."""
    return (np.r_[arm.joint_lower, arm.velocity_lower], np.r_[arm.joint_upper, arm.velocity_upper])


def plan_from_cli(args, parse_state, usage_error):
    """Run ``resarm plan``; returns (JSON-ready dict, success flag)."""
    from ..arms import load_arm
    from ..steering import make_steering

    saved = None
    if args.resume:
        folder = Path(args.resume)
        if not (folder / SETTINGS_FILE).is_file():
            raise usage_error(f"--resume: no {SETTINGS_FILE} in {folder}")
        saved = json.loads((folder / SETTINGS_FILE).read_text())
        for key in ("arm", "start", "goal", "steering", "neighbors", "cutoff", "goal_bias",
                    "velocity_weight", "region", "seed", "informed", "estimate_margin"):
            if key in saved:
                setattr(args, key, saved[key])
        args.out = args.out or str(folder)
    arm = load_arm(args.arm)
    start = parse_state(arm, args.start, arm.default_start, "start")
    goal = parse_state(arm, args.goal, arm.default_goal, "goal")
    if args.region is None:
        region = default_region(arm)
    else:
        r = np.asarray(args.region, dtype=float)
        if r.size != 2 * arm.nx:
            raise usage_error(f"--region needs {2 * arm.nx} values (lower and upper bound of "
                              f"{' '.join(arm.state_names())}), got {r.size}")
        region = (r[0::2], r[1::2])
        if np.any(region[0] >= region[1]):
            raise usage_error("--region: every lower bound must be below its upper bound")
    for what, x in (("start", start), ("goal", goal)):
        if np.any(x < region[0]) or np.any(x > region[1]):
            raise usage_error(f"the {what} state {x.tolist()} lies outside the sampling region")
    steer = make_steering(arm, args.steering)
    settings = RRTStarSettings(iterations=args.iterations, time_budget=args.time_budget,
                               neighbors=args.neighbors, cutoff=args.cutoff,
                               goal_bias=args.goal_bias, seed=args.seed,
                               informed=bool(args.informed),
                               estimate_margin=args.estimate_margin)
    planner = build_planner(arm, steer, start, goal, settings, region, args.velocity_weight)
    record = {"arm": arm.name, "start": start.tolist(), "goal": goal.tolist(),
              "steering": steer.name, "neighbors": args.neighbors, "cutoff": args.cutoff,
              "goal_bias": args.goal_bias, "velocity_weight": args.velocity_weight,
              "region": np.column_stack(region).ravel().tolist(), "seed": args.seed,
              "informed": bool(args.informed), "estimate_margin": args.estimate_margin}
    out_dir = Path(args.out) if args.out else None
    if saved is not None:
        load_tree(planner, args.resume)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / SETTINGS_FILE).write_text(json.dumps(record, indent=1))

    optimum = steer(start, goal)

    def progress(p):
        _, c = p.best_goal()
        best = "-" if c is None else f"{c:.5f} s"
        sys.stderr.write(f"\r[resarm plan] iteration {p.iteration}  vertices {p.n}  best {best}  "
                         f"steer {p.counters['steer_successes']}/{p.counters['steer_calls']}   ")
        sys.stderr.flush()

    def checkpoint(p):
        if out_dir is not None:
            save_tree(p, out_dir)
            (out_dir / RESULT_FILE).write_text(json.dumps(_report(p, record, optimum, arm, None)))

    interrupted = False
    try:
        planner.run(progress=progress, checkpoint=checkpoint)
    except KeyboardInterrupt:
        interrupted = True
    sys.stderr.write("\n")
    check = _verify(arm, planner)
    out = _report(planner, record, optimum, arm, check)
    out["interrupted"] = interrupted
    if out_dir is not None:
        (out_dir / RESULT_FILE).write_text(json.dumps(out, indent=1))
        from ..plots import plot_plan_1dof
        out["figures"] = plot_plan_1dof(arm, steer, planner, optimum, check, out_dir)
        (out_dir / RESULT_FILE).write_text(json.dumps(out, indent=1))
        out["out"] = str(out_dir)
    approximate = steer.name == "approx-analytic"  # its edges live in the approximate model
    out["approximate"] = approximate
    ok = out["status"] == "success" and (bool(out.get("verified")) or approximate)
    return out, ok


def _verify(arm, planner):
    """Independent re-simulation of the best trajectory (DOP853 on the plant)."""
    from ..steering.verify import check_segments

    res = planner.result()
    if not res.segments:
        return None
    # the goal vertex is within goal_tolerance; the re-simulation of the whole path may
    # add the compiled integrator's error (< 1e-7 per edge, H_MAX) on top
    return check_segments(arm, planner.start, planner.goal, res.segments,
                          planner.settings.goal_tolerance + 1e-6)


def _report(planner, record, optimum, arm, check):
    res = planner.result()
    out = dict(record)
    out.update({
        "status": res.status,
        "duration": res.duration,
        "segments": [{"torque": [float(v) for v in np.atleast_1d(t)], "duration": float(d)}
                     for t, d in res.segments],
        "history": res.history,
        "iterations": res.iterations,
        "vertices": res.vertices,
        "steer_calls": res.counters["steer_calls"],
        "steer_successes": res.counters["steer_successes"],
        "rewire_attempts": res.counters["rewire_attempts"],
        "rewire_successes": res.counters["rewire_successes"],
        "wall_s": res.wall_s,
        "goal_tolerance": planner.settings.goal_tolerance,
        "optimum": optimum.duration if optimum.success else None,
        "iterations_setting": planner.settings.iterations,
        "time_budget": planner.settings.time_budget,
        "final_state": res.path[-1].tolist() if res.segments else None,
    })
    if check is not None:
        out["verified"] = check["verified"]
        out["resim_goal_error"] = check["resim_goal_error"]
        out["resim_final_state"] = check["simulation"].final_state.tolist()
    return out


__all__ = ["build_planner", "default_region", "plan_from_cli"]
