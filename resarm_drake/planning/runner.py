"""Glue between the command line and the planner: build, resume, checkpoint, report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .checkpoint import load_tree, save_tree
from .metrics import make_metric
from .rrt_star import RRTStar, RRTStarSettings
from .sampling import BoxSampler
from .validity import JointLimitValidity, ObstacleValidity

SETTINGS_FILE = "settings.json"
RESULT_FILE = "result.json"


def build_planner(arm, steer, start, goal, settings: RRTStarSettings, region, velocity_weight,
                  metric: str = "euclidean", obstacles=(), penalty=(1.5, 1.5)):
    """An RRT* on ``arm``: box sampler, the named metric, joint limits (and obstacles)."""
    rng = np.random.default_rng(settings.seed)
    sampler = BoxSampler(region[0], region[1], goal, settings.goal_bias, rng)
    omega_max = np.maximum(np.abs(region[0][arm.ndof:]), np.abs(region[1][arm.ndof:]))
    metric_fn = make_metric(metric, arm.ndof, velocity_weight, penalty, omega_max)
    if obstacles:
        validity = ObstacleValidity(arm, obstacles)
    else:
        validity = JointLimitValidity(arm.joint_lower, arm.joint_upper)
    return RRTStar(start, goal, steer, metric_fn, sampler, validity, settings)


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
                    "velocity_weight", "region", "seed", "informed", "estimate_margin",
                    "obstacle", "variant", "connect", "metric", "path_bias"):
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
    from ..collision import Obstacle, endpoint_conflict

    obstacles = [Obstacle(*o) for o in (args.obstacle or [])]
    if obstacles and arm.ndof != 2:
        raise usage_error("--obstacle applies to the two-dof arm (ra2)")
    if obstacles and (msg := endpoint_conflict(arm, obstacles, start, goal)):
        raise usage_error(msg)
    # the two-dof steering's multi-start fallback would make every failing connection attempt
    # (most of them) several times slower; the planner does without it
    options = {"fallback_starts": 0} if arm.ndof == 2 else {}
    steer = make_steering(arm, args.steering, **options)
    settings = RRTStarSettings(iterations=args.iterations, time_budget=args.time_budget,
                               neighbors=args.neighbors, cutoff=args.cutoff,
                               goal_bias=args.goal_bias, seed=args.seed,
                               informed=bool(args.informed),
                               estimate_margin=args.estimate_margin,
                               variant=args.variant, connect=args.connect,
                               path_bias=args.path_bias)
    planner = build_planner(arm, steer, start, goal, settings, region, args.velocity_weight,
                            args.metric, obstacles)
    record = {"arm": arm.name, "start": start.tolist(), "goal": goal.tolist(),
              "steering": steer.name, "neighbors": args.neighbors, "cutoff": args.cutoff,
              "goal_bias": args.goal_bias, "velocity_weight": args.velocity_weight,
              "region": np.column_stack(region).ravel().tolist(), "seed": args.seed,
              "informed": bool(args.informed), "estimate_margin": args.estimate_margin,
              "obstacle": [[o.x, o.y, o.r] for o in obstacles], "variant": args.variant,
              "connect": args.connect, "metric": args.metric,
              "path_bias": args.path_bias}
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
    check = verify_plan(arm, planner, obstacles)
    out = _report(planner, record, optimum, arm, check)
    out["interrupted"] = interrupted
    if arm.ndof == 2 and planner.result().segments:
        from ..motion import classify_motion
        sim = check["simulation"]
        out["motion"] = classify_motion(sim.times, sim.states)
    if out_dir is not None:
        (out_dir / RESULT_FILE).write_text(json.dumps(out, indent=1))
        if arm.ndof == 1:
            from ..plots import plot_plan_1dof
            out["figures"] = plot_plan_1dof(arm, steer, planner, optimum, check, out_dir)
        else:
            from ..plots import plot_plan_2dof
            out["figures"] = plot_plan_2dof(arm, planner, optimum, check, out_dir, obstacles)
        (out_dir / RESULT_FILE).write_text(json.dumps(out, indent=1))
        out["out"] = str(out_dir)
    approximate = steer.name == "approx-analytic"  # its edges live in the approximate model
    out["approximate"] = approximate
    ok = out["status"] == "success" and (bool(out.get("verified")) or approximate)
    return out, ok


def verify_plan(arm, planner, obstacles=()):
    """Independent re-simulation of the best trajectory (DOP853 on the plant; Drake geometry).

    Returns :func:`~resarm_drake.steering.verify.check_segments`'s dict, or None without a path.
    """
    from ..steering.verify import check_segments

    res = planner.result()
    if not res.segments:
        return None
    # the goal vertex is within goal_tolerance; the re-simulation of the whole path may
    # add the compiled integrator's error (< 1e-7 per edge, H_MAX) on top
    return check_segments(arm, planner.start, planner.goal, res.segments,
                          planner.settings.goal_tolerance + 1e-6, obstacles=list(obstacles))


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
        "goal_attempts": res.counters.get("goal_attempts", 0),
        "goal_successes": res.counters.get("goal_successes", 0),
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
        out["collision_free"] = check["collision_free"]
        out["min_clearance_m"] = check["min_clearance_m"]
    return out


__all__ = ["build_planner", "default_region", "plan_from_cli", "verify_plan"]
