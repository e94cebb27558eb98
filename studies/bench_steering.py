"""Benchmark of the steering functions: wall time per call and outcome over random pairs.

For each (arm, steering) pair it draws N start/goal pairs uniformly in the
joint limits x velocity bounds (seeded), calls the steering function on
each and prints the median and 90th-percentile wall time per call and the
share of each status.  Every 10th successful answer is re-simulated with the
independent DOP853 integration on the MultibodyPlant and the largest goal
error is printed.  Rows go to ``results/bench_steering.csv``.

Thesis reference: its MATLAB numerical steering took on the order of 0.2 s
per call for the one-dof arm (thesis 5.5).  Target here: ra1 bang-bang
<= 5 ms median.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import time

import numpy as np

import resarm_drake as rd
from resarm_drake.steering.verify import verify

CASES = [("linear1", "analytic"), ("linear1", "approx-analytic"), ("linear1", "bang-bang"),
         ("ra1", "approx-analytic"), ("ra1", "bang-bang")]


def run_case(arm_name, steering, n, seed):
    arm = rd.load_arm(arm_name)
    steer = rd.make_steering(arm, steering)
    rng = np.random.default_rng(seed)
    lo = np.r_[arm.joint_lower, arm.velocity_lower]
    hi = np.r_[arm.joint_upper, arm.velocity_upper]
    pairs = rng.uniform(lo, hi, size=(n, 2, lo.size))
    steer(arm.default_start, arm.default_goal)  # load the compiled kernels before timing
    times, statuses, results = [], [], []
    for a, b in pairs:
        t0 = time.perf_counter()
        res = steer(a, b)
        times.append(time.perf_counter() - t0)
        statuses.append(res.status.value)
        results.append(res)
    times = np.array(times)
    ok = [r for r in results if r.success]
    worst = 0.0
    for r in ok[::10]:
        check = verify(arm, r)
        if "model_error" not in r.info:
            worst = max(worst, check.resim_goal_error)
    row = {
        "arm": arm_name, "steering": steering, "pairs": n, "seed": seed,
        "median_ms": 1e3 * float(np.median(times)), "p90_ms": 1e3 * float(np.percentile(times, 90)),
        "mean_ms": 1e3 * float(times.mean()),
        "success": statuses.count("success") / n, "infeasible": statuses.count("infeasible") / n,
        "no_solution": statuses.count("no_solution") / n,
        "solver_failure": statuses.count("solver_failure") / n,
        "resim_checked": len(ok[::10]), "max_resim_goal_error": worst,
    }
    if "approx" in steering:
        row["mean_model_error"] = float(np.mean([r.info["model_error"] for r in ok])) if ok else float("nan")
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", type=int, default=1000, help="random pairs per case (default 1000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="50 pairs per case (smoke test)")
    ap.add_argument("--out", default="results", help="folder for the CSV")
    args = ap.parse_args(argv)
    n = 50 if args.quick else args.pairs
    if n < 1:
        ap.error("--pairs must be >= 1")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"{n} random pairs per case, seed {args.seed}")
    print(f"{'arm':8s} {'steering':16s} {'median ms':>10s} {'p90 ms':>8s} {'success':>8s} "
          f"{'infeas.':>8s} {'none':>8s} {'failure':>8s} {'max resim err':>14s}")
    rows = []
    for arm_name, steering in CASES:
        row = run_case(arm_name, steering, n, args.seed)
        rows.append(row)
        extra = (f"  (approximate: mean model error {row['mean_model_error']:.3g})"
                 if "mean_model_error" in row else "")
        print(f"{arm_name:8s} {steering:16s} {row['median_ms']:10.3f} {row['p90_ms']:8.3f} "
              f"{row['success']:8.1%} {row['infeasible']:8.1%} {row['no_solution']:8.1%} "
              f"{row['solver_failure']:8.1%} "
              f"{row['max_resim_goal_error']:14.2e}{extra}", flush=True)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "bench_steering.csv")
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    print(f"rows written to {path}")
    print("thesis: MATLAB numerical steering ~0.2 s per call (one dof); target ra1 bang-bang <= 5 ms median")


if __name__ == "__main__":
    main()
