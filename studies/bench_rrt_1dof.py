"""Benchmark of RRT* on the one-dof arms: wall time to come within 1 % and 0.5 % of the optimum.

For each arm and seed the planner runs with the thesis settings (k = 200
neighbours, cutoff 0.5, goal bias 10 %, region [-pi/3, pi/3] x [-12.5, 12.5],
metric weight 0.1) until it is within 0.5 % of the standalone optimum or its
time budget runs out.  Seeds run in parallel on the machine's cores (each run
is single-threaded, so the timings are per core).  Prints the time to 1 % and
to 0.5 % per seed and the median; rows go to ``results/bench_rrt_1dof.csv``.

Thesis: linear1 converged to 0.3379 s (0.78 % above 0.3353 s) in minutes
(4.5.2); ra1 with numerical steering needed 21 hours for 2 % and 100 hours
for 0.78 % (5.5.4).  Targets: linear1 within 0.5 % in <= 10 s median; ra1
within 1 % of 0.3290 s in <= 60 s median.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

ARMS = {"linear1": "analytic", "ra1": "bang-bang"}


def run_one(arm_name, steering, seed, budget, neighbors, cutoff, informed, margin):
    import resarm_drake as rd
    from resarm_drake.planning.presets import resolve_config

    arm = rd.load_arm(arm_name)
    steer = rd.make_steering(arm, steering)
    opt = steer(arm.default_start, arm.default_goal).duration
    # the thesis table of the arm (4.4.3 / 5.5.3: goal bias 10 %, the +-12.5 rad/s region of
    # eq. 4.29) with this run's budget, k, cutoff and options
    preset = "thesis-4.4" if arm_name == "linear1" else "thesis-5.5"
    config = resolve_config(arm_name, preset, steering=steering, time_budget=budget,
                            neighbors=neighbors, cutoff=cutoff, seed=seed, informed=informed,
                            estimate_margin=margin)
    p = rd.Scenario(arm_name, config=config).planner(arm, steer)
    t0 = time.perf_counter()
    hit = {}

    def improved(planner, c):
        for pct in (1.0, 0.5):
            if pct not in hit and c <= opt * (1 + pct / 100):
                hit[pct] = (planner.history[-1][0], planner.iteration)

    p.run(until=lambda planner: 0.5 in hit, on_improvement=improved)
    _, best = p.best_goal()
    return {"arm": arm_name, "steering": steering, "seed": seed, "optimum_s": opt,
            "best_s": best, "gap_pct": None if best is None else 100 * (best / opt - 1),
            "t_1pct_s": hit.get(1.0, (None,))[0], "it_1pct": hit.get(1.0, (None, None))[1],
            "t_05pct_s": hit.get(0.5, (None,))[0], "it_05pct": hit.get(0.5, (None, None))[1],
            "iterations": p.iteration, "vertices": p.n, "budget_s": budget,
            "neighbors": neighbors, "cutoff": cutoff, "informed": informed, "estimate_margin": margin,
            "steer_calls": p.counters["steer_calls"], "wall_s": time.perf_counter() - t0}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=float, default=180.0, help="seconds per run (default 180)")
    ap.add_argument("--neighbors", type=int, default=200)
    ap.add_argument("--cutoff", type=float, default=0.5)
    ap.add_argument("--informed", action="store_true",
                    help="informed sampling (beyond the thesis): once a solution exists, sample only "
                         "states whose time bound start -> x -> goal beats it")
    ap.add_argument("--estimate-margin", type=float, default=None, metavar="S",
                    help="skip a steering program whose switch-point estimate loses by more than S "
                         "seconds (beyond the thesis; default: solve every candidate)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--arms", nargs="+", default=list(ARMS), choices=list(ARMS))
    ap.add_argument("--quick", action="store_true", help="2 seeds, 5 s budget (smoke test)")
    ap.add_argument("--out", default="results")
    args = ap.parse_args(argv)
    seeds, budget = (2, 5.0) if args.quick else (args.seeds, args.budget)
    jobs = [(a, ARMS[a], s, budget, args.neighbors, args.cutoff, args.informed, args.estimate_margin)
            for a in args.arms for s in range(seeds)]
    print(f"{len(jobs)} runs, {args.workers} in parallel, budget {budget:g} s each, "
          f"k = {args.neighbors}, cutoff {args.cutoff}, informed sampling {args.informed}, "
          f"estimate margin {args.estimate_margin}", flush=True)
    with ProcessPoolExecutor(max_workers=args.workers) as ex:
        rows = list(ex.map(run_one, *zip(*jobs)))
    fmt = lambda v: "   -   " if v is None else f"{v:7.2f}"
    print(f"{'arm':8s} {'seed':>4s} {'t(1%) s':>8s} {'t(0.5%) s':>9s} {'best s':>9s} {'gap %':>6s} {'iters':>6s}")
    for r in rows:
        print(f"{r['arm']:8s} {r['seed']:4d} {fmt(r['t_1pct_s'])} {fmt(r['t_05pct_s'])}   "
              f"{r['best_s'] or float('nan'):.5f} {r['gap_pct'] or float('nan'):6.2f} {r['iterations']:6d}")
    for a in args.arms:
        for key, label in (("t_1pct_s", "1 %"), ("t_05pct_s", "0.5 %")):
            vals = [r[key] if r[key] is not None else np.inf for r in rows if r["arm"] == a]
            med = float(np.median(vals))
            print(f"{a}: median time to within {label}: "
                  f"{'not reached in budget' if not np.isfinite(med) else f'{med:.2f} s'} "
                  f"({sum(np.isfinite(vals))}/{len(vals)} runs reached it)")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "bench_rrt_1dof.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"rows written to {path}")
    print("thesis: linear1 0.3379 s (0.78 %) in minutes; ra1 2 % after 21 h, 0.78 % after 100 h")


if __name__ == "__main__":
    main()
