"""Steering speed on every kind of pair, both arms, and the ra2 planner's iterations per second.

Pair kinds (seeded; the goal of a reachable pair is the end of random
controls from its start, :func:`resarm_drake.steering.pairs.reachable_pairs`):

* ``6.7``          the thesis 6.7 protocol: 20 intervals of at most 0.1 s, starts
                   with speeds in +-5 rad/s;
* ``short-moving`` 20 intervals of at most 0.01 s (at most 0.2 s apart), starts with
                   speeds in +-8 rad/s, so both ends move;
* ``long``         20 intervals of at most 0.04 s (0.2 to 0.8 s apart), starts with
                   speeds in +-8 rad/s;
* ``near-limits``  the 6.7 protocol from starts within 0.15 rad of a joint limit;
* ``fast-moving``  20 intervals of at most 0.04 s, starts with speeds in +-12 rad/s (the
                   sampling region's bound on the first joint; added after the targets were
                   met on the other kinds, as a kind that no setting was tuned on);
* ``random``       start and goal uniform in the default sampling region: many are
                   infeasible (how fast a call says no).

A call counts as a success only when its answer, re-simulated independently
(DOP853 on the plant), reaches the goal within the steering's tolerance
(``unverified`` counts the answers that did not).  Each call is timed; its
time is split into the screen (ra2), the programs and the rest (Python,
re-simulation of the answer) from the call's own ``info``.  Two steering
set-ups on ra2: ``planner`` (as ``plan()`` builds it: joint limits enforced,
no multi-start fallback, no second screen guess, no long guess) and
``standalone`` (as ``resarm optimal`` without joint limits: the second guess
from the time bound, the long guess and the default fallbacks; the thesis 6.7
comparison, where every reachable pair must succeed).  Every successful answer
is re-simulated independently (DOP853) and the largest goal error printed.

The rows of calls that needed a later stage are followed by how many calls
each stage answered (the primary screens, the long guess's screen, the fallback
screens, the SNOPT programs) and their median times.

``--planner S`` also runs the ra2 planner with the default settings (polish
off, so that the tree's own rate is measured) for S seconds per seed, with
batched rewire screens (the default) and without, and prints iterations per
second and steering calls per iteration.

Each row also counts the calls that end within the arm's target (``<=target``): the median
is within it only when they are at least half of the calls.

The wall times move with the machine (on this 2-core machine by up to 1.9x within hours
with the same code), so the run starts and ends with a machine reference: a fixed compiled
loop, the same kind of loop on two threads at once with a small allocation per step (as
the steering's screen runs), and a fixed Python loop, none of which a change to the project
touches.  Compare runs only beside it; changes are measured paired, call by call in one
process.

Each row also prints the share of the CPUs' time that the virtual machine's host took while
the row ran (``steal %``, from ``/proc/stat``; nan where there is none).  On this 2-core
machine it read 0-35 % in 5 s samples on 2026-12-21, and a row measured in such a spell can
read up to twice the time of the same calls a minute later.

Targets (issue 12): ra1 feasible pairs <= 2 ms median, ra2 <= 10 ms median
on every kind with 100 % success on reachable pairs without joint limits;
the thesis: about 3 s per ra2 call (MATLAB).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import time

import numpy as np
from numba import njit, prange

import resarm_drake as rd
from resarm_drake.planning.presets import REGION_1DOF, REGION_RA2
from resarm_drake.steering import planner_steering
from resarm_drake.steering.pairs import reachable_pairs
from resarm_drake.steering.verify import check_segments

KINDS = ("6.7", "short-moving", "long", "near-limits", "fast-moving", "random")
#: Issue 12's targets for the median call [ms] by the arm's number of joints: each row
#: counts the calls within its arm's.
TARGET_MS = {1: 2.0, 2: 10.0}


def pairs_of(arm, kind, n, seed):
    if kind == "6.7":
        return reachable_pairs(arm, n, 0.1, seed=seed)
    if kind == "short-moving":
        return reachable_pairs(arm, n, 0.01, seed=seed, start_speed=8.0)
    if kind == "long":
        out = []
        s = seed
        while len(out) < n:
            out += [p for p in reachable_pairs(arm, n, 0.04, seed=s, start_speed=8.0)
                    if p[2] >= 0.2]
            s += 1000
        return out[:n]
    if kind == "fast-moving":
        return reachable_pairs(arm, n, 0.04, seed=seed, start_speed=12.0)
    rng = np.random.default_rng(seed)
    if kind == "near-limits":
        out = []
        while len(out) < n:
            for x0, xg, T in reachable_pairs(arm, 4 * n, 0.1, seed=int(rng.integers(1 << 30))):
                lo, hi = arm.joint_lower, arm.joint_upper
                if np.any(np.minimum(x0[:arm.ndof] - lo, hi - x0[:arm.ndof]) < 0.15):
                    out.append((x0, xg, T))
        return out[:n]
    if kind == "random":
        lo, hi = (np.array(b) for b in (REGION_RA2 if arm.ndof == 2 else REGION_1DOF))
        return [(rng.uniform(lo, hi), rng.uniform(lo, hi), float("nan")) for _ in range(n)]
    raise ValueError(kind)


def steerings(arm):
    if arm.ndof == 2:
        return {"planner": planner_steering(arm, "bang-bang"),
                "standalone": rd.make_steering(arm, "bang-bang", enforce_limits=False)}
    # the one-dof steering has no joint-limit switch: one set-up serves both
    return {"planner": rd.make_steering(arm, "bang-bang")}


STAGE_CLASSES = ("primary", "long", "fallback", "snopt")


def stage_class(stages):
    """The last class of stage a ra2 call ran: only the primary screens, the long guess's
    screen, the fallback screens, or the SNOPT programs too (``info["stages"]``; "primary"
    for ra1)."""
    if any(s.startswith("snopt") for s in stages[1:]):
        return "snopt"  # the fallback programs (screen=False solves them as its first stage)
    if any(s.startswith("fallback") for s in stages):
        return "fallback"
    if any(s.startswith("long") for s in stages):
        return "long"
    return "primary"


def cpu_times(path="/proc/stat"):
    """(all, stolen) CPU time in clock ticks since boot, summed over the CPUs, from the first
    line of ``/proc/stat`` (Linux); None where it cannot be read.  Stolen time is the time
    a virtual machine's host ran something else while this machine had work to run."""
    try:
        with open(path) as f:
            fields = f.readline().split()
        if not fields or fields[0] != "cpu":
            return None
        # user nice system idle iowait irq softirq steal (guest time is counted in user)
        ticks = [int(x) for x in fields[1:9]]
    except (OSError, ValueError):
        return None
    return sum(ticks), (ticks[7] if len(ticks) > 7 else 0)


def steal_pct(before, after):
    """The share of the CPUs' time [%] that the host took between two :func:`cpu_times`
    (nan where either is missing or no time passed)."""
    if before is None or after is None or after[0] <= before[0]:
        return float("nan")
    return 100.0 * (after[1] - before[1]) / (after[0] - before[0])


def run_kind(arm, steer, pairs):
    times, screen, ok, worst, unverified, reach = [], [], [], 0.0, 0, []
    cpu0 = cpu_times()
    for x0, xg, _T in pairs:
        t0 = time.perf_counter()
        res = steer(x0, xg)
        times.append(time.perf_counter() - t0)
        screen.append(float(res.info.get("screen_s", 0.0)))
        reach.append(stage_class(res.info.get("stages", [])))
        good = res.success
        if res.success:
            chk = check_segments(arm, x0, xg, res.segments)
            # a success counts only when the independent re-simulation reaches the goal too
            good = chk.resim_goal_error <= steer.goal_tolerance
            unverified += not good
            if good:
                worst = max(worst, chk.resim_goal_error)
        ok.append(good)
    cpu1 = cpu_times()
    t = 1e3 * np.array(times)
    s = 1e3 * np.array(screen)
    ok = np.array(ok)
    row = {"median_ms": float(np.median(t)), "p90_ms": float(np.percentile(t, 90)),
           "success_pct": 100.0 * ok.mean(),
           # the calls that end within the target: the median is within it only when these
           # are at least half of the calls
           "within_target": int(np.sum(t <= TARGET_MS[arm.ndof])),
           "median_ok_ms": float(np.median(t[ok])) if ok.any() else float("nan"),
           "median_failed_ms": float(np.median(t[~ok])) if (~ok).any() else float("nan"),
           "screen_share_pct": 100.0 * s.sum() / max(t.sum(), 1e-12),
           "max_resim_goal_error": worst, "unverified": unverified,
           # the CPU time the virtual machine's host took during the row: a row measured in
           # a spell of it is slower with the same code
           "steal_pct": steal_pct(cpu0, cpu1)}
    # which stage the calls needed: answered by the primary screens, by the fallback
    # screens, by the SNOPT programs, or not at all (and their median times)
    reach = np.array(reach)
    for cls in STAGE_CLASSES:
        sel = (reach == cls) & ok
        row[f"n_{cls}"] = int(sel.sum())
        row[f"ms_{cls}"] = float(np.median(t[sel])) if sel.any() else float("nan")
    row["n_none"] = int((~ok).sum())
    return row


@njit(cache=True)
def _reference_loop(n):
    """RK4 of a pendulum, n steps of 1 ms: fixed compiled arithmetic and sin calls."""
    x, v, h = 1.0, 0.0, 1e-3
    for _ in range(n):
        k1x, k1v = v, -math.sin(x)
        k2x, k2v = v + 0.5 * h * k1v, -math.sin(x + 0.5 * h * k1x)
        k3x, k3v = v + 0.5 * h * k2v, -math.sin(x + 0.5 * h * k2x)
        k4x, k4v = v + h * k3v, -math.sin(x + h * k3x)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return x


@njit(cache=True, parallel=True)
def _reference_loop_threads(n):
    """A pendulum loop like :func:`_reference_loop` (midpoint steps of 1 ms) on two threads
    at once, n steps each, with one small array allocated per step (as the steering's screen
    runs: two threads, fresh small arrays)."""
    out = np.zeros(2)
    for k in prange(2):
        x, v, h = 1.0 + k, 0.0, 1e-3
        for _ in range(n):
            s = np.empty(2)
            s[0] = x + 0.5 * h * v
            s[1] = v - 0.5 * h * math.sin(x)
            x, v = x + h * s[1], v - h * math.sin(s[0])
        out[k] = x
    return out


def machine_reference():
    """Best of five [ms]: 1e6 compiled pendulum RK4 steps; 1e6 midpoint steps on each of
    two threads at once, with a small allocation per step; and a pure-Python loop of 2e5
    float operations (all independent of the project's code)."""
    _reference_loop(10)
    _reference_loop_threads(10)
    compiled, threads, python = [], [], []
    for _ in range(5):
        t0 = time.perf_counter()
        _reference_loop(1_000_000)
        compiled.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        _reference_loop_threads(1_000_000)
        threads.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        acc = 0.0
        for i in range(200_000):
            acc += math.sqrt(i + acc * 1e-9)
        python.append(time.perf_counter() - t0)
    return 1e3 * min(compiled), 1e3 * min(threads), 1e3 * min(python)


def print_machine_reference(when):
    c, t, p = machine_reference()
    print(f"# machine reference ({when}): compiled loop {c:.1f} ms, two-thread loop {t:.1f} ms, "
          f"Python loop {p:.1f} ms", flush=True)


def planner_run(seconds, seed, **kw):
    """One ra2 planner run with the default settings, polish off (``kw`` to ``rd.plan``):
    its iterations, iterations per second, steering calls per iteration and best path."""
    out = rd.plan("ra2", time_budget=seconds, polish=False, seed=seed, **kw)
    return {"iterations": out["iterations"],
            "it_per_s": out["iterations"] / out["planner_wall_s"],
            "steer_per_it": out["steer_calls"] / max(1, out["iterations"]),
            "best_s": out["duration"]}


def planner_rate(seconds, seeds):
    """The ra2 planner's rate per seed, with batched rewire screens (the default) and
    without (one steering call at a time), one after the other on the same machine."""
    return [{"seed": seed, "batch": batch, **planner_run(seconds, seed, batch=batch)}
            for seed in seeds for batch in (True, False)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100, help="pairs per kind")
    ap.add_argument("--arms", nargs="+", default=["ra1", "ra2"])
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--planner", type=float, default=0.0, metavar="S",
                    help="also time the ra2 planner for S seconds per seed")
    ap.add_argument("--planner-seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", default="results/bench_steering_kinds")
    ap.add_argument("--quick", action="store_true", help="3 pairs per kind, planner 5 s, seed 0")
    args = ap.parse_args(argv)
    if args.quick:
        args.pairs, args.planner, args.planner_seeds = 3, 5.0, [0]
    os.makedirs(args.out, exist_ok=True)
    print_machine_reference("start")
    rows = []
    print(f"{'arm':4s} {'steering':10s} {'kind':13s} {'median ms':>9s} {'p90 ms':>8s} "
          f"{'ok %':>6s} {'ok ms':>7s} {'fail ms':>7s} {'screen %':>8s} {'resim err':>9s} "
          f"{'unverif':>7s} {'<=target':>8s} {'steal %':>7s}")
    for name in args.arms:
        arm = rd.load_arm(name)
        steers = steerings(arm)
        for st in steers.values():
            st(arm.default_start, arm.default_goal)  # compile before timing
        for kind in args.kinds:
            pairs = pairs_of(arm, kind, args.pairs, args.seed)
            for label, st in steers.items():
                row = {"arm": name, "steering": label, "kind": kind, "pairs": len(pairs),
                       **run_kind(arm, st, pairs)}
                rows.append(row)
                print(f"{name:4s} {label:10s} {kind:13s} {row['median_ms']:9.2f} "
                      f"{row['p90_ms']:8.2f} {row['success_pct']:6.1f} {row['median_ok_ms']:7.2f} "
                      f"{row['median_failed_ms']:7.2f} {row['screen_share_pct']:8.1f} "
                      f"{row['max_resim_goal_error']:9.1e} {row['unverified']:7d} "
                      f"{row['within_target']:8d} {row['steal_pct']:7.1f}", flush=True)
                if row["n_long"] or row["n_fallback"] or row["n_snopt"]:
                    print("     answered by " + ", ".join(
                        f"{cls} {row['n_' + cls]} ({row['ms_' + cls]:.1f} ms)"
                        for cls in STAGE_CLASSES)
                        + f"; no answer {row['n_none']} ({row['median_failed_ms']:.1f} ms)",
                        flush=True)
    with open(os.path.join(args.out, "bench_steering_kinds.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    if args.planner > 0:
        print(f"\n# ra2 planner, default settings, polish off, {args.planner:g} s per seed")
        prow = planner_rate(args.planner, args.planner_seeds)
        for r in prow:
            print(f"  seed {r['seed']} batch {str(r['batch']):5s}: {r['iterations']} iterations, "
                  f"{r['it_per_s']:.2f} it/s, "
                  f"{r['steer_per_it']:.1f} steering calls per iteration, best {r['best_s']}")
        with open(os.path.join(args.out, "planner_rate.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(prow[0]))
            w.writeheader()
            w.writerows(prow)
    print_machine_reference("end")
    print("thesis: ~3000 ms per ra2 call (MATLAB fmincon, 32 programs)")


if __name__ == "__main__":
    main()
