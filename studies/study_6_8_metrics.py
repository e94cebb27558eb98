"""Thesis 6.8: which (pseudo)metric picks neighbours the steering can connect from.

The tree is the vertex set of an RRT* run from the default start to the
default goal (``--tree rrtstar``, the default: thesis 6.9 run c's settings
for ``--tree-budget`` seconds, polish off), the states a planner's neighbour
queries see; ``--tree random`` grows 2000 reachable states by random
extension instead (a random vertex, a random bang-bang control for 0.05-0.2
s, kept when it stays within the joint limits and the region +-9 / +-11
rad/s; seeded).  20 reachable states from random extension are the targets.  For each target each
metric returns its 50 nearest vertices, and the three-switch bang-bang
steering (joint limits enforced) is called from each of them.  Reported per
metric: the success rate and the mean duration of the successful
connections (Figs. 6.19-6.21; thesis: Euclidean 77.9 %, simple penalty
79.3 %, complex penalty 77.6 %).

Metrics: scaled Euclidean with velocity weights 0.01, 0.05, 0.1, 0.2, 0.5, 1;
the complex penalty with maximum factors 1.5/1.5, 2/2, 2.5/2.5, 3/3, 2/1.5,
1.5/2 (velocity weight 0.1); the simple penalty (velocity weight 0.1).
Targets run as Dask jobs.  Writes ``<out>/study_6_8.csv``, a PNG, and
``fig6_16_17_close_but_far.png``: why a metric must see more than distance (two goals
0.05 from a moving start, one 23x farther in time).
"""

from __future__ import annotations

import argparse
import csv
import os
import time

import numpy as np

from resarm_drake.planning.presets import REGION_6_9_FREE, region_label

WEIGHTS = (0.01, 0.05, 0.1, 0.2, 0.5, 1.0)
FACTORS = ((1.5, 1.5), (2.0, 2.0), (2.5, 2.5), (3.0, 3.0), (2.0, 1.5), (1.5, 2.0))
THESIS = {"euclidean": 77.9, "simple-penalty": 79.3, "complex-penalty": 77.6}
REGION = tuple(np.array(b) for b in REGION_6_9_FREE)  # thesis 6.9: +-9 / +-11 rad/s


def grow_states(n, seed):
    """n reachable states by random extension from the default start (see the docstring)."""
    import resarm_drake as rd
    from resarm_drake.arms.fast import FastArm

    arm = rd.load_arm("ra2")
    fast = FastArm(arm.params)
    rng = np.random.default_rng(seed)
    X = [arm.default_start.copy()]
    while len(X) < n:
        x0 = X[rng.integers(len(X))]
        tq = rng.choice([-1.0, 1.0], (1, 2)) * arm.torque_limits
        sim = fast.simulate(x0, tq, [rng.uniform(0.05, 0.2)])
        xf, lo, hi = sim.xf, sim.qmin, sim.qmax
        if (np.all(lo >= arm.joint_lower) and np.all(hi <= arm.joint_upper)
                and np.all(xf >= REGION[0]) and np.all(xf <= REGION[1])):
            X.append(xf)
    return np.array(X)


def rrt_star_states(budget_s, seed):
    """The vertices of an RRT* tree grown from the default start to the default goal for
    ``budget_s`` seconds (thesis 6.9 run c's settings: greedy, simple penalty, region
    +-9 / +-11 rad/s, cutoff 1.0, k 50; polish off): the states a planner's neighbour
    queries actually see."""
    from resarm_drake.planning.presets import resolve_config
    from resarm_drake.planning.scenario import Scenario
    config = resolve_config("ra2", "thesis-6.9c", time_budget=budget_s, seed=seed)
    p = Scenario("ra2", config=config).planner()
    p.run()
    return p.states[:p.n].copy()


def metric_list():
    out = [(f"euclidean w={w:g}", "euclidean", w, None) for w in WEIGHTS]
    out += [("simple-penalty", "simple-penalty", 0.1, None)]
    out += [(f"complex-penalty {a:g}/{b:g}", "complex-penalty", 0.1, (a, b)) for a, b in FACTORS]
    return out


def one_target(X, target, k):
    """Steer from each metric's k nearest vertices to ``target``: {label: (successes, costs)}."""
    import resarm_drake as rd
    from resarm_drake.planning.metrics import make_metric
    from resarm_drake.steering import planner_steering

    arm = rd.load_arm("ra2")
    steer = planner_steering(arm, "bang-bang", bound_guess=True)  # as before: no fallbacks
    omega_max = np.maximum(np.abs(REGION[0][2:]), np.abs(REGION[1][2:]))
    cache = {}
    out = {}
    for label, name, w, fac in metric_list():
        m = make_metric(name, 2, w, fac or (1.5, 1.5), omega_max)
        d = m(X, target)
        idx = [i for i in np.argsort(d)[:k] if np.isfinite(d[i])]
        ok, costs = 0, []
        for i in idx:
            if i not in cache:
                r = steer(X[i], target)
                cache[i] = r.duration if r.success else None
            if cache[i] is not None:
                ok += 1
                costs.append(cache[i])
        out[label] = (ok, len(idx), costs)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vertices", type=int, default=2000)
    ap.add_argument("--targets", type=int, default=20)
    ap.add_argument("--neighbors", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (default: local)")
    ap.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
    ap.add_argument("--out", default="results/study_6_8")
    ap.add_argument("--tree", choices=("rrtstar", "random"), default="rrtstar",
                    help="where the vertices come from: an RRT* run (default) or random extension")
    ap.add_argument("--tree-budget", type=float, default=300.0, metavar="S",
                    help="seconds of RRT* growing the tree (--tree rrtstar)")
    ap.add_argument("--quick", action="store_true",
                    help="300 vertices (random) or 5 s of RRT*, 2 targets, 8 neighbours")
    args = ap.parse_args(argv)
    if args.quick:
        args.vertices, args.targets, args.neighbors, args.tree_budget = 300, 2, 8, 5.0
    from resarm_drake.sweep import end_study, failure_report, run_study_sweep, successes

    t0 = time.perf_counter()
    S = grow_states(args.vertices + args.targets, args.seed)
    X, targets = S[:args.vertices], S[args.vertices:]
    if args.tree == "rrtstar":
        X = rrt_star_states(args.tree_budget, args.seed)
    tree_label = ("tree grown by random extension (not RRT*)" if args.tree == "random" else
                  f"RRT* tree (thesis-6.9c, {args.tree_budget:g} s, {len(X)} vertices)")
    print(f"# {len(X)} tree vertices, {len(targets)} targets, {args.neighbors} neighbours each",
          flush=True)
    # after a Ctrl-C the finished targets are counted all the same
    results, stopped = run_study_sweep(
        one_target, [(X, t, args.neighbors) for t in targets], args.scheduler, args.workers,
        on_result=lambda i, r: print(f"  target {i} done", flush=True))
    res = successes(results)  # a failed target is reported at the end; the others count
    if not res:
        failure_report(results)
        end_study(stopped)
        raise SystemExit("every target failed; no CSV written")
    rows = []
    for label, name, w, fac in metric_list():
        ok = sum(r[label][0] for r in res)
        tried = sum(r[label][1] for r in res)
        costs = [c for r in res for c in r[label][2]]
        rows.append({"metric": label, "seed": args.seed, "k": args.neighbors,
                     "region": region_label(REGION_6_9_FREE),
                     "variant": tree_label,
                     "budget": f"{len(X)} vertices, {args.targets} targets",
                     "attempts": tried, "successes": ok,
                     "success_pct": 100 * ok / tried if tried else float("nan"),
                     "mean_cost_s": float(np.mean(costs)) if costs else float("nan"),
                     "thesis_best_of_kind_pct": THESIS.get(name, "")})
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "study_6_8.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"{'metric':26s} {'attempts':>8s} {'success %':>9s} {'mean cost [s]':>13s} "
          f"{'thesis %':>8s}  (thesis: its best setting of each kind)")
    for r in rows:
        print(f"{r['metric']:26s} {r['attempts']:8d} {r['success_pct']:9.1f} {r['mean_cost_s']:13.4f} "
              f"{str(r['thesis_best_of_kind_pct']):>8s}")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(13, 4))
    labels = [r["metric"] for r in rows]
    ax[0].bar(labels, [r["success_pct"] for r in rows])
    ax[0].set_title("steering success from the 50 nearest [%] (Figs. 6.19-6.21)")
    ax[1].bar(labels, [r["mean_cost_s"] for r in rows])
    ax[1].set_title("mean duration of the connections [s]")
    for a in ax:
        a.tick_params(axis="x", rotation=70)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "study_6_8.png"), dpi=110)
    plt.close(fig)
    plot_close_but_far(os.path.join(args.out, "fig6_16_17_close_but_far.png"))
    print(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s)")
    end_study(stopped, failure_report(results))


def plot_close_but_far(path):
    """Thesis Figs. 6.16 / 6.17, on the one-dof arm: two goals equally close to a moving start in
    the Euclidean sense, one ahead (a short push) and one behind (brake, back up, speed up
    again): the time-optimal trajectories (ra1's exact steering) in state space."""
    import matplotlib.pyplot as plt

    import resarm_drake as rd
    arm = rd.load_arm("ra1")
    steer = rd.make_steering(arm, "bang-bang")
    start = np.array([0.3, 4.0])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(*start, "ko", label="start S1 [0.3, 4]")
    for goal, color in ((np.array([0.35, 4.0]), "C0"), (np.array([0.25, 4.0]), "C3")):
        r = steer(start, goal)
        d = float(np.linalg.norm(goal - start))
        ax.plot(r.states[:, 0], r.states[:, 1], "-", color=color,
                label=f"to S2 = {goal.tolist()}: Euclidean {d:.2f}, optimal {r.duration:.3f} s")
        ax.plot(*goal, "s", color=color)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel(r"$\theta$ [rad]"); ax.set_ylabel(r"$\omega$ [rad/s]"); ax.grid(alpha=0.3)
    ax.set_title("close in distance, far in time (thesis Figs. 6.16, 6.17; ra1)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
