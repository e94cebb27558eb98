"""Thesis 6.5, 6.6 and 6.9: the two-dof RRT* variants and the final settings, with obstacles.

Every run plans ra2 from [-0.88, 0, 0, 0] to [0.88, 0, 0, 0] for a wall-clock
budget (the thesis ran 1 h to 43 h per result); runs are Dask jobs
(:func:`resarm_drake.sweep.run_sweep`) and each finished run is appended to
``<out>/study_6_9.jsonl``.  The best path of every run is re-simulated on
the plant at 1 ms steps, checked with Drake's geometry, and called push or
pull.  Rows (ours beside the thesis):

* 6.5  standard RRT*, Euclidean metric, k 50, cutoff 1, goal bias 10 %:
  connect to the nearest first vs to all k nearest; vertices added per hour
  (thesis 119 vs 135) and the best found (thesis 0.9019 s after 1 h with
  k-nearest, 0.9364 s after 5000 iterations / 32 h).
* 6.6  greedy RRT* (thesis 0.606 s, steering success 4.08 %).
* 6.9  greedy, simple-penalty metric with velocity weight 0.01 (6.8.3): run a
  without cutoff on 6.6's region (thesis: steering success 6.00 %, 0.6196 s),
  run b on the region +-9 / +-11 rad/s (18.5 %), then with cutoff 1.0, k 50
  and 100 (runs c and d: 27.3 % / 22.1 %, best 0.5934 / 0.5682 s in 43 h),
  then the four obstacles with region omega1 in [-5, 12], omega2 in
  [-14, 14] (thesis 0.9209 / 0.6416 / 0.7513 s / not reported).

Steering success: by default each connection attempt is given the time it must beat and
gives up on slower roots, so it counts only the edges that can improve the tree.  The
thesis steered every attempt in full and counted every trajectory found; with
``--full-steering`` the rows count the same way.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os

import numpy as np

from resarm_drake.planning.jobs import THESIS_OBSTACLES as OBSTACLES  # noqa: I001

#: The thesis model's own unobstructed optimum (its Table 6.x / 6.9: 0.5553 s); each row's
#: thesis gap is to it, ours to our model's (0.521375 s).
THESIS_OPTIMUM = 0.5553
#: The thesis's best time of each row [s] (None: no path / not reported).
THESIS_BEST = {"6.5 nearest first": None, "6.5 k-nearest": 0.9019, "6.6 greedy": 0.606,
               "6.9 run a (no cutoff, 6.6 region)": 0.6196, "6.9 run b (no cutoff)": None,
               "6.9 k 50 (run c)": 0.5934, "6.9 k 100 (run d)": 0.5682,
               **{f"6.9 obstacle {n}": t for n, (_o, t) in OBSTACLES.items()}}


def runs(budget, iterations=None, seeds=(0,), full_steering=False):
    """(label, thesis note, scenario) of every row and seed: the thesis presets."""
    from resarm_drake.planning.presets import REGION_6_5, REGION_6_9_OBSTACLES
    out = [
        ("6.5 nearest first", "119 vertices/h, no path in 1 h",
         dict(preset="thesis-6.5", connect="nearest")),
        ("6.5 k-nearest", "135 vertices/h, 0.9019 s after 1 h", dict(preset="thesis-6.5")),
        ("6.6 greedy", "0.606 s, steering success 4.08 %", dict(preset="thesis-6.6")),
        # runs a and b of 6.9.3 are run c without its cutoff: a on 6.6's region, b on 6.9's
        ("6.9 run a (no cutoff, 6.6 region)", "success 6.00 %, 0.6196 s in 17 h",
         dict(preset="thesis-6.9c", cutoff=math.inf, region=REGION_6_5)),
        ("6.9 run b (no cutoff)", "success 18.5 %, best comparable to run a, 16 h",
         dict(preset="thesis-6.9c", cutoff=math.inf)),
        ("6.9 k 50 (run c)", "success 27.3 %, 0.5934 s", dict(preset="thesis-6.9c")),
        ("6.9 k 100 (run d)", "success 22.1 %, 0.5682 s (2.32 %) in 43 h",
         dict(preset="thesis-6.9d")),
    ]
    for name, (obs, thesis) in OBSTACLES.items():
        out.append((f"6.9 obstacle {name}", f"{thesis} s" if thesis else "not reported",
                    dict(preset="thesis-6.9d", region=REGION_6_9_OBSTACLES, obstacles=(obs,))))
    # the presets' iteration counts are the thesis's; here every row gets the same wall budget
    # (or, with ``iterations``, the same iteration count: e.g. 6.5's 5000-iteration run)
    from resarm_drake.planning.presets import resolve_config
    from resarm_drake.planning.scenario import Scenario
    rows = []
    for label, note, kw in out:
        for seed in seeds:
            kw2 = dict(kw)
            obstacles = kw2.pop("obstacles", ())
            budget_kw = {"iterations": iterations} if iterations else {"time_budget": budget}
            if full_steering:
                budget_kw["steer_budget"] = False
            config = resolve_config("ra2", kw2.pop("preset"), seed=seed, **budget_kw, **kw2)
            rows.append((label, note, Scenario("ra2", None, None, obstacles, config)))
    return rows


def switch_counts(segments) -> list:
    """Torque switches of each motor along a path (sign changes between segments)."""
    tq = np.array([s["torque"] for s in segments if s["duration"] > 0.0])
    if tq.size == 0:
        return []
    return [int(np.count_nonzero(np.diff(np.sign(tq[:, j])))) for j in range(tq.shape[1])]


def singular_arc_check(scenario, segments) -> dict:
    """Thesis 6.9.4: is the path around the obstacles bang-bang?  DirectCollocation with the
    obstacles from the path (61 knots, friction width 0.05 rad/s); the share of its time
    with a torque more than 5 % inside its limit, and its duration."""
    import resarm_drake as rd
    from resarm_drake.collocation import collocate, initial_from_segments
    from resarm_drake.controls import Controls
    arm = rd.load_arm(scenario.arm)
    sc = scenario.resolved(arm)
    init = initial_from_segments(arm, sc.start_array, Controls.from_json(segments, arm.ndof))
    c = collocate(arm, sc.start_array, sc.goal_array, initial=init, obstacles=sc.obstacles)
    return {"collocation_s": c.duration if c.success else None,
            "collocation_status": c.solver_status,
            "singular_arc_pct": 100 * c.off_limit_share_any if c.success else None}


def run_key(label, seed, settings) -> tuple:
    """What makes a saved run the same run: its row, seed and planner settings (JSON form)."""
    return (label, seed, json.dumps(settings, sort_keys=True))


def saved_runs(log) -> dict:
    """The finished runs of a study log (JSONL) by :func:`run_key`, the last of each; runs
    stopped early by Ctrl-C and a truncated last line (a killed study) are left out."""
    out = {}
    if not os.path.exists(log):
        return out
    with open(log) as f:
        for line in f:
            try:
                r = json.loads(line)
                key = run_key(r["label"], r["seed"], r["settings"])
            except (ValueError, KeyError, TypeError):
                continue
            if not r.get("interrupted"):
                out[key] = r
    return out


def _job(scenario_json):
    import resarm_drake as rd
    from resarm_drake.planning.scenario import Scenario
    from resarm_drake.sweep import stop_requested
    scenario = Scenario.from_json(scenario_json)
    out = rd.plan(scenario, should_stop=stop_requested)  # Ctrl-C: ends early, keeps its best
    counters = {k: out[k] for k in ("steer_calls", "steer_successes", "rewire_attempts",
                                    "rewire_successes")}
    return {"best_s": out["duration"], "vertices": out["vertices"], "iterations": out["iterations"],
            "wall_s": out["planner_wall_s"], "counters": counters, "motion": out.get("motion"),
            "verified": out.get("verified"), "collision_free": out.get("collision_free"),
            "history": out["history"], "settings": out["settings"],
            "interrupted": bool(out.get("interrupted")),
            "switches": switch_counts(out["segments"]) if out.get("segments") else None,
            **(singular_arc_check(scenario, out["segments"])
               if scenario.obstacles and out.get("segments") else {})}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=600.0, help="wall-clock budget per run [s]")
    ap.add_argument("--iterations", type=int, default=None,
                    help="an iteration count per run instead of the wall budget")
    ap.add_argument("--only", nargs="+", default=None, help="row labels to run (prefix match)")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (default: local)")
    ap.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
    ap.add_argument("--out", default="results/study_6_9")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="planner seeds; every row is run once per seed and reported per seed")
    ap.add_argument("--full-steering", action="store_true",
                    help="steer every connection attempt in full, without the time it must "
                         "beat, as the thesis did: its steering success rates count the same "
                         "way (the same tree, about a third slower)")
    ap.add_argument("--quick", action="store_true", help="8 s per run, three rows")
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs already saved in <out>/study_6_9.jsonl (the same row, "
                         "seed and settings, not stopped early) and run only the others: "
                         "after a Ctrl-C, the rest of the study")
    args = ap.parse_args(argv)
    todo = runs(8.0 if args.quick else args.budget, None if args.quick else args.iterations,
                seeds=tuple(args.seeds), full_steering=args.full_steering)
    if args.quick:
        quick = ("6.5 k-nearest", "6.6 greedy", "6.9 obstacle (0.8, 0)")
        todo = [t for t in todo if t[0] in quick]
    if args.only:
        todo = [t for t in todo if any(t[0].startswith(p) for p in args.only)]
    import resarm_drake as rd
    from resarm_drake.files import append_jsonl
    from resarm_drake.sweep import (end_study, failure_report, is_result, run_study_sweep,
                                    stopped_early_note)

    arm = rd.load_arm("ra2")
    opt = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal).duration
    os.makedirs(args.out, exist_ok=True)
    log = os.path.join(args.out, "study_6_9.jsonl")
    saved = saved_runs(log) if args.resume else {}
    results = [saved.get(run_key(label, sc.config.seed, sc.config.to_json()))
               for label, _n, sc in todo]
    pending = [i for i, r in enumerate(results) if r is None]
    kept = f"; {len(todo) - len(pending)} kept from {log}" if args.resume else ""
    print(f"# {len(todo)} runs of {todo[0][2].config.study_columns()['budget']}; optimum of our model "
          f"{opt:.6f} s{kept}",
          flush=True)

    def done(j, r):
        i = pending[j]
        r["label"] = todo[i][0]
        r["seed"] = todo[i][2].config.seed
        append_jsonl(log, r)
        print(f"  {todo[i][0]} seed {r['seed']}: best {r['best_s']}, {r['vertices']} vertices"
              f"{stopped_early_note(r, r['wall_s'])}", flush=True)

    stopped = None
    if pending:  # after a Ctrl-C the finished runs are reported all the same
        new, stopped = run_study_sweep(_job, [(todo[i][2].to_json(),) for i in pending],
                                       args.scheduler, args.workers, on_result=done,
                                       stoppable=True)
        for i, r in zip(pending, new):
            results[i] = r
    rows = []
    for (label, note, sc), r in zip(todo, results):
        if not is_result(r):
            continue  # failures are reported at the end; the other runs' rows are written
        c = r["counters"]
        b = r["best_s"]
        tb = THESIS_BEST.get(label)
        rows.append({"run": label, **sc.config.study_columns(), "planner_wall_s": r["wall_s"],
                     "best_s": b,
                     "above_optimum_pct": None if b is None else 100 * (b / opt - 1),
                     "thesis_best_s": tb,
                     "thesis_above_optimum_pct": None if tb is None else
                     100 * (tb / THESIS_OPTIMUM - 1),
                     "vertices": r["vertices"], "vertices_per_hour": 3600 * r["vertices"] / r["wall_s"],
                     "iterations": r["iterations"],
                     "steer_budget": sc.config.steer_budget,
                     "steer_success_pct": 100 * c["steer_successes"] / max(1, c["steer_calls"]),
                     "rewire_success_pct": 100 * c["rewire_successes"] / max(1, c["rewire_attempts"]),
                     "motion": r.get("motion"), "verified": r.get("verified"),
                     "switches_per_motor": "-" if not r.get("switches") else
                     " / ".join(map(str, r["switches"])),
                     "collocation_s": r.get("collocation_s"),
                     "singular_arc_pct": r.get("singular_arc_pct"),
                     "collision_free": r.get("collision_free"),
                     "interrupted": bool(r.get("interrupted")), "thesis": note})
    if not rows:
        failure_report(results)
        end_study(stopped, 0, log)
        raise SystemExit("every run failed; no CSV written")
    with open(os.path.join(args.out, "study_6_9.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\n{'run':34s} {'seed':>4s} {'best [s]':>9s} {'+% opt':>7s} {'thesis +%':>9s} {'vert/h':>8s} "
          f"{'steer %':>7s} {'motion':>6s} {'switches':>8s}  thesis (gap to its own "
          f"{THESIS_OPTIMUM} s optimum)")
    for r in rows:
        b = "-" if r["best_s"] is None else f"{r['best_s']:.4f}"
        pct = "-" if r["above_optimum_pct"] is None else f"{r['above_optimum_pct']:.2f}"
        tp = "-" if r["thesis_above_optimum_pct"] is None else f"{r['thesis_above_optimum_pct']:.2f}"
        print(f"{r['run']:34s} {r['seed']:>4s} {b:>9s} {pct:>7s} {tp:>9s} {r['vertices_per_hour']:8.0f} "
              f"{r['steer_success_pct']:7.1f} {str(r['motion']):>6s} "
              f"{r['switches_per_motor']:>8s}  {r['thesis']}"
              f"{stopped_early_note(r, r['planner_wall_s'])}")
        if r["collocation_s"] is not None:
            print(f"{'':34s} singular-arc check: collocation with the obstacle from this path "
                  f"{r['collocation_s']:.4f} s, torque off its limits {r['singular_arc_pct']:.1f} "
                  "% of the time")
    if len(args.seeds) > 1:
        print(f"\nper row over seeds {args.seeds}: best / median / worst gap to our optimum [%], "
              "steering success [%]")
        for label in dict.fromkeys(r["run"] for r in rows):
            mine = [r for r in rows if r["run"] == label]
            gaps = sorted(r["above_optimum_pct"] for r in mine if r["above_optimum_pct"] is not None)
            succ = [r["steer_success_pct"] for r in mine]
            g = "no path" if not gaps else (f"{gaps[0]:.2f} / {float(np.median(gaps)):.2f} / "
                                            f"{gaps[-1]:.2f} ({len(gaps)} of {len(mine)} with a path)")
            print(f"  {label:34s} {g}; success {min(succ):.1f}-{max(succ):.1f}")
    print(f"wrote {args.out}")
    end_study(stopped, failure_report(results), log)


if __name__ == "__main__":
    main()
