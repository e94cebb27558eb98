"""Thesis 5.5: RRT* with the numerical bang-bang steering on the one-dof Resonating Arm.

Settings of thesis 5.5.3: 10000 iterations, k = 200, cutoff 0.5, goal bias
10 %, region [-pi/3, pi/3] x [-12.5, 12.5], metric weight 0.1.  The thesis
found 0.3316 s (0.78 % above its optimum 0.3290 s) after about 100 hours,
2 % after 21 hours and 5 % after 80 minutes.  Prints our best after the
iterations, the wall time to reach 5 %, 2 % and 1 % of our optimum, and
writes a CSV row and the cost-over-time figure.  ``--informed`` and
``--estimate-margin`` switch on the two speed-ups beyond the thesis.
"""

from __future__ import annotations

import argparse
import csv
import os
import time

import numpy as np

THESIS = {"best_s": 0.3316, "gap_pct": 0.78, "hours": 100, "t_2pct_h": 21, "t_5pct_h": 80 / 60}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--informed", action="store_true")
    ap.add_argument("--estimate-margin", type=float, default=None)
    ap.add_argument("--quick", action="store_true", help="300 iterations (smoke test)")
    ap.add_argument("--out", default="results/ch5")
    args = ap.parse_args(argv)
    iters = 300 if args.quick else args.iterations

    import resarm_drake as rd
    from resarm_drake.planning.presets import resolve_config

    arm = rd.load_arm("ra1")
    steer = rd.make_steering(arm, "bang-bang")
    opt = steer(arm.default_start, arm.default_goal).duration
    # thesis 5.5.3's table (k 200, cutoff 0.5, goal bias 10 %) with this run's options
    config = resolve_config("ra1", "thesis-5.5", iterations=iters, seed=args.seed,
                            informed=args.informed, estimate_margin=args.estimate_margin)
    p = rd.Scenario("ra1", config=config).planner(arm, steer)

    t0 = time.perf_counter()
    res = p.run()
    wall = time.perf_counter() - t0
    hist = np.array(res.history) if res.history else np.zeros((0, 3))

    def t_within(pct):
        ok = hist[:, 2] <= opt * (1 + pct / 100) if len(hist) else np.zeros(0, bool)
        return float(hist[np.argmax(ok), 0]) if ok.any() else None

    row = {**config.study_columns(), "iterations": iters, "informed": args.informed,
           "estimate_margin": args.estimate_margin, "optimum_s": opt, "best_s": res.duration,
           "gap_pct": None if res.duration is None else 100 * (res.duration / opt - 1),
           "t_5pct_s": t_within(5), "t_2pct_s": t_within(2), "t_1pct_s": t_within(1),
           "wall_s": wall, "vertices": res.vertices, "steer_calls": res.counters["steer_calls"],
           "thesis_best_s": THESIS["best_s"], "thesis_gap_pct": THESIS["gap_pct"],
           "thesis_wall_h": THESIS["hours"]}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "study_5_5.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        w.writeheader()
        w.writerow(row)
    fmt = lambda v: "-" if v is None else f"{v:.1f} s"
    print(f"ra1 numerical steering, {iters} iterations (seed {args.seed}, informed {args.informed}, "
          f"estimate margin {args.estimate_margin}): best "
          f"{res.duration if res.duration is None else round(res.duration, 5)} s, "
          f"{row['gap_pct'] if row['gap_pct'] is None else round(row['gap_pct'], 2)} % above {opt:.5f} s, "
          f"wall {wall:.0f} s")
    print(f"  time to 5 % {fmt(row['t_5pct_s'])}, 2 % {fmt(row['t_2pct_s'])}, 1 % {fmt(row['t_1pct_s'])}")
    print("  thesis: 0.3316 s (0.78 % above 0.3290 s) after ~100 h; 2 % after 21 h; 5 % after 80 min")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    if len(hist):
        ax.step(hist[:, 0], hist[:, 2], where="post", label="best found")
    ax.axhline(opt, color="r", label=f"optimum {opt:.4f} s")
    ax.set_xscale("log"); ax.set_xlabel("wall time [s]"); ax.set_ylabel("best duration [s]")
    ax.grid(alpha=0.3, which="both"); ax.legend(); ax.set_title("ra1, numerical steering (thesis Fig. 5.4b)")
    fig.tight_layout(); fig.savefig(os.path.join(args.out, "fig5_4b_cost.png"), dpi=120); plt.close(fig)


if __name__ == "__main__":
    main()
