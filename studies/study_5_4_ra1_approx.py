"""Thesis 5.4: RRT* with the approximate analytic steering + the PD tracker on ra1.

Settings of thesis 5.4.3: 100000 iterations, k = 500, cutoff 0.1, goal bias
10 %, region [-pi/3, pi/3] x [-12.5, 12.5]; tracker Kp = 5, Kd = 50.  The
planned path lives in the approximate (constant spring + friction) model;
the PD tracker turns it into a trajectory of the real arm.  Thesis: 0.3420 s
after tracking, 3.95 % above the optimum, in about 12 hours.  Prints the
planned cost, the tracked duration and how far the tracked trajectory ends
from the goal, and writes a CSV row and a state-space figure.
"""

from __future__ import annotations

import argparse
import csv
import os
import time

import numpy as np


#: Speed below which the tracked link counts as at rest [rad/s].
REST_SPEED = 0.01


def arrival_criteria(arm, config, tr, optimum):
    """Arrival times of a tracking held at the goal: within the planner's goal tolerance
    (its scaled metric), at rest at the goal, and the closest approach."""
    from resarm_drake.planning.metrics import ScaledEuclidean
    tol = config.rrt_settings().goal_tolerance
    d = ScaledEuclidean(arm.ndof, config.velocity_weight)(tr.states, arm.default_goal)
    inside = np.flatnonzero(d <= tol)
    rest = np.flatnonzero((np.abs(tr.states[:, 1]) < REST_SPEED)
                          & (np.abs(tr.states[:, 0] - arm.default_goal[0]) <= 1e-3))
    i = int(np.argmin(d))
    t_tol = float(tr.times[inside[0]]) if inside.size else None
    return {"goal_tolerance": tol, "t_within_goal_tolerance_s": t_tol,
            "within_tolerance_gap_pct": None if t_tol is None else 100 * (t_tol / optimum - 1),
            "t_at_rest_s": float(tr.times[rest[0]]) if rest.size else None,
            "closest_distance": float(d[i]), "t_closest_s": float(tr.times[i])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=100000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--arrival-tolerance", type=float, default=1e-3, metavar="RAD",
                    help="the tracked motion arrives when the link is this close to the goal "
                         "angle (Coulomb friction can hold it just short; default 1e-3 rad)")
    ap.add_argument("--quick", action="store_true", help="3000 iterations, cutoff 0.5 (smoke test)")
    ap.add_argument("--out", default="results/ch5")
    args = ap.parse_args(argv)
    iters, cutoff = (3000, 0.5) if args.quick else (args.iterations, 0.1)

    import resarm_drake as rd
    from resarm_drake.planning.presets import resolve_config
    from resarm_drake.steering.common import goal_distance
    from resarm_drake.steering.tracker import track_path

    arm = rd.load_arm("ra1")
    opt = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal)
    steer = rd.make_steering(arm, "approx-analytic")
    # thesis 5.4: 5.5.3's table with k 500 and the run's cutoff, on the approximate steering
    config = resolve_config("ra1", "thesis-5.5", steering="approx-analytic", iterations=iters,
                            neighbors=500, cutoff=cutoff, seed=args.seed)
    p = rd.Scenario("ra1", config=config).planner(arm, steer)
    t0 = time.perf_counter()
    res = p.run()
    wall = time.perf_counter() - t0
    row = {**config.study_columns(), "iterations": iters,
           "optimum_s": opt.duration, "planned_s": res.duration, "tracked_s": None,
           "tracked_gap_pct": None, "tracked_goal_error": None, "wall_s": wall,
           "vertices": res.vertices, "thesis_tracked_s": 0.3420, "thesis_gap_pct": 3.95,
           "thesis_wall_h": 12, "arrival_tolerance_rad": args.arrival_tolerance}
    tr = None
    if res.duration is not None:
        v, _ = p.best_goal()
        chain = []
        while v > 0:
            chain.append(v)
            v = p.parent[v]
        times = np.r_[0.0, np.cumsum([float(np.sum(p.edges[u][1])) for u in reversed(chain)])]
        tr = track_path(arm, res.path, times, arrival_tolerance=args.arrival_tolerance)
        row.update(tracked_s=tr.duration,
                   tracked_gap_pct=None if tr.duration is None else 100 * (tr.duration / opt.duration - 1),
                   tracked_goal_error=goal_distance(tr.final_state, arm.default_goal))
        # other arrival criteria, from the same tracking held at the goal afterwards
        held = track_path(arm, res.path, times, arrival_tolerance=args.arrival_tolerance,
                          t_extra=0.5, stop_at_goal=False)
        row.update(arrival_criteria(arm, config, held, opt.duration))
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "study_5_4.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        w.writeheader()
        w.writerow(row)
    print(f"ra1 approx-analytic steering, {iters} iterations, cutoff {cutoff}, k 500: planned "
          f"{res.duration} s in {wall:.0f} s ({res.vertices} vertices)")
    if tr is not None and tr.duration is None:
        print(f"  PD tracker (Kp 5, Kd 50): never came within {args.arrival_tolerance:g} rad of "
              f"the goal angle; ends at "
              f"{np.round(tr.final_state, 4).tolist()}")
    elif tr is not None:
        print(f"  PD tracker (Kp 5, Kd 50): within {args.arrival_tolerance:g} rad of the goal "
              f"angle after {tr.duration:.4f} s, "
              f"{row['tracked_gap_pct']:.2f} % above {opt.duration:.4f} s, with state "
              f"{np.round(tr.final_state, 4).tolist()} (scaled goal error {row['tracked_goal_error']:.3g})")
    if "t_within_goal_tolerance_s" in row:
        fmt = lambda v: "never" if v is None else f"{v:.4f} s"
        print(f"  other arrival criteria (tracking held at the goal): within the planner's goal "
              f"tolerance {row['goal_tolerance']:g} (scaled) {fmt(row['t_within_goal_tolerance_s'])};"
              f" at rest at the goal (|w| < {REST_SPEED} rad/s, angle within "
              f"{args.arrival_tolerance:g} rad) {fmt(row['t_at_rest_s'])}; closest "
              f"{row['closest_distance']:.3g} at {row['t_closest_s']:.4f} s")
    print("  thesis: 0.3420 s after tracking, 3.95 % above the optimum, ~12 h (its criterion is "
          "not stated; 0.3420 s fits the goal angle being reached, the first one above)")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(opt.states[:, 0], opt.states[:, 1], "g-", lw=2, label=f"optimum {opt.duration:.4f} s")
    if tr is not None:
        ax.plot(res.path[:, 0], res.path[:, 1], "b.", ms=4, label="set points (planned path vertices)")
        lab = "tracked (goal angle not reached)" if tr.duration is None else f"tracked {tr.duration:.4f} s"
        ax.plot(tr.states[:, 0], tr.states[:, 1], "m-", lw=2, label=lab)
    ax.set_xlabel(r"$\theta$ [rad]"); ax.set_ylabel(r"$\omega$ [rad/s]"); ax.grid(alpha=0.3)
    ax.legend(fontsize=8); ax.set_title("ra1: approximate steering + PD tracker (thesis Fig. 5.3a)")
    fig.tight_layout(); fig.savefig(os.path.join(args.out, "fig5_3a_tracked.png"), dpi=120); plt.close(fig)


if __name__ == "__main__":
    main()
