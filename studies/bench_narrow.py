"""Narrow passages, clutter, moving and folded starts, and separated scenes, with the defaults.

Each run is ``resarm_drake.plan("ra2", start, goal, obstacles, seed=s, time_budget=B)``
with nothing else set.  The scenes are our own, none tuned on: the passage column is the
smallest clearance along the map's widest route (cell centres; a route keeps to the middle
of its passage), in cm.  Per run it prints the status, the wall time, when the first verified
path came (every path of the timeline is re-simulated on the plant and checked with Drake's
geometry), the best at 30 s and at the end, and its gap to the best known for the scene: the
fastest verified path over every seed of this run and every class it polished.  Separated
scenes must answer ``infeasible`` (with the map's certificate) within 5 s.

Writes ``<out>/bench_narrow.jsonl`` (one line per run, appended as each ends).
"""

from __future__ import annotations

import argparse
import json
import os
import time

#: (name, kind, start, goal, obstacles); None: the default state.
SCENES = [
    ("channel", "narrow", None, None, [(0.6, 0.25, 0.1), (0.6, -0.25, 0.1)]),
    ("gap", "narrow", None, None, [(0.62, 0.19, 0.08), (0.62, -0.19, 0.08)]),
    ("gap, unequal", "narrow", None, None, [(0.55, 0.2, 0.1), (0.7, -0.12, 0.06)]),
    ("clutter 3", "clutter", None, None, [(0.55, 0.35, 0.07), (0.75, 0.0, 0.07),
                                          (0.55, -0.35, 0.07)]),
    ("clutter 5, other states", "clutter", [-0.7, 0.4, 0, 0], [0.8, -0.3, 0, 0],
     [(0.3, 0.6, 0.05), (0.65, 0.25, 0.06), (0.75, -0.15, 0.05), (0.5, -0.5, 0.06),
      (0.0, 0.7, 0.06)]),
    ("channel, moving start", "moving", [-0.88, 0, 3.0, -2.0], None,
     [(0.6, 0.25, 0.1), (0.6, -0.25, 0.1)]),
    ("folded elbow start", "folded", [-0.4, 1.9, 0, 0], None,
     [(0.65, 0.15, 0.08), (0.5, -0.35, 0.08)]),
    ("wall of two", "separated", None, None, [(0.3, 0.1, 0.1), (0.3, -0.1, 0.1)]),
    ("wall of three", "separated", None, None, [(0.2, 0.02, 0.06), (0.3, -0.03, 0.06),
                                                (0.4, 0.01, 0.06)]),
    ("one large", "separated", None, None, [(0.55, 0.0, 0.3)]),
]
QUICK = ["channel", "wall of two"]


def passage_cm(arm, start, goal, obstacles):
    from resarm_drake.planning.cspace import map_and_certificate
    from resarm_drake.scene import Scene
    m, cert = map_and_certificate(Scene(arm, start, goal, obstacles))
    if cert is not None:
        return None
    routes = m.routes(start, goal)
    return 100 * max(r.min_clearance_m for r in routes) if routes else None


def best_at(run, t):
    ds = [d for w, d, _s in run.get("timeline") or [] if w <= t]
    return min(ds) if ds else None


def markdown_table(runs) -> str:
    """The published table of a set of runs (docs/benchmarks.md is written from it): per
    scene and seed the status, when the first verified path came, the best verified path at
    30 s and at the end, and the gap to the best known for the scene (over every seed)."""
    lines = ["| scene | kind | passage [cm] | seed | status | wall [s] | first path [s] | "
             "best at 30 s [s] | best at the end [s] | vs best known |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    names = list(dict.fromkeys(r["scene"] for r in runs))
    for name in names:
        rows = [r for r in runs if r["scene"] == name]
        ds = [r["duration"] for r in rows if r["verified"] and r["duration"] is not None]
        best = min(ds) if ds else None
        for r in rows:
            tl = r["timeline"] or []
            first = f"{tl[0][0]:.1f}" if tl else "-"
            b30 = best_at(r, 30.0)
            end = r["duration"] if r["verified"] else None
            gap = "-" if end is None or best is None else f"{100 * (end / best - 1):+.3f} %"
            pc = "-" if r["passage_cm"] is None else f"{r['passage_cm']:.2f}"
            lines.append(f"| {name} | {r['kind']} | {pc} | {r['seed']} | {r['status']} | "
                         f"{r['wall_s']:.{1 if r['wall_s'] >= 1 else 2}f} | {first} | "
                         f"{'-' if b30 is None else f'{b30:.6f}'} | "
                         f"{'-' if end is None else f'{end:.6f}'} | {gap} |")
    return "\n".join(lines)


def load_runs(path) -> list:
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two scenes, one seed, 30 s")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--budget", type=float, default=120.0)
    ap.add_argument("--scenes", nargs="+", default=None, help="only these scenes (names)")
    ap.add_argument("--out", default="bench_narrow_out")
    ap.add_argument("--from-log", default=None, help="print the table of a saved JSONL")
    args = ap.parse_args(argv)
    if args.from_log:
        print(markdown_table(load_runs(args.from_log)))
        return 0
    import numpy as np

    import resarm_drake as rd
    scenes = [s for s in SCENES if (not args.quick or s[0] in QUICK)
              and (args.scenes is None or s[0] in args.scenes)]
    seeds = [0] if args.quick else args.seeds
    budget = 30.0 if args.quick else args.budget
    os.makedirs(args.out, exist_ok=True)
    log = os.path.join(args.out, "bench_narrow.jsonl")
    arm = rd.load_arm("ra2")
    # a fresh clone compiles its kernels in its first plan (about a minute), which is not
    # the planner's time: a short unobstructed plan loads them before the timed runs
    rd.plan("ra2", seed=0, time_budget=1.0)
    runs = []
    for name, kind, start, goal, obstacles in scenes:
        s = np.array(start if start is not None else arm.default_start, float)
        g = np.array(goal if goal is not None else arm.default_goal, float)
        gap = passage_cm(arm, s, g, obstacles)
        for seed in seeds:
            t0 = time.perf_counter()
            res = rd.plan("ra2", s, g, obstacles, seed=seed, time_budget=budget)
            wall = time.perf_counter() - t0
            row = {"scene": name, "kind": kind, "seed": seed, "budget": budget,
                   "passage_cm": gap, "status": res["status"], "wall_s": wall,
                   "duration": res.get("duration"), "verified": res.verified,
                   "timeline": res.get("timeline"), "source": res.get("source"),
                   "classes": [(c["class"], c["duration"]) for c in res.get("classes", [])],
                   "budget_cut": res.get("budget_cut")}
            runs.append(row)
            with open(log, "a") as f:
                f.write(json.dumps(row) + "\n")
            print(f"  {name} seed {seed}: {row['status']} {row['duration']} in {wall:.1f} s",
                  flush=True)
    print()
    print(markdown_table(runs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
