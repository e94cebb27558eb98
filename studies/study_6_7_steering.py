"""Thesis 6.7: the two-dof steering functions compared, their optimality, and joint-limit crossing.

Part A (Fig. 6.13): on pairs of the 6.7 protocol (random controls over 20
intervals of at most 0.1 s), without joint limits:
  BB      three-switch bang-bang (compiled screen + SNOPT programs)
  BB-MS   the same with 16 seeded multi-starts per candidate (GlobalSearch's role)
  PWC-1/2 piecewise-constant control, 10 intervals, h = 0.01 / 0.001 s
  PWL-1/2 piecewise-linear control, 10 points, h = 0.01 / 0.001 s
Success = reached the goal within 1e-6 (scaled) in the steering's own
integration; every success is also re-simulated on the plant (DOP853) and
the share within 1e-3 of the goal is reported ("re-sim ok").  Mean duration
is over the pairs every method solved; compute time is per pair.

Part B (Fig. 6.14): on the first pairs, BB against PWC with h = 0.001 and
many random starts (the thesis: 1000 and 5000 starts).

Part C (Fig. 6.15): BB with the joint limits enforced, on 100 pairs whose
generating trajectories (within the joint limits) last at most 2 / 1 / 0.5 /
0.2 s; with the limits checked after solving (the thesis) and as path
constraints inside the programs (its recommendation, 7.2).

Writes ``<out>/study_6_7_{compare,optimality,limits}.csv`` and a PNG.
"""

from __future__ import annotations

import argparse
import csv
import os
import time

import numpy as np

import resarm_drake as rd
from resarm_drake.steering.direct import PiecewiseControlSteering
from resarm_drake.steering.pairs import reachable_pairs
from resarm_drake.steering.verify import check_segments

RESIM_OK = 1e-3
THESIS_LIMITS = {2.0: 14, 1.0: 18, 0.5: 41, 0.2: 82}  # success % with limits, Fig. 6.15
#: Fig. 6.13 as the thesis describes it: BB and BB-GS 100 %, the others >= 94 %;
#: compute time ~3 s (BB), ~93 s (BB-GS), ~400 s (h = 0.001), ~50 s (h = 0.01)
THESIS_COMPARE = {"BB": (100, 3.0), "BB-MS": (100, 93.0), "PWC-1": (">=94", 50.0),
                  "PWC-2": (">=94", 400.0), "PWL-1": (">=94", 50.0), "PWL-2": (">=94", 400.0)}


def methods(arm, ms_starts, pw_starts):
    return {
        "BB": rd.make_steering(arm, "bang-bang", enforce_limits=False),
        "BB-MS": rd.make_steering(arm, "bang-bang", enforce_limits=False, multistart=ms_starts,
                                  all_optima=True),
        "PWC-1": PiecewiseControlSteering(arm, "constant", h=0.01, starts=pw_starts),
        "PWC-2": PiecewiseControlSteering(arm, "constant", h=0.001, starts=pw_starts),
        "PWL-1": PiecewiseControlSteering(arm, "linear", h=0.01, starts=pw_starts),
        "PWL-2": PiecewiseControlSteering(arm, "linear", h=0.001, starts=pw_starts),
    }


def part_a(arm, pairs, ms_starts, pw_starts, which, seed):
    ms = methods(arm, ms_starts, pw_starts)
    rows, durations = [], {}
    for name in which:
        st = ms[name]
        st(pairs[0][0], pairs[0][1])  # compile before timing
        d, walls, resim_ok = [], [], 0
        for x0, xg, _T in pairs:
            t0 = time.perf_counter()
            res = st(x0, xg)
            walls.append(time.perf_counter() - t0)
            d.append(res.duration if res.success else np.nan)
            if res.success:
                resim_ok += check_segments(arm, x0, xg, res.segments).resim_goal_error <= RESIM_OK
        durations[name] = np.array(d)
        n_ok = int(np.isfinite(durations[name]).sum())
        rows.append({"method": name, "pairs": len(pairs), "seed": seed,
                     "budget": f"{len(pairs)} pairs, {pw_starts} starts (PWC / PWL), "
                               f"{ms_starts} (BB-MS)",
                     "success_pct": 100 * n_ok / len(pairs),
                     "resim_ok_pct": 100 * resim_ok / len(pairs),
                     "mean_wall_s": float(np.mean(walls)),
                     "thesis_success_pct": THESIS_COMPARE[name][0],
                     "thesis_wall_s": THESIS_COMPARE[name][1]})
        print(f"  {name:6s} success {rows[-1]['success_pct']:5.1f} %  re-sim ok "
              f"{rows[-1]['resim_ok_pct']:5.1f} %  {rows[-1]['mean_wall_s'] * 1e3:9.1f} ms/pair",
              flush=True)
    common = np.all([np.isfinite(v) for v in durations.values()], axis=0)
    for r in rows:
        v = durations[r["method"]][common]
        r["mean_duration_s"] = float(v.mean()) if v.size else float("nan")
        r["pairs_in_mean"] = int(common.sum())
    return rows


def part_b(arm, pairs, starts, h, seed):
    bb = rd.make_steering(arm, "bang-bang", enforce_limits=False)
    pwc = PiecewiseControlSteering(arm, "constant", h=h, starts=starts, seed=1)
    rows = []
    for k, (x0, xg, _T) in enumerate(pairs):
        t0 = time.perf_counter()
        a = bb(x0, xg)
        ta = time.perf_counter() - t0
        t0 = time.perf_counter()
        b = pwc(x0, xg)
        tb = time.perf_counter() - t0
        rows.append({"pair": k, "seed": seed, "budget": f"{starts} PWC starts, h {h:g} s",
                     "bb_s": a.duration, "bb_wall_s": ta,
                     f"pwc_ms{starts}_s": b.duration, "pwc_wall_s": tb,
                     "pwc_better_pct": 100 * (1 - b.duration / a.duration)
                     if a.success and b.success else float("nan")})
        print(f"  pair {k}: BB {a.duration:.4f} s ({ta * 1e3:.0f} ms), PWC-MS {b.duration:.4f} s "
              f"({tb:.1f} s)", flush=True)
    return rows


def part_c(arm, n, seed):
    rows = []
    enforce = rd.make_steering(arm, "bang-bang")
    inprog = rd.make_steering(arm, "bang-bang", limits_in_program=True)
    free = rd.make_steering(arm, "bang-bang", enforce_limits=False)
    for T, thesis in THESIS_LIMITS.items():
        pairs = reachable_pairs(arm, n, max_interval=T / 20, seed=seed, within_limits=True)
        counts = {"checked": 0, "in_program": 0, "no_limits": 0, "fastest_only": 0}
        t0 = time.perf_counter()
        for x0, xg, _T in pairs:
            for key, st in (("checked", enforce), ("in_program", inprog), ("no_limits", free)):
                r = st(x0, xg)
                if r.success and key != "no_limits":
                    assert check_segments(arm, x0, xg, r.segments).within_joint_limits
                counts[key] += r.success
                if key == "no_limits" and r.success:
                    # the thesis's reading (hypothesis): only the fastest candidate is
                    # checked against the limits; when it crosses one, the call fails
                    counts["fastest_only"] += check_segments(arm, x0, xg,
                                                             r.segments).within_joint_limits
        rows.append({"max_generating_s": T, "pairs": n, "seed": seed,
                     "budget": f"{n} pairs",
                     "success_pct_limits_checked": 100 * counts["checked"] / n,
                     "success_pct_fastest_only": 100 * counts["fastest_only"] / n,
                     "success_pct_limits_in_program": 100 * counts["in_program"] / n,
                     "success_pct_without_limits": 100 * counts["no_limits"] / n,
                     "thesis_success_pct": thesis, "wall_s": time.perf_counter() - t0})
        print(f"  <= {T:3.1f} s: limits checked {rows[-1]['success_pct_limits_checked']:5.1f} %, "
              f"in program {rows[-1]['success_pct_limits_in_program']:5.1f} %, fastest candidate "
              f"only {rows[-1]['success_pct_fastest_only']:5.1f} %, without limits "
              f"{rows[-1]['success_pct_without_limits']:5.1f} %  (thesis {thesis} %)", flush=True)
    return rows


def write(path, rows):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def plot(rows_a, rows_c, path):
    """Fig. 6.13 (duration, success, time per method) and Fig. 6.15 (joint-limit crossing)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 4, figsize=(16, 3.8))
    names = [r["method"] for r in rows_a if r["method"] in THESIS_COMPARE]
    sub = [r for r in rows_a if r["method"] == "BB (PW subset)"]
    main_rows = [r for r in rows_a if r["method"] in THESIS_COMPARE]
    ax[0].bar(names, [r["mean_duration_s"] for r in main_rows])
    if sub:
        ax[0].axhline(sub[0]["mean_duration_s"], color="k", ls="--", lw=1,
                      label="BB on the PWC/PWL pairs")
        ax[0].legend(fontsize=7, loc="lower right")
    ax[0].set_title(f"mean duration [s] (BB: {main_rows[0]['pairs']} pairs, PW: "
                    f"{main_rows[-1]['pairs']})")
    rows_a = main_rows
    ax[1].bar(names, [r["success_pct"] for r in rows_a])
    ax[1].set_title("success [%]")
    ax[2].bar(names, [r["mean_wall_s"] for r in rows_a])
    ax[2].set_yscale("log")
    ax[2].set_title("compute time per pair [s]")
    Ts = [r["max_generating_s"] for r in rows_c]
    x = np.arange(len(Ts))
    w = 0.2
    ax[3].bar(x - 1.5 * w, [r["success_pct_limits_checked"] for r in rows_c], w,
              label="ours, every candidate checked")
    ax[3].bar(x - 0.5 * w, [r["success_pct_limits_in_program"] for r in rows_c], w,
              label="ours, limits in the program")
    ax[3].bar(x + 0.5 * w, [r["success_pct_fastest_only"] for r in rows_c], w,
              label="ours, fastest candidate only")
    ax[3].bar(x + 1.5 * w, [r["thesis_success_pct"] for r in rows_c], w, label="thesis")
    ax[3].set_xticks(x, [f"<= {t} s" for t in Ts])
    ax[3].set_title("success with joint limits [%] (Fig. 6.15)")
    ax[3].legend(fontsize=7)
    for a in ax[:3]:
        a.tick_params(axis="x", rotation=45)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100, help="pairs for BB / BB-MS (part A)")
    ap.add_argument("--pw-pairs", type=int, default=10, help="pairs for the PWC / PWL methods")
    ap.add_argument("--pw-starts", type=int, default=2, help="starts per PWC / PWL call")
    ap.add_argument("--ms-starts", type=int, default=16)
    ap.add_argument("--opt-pairs", type=int, default=3, help="pairs of part B")
    ap.add_argument("--opt-starts", type=int, default=10, help="PWC starts in part B")
    ap.add_argument("--limit-pairs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results/study_6_7")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.pairs, args.pw_pairs, args.pw_starts, args.ms_starts = 3, 1, 1, 2
        args.opt_pairs, args.opt_starts, args.limit_pairs = 1, 1, 3
    pw_methods = ["PWC-1", "PWL-1"] if args.quick else ["PWC-1", "PWC-2", "PWL-1", "PWL-2"]
    os.makedirs(args.out, exist_ok=True)
    arm = rd.load_arm("ra2")
    pairs = reachable_pairs(arm, max(args.pairs, args.pw_pairs), max_interval=0.1, seed=args.seed)
    print(f"# part A: steering functions compared, without joint limits "
          f"(BB on {args.pairs} pairs, PWC/PWL on {args.pw_pairs})")
    rows_a = part_a(arm, pairs[:args.pairs], args.ms_starts, args.pw_starts, ["BB", "BB-MS"],
                    args.seed)
    rows_pw = part_a(arm, pairs[:args.pw_pairs], args.ms_starts, args.pw_starts,
                     ["BB", *pw_methods], args.seed)
    rows_a = rows_a + [r for r in rows_pw if r["method"] != "BB"]
    for r in rows_pw:  # mean durations on the PWC/PWL subset, BB beside them
        if r["method"] == "BB":
            r["method"] = "BB (PW subset)"
            rows_a.append(r)
    write(os.path.join(args.out, "study_6_7_compare.csv"), rows_a)
    print(f"# part B: BB against PWC with {args.opt_starts} starts (h = 0.001; 0.01 in --quick)")
    rows_b = part_b(arm, pairs[:args.opt_pairs], args.opt_starts, 0.01 if args.quick else 0.001,
                    args.seed)
    write(os.path.join(args.out, "study_6_7_optimality.csv"), rows_b)
    print(f"# part C: joint-limit crossing, {args.limit_pairs} pairs per set")
    rows_c = part_c(arm, args.limit_pairs, args.seed)
    write(os.path.join(args.out, "study_6_7_limits.csv"), rows_c)
    plot(rows_a, rows_c,
         os.path.join(args.out, "study_6_7.png"))
    print(f"# table (ours beside the thesis)\n{'method':15s} {'success %':>9s} {'thesis':>7s} "
          f"{'mean T [s]':>10s} {'s/pair':>9s} {'thesis s/pair':>13s}")
    for r in rows_a:
        print(f"{r['method']:15s} {r['success_pct']:9.1f} {str(r.get('thesis_success_pct', '')):>7s} "
              f"{r['mean_duration_s']:10.4f} {r['mean_wall_s']:9.3f} "
              f"{str(r.get('thesis_wall_s', '')):>13s}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
