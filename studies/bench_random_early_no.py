"""Could a standalone ra2 call say "no" after its first screens?  The random pairs, by stage.

Issue 12's last open cell is the median ra2 call of the standalone set-up (``resarm
optimal`` without joint limits: the long guess, the fallback screens and the SNOPT
stage on) over the random pairs of ``bench_steering_kinds.py``, many of them without an
answer.  A call that the primary screens do not answer goes on to the long guess, the
eight fallback screens and the 32 SNOPT programs, and ends about a second later with or
without an answer; only the calls that the primary or long-guess screens answer can end
within 10 ms.  This script measures whether a rule after the primary screens could tell
the pairs that will end without an answer from those that a later stage answers, so that
the first could stop there.

Per seed it runs every random pair through the standalone steering (each call timed,
every answer re-simulated independently: DOP853 on the plant) and through the same
steering without its later stages (the time a stop after the primary screens takes), and
screens the pair's primary guesses once more, untimed, for the smallest scaled residual
that any candidate reached (``best residual``; a candidate converges below
``steering.bangbang2.SCREEN_TOLERANCE``).  It prints

* per stage that answered (``primary``, ``long``, ``fallback``, ``snopt``, ``none``: no
  answer) the calls, their median time and the 10th / 50th / 90th percentile of the best
  residual and of the pair's time bound;
* how many calls can end within 10 ms at all (those the primary or long-guess screens
  answer), and so which share of them must, for the median call to;
* for each threshold on the best residual, the rule "no primary answer and the best
  residual above it: stop": the calls without an answer that it stops, the answers it
  loses, and the calls within 10 ms and the median it would give (stopped calls at their
  stop time).

``--quick``: 6 pairs of one seed.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import resarm_drake as rd
from bench_screen_spring_table import write_rows
from bench_steering_kinds import TARGET_MS as TARGETS, pairs_of, stage_class
from resarm_drake.steering.verify import check_segments

TARGET_MS = TARGETS[2]
CLASSES = ("primary", "long", "fallback", "snopt", "none")
THRESHOLDS = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)


def best_primary_residual(steer, x0, xg):
    """The smallest scaled residual that any candidate's screen from the call's primary
    guesses reaches (the steering's own first screen, uncapped, converged or not)."""
    x0, xg = steer._checked_pair(x0, xg)
    _T, R = steer._screen_points([x0], [xg], [steer.guesses(x0, xg, None)], [np.inf])
    return float(R.min())


def calls(arm, steer, stop, pairs):
    """Per pair: the standalone call's time, the stage that answered it (``none`` where no
    verified answer), the time of the same call stopped after the primary screens, the
    best primary residual and the pair's time bound."""
    out = []
    for x0, xg, _T in pairs:
        t0 = time.perf_counter()
        res = steer(x0, xg)
        wall = time.perf_counter() - t0
        good = res.success and (check_segments(arm, x0, xg, res.segments).resim_goal_error
                                <= steer.goal_tolerance)
        t0 = time.perf_counter()
        stop(x0, xg)
        wall_stop = time.perf_counter() - t0
        cls = stage_class(res.info.get("stages", [])) if good else "none"
        out.append({"ms": 1e3 * wall, "stop_ms": 1e3 * wall_stop, "stage": cls,
                    "best_residual": best_primary_residual(steer, x0, xg),
                    "time_bound_s": float(steer.time_lower_bound(
                        np.asarray(x0, dtype=float), np.atleast_2d(xg))[0])})
    return out


def rule(rows, threshold):
    """The rule "no primary answer and best residual > threshold: stop" on a seed's calls:
    (calls without an answer stopped, answers lost, calls within the target, median ms)."""
    ms, stopped, lost = [], 0, 0
    for r in rows:
        stops = r["stage"] != "primary" and r["best_residual"] > threshold
        if stops:
            stopped += r["stage"] == "none"
            lost += r["stage"] != "none"
        ms.append(r["stop_ms"] if stops else r["ms"])
    ms = np.array(ms)
    return stopped, lost, int(np.sum(ms <= TARGET_MS)), float(np.median(ms))


def pct(values, q):
    return np.percentile(values, q) if len(values) else [np.nan] * len(q)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", default="results/bench_random_early_no")
    ap.add_argument("--quick", action="store_true", help="6 pairs of one seed")
    args = ap.parse_args(argv)
    if args.quick:
        args.pairs, args.seeds = 6, [0]
    os.makedirs(args.out, exist_ok=True)
    arm = rd.load_arm("ra2")
    steer = rd.make_steering(arm, "bang-bang", enforce_limits=False)
    # the same steering stopped after the primary screens (no long guess, no fallbacks)
    stop = rd.make_steering(arm, "bang-bang", enforce_limits=False, long_guess=0.0,
                            fallback_starts=0, fallback_snopt=False)
    for st in (steer, stop):
        st(arm.default_start, arm.default_goal)  # compile before timing
    rows, table = [], []
    for seed in args.seeds:
        seed_rows = calls(arm, steer, stop, pairs_of(arm, "random", args.pairs, seed))
        for r in seed_rows:
            r["seed"] = seed
        rows += seed_rows
        ms = np.array([r["ms"] for r in seed_rows])
        print(f"\nseed {seed}: {len(ms)} random pairs, median {np.median(ms):.2f} ms, "
              f"{int(np.sum(ms <= TARGET_MS))} within {TARGET_MS:g} ms")
        print(f"  {'stage':9s} {'calls':>5s} {'median ms':>9s}  best residual p10/p50/p90"
              f"   time bound [s] p10/p50/p90")
        for cls in CLASSES:
            sel = [r for r in seed_rows if r["stage"] == cls]
            res = pct([r["best_residual"] for r in sel], [10, 50, 90])
            tb = pct([r["time_bound_s"] for r in sel], [10, 50, 90])
            med = np.median([r["ms"] for r in sel]) if sel else np.nan
            print(f"  {cls:9s} {len(sel):5d} {med:9.1f}  {res[0]:7.3f} {res[1]:6.3f} {res[2]:6.3f}"
                  f"      {tb[0]:6.3f} {tb[1]:6.3f} {tb[2]:6.3f}")
        can = sum(r["stage"] in ("primary", "long") for r in seed_rows)
        need = int(np.ceil(len(seed_rows) / 2))
        print(f"  calls that can end within {TARGET_MS:g} ms (primary or long-guess answers): "
              f"{can}; the median needs {need} of them"
              + (f" ({100.0 * need / can:.0f} %)" if can else ""))
        print("  stop after the primary screens when their best residual > r:")
        print(f"  {'r':>5s} {'no-answer calls stopped':>23s} {'answers lost':>12s} "
              f"{'within':>6s} {'median ms':>9s}")
        for thr in (np.inf,) + THRESHOLDS:
            stopped, lost, within, med = rule(seed_rows, thr)
            table.append({"seed": seed, "threshold": thr, "none_stopped": stopped,
                          "answers_lost": lost, "within_target": within, "median_ms": med,
                          "pairs": len(seed_rows)})
            print(f"  {thr:5.2f} {stopped:23d} {lost:12d} {within:6d} {med:9.2f}")
    write_rows(os.path.join(args.out, "calls.csv"), rows)
    write_rows(os.path.join(args.out, "rule.csv"), table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
