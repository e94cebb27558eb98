"""The two-dof steering's long guess against none, paired call by call.

When no primary guess of the ra2 bang-bang steering answers a pair, the
standalone steering screens the long guess (``bangbang2.LONG_GUESS`` per segment)
before its eight fallback guesses, and a call it answers ends there.  This script
times the same steering object with the long guess (``--values``, default the
module's) and without it (``long_guess = 0``, the code before), on the pairs of
``bench_steering_kinds.py`` (standalone set-up, the defaults: fallbacks and the
SNOPT stage on), alternating which goes first from call to call, and compares the
answers.

Per row and value: median and p90 wall time of each side, how many calls took at
most 10 ms (issue 12's target on the median), then how many answers are the same
(candidate, and duration within 1e-9 s; or both without an answer), how many the
long guess made faster or slower (and the largest change), and how many answers
it lost or gained.  The planner set-up has no long guess (``PLANNER_OPTIONS``).

``--no-snopt``: without the last stage (``fallback_snopt=False``), which costs a pair
without an answer about a second on both sides and touches no call within 10 ms.

``--quick``: 3 pairs of two kinds, one seed.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import resarm_drake as rd
from bench_screen_spring_table import paired_arguments, paired_calls, parse_paired, write_rows
from bench_steering_kinds import TARGET_MS as TARGETS, pairs_of
from resarm_drake.steering import bangbang2 as bb

#: issue 12's target on the median ra2 call [ms] (the long guess is ra2's)
TARGET_MS = TARGETS[2]


def compare(steer, pairs, value):
    """Each pair with ``steer.long_guess = value`` and with 0, alternating the order."""
    before = steer.long_guess

    def setup(side):
        steer.long_guess = value if side == "long" else 0.0
    try:
        times, counts, worst_slower, best_faster = paired_calls(steer, pairs, ("long", "none"),
                                                                setup)
    finally:
        steer.long_guess = before
    a, b = times["long"], times["none"]
    return {"median_none_ms": float(np.median(b)), "median_long_ms": float(np.median(a)),
            "p90_none_ms": float(np.percentile(b, 90)), "p90_long_ms": float(np.percentile(a, 90)),
            "within_none": int(np.sum(b <= TARGET_MS)), "within_long": int(np.sum(a <= TARGET_MS)),
            **counts, "worst_slower_pct": 100.0 * worst_slower,
            "best_faster_pct": 100.0 * best_faster, "pairs": len(pairs)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--values", type=float, nargs="+", default=[bb.LONG_GUESS],
                    help="long guesses to compare with none [s per segment]")
    ap.add_argument("--no-snopt", action="store_true",
                    help="without the SNOPT stage (fallback_snopt=False)")
    paired_arguments(ap, "results/bench_long_guess")
    args = parse_paired(ap, argv)
    if not all(0.0 < v <= bb.T_SEGMENT_MAX for v in args.values):
        ap.error(f"--values must be in (0, {bb.T_SEGMENT_MAX}] s")
    if "planner" in args.setups and not args.quick:
        print("(the planner set-up has no long guess: standalone only)")
    os.makedirs(args.out, exist_ok=True)
    arm = rd.load_arm("ra2")
    st = rd.make_steering(arm, "bang-bang", enforce_limits=False,
                          fallback_snopt=not args.no_snopt)
    st(arm.default_start, arm.default_goal)  # compile before timing
    print(f"long guess against none, standalone set-up, SNOPT stage "
          f"{'off' if args.no_snopt else 'on'}")
    print(f"{'kind':13s} {'seed':>4s} {'long':>5s} {'none ms':>7s} {'long ms':>7s} "
          f"{'p90 none':>8s} {'p90 long':>8s} {'<=10 none':>9s} {'<=10 long':>9s} "
          f"{'same':>8s} {'faster':>6s} {'slower':>6s} {'lost':>4s} {'gained':>6s} {'worst':>6s}")
    rows = []
    for seed in args.seeds:
        for kind in args.kinds:
            pairs = pairs_of(arm, kind, args.pairs, seed)
            for value in args.values:
                row = {"kind": kind, "seed": seed, "long_guess": value,
                       **compare(st, pairs, value)}
                rows.append(row)
                print(f"{kind:13s} {seed:4d} {value:5.3f} {row['median_none_ms']:7.2f} "
                      f"{row['median_long_ms']:7.2f} {row['p90_none_ms']:8.1f} "
                      f"{row['p90_long_ms']:8.1f} {row['within_none']:9d} "
                      f"{row['within_long']:9d} {row['same']:4d}/{row['pairs']:<3d} "
                      f"{row['faster']:6d} {row['slower']:6d} {row['lost']:4d} "
                      f"{row['gained']:6d} {row['worst_slower_pct']:+5.1f}%", flush=True)
    for value in args.values:
        sel = [r for r in rows if r["long_guess"] == value]
        total = {k: sum(r[k] for r in sel) for k in ("same", "faster", "slower", "lost",
                                                     "gained", "pairs")}
        print(f"in all, long guess {value}: " + ", ".join(f"{k} {v}" for k, v in total.items()))
    write_rows(os.path.join(args.out, "bench_long_guess.csv"), rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
