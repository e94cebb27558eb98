"""The two-dof screen's longer first steps against 20 ms throughout, paired call by call.

The primary screens of the ra2 bang-bang steering take their first
``bangbang2.SCREEN_COARSE_ITERATIONS`` Newton iterations with RK4 steps of up to
``bangbang2.SCREEN_H_COARSE`` (most candidates without a root stop there), then
simulate the iterate again at ``SCREEN_H`` and go on at that step, on whose model
alone a candidate converges.  This script times the same steering object with
that setting (``--h-coarse``, default the module's) and with 20 ms steps
throughout (``SCREEN_H_COARSE = 0``, the code before), on the pairs of
``bench_steering_kinds.py``, alternating which goes first from call to call (so
that a machine whose speed drifts slows both alike), and compares the answers.

Per row: median wall time of each side, the ratio of the sums and the median of
the per-call ratios (coarse / 20 ms), then how many answers are the same
(candidate, and duration within 1e-9 s; or both without an answer), how many
the coarse steps made faster or slower (and the largest change), and how many
answers they lost or gained.

``--iterations-against K`` compares the module's settings with the same steps over
K coarse iterations instead (``SCREEN_COARSE_ITERATIONS``; "coarse" is then the
module's, "fine" the other).

``--planner S`` also runs the ra2 planner (default settings, polish off) for S
seconds per seed both ways, in one process, alternating which goes first from seed
to seed, and prints iterations per second and the path's duration.

``--quick``: 3 pairs of two kinds, one seed, the standalone set-up.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import resarm_drake as rd
from bench_screen_spring_table import paired_arguments, paired_calls, parse_paired, write_rows
from bench_steering_kinds import pairs_of, planner_run
from resarm_drake.steering import bangbang2 as bb
from resarm_drake.steering import planner_steering


def compare(steer, pairs, h_coarse, iterations_against=None):
    h0, n_coarse = bb.SCREEN_H_COARSE, bb.SCREEN_COARSE_ITERATIONS

    def setup(side):
        if iterations_against is None:
            bb.SCREEN_H_COARSE = h_coarse if side == "coarse" else 0.0
        else:
            bb.SCREEN_H_COARSE = h_coarse
            bb.SCREEN_COARSE_ITERATIONS = n_coarse if side == "coarse" else iterations_against
    try:
        times, counts, worst_slower, best_faster = paired_calls(steer, pairs,
                                                                ("coarse", "fine"), setup)
    finally:
        bb.SCREEN_H_COARSE, bb.SCREEN_COARSE_ITERATIONS = h0, n_coarse
    c, f = times["coarse"], times["fine"]
    return {"median_fine_ms": float(np.median(f)), "median_coarse_ms": float(np.median(c)),
            "sum_ratio": float(c.sum() / f.sum()), "median_ratio": float(np.median(c / f)),
            **counts, "worst_slower_pct": 100.0 * worst_slower,
            "best_faster_pct": 100.0 * best_faster, "pairs": len(pairs)}


def planner_rows(seconds, seeds, h_coarse):
    h0 = bb.SCREEN_H_COARSE
    rows = []
    try:
        for seed in seeds:
            for hc in ((h_coarse, 0.0) if seed % 2 == 0 else (0.0, h_coarse)):
                bb.SCREEN_H_COARSE = hc
                rows.append({"seed": seed, "h_coarse": hc, **planner_run(seconds, seed)})
                r = rows[-1]
                print(f"planner seed {seed} h_coarse {hc}: {r['iterations']} iterations, "
                      f"{r['it_per_s']:.2f} it/s, {r['steer_per_it']:.1f} steering calls per "
                      f"iteration, best {r['best_s']:.6f} s", flush=True)
    finally:
        bb.SCREEN_H_COARSE = h0
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h-coarse", type=float, default=bb.SCREEN_H_COARSE)
    ap.add_argument("--iterations-against", type=int, default=None, metavar="K")
    ap.add_argument("--planner", type=float, default=0.0, metavar="S")
    paired_arguments(ap, "results/bench_screen_coarse_step")
    args = parse_paired(ap, argv)
    if not args.h_coarse > 0.0:
        ap.error("--h-coarse must be positive")
    os.makedirs(args.out, exist_ok=True)
    arm = rd.load_arm("ra2")
    steers = {"standalone": rd.make_steering(arm, "bang-bang", enforce_limits=False),
              "planner": planner_steering(arm, "bang-bang")}
    if args.iterations_against is None:
        print(f"SCREEN_H_COARSE {args.h_coarse} s against {bb.SCREEN_H} s throughout "
              f"({bb.SCREEN_COARSE_ITERATIONS} coarse iterations)")
    else:
        print(f"{bb.SCREEN_COARSE_ITERATIONS} coarse iterations ('coarse') against "
              f"{args.iterations_against} ('20ms' column), both at {args.h_coarse} s")
    print(f"{'set-up':10s} {'kind':13s} {'seed':>4s} {'20ms ms':>7s} {'coarse':>6s} "
          f"{'sum ratio':>9s} {'med ratio':>9s} {'same':>8s} {'faster':>6s} {'slower':>6s} "
          f"{'lost':>4s} {'gained':>6s} {'worst':>6s}")
    rows = []
    for setup in args.setups:
        st = steers[setup]
        st(arm.default_start, arm.default_goal)  # compile before timing
        for seed in args.seeds:
            for kind in args.kinds:
                row = {"setup": setup, "kind": kind, "seed": seed, "h_coarse": args.h_coarse,
                       **compare(st, pairs_of(arm, kind, args.pairs, seed), args.h_coarse,
                                 args.iterations_against)}
                rows.append(row)
                print(f"{setup:10s} {kind:13s} {seed:4d} {row['median_fine_ms']:7.2f} "
                      f"{row['median_coarse_ms']:6.2f} {row['sum_ratio']:9.3f} "
                      f"{row['median_ratio']:9.3f} {row['same']:4d}/{row['pairs']:<3d} "
                      f"{row['faster']:6d} {row['slower']:6d} {row['lost']:4d} "
                      f"{row['gained']:6d} {row['worst_slower_pct']:+5.1f}%", flush=True)
    total = {k: sum(r[k] for r in rows) for k in ("same", "faster", "slower", "lost", "gained",
                                                   "pairs")}
    print("in all: " + ", ".join(f"{k} {v}" for k, v in total.items()))
    write_rows(os.path.join(args.out, "bench_screen_coarse_step.csv"), rows)
    if args.planner > 0:
        rd.plan("ra2", time_budget=3, polish=False, seed=9)  # compile the planner's paths
        write_rows(os.path.join(args.out, "planner_coarse_step.csv"),
                   planner_rows(args.planner, args.seeds, args.h_coarse))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
