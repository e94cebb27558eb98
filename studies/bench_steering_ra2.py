"""Benchmark of the two-dof three-switch bang-bang steering on the 100-pair protocol (thesis 6.7).

Pairs: :func:`resarm_drake.steering.pairs.reachable_pairs` (random controls
over 20 intervals of at most 0.1 s from random starts, seeded).  Variants:

* ``screened``      - the default: compiled Newton screen of all 32
  candidates (both cores), SNOPT programs for the screened ones;
  joint limits **not** enforced (the thesis's 6.7 comparison).
* ``screened+limits`` - the same, joint limits checked along every candidate.
* ``in-program``    - joint limits as path constraints inside the programs.
* ``all-snopt``     - no screen: all 32 programs solved by SNOPT from the
  thesis's initial guess (0.1 s each); limits not enforced.  Slow; it runs
  on ``--snopt-pairs`` pairs only.

Prints median / 90th-percentile wall time per call and the success rate;
every successful answer is re-simulated on the plant (DOP853) and the
largest goal error is printed.  Rows go to ``<out>/bench_steering_ra2.csv``.

Thesis: 100 % success without joint limits, about 3 s per call in MATLAB.
Target: <= 20 ms median per call on a 2-core machine, 100 % success
without joint limits.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import time

import numpy as np

import resarm_drake as rd
from resarm_drake.steering.pairs import reachable_pairs
from resarm_drake.steering.verify import check_segments

VARIANTS = {
    "screened": {"enforce_limits": False},
    "screened+limits": {},
    "in-program": {"limits_in_program": True},
    "all-snopt": {"screen": False, "enforce_limits": False},
}


def run_variant(arm, name, pairs):
    steer = rd.make_steering(arm, "bang-bang", **VARIANTS[name])
    steer(arm.default_start, arm.default_goal)  # compile / warm up before timing
    times, ok, worst, durations, per_pair = [], 0, 0.0, [], []
    for x0, xg, _T in pairs:
        t0 = time.perf_counter()
        res = steer(x0, xg)
        times.append(time.perf_counter() - t0)
        per_pair.append(res.duration if res.success else float("nan"))
        if res.success:
            ok += 1
            durations.append(res.duration)
            chk = check_segments(arm, x0, xg, res.segments)
            worst = max(worst, chk.resim_goal_error)
    times = np.array(times)
    return {"variant": name, "pairs": len(pairs), "median_ms": 1e3 * float(np.median(times)),
            "p90_ms": 1e3 * float(np.percentile(times, 90)), "mean_ms": 1e3 * float(times.mean()),
            "success": ok / len(pairs),
            "mean_duration_s": float(np.mean(durations)) if durations else float("nan"),
            "max_resim_goal_error": worst, "_per_pair": per_pair}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--snopt-pairs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true", help="5 pairs, 2 for all-snopt")
    args = ap.parse_args(argv)
    if args.quick:
        args.pairs, args.snopt_pairs = 5, 2
    arm = rd.load_arm("ra2")
    pairs = reachable_pairs(arm, args.pairs, max_interval=0.1, seed=args.seed)
    print(f"# ra2 three-switch bang-bang, {len(pairs)} pairs (6.7 protocol, seed {args.seed}); "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"{'variant':16s} {'pairs':>5s} {'median ms':>10s} {'p90 ms':>8s} {'success':>8s} "
          f"{'mean T [s]':>10s} {'max resim err':>13s}")
    rows = []
    for name in args.variants:
        sub = pairs[:args.snopt_pairs] if name == "all-snopt" else pairs
        row = run_variant(arm, name, sub)
        rows.append(row)
        print(f"{name:16s} {row['pairs']:5d} {row['median_ms']:10.2f} {row['p90_ms']:8.2f} "
              f"{100 * row['success']:7.1f}% {row['mean_duration_s']:10.4f} "
              f"{row['max_resim_goal_error']:13.2e}", flush=True)
    by = {r["variant"]: np.array(r.pop("_per_pair")) for r in rows}
    if "all-snopt" in by and "screened" in by:
        a = by["all-snopt"]
        b = by["screened"][:a.size]
        both = np.isfinite(a) & np.isfinite(b)
        worse = both & (b > a * (1 + 1e-6))
        print(f"screened vs all-snopt on the same {a.size} pairs: screened slower on {worse.sum()}"
              f" (by {100 * np.nanmax(np.where(worse, b / a - 1, np.nan)) if worse.any() else 0:.2f}"
              f" % at most), faster on {(both & (a > b * (1 + 1e-6))).sum()}, only all-snopt "
              f"found {(np.isfinite(a) & ~np.isfinite(b)).sum()}, only screened found "
              f"{(~np.isfinite(a) & np.isfinite(b)).sum()}")
    print("thesis (MATLAB fmincon, 32 programs): ~3000 ms per call, 100 % success without limits")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "bench_steering_ra2.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
