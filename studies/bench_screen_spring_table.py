"""The two-dof screen's spring table against the closed form, paired call by call.

The screen of the ra2 bang-bang steering evaluates the spring torque from a cubic
Hermite table (``bangbang2.SCREEN_SPRING_TABLE``, ``kernels.with_spring_table``)
instead of its closed form; refinement and checks use the closed form.  This
script times the same steering object both ways on the pairs of
``bench_steering_kinds.py``, alternating which goes first from call to call (so
that a machine whose speed drifts slows both alike), and compares the answers:
the same candidate and a duration within 1e-9 s counts as the same answer.

Per row: median wall time of each side, the ratio of the sums and the median of
the per-call ratios (table / closed form), and how many answers agree.

``--quick``: 3 pairs of two kinds, one seed, the standalone set-up.
"""

from __future__ import annotations

import argparse
import csv
import os
import time

import numpy as np

import resarm_drake as rd
from bench_steering_kinds import KINDS, pairs_of
from resarm_drake.steering import planner_steering


def answer(res):
    return (res.duration, res.info.get("signs"), res.info.get("switches")) if res.success \
        else None


def same(a, b):
    if a is None or b is None:
        return a is None and b is None
    return a[1:] == b[1:] and abs(a[0] - b[0]) < 1e-9


def new_counts():
    """The answer counts of a paired comparison, all zero (:func:`count_answer`)."""
    return {"same": 0, "faster": 0, "slower": 0, "lost": 0, "gained": 0}


def count_answer(counts, a, b):
    """Count answer ``a`` (the side measured) against ``b`` (the reference), both from
    :func:`answer`, in ``counts``; returns the relative change of the duration (0 unless
    both answered differently)."""
    if same(a, b):
        counts["same"] += 1
    elif a is None:
        counts["lost"] += 1
    elif b is None:
        counts["gained"] += 1
    else:
        rel = a[0] / b[0] - 1.0
        counts["slower" if rel > 0 else "faster"] += 1
        return rel
    return 0.0


def paired_calls(steer, pairs, sides, setup):
    """Each pair steered on both ``sides`` (two names), alternating which goes first from
    call to call (so that a machine whose speed drifts slows both alike); ``setup(side)``
    sets the steering up before each call.  Returns the wall times per side [ms], the
    counts of the first side's answers against the second's (:func:`count_answer`), and the
    largest relative slow-down and speed-up of the first side's durations."""
    first, second = sides
    times = {first: [], second: []}
    counts = new_counts()
    worst_slower, best_faster = 0.0, 0.0
    for i, (x0, xg, _T) in enumerate(pairs):
        got = {}
        for side in (sides if i % 2 == 0 else sides[::-1]):
            setup(side)
            t0 = time.perf_counter()
            got[side] = answer(steer(x0, xg))
            times[side].append(time.perf_counter() - t0)
        rel = count_answer(counts, got[first], got[second])
        worst_slower, best_faster = max(worst_slower, rel), min(best_faster, rel)
    return ({k: 1e3 * np.array(v) for k, v in times.items()}, counts, worst_slower,
            best_faster)


def write_rows(path, rows):
    """The rows (dicts with the same keys) as a CSV table."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def paired(steer, pairs):
    tabled, closed = steer._P_screen, steer.fast.P

    def setup(side):
        steer._P_screen = tabled if side == "table" else closed
    try:
        times, counts, _w, _b = paired_calls(steer, pairs, ("table", "closed"), setup)
    finally:
        steer._P_screen = tabled
    t, c = times["table"], times["closed"]
    return {"median_closed_ms": float(np.median(c)), "median_table_ms": float(np.median(t)),
            "sum_ratio": float(t.sum() / c.sum()), "median_ratio": float(np.median(t / c)),
            "same_answers": counts["same"], "pairs": len(pairs)}


def paired_arguments(ap, out):
    """The pair sets of a paired comparison (``--pairs --kinds --seeds --setups --out
    --quick``) on the parser ``ap``."""
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--setups", nargs="+", default=["standalone", "planner"],
                    choices=["standalone", "planner"])
    ap.add_argument("--out", default=out)
    ap.add_argument("--quick", action="store_true",
                    help="3 pairs of two kinds, one seed, the standalone set-up")


def parse_paired(ap, argv):
    """``ap.parse_args(argv)`` with ``--quick`` applied."""
    args = ap.parse_args(argv)
    if args.quick:
        args.pairs, args.kinds, args.seeds, args.setups = 3, ["6.7", "near-limits"], [0], \
            ["standalone"]
    return args


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    paired_arguments(ap, "results/bench_screen_spring_table")
    args = parse_paired(ap, argv)
    os.makedirs(args.out, exist_ok=True)
    arm = rd.load_arm("ra2")
    steers = {"standalone": rd.make_steering(arm, "bang-bang", enforce_limits=False),
              "planner": planner_steering(arm, "bang-bang")}
    rows = []
    print(f"{'set-up':10s} {'kind':13s} {'seed':>4s} {'closed ms':>9s} {'table ms':>8s} "
          f"{'sum ratio':>9s} {'med ratio':>9s} {'same':>8s}")
    for setup in args.setups:
        st = steers[setup]
        st(arm.default_start, arm.default_goal)  # compile before timing
        for seed in args.seeds:
            for kind in args.kinds:
                row = {"setup": setup, "kind": kind, "seed": seed,
                       **paired(st, pairs_of(arm, kind, args.pairs, seed))}
                rows.append(row)
                print(f"{setup:10s} {kind:13s} {seed:4d} {row['median_closed_ms']:9.2f} "
                      f"{row['median_table_ms']:8.2f} {row['sum_ratio']:9.3f} "
                      f"{row['median_ratio']:9.3f} {row['same_answers']:4d}/{row['pairs']:<3d}",
                      flush=True)
    write_rows(os.path.join(args.out, "bench_screen_spring_table.csv"), rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
