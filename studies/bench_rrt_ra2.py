"""Two-dof RRT* benchmark: time to come near the bang-bang optimum, and obstacle runs (thesis 6.9).

Without obstacles: for each seed, the wall time at which the best path first
comes within 2.5 % and 1 % of the three-switch bang-bang optimum of our model
(``resarm optimal --arm ra2``), with the simple-penalty metric, region
+-9 / +-11 rad/s, k = 50 and the greedy variant of thesis 6.6 by default
(``--variant standard`` uses cutoff 1.0 and goal bias 10 %, the 6.9 settings)
and, beyond the thesis, half of the samples drawn near the best path once one
exists (``--path-bias 0.5``; ``--path-bias 0`` samples uniformly, as the thesis).
With each of the four obstacles of thesis 6.9 (radius 0.2 m + the 0.05 m
margin, region omega1 in [-5, 12], omega2 in [-14, 14]): the best time after
10 and 30 minutes (or after the budget given), re-simulated on the plant at
1 ms and checked with Drake's geometry, and push / pull.

Runs are Dask jobs (:func:`resarm_drake.sweep.run_sweep`): a LocalCluster of
one worker per core, or ``--scheduler ADDRESS``.  Each finished run is
appended to ``<out>/bench_rrt_ra2.jsonl`` as it arrives.

Thesis: 2.32 % above its optimum after 43 h (k = 100; 0.5934 s with k = 50);
with obstacles 0.9209 / 0.6416 / 0.7513 s for (0.8, 0) / (0.9, 0) / (0.8, 0.2),
(0.8, -0.2) not reported.  Targets: within 2.5 % in <= 15 min median; each
obstacle case faster than the thesis within 30 min.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from resarm_drake.planning.jobs import THESIS_OBSTACLES

OBSTACLES = {name: obs for name, (obs, _t) in THESIS_OBSTACLES.items()}
THESIS_OBSTACLE = {name: t for name, (_o, t) in THESIS_OBSTACLES.items()}


#: Settings of the collocation cross-check with an obstacle (resarm collocate's defaults).
COLLOCATION_KNOTS, COLLOCATION_WIDTH = 61, 0.05


def collocation_refs(arm, obstacles, runs, blocked=None):
    """Independent check of an obstacle result: minimum-time DirectCollocation with the obstacle.

    Started from the planner's best path and from ``blocked``, the
    unobstructed optimum when the obstacle blocks it (another way around);
    returns {start: summary}.  The collocation model smooths the friction
    and keeps the obstacle clear at the knots only (its ``min_clearance_m``
    is measured along its own trajectory at 1 ms), so it is a cross-check of
    the planner's local optimality, not a verified trajectory.
    """
    from resarm_drake.collocation import collocate, initial_from_segments
    from resarm_drake.motion import classify_motion

    starts = {}
    done = [r for r in runs if r["best_s"] is not None]
    if done:
        best = min(done, key=lambda r: r["best_s"])
        from resarm_drake.controls import Controls  # old logs: [[torques], duration] pairs
        starts[f"planner path {best['best_s']:.4f} s"] = initial_from_segments(
            arm, arm.default_start, Controls.of(best["segments"], arm.ndof))
    if blocked is not None:
        starts[f"unobstructed {classify_motion(blocked.times, blocked.states)} optimum "
               f"{blocked.duration:.4f} s"] = blocked
    out = {}
    for label, init in starts.items():
        c = collocate(arm, arm.default_start, arm.default_goal, initial=init,
                      knots=COLLOCATION_KNOTS, width=COLLOCATION_WIDTH, obstacles=obstacles)
        out[label] = (f"{c.duration:.4f} s, {classify_motion(c.times, c.states)}, clearance "
                      f"{1e3 * c.min_clearance_m:.1f} mm, {c.wall_s:.0f} s" if c.success
                      else f"not converged ({c.solver_status})")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budget", type=float, default=900.0, help="per run without obstacles [s]")
    ap.add_argument("--obstacle-budget", type=float, nargs="+", default=[1800.0],
                    help="per obstacle run [s]; several values: one per seed (e.g. 1800 600 600 "
                         "runs seed 0 for 30 min and seeds 1, 2 for 10)")
    ap.add_argument("--obstacle-seeds", type=int, default=None, help="default: --seeds")
    ap.add_argument("--neighbors", type=int, default=50)
    ap.add_argument("--variant", default="greedy", choices=("standard", "greedy"),
                    help="planner variant (default greedy, thesis 6.6: it reaches the goal "
                         "region first; 'standard' with the 6.9 settings is study_6_9)")
    ap.add_argument("--path-bias", type=float, default=0.5,
                    help="share of samples near the best path once one exists (0: the thesis's "
                         "uniform sampling)")
    ap.add_argument("--cases", nargs="+", default=["free", *OBSTACLES],
                    help="'free' and/or obstacle names")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (default: local)")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", default="results")
    ap.add_argument("--from-log", default=None, metavar="JSONL",
                    help="no runs: summarize and plot the runs saved in this log")
    ap.add_argument("--no-collocation", action="store_true",
                    help="skip the collocation cross-check of the obstacle results")
    ap.add_argument("--ompl-log", default=None, metavar="DIR",
                    help="also write the runs in OMPL's benchmark log format, one file per case "
                         "(ompl_benchmark_statistics.py / Planner Arena read them)")
    ap.add_argument("--quick", action="store_true", help="1 seed, 10 s, no obstacle + one")
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds, args.budget, args.obstacle_budget = 1, 10.0, [10.0]
        args.cases = ["free", "(0.9, 0)"]
    oseeds = args.seeds if args.obstacle_seeds is None else args.obstacle_seeds
    if len(args.obstacle_budget) == 1:
        args.obstacle_budget = args.obstacle_budget * oseeds
    elif len(args.obstacle_budget) != oseeds:
        ap.error(f"--obstacle-budget: give one value or one per seed ({oseeds})")


    import resarm_drake as rd
    from resarm_drake.collision import Obstacle
    from resarm_drake.planning.jobs import best_at, ra2_scenario, time_to, tree_job
    from resarm_drake.steering.verify import check_segments
    from resarm_drake.files import append_jsonl
    from resarm_drake.sweep import end_study, run_study_sweep, stopped_early_note

    arm = rd.load_arm("ra2")
    steer = rd.make_steering(arm, "bang-bang", all_optima=True)
    free_opt = steer(arm.default_start, arm.default_goal)
    opt = free_opt.duration
    # reference: the unobstructed local optima (push and pull) that clear each obstacle; if the
    # global one does, it is the optimum with that obstacle too
    local = sorted((steer.candidate_result(arm.default_start, arm.default_goal, c)
                    for c in free_opt.info["local_optima"]), key=lambda r: r.duration)
    def clears(r, obs):
        return check_segments(arm, arm.default_start, arm.default_goal, r.segments, 1e-5,
                              obstacles=obs).verified

    clear_ref, blocked = {}, {}  # blocked: the global unobstructed optimum, if the case blocks it
    for case in args.cases:
        if case != "free":
            obs = [Obstacle(*OBSTACLES[case])]
            if clears(local[0], obs):
                blocked[case], clear_ref[case] = None, round(local[0].duration, 6)
            else:
                blocked[case] = local[0]
                clear_ref[case] = next((round(r.duration, 6) for r in local[1:]
                                        if clears(r, obs)), None)
    jobs, names = [], []
    for case in args.cases:
        if case == "free":
            for s in range(args.seeds):
                jobs.append(ra2_scenario(s, args.budget, (), args.neighbors, 1.0,
                                         "simple-penalty", args.variant,
                                         path_bias=args.path_bias))
                names.append(("free", s))
        else:
            for s in range(oseeds):
                jobs.append(ra2_scenario(s, args.obstacle_budget[s], (OBSTACLES[case],),
                                         args.neighbors, 1.0, "simple-penalty", args.variant,
                                         path_bias=args.path_bias))
                names.append((case, s))
    # longest runs first: two workers then finish together instead of one long run at the end
    order = sorted(range(len(jobs)), key=lambda i: -jobs[i].config.time_budget)
    jobs, names = [jobs[i] for i in order], [names[i] for i in order]
    os.makedirs(args.out, exist_ok=True)
    log = os.path.join(args.out, "bench_rrt_ra2.jsonl")
    print(f"# ra2 RRT* ({args.variant}), k {args.neighbors}, simple-penalty, cutoff 1.0 (not used "
          f"by greedy), path bias {args.path_bias}; optimum {opt:.6f} s; "
          f"{len(jobs)} runs on Dask; log {log}", flush=True)
    t0 = time.perf_counter()

    def done(i, r):
        case, s = names[i]
        r["case"] = case
        append_jsonl(log, r)
        b = r["best_s"]
        print(f"  [{time.perf_counter() - t0:6.0f} s] {case} seed {s}: best "
              f"{'-' if b is None else f'{b:.4f} s ({100 * (b / opt - 1):+.2f} %)'}, "
              f"{r['vertices']} vertices, {r['iterations']} iterations, steer "
              f"{r['counters']['steer_successes']}/{r['counters']['steer_calls']}, "
              f"verified {r.get('verified')}, {r.get('motion', '')}{stopped_early_note(r)}",
              flush=True)

    for case, ref in clear_ref.items():
        print(f"# {case}: fastest unobstructed bang-bang optimum clear of it: {ref} s", flush=True)
    stopped = None
    if args.from_log:
        with open(args.from_log) as f:
            results = [json.loads(line) for line in f if line.strip()]
        names = [(r["case"], r["seed"]) for r in results]
    else:
        # after a Ctrl-C the finished runs are reported all the same
        results, stopped = run_study_sweep(tree_job, [(j.to_json(),) for j in jobs],
                                           scheduler=args.scheduler, workers=args.workers,
                                           on_result=done, stoppable=True)
        from resarm_drake.sweep import failure_report, is_result
        failure_report(results)  # the failed runs are left out below; the others are reported
        names = [n for n, r in zip(names, results) if is_result(r)]
        results = [r for r in results if is_result(r)]
    if args.ompl_log or args.quick:
        write_ompl_logs(args.ompl_log or os.path.join(args.out, "ompl_logs"), results, names)
    print("\n# without obstacles (thesis: 2.32 % after 43 h)")
    free = [r for r, (c, _s) in zip(results, names) if c == "free"]
    if free:
        t25 = [time_to(r["history"], 1.025 * opt) for r in free]
        t10 = [time_to(r["history"], 1.01 * opt) for r in free]
        for r, a, b in zip(free, t25, t10):
            print(f"  seed {r['seed']}: best {r['best_s']}, t(2.5 %) {a}, t(1 %) {b} s "
                  f"(budget {r['budget_s']:.0f} s){stopped_early_note(r, r['wall_s'])}")

        def med(v):
            # runs that never got there count as longer than the budget
            w = sorted(x if x is not None else np.inf for x in v)
            return w[len(w) // 2]
        print(f"  median t(2.5 %) {med(t25)} s, median t(1 %) {med(t10)} s (target <= 900 s)")
    print("\n# obstacles (thesis 0.9209 / 0.6416 / 0.7513 s / not reported)")
    for case in OBSTACLES:
        rs = [r for r, (c, _s) in zip(results, names) if c == case]
        for r in rs:
            b10 = best_at(r["history"], 600.0) if r["budget_s"] >= 600 else "n/a (budget < 10 min)"
            print(f"  {case} seed {r['seed']}: best after 10 min {b10}, after "
                  f"{r['budget_s'] / 60:.0f} min {r['best_s']} ({r.get('motion', '-')}, "
                  f"collision-free on re-simulation: {r.get('collision_free')}); thesis "
                  f"{THESIS_OBSTACLE[case]}; unobstructed optimum clear of it "
                  f"{clear_ref.get(case)}{stopped_early_note(r, r['wall_s'])}")
        if rs and not args.no_collocation:
            # --quick: from the planner's path only (the smoke test's time)
            refs = collocation_refs(arm, [Obstacle(*OBSTACLES[case])], rs,
                                    None if args.quick else blocked[case])
            print(f"  {case} collocation ({COLLOCATION_KNOTS} knots, friction width "
                  f"{COLLOCATION_WIDTH} rad/s, obstacle kept clear at the knots) from "
                  + ("; ".join(f"{k}: {v}" for k, v in refs.items()) or "- (no path to start "
                     "from; the unobstructed optimum is clear)"), flush=True)
    from resarm_drake.plots import plot_bench_ra2
    cases = {}
    for case in [c for c in ["free", *OBSTACLES] if c in {n for n, _s in names}]:
        obs = [] if case == "free" else [Obstacle(*OBSTACLES[case])]
        thesis = 0.5682 if case == "free" else THESIS_OBSTACLE[case]
        cases[case] = (obs, thesis, [r for r, (c, _s) in zip(results, names) if c == case])
    png = os.path.join(args.out, "bench_rrt_ra2.png")
    if cases:
        plot_bench_ra2(arm, cases, opt, png)
        print(f"\n# figure {png}")
    else:
        print("\n# no finished run: no figure")
    end_study(stopped, 0, log)  # the failed runs were reported above


def write_ompl_logs(folder, results, names):
    """One OMPL benchmark log per case: every seed's run, its best cost over time."""
    from resarm_drake.ompl_log import write_benchmark_log
    os.makedirs(folder, exist_ok=True)
    for k, case in enumerate(dict.fromkeys(c for c, _s in names)):
        runs = [r for r, (c, _s) in zip(results, names) if c == case]
        planner = [{"time": r["wall_s"], "solved": r["best_s"] is not None and
                    bool(r.get("verified", True)), "best_cost": r["best_s"],
                    "graph_states": r["vertices"], "iterations": r["iterations"],
                    "progress": [(w, c) for w, _i, c in r["history"]]} for r in runs]
        r0 = runs[0]
        path = os.path.join(folder, f"case{k}.log")
        write_benchmark_log(path, f"resarm_drake ra2 {case}",
                            {f"resarm_drake_{r0['variant']}": planner}, r0["budget_s"],
                            seed=min(s for c, s in names if c == case),
                            setup=f"case {case}; obstacles {r0['obstacles']}; k "
                                  f"{r0['neighbors']}; metric {r0['metric']}; path bias "
                                  f"{r0['path_bias']}")
        print(f"OMPL benchmark log ({case}): {path}")


if __name__ == "__main__":
    main()
