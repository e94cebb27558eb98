"""Thesis chapter 4 studies on the linear one-dof arm (4.5.2 - 4.5.4).

* convergence: one run of 10000 iterations (thesis best 0.3379 s, 0.78 %
  above the analytic 0.3353 s) with the best trajectory after 100, 1000,
  ... iterations (Fig. 4.5), and 10 runs of 5000 iterations whose spread is
  drawn as boxplots (Fig. 4.7);
* cutoff: 0.2 / 0.5 / 1.0, 10 runs each (Fig. 4.8);
* neighbors: 100 / 200 / 500, 10 runs each (Fig. 4.9).

Settings as thesis 4.4.3 (goal bias 10 %, region [-pi/3, pi/3] x [-12.5,
12.5], metric weight 0.1, k = 200, cutoff 0.5 unless varied).  Runs are
independent and go to a process pool (both cores).  Writes CSV tables (our
numbers beside the thesis's) and PNG figures to ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

THESIS_BEST = 0.3379
OPTIMUM_THESIS = 0.3353


def config_of(seed, iterations, neighbors, cutoff):
    """Thesis 4.4.3's table (k 200, cutoff 0.5, goal bias 10 %, the +-12.5 rad/s region) with
    a run's iterations, k, cutoff and seed."""
    from resarm_drake.planning.presets import resolve_config
    return resolve_config("linear1", "thesis-4.4", iterations=iterations, neighbors=neighbors,
                          cutoff=cutoff, seed=seed)


def run(seed, iterations, neighbors, cutoff, snapshots=()):
    import resarm_drake as rd

    config = config_of(seed, iterations, neighbors, cutoff)
    arm = rd.load_arm("linear1")
    steer = rd.make_steering(arm, "analytic")
    p = rd.Scenario("linear1", config=config).planner(arm, steer)
    snaps = {}

    def snapshot(planner):  # asked after every iteration; never ends the run
        if planner.iteration in snapshots:
            r = planner.result()
            snaps[planner.iteration] = (r.duration, r.path.tolist(),
                                        planner.states[:planner.n].copy().tolist(),
                                        [int(v) for v in planner.parent[:planner.n]])
        return False

    p.run(until=snapshot)
    r = p.result()
    return {"seed": seed, "iterations": iterations, "neighbors": neighbors, "cutoff": cutoff,
            "best_s": r.duration, "wall_s": p.wall_offset, "history": r.history, "snapshots": snaps,
            "vertices": r.vertices}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="2 runs of 300 iterations per setting")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--long", type=int, default=10000, help="iterations of the single long run")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default="results/ch4")
    args = ap.parse_args(argv)
    runs, iters, long_iters = (2, 300, 600) if args.quick else (args.runs, args.iterations, args.long)
    os.makedirs(args.out, exist_ok=True)
    import resarm_drake as rd
    from resarm_drake.planning.jobs import best_at
    arm = rd.load_arm("linear1")
    opt = rd.make_steering(arm, "analytic")(arm.default_start, arm.default_goal)

    jobs = {"long": [(0, long_iters, 200, 0.5, tuple(sorted({k for k in (100, 1000, 3000, 10000) if k <= long_iters} | {long_iters})))]}
    jobs["spread"] = [(s, iters, 200, 0.5, ()) for s in range(runs)]
    for c in (0.2, 1.0):
        jobs[f"cutoff {c}"] = [(s, iters, 200, c, ()) for s in range(runs)]
    for k in (100, 500):
        jobs[f"k {k}"] = [(s, iters, k, 0.5, ()) for s in range(runs)]
    flat = [(name, j) for name, js in jobs.items() for j in js]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as ex:
        futs = [(name, ex.submit(run, *j)) for name, j in flat]
        results = {}
        for name, f in futs:
            r = f.result()
            if r["best_s"] is None:
                r["best_s"] = float("nan")  # no solution within the iterations
            results.setdefault(name, []).append(r)
            print(f"  {name}: seed {r['seed']} best {r['best_s']:.5f} s in {r['wall_s']:.1f} s",
                  flush=True)
    results["cutoff 0.5"] = results["spread"]
    results["k 200"] = results["spread"]

    rows = []
    long = results["long"][0]
    rows.append({"study": "4.5.2 long run", "setting": f"{long_iters} it, k 200, cutoff 0.5",
                 **config_of(0, long_iters, 200, 0.5).study_columns(), "runs": 1, "best_mean_s": long["best_s"], "best_min_s": long["best_s"],
                 "best_max_s": long["best_s"], "solved_runs": int(np.isfinite(long["best_s"])),
                 "gap_pct": 100 * (long["best_s"] / opt.duration - 1),
                 "thesis_best_s": THESIS_BEST, "thesis_gap_pct": 0.78, "wall_mean_s": long["wall_s"],
                 "equal_wall_s": long["wall_s"], "best_mean_at_equal_wall_s": long["best_s"]})
    for study, names in (("4.5.2 spread", ["spread"]), ("4.5.3 cutoff", ["cutoff 0.2", "cutoff 0.5", "cutoff 1.0"]),
                         ("4.5.4 neighbors", ["k 100", "k 200", "k 500"])):
        # the thesis compares the settings at equal wall time (Figs. 4.8, 4.9): every setting
        # at the median run time of the thesis's own (cutoff 0.5, k 200)
        t_eq = float(np.median([r["wall_s"] for r in results["spread"]]))
        for n in names:
            b = np.array([r["best_s"] for r in results[n]], dtype=float)
            one = results[n][0]
            columns = config_of(one["seed"], iters, one["neighbors"], one["cutoff"]).study_columns(
                seeds=[r["seed"] for r in results[n]])
            rows.append({"study": study, "setting": f"{n}, {iters} it", **columns, "runs": len(b),
                         "best_mean_s": np.nanmean(b) if np.isfinite(b).any() else np.nan,
                         "best_min_s": np.nanmin(b) if np.isfinite(b).any() else np.nan,
                         "best_max_s": np.nanmax(b) if np.isfinite(b).any() else np.nan,
                         "solved_runs": int(np.isfinite(b).sum()),
                         "gap_pct": 100 * (np.nanmean(b) / opt.duration - 1) if np.isfinite(b).any() else np.nan,
                         "thesis_best_s": "", "thesis_gap_pct": "",
                         "wall_mean_s": float(np.mean([r["wall_s"] for r in results[n]])),
                         "equal_wall_s": t_eq,
                         "best_mean_at_equal_wall_s": float(np.nanmean(at)) if np.isfinite(
                             at := np.array([best_at(r["history"], t_eq) for r in results[n]], dtype=float)).any()
                         else np.nan})
    path = os.path.join(args.out, "ch4_linear.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\nanalytic optimum {opt.duration:.5f} s (thesis {OPTIMUM_THESIS} s)")
    print(f"{'study':16s} {'setting':28s} {'mean best':>9s} {'min':>8s} {'max':>8s} {'gap %':>6s} "
          f"{'wall s':>7s} {'mean best at equal wall (s)':>28s}")
    for r in rows:
        print(f"{r['study']:16s} {r['setting']:28s} {r['best_mean_s']:9.5f} {r['best_min_s']:8.5f} "
              f"{r['best_max_s']:8.5f} {r['gap_pct']:6.2f} {r['wall_mean_s']:7.1f} "
              f"{r['best_mean_at_equal_wall_s']:18.5f} ({r['equal_wall_s']:.1f})")
    print("thesis 4.5.2: best 0.3379 s (0.78 % above 0.3353 s); 4.5.3: larger cutoff converges faster; "
          "4.5.4: k hardly matters (< 0.5 %)")
    spread = spread_over_time(results["spread"], config_of(0, iters, 200, 0.5), opt.duration)
    with open(os.path.join(args.out, "ch4_spread_over_time.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(spread[0]))
        w.writeheader()
        w.writerows(spread)
    print("\n4.5.2 spread over time (Fig. 4.7 right; thesis: largest deviation from the mean 3.2 % "
          "at 100 s, 0.5 % at 900 s)")
    for r in spread:
        print(f"  at {r['time_s']:6.2f} s ({r['fraction_of_run']:.2f} of the run): "
              f"{r['runs_with_path']} of {r['runs']} runs with a path, mean {r['best_mean_s']:.5f} s "
              f"(+{r['gap_pct']:.2f} %), largest deviation from the mean {r['max_deviation_pct']:.2f} %")
    _figures(args.out, results, long, opt, arm, spread)
    print(f"tables and figures in {args.out} ({time.perf_counter() - t0:.0f} s)")


def spread_over_time(runs, config, optimum, points=9):
    """Fig. 4.7 (right): the runs' best at ``points`` evenly spaced times up to the shortest
    run's wall time (every run is still going there): mean, largest deviation from the mean
    [% of the mean], and how many runs have a path yet."""
    from resarm_drake.planning.jobs import best_at
    t_end = min(r["wall_s"] for r in runs)
    columns = config.study_columns(seeds=[r["seed"] for r in runs])
    rows = []
    for k in range(1, points + 1):
        t = t_end * k / points
        b = np.array([np.nan if (v := best_at(r["history"], t)) is None else v for r in runs])
        ok = b[np.isfinite(b)]
        mean = float(ok.mean()) if ok.size else np.nan
        rows.append({**columns, "time_s": t, "fraction_of_run": k / points, "runs": len(b),
                     "runs_with_path": int(ok.size), "best_mean_s": mean,
                     "gap_pct": 100 * (mean / optimum - 1),
                     "max_deviation_pct": 100 * float(np.max(np.abs(ok - mean))) / mean
                     if ok.size else np.nan,
                     "values_s": " ".join(f"{v:.5f}" for v in b)})
    return rows


def _figures(out, results, long, opt, arm, spread=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from matplotlib.collections import LineCollection

    snaps = sorted(long["snapshots"].items())
    cols = 2 if len(snaps) > 1 else 1
    rows = (len(snaps) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(7 * cols, 4.8 * rows), squeeze=False)
    for ax, (k, (d, path, X, parent)) in zip(axes.flat, snaps):
        X = np.array(X)
        segs = [(X[q], X[v]) for v, q in enumerate(parent) if q >= 0]
        ax.add_collection(LineCollection(segs, colors="0.6", lw=0.4))
        ax.plot(X[:, 0], X[:, 1], ".", color="C3", ms=2, label=f"{len(X)} vertices")
        ax.plot(opt.states[:, 0], opt.states[:, 1], "g-", lw=2.5, label=f"analytic {opt.duration:.4f} s")
        if d is not None:
            path = np.array(path)
            ax.plot(path[:, 0], path[:, 1], "m.-", lw=2, label=f"best {d:.4f} s")
        ax.set_title(f"after {k} iterations" + ("" if d is not None else " (goal not reached)"))
        ax.set_xlabel(r"$\theta$ [rad]"); ax.set_ylabel(r"$\omega$ [rad/s]"); ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    for ax in list(axes.flat)[len(snaps):]:
        ax.axis("off")
    fig.suptitle("linear1: RRT* tree (edges as straight lines between their end states) and best "
                 "path (Fig. 4.5)")
    fig.tight_layout(); fig.savefig(os.path.join(out, "fig4_5_paths.png"), dpi=110); plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), sharey=True)
    for ax, (title, names) in zip(axes, (("spread of 10 runs (Fig. 4.7)", ["spread"]),
                                         ("cutoff (Fig. 4.8)", ["cutoff 0.2", "cutoff 0.5", "cutoff 1.0"]),
                                         ("neighbours (Fig. 4.9)", ["k 100", "k 200", "k 500"]))):
        for i, n in enumerate(names):
            for r in results[n]:
                if r["history"]:
                    h = np.array(r["history"])
                    ax.step(h[:, 0], h[:, 2], where="post", color=f"C{i}", alpha=0.6,
                            label=n if r is results[n][0] else None)
        ax.axhline(opt.duration, color="r", lw=1)
        ax.set_xscale("log"); ax.set_xlabel("wall time [s]"); ax.set_title(title); ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("best duration [s]")
    axes[0].set_ylim(opt.duration * 0.995, opt.duration * 1.10)
    fig.tight_layout(); fig.savefig(os.path.join(out, "fig4_7_9_convergence.png"), dpi=120); plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    data = [[r["best_s"] for r in results[n] if np.isfinite(r["best_s"])]
            for n in ("cutoff 0.2", "cutoff 0.5", "cutoff 1.0", "k 100", "k 500")]
    ax.boxplot(data)
    ax.set_xticks(range(1, 6), ["c 0.2", "c 0.5 / k 200", "c 1.0", "k 100", "k 500"])
    ax.axhline(opt.duration, color="r", lw=1, label="analytic optimum")
    ax.set_ylabel("best duration after the run [s]"); ax.legend(); ax.grid(alpha=0.3)
    fig.tight_layout(); fig.savefig(os.path.join(out, "boxplots.png"), dpi=120); plt.close(fig)

    if spread:
        fig, ax = plt.subplots(figsize=(7, 4))
        data = [[float(v) for v in r["values_s"].split() if v != "nan"] for r in spread]
        pos = [r["time_s"] for r in spread]
        ax.boxplot(data, positions=pos, widths=0.6 * (pos[1] - pos[0]) if len(pos) > 1 else 0.5,
                   manage_ticks=False)
        ax.axhline(opt.duration, color="r", lw=1, label="analytic optimum")
        for r, d in zip(spread, data):
            label = (f"{r['max_deviation_pct']:.1f} %" if np.isfinite(r["max_deviation_pct"])
                     else "no path")
            ax.annotate(label, (r["time_s"], max(d or [opt.duration])),
                        textcoords="offset points", xytext=(0, 4), ha="center", fontsize=7)
        ax.set_xlim(0, pos[-1] * 1.08)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("best duration so far [s]")
        ax.set_title(f"spread of {spread[0]['runs']} runs (Fig. 4.7 right); label: largest "
                     "deviation from the mean", fontsize=9)
        ax.legend(fontsize=8); ax.grid(alpha=0.3)
        fig.tight_layout(); fig.savefig(os.path.join(out, "fig4_7_spread_boxplots.png"), dpi=120)
        plt.close(fig)


if __name__ == "__main__":
    main()
