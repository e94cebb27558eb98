"""Planning with the default settings only: every case, every seed, planned and polished.

Each run is ``resarm_drake.plan(arm, start, goal, obstacles, seed=s, time_budget=B)``
with nothing else set: the per-arm defaults of
:func:`resarm_drake.planning.presets.default_config` (greedy RRT*, k 50,
path bias 0.5, ra2: simple penalty and the +-12 / +-15 rad/s region, polish
on).  Runs are Dask jobs (one worker per core); each finished run is appended
to ``<out>/bench_defaults.jsonl``.

Cases: the unobstructed problems of the three arms (reference: the steering's
optimum, exact for linear1, the 32-candidate bang-bang optimum for ra2), the
thesis's 6.9 obstacles, and obstacle cases of our own, on the default and on
other start / goal states.  For every obstacle case the script says whether it
*binds*: whether the fastest unobstructed local optimum already clears it
(then it is also the answer with the obstacle), or only a slower one (an upper
bound), or none.  The
reference of an obstacle case is the best verified local optimum known for it:
the fastest verified path over all seeds of this run and an independent
collocation from a straight line (snapped to bang-bang and polished).

Per run it prints the time at which the best *verified* path (the timeline of
the polished paths; every entry re-simulated on the plant and checked with
Drake's geometry) first came within 1 % / 0.5 % / 0.2 % / 0.1 % of the
reference, the best at 60 s and at the end, the tree's own best (planned),
the class and the source of the final answer.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

#: (name, arm, start, goal, obstacles [(x, y, r)], budget [s]); None: the arm's defaults.
FREE = [("linear1 free", "linear1", None, None, [], 5.0),
        ("ra1 free", "ra1", None, None, [], 30.0),
        ("ra2 free", "ra2", None, None, [], 30.0)]
OBSTACLES = [
    ("ra2 (0.8, 0)", "ra2", None, None, [(0.8, 0.0, 0.2)], 120.0),
    ("ra2 (0.9, 0)", "ra2", None, None, [(0.9, 0.0, 0.2)], 120.0),
    ("ra2 (0.8, 0.2)", "ra2", None, None, [(0.8, 0.2, 0.2)], 120.0),
    ("ra2 (0.8, -0.2)", "ra2", None, None, [(0.8, -0.2, 0.2)], 120.0),
    # our own: a small obstacle on the free push optimum's path, and a two-obstacle scene
    # on other start and goal states
    ("ra2 (0.6, 0.1, 0.1)", "ra2", None, None, [(0.6, 0.1, 0.1)], 120.0),
    ("ra2 two obstacles, other states", "ra2", [-0.5, 0.3, 0, 0], [0.7, -0.4, 0, 0],
     [(0.75, 0.1, 0.1), (0.2, 0.75, 0.1)], 120.0),
]
THESIS = {"ra2 (0.8, 0)": "0.9209 s after 43 h", "ra2 (0.9, 0)": "0.6416 s",
          "ra2 (0.8, 0.2)": "0.7513 s", "ra2 (0.8, -0.2)": "not reported",
          "ra2 free": "0.5682 s (+2.32 % of its 0.5553 s) after 43 h",
          "ra1 free": "0.3316 s (+0.78 %) after 100 h", "linear1 free": "+1 % after ~1 h (4.5)"}
MARKS = (0.01, 0.005, 0.002, 0.001)


def scenario(arm, start, goal, obstacles, budget, seed):
    """A case's Scenario: the arm's default settings with the case's budget and the seed."""
    from resarm_drake.planning.presets import resolve_config
    from resarm_drake.planning.scenario import Scenario
    return Scenario(arm, start, goal, obstacles,
                    resolve_config(arm, seed=seed, time_budget=budget))


def _job(name, scenario_json):
    import resarm_drake as rd
    from resarm_drake.planning.scenario import Scenario
    from resarm_drake.sweep import stop_requested
    sc = Scenario.from_json(scenario_json)
    out = rd.plan(sc, should_stop=stop_requested)  # Ctrl-C: ends early, keeps its best
    seed, budget = sc.config.seed, sc.config.time_budget
    keep = ("arm", "start", "goal", "obstacles", "duration", "verified", "class", "source",
            "timeline", "optimum", "iterations", "vertices", "wall_s", "seed_wall_s",
            "collocation", "min_clearance_m", "history", "interrupted")
    r = {k: out.get(k) for k in keep}
    r.update(name=name, seed=seed, budget=budget, settings=out["settings"],
             planned=out["planned"].get("duration"),
             planned_verified=out["planned"].get("verified"),
             classes=[{k: c[k] for k in ("class", "duration", "source")}
                      for c in out.get("classes", [])],
             schema_version=out["schema_version"], versions=out["versions"])
    return r


def binding(arm_name, start, goal, obstacles):
    """Which unobstructed local optima clear the obstacles: [(duration, motion, clears)]."""
    import resarm_drake as rd
    from resarm_drake.collision import Obstacle
    from resarm_drake.motion import classify_motion
    from resarm_drake.steering.verify import check_segments
    arm = rd.load_arm(arm_name)
    s = rd.make_steering(arm, "bang-bang", all_optima=True, multistart=16)
    start = arm.default_start if start is None else np.asarray(start, float)
    goal = arm.default_goal if goal is None else np.asarray(goal, float)
    res = s(start, goal)
    out = []
    for c in res.info.get("local_optima", []):
        r = s.candidate_result(start, goal, c)
        chk = check_segments(arm, start, goal, r.segments, 1e-5,
                             obstacles=[Obstacle(*o) for o in obstacles])
        out.append((r.duration, classify_motion(r.times, r.states), bool(chk.collision_free)))
    return out


def first_within(timeline, ref, frac):
    for t, d, _src in timeline or []:
        if d <= ref * (1 + frac) + 1e-12:
            return t
    return None


def best_by(timeline, t_max):
    vals = [d for t, d, _s in timeline or [] if t <= t_max]
    return min(vals) if vals else None


def load_runs(path) -> list:
    """The runs of a saved ``bench_defaults.jsonl``."""
    import json
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def markdown_table(runs) -> str:
    """The published table of a set of runs (docs/benchmarks.md is written from it): per
    case and seed the budget, when the best verified path first came within 0.1 % of the
    case's reference (the best over its seeds), the answer, its gap and its source."""
    lines = ["| case | budget [s] | seed | within 0.1 % at [s] | answer [s] | vs best of the "
             "seeds | class / source |", "|---|---|---|---|---|---|---|"]
    for name in dict.fromkeys(r["name"] for r in runs):
        rows = [r for r in runs if r["name"] == name]
        ds = [r["duration"] for r in rows if r["verified"] and r["duration"] is not None]
        ref = min(ds) if ds else None
        for r in sorted(rows, key=lambda r: r["seed"]):
            end = r["duration"] if r["verified"] else None
            t = first_within(r.get("timeline"), ref, 0.001) if ref else None
            gap = "-" if end is None or ref is None else f"{100 * (end / ref - 1):+.3f} %"
            lines.append(f"| {name} | {r['budget']:g} | {r['seed']} | "
                         f"{'-' if t is None else f'{t:.1f}'} | "
                         f"{'-' if end is None else f'{end:.6f}'} | {gap} | "
                         f"{r.get('class') or '-'} / {r.get('source') or '-'} |")
    return "\n".join(lines)


def write_ompl_logs(folder, results):
    """One OMPL benchmark log per case: each seed's run, the best verified cost over time."""
    from resarm_drake.ompl_log import write_benchmark_log
    os.makedirs(folder, exist_ok=True)
    names = list(dict.fromkeys(r["name"] for r in results))
    for k, name in enumerate(names):
        rs = [r for r in results if r["name"] == name]
        runs = [{"time": r["wall_s"], "solved": bool(r["verified"]), "best_cost": r["duration"],
                 "graph_states": r["vertices"], "iterations": r["iterations"],
                 "progress": [(t, d) for t, d, _src in r.get("timeline") or []]} for r in rs]
        path = os.path.join(folder, f"case{k}.log")
        write_benchmark_log(path, f"resarm_drake defaults {name}", {"resarm_drake": runs},
                            rs[0]["budget"], seed=min(r["seed"] for r in rs),
                            setup=f"case {name}; start {rs[0]['start']}; goal {rs[0]['goal']}; "
                                  f"obstacles {rs[0]['obstacles']}; default settings")
        print(f"OMPL benchmark log ({name}): {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--only", nargs="+", default=None, help="case names to run (prefix match)")
    ap.add_argument("--budget", type=float, default=None, help="override every case's budget [s]")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--out", default="results/bench_defaults")
    ap.add_argument("--from-log", default=None, help="summarize a saved JSONL instead of running")
    ap.add_argument("--ompl-log", default=None, metavar="DIR",
                    help="also write the runs in OMPL's benchmark log format, one file per case")
    ap.add_argument("--quick", action="store_true", help="linear1 and ra2 free, one seed, 5 s")
    args = ap.parse_args(argv)
    cases = FREE + OBSTACLES
    if args.quick:
        cases = [(n, a, s, g, o, 5.0) for n, a, s, g, o, _b in (FREE[0], FREE[2])]
        args.seeds = [0]
    if args.only:
        cases = [c for c in cases if any(c[0].startswith(p) for p in args.only)]
    if args.budget:
        cases = [c[:5] + (args.budget,) for c in cases]
    os.makedirs(args.out, exist_ok=True)
    log = os.path.join(args.out, "bench_defaults.jsonl")
    from resarm_drake.files import append_jsonl
    from resarm_drake.sweep import end_study, run_study_sweep, stopped_early_note
    stopped = None
    if args.from_log:
        results = [json.loads(line) for line in open(args.from_log)]
    else:
        jobs = [(c[0], scenario(*c[1:], s).to_json())
                for c in sorted(cases, key=lambda c: -c[5]) for s in args.seeds]
        print(f"# {len(jobs)} runs, default settings only", flush=True)

        def done(i, r):
            append_jsonl(log, r)
            print(f"  {r['name']} seed {r['seed']}: {r['duration']} ({r['class']}, {r['source']})"
                  f"{stopped_early_note(r)}", flush=True)
        # after a Ctrl-C the finished runs are summarized all the same
        results, stopped = run_study_sweep(_job, jobs, args.scheduler, args.workers,
                                           on_result=done, stoppable=True)
    from resarm_drake.sweep import failure_report, successes
    summarize(successes(results), cases, args.out)
    if args.ompl_log or args.quick:
        write_ompl_logs(args.ompl_log or os.path.join(args.out, "ompl_logs"), successes(results))
    end_study(stopped, failure_report(results), log)


def summarize(results, cases, out):
    from resarm_drake.sweep import stopped_early_note
    by = {}
    for r in results:
        by.setdefault(r["name"], []).append(r)
    lines = []
    for name, _arm, start, goal, obstacles, budget in cases:
        runs = sorted(by.get(name, []), key=lambda r: r["seed"])
        if not runs:
            continue
        arm = runs[0]["arm"]
        if obstacles:
            col = [r["collocation"] for r in runs
                   if r.get("collocation") and r["collocation"].get("duration") is not None]
            known = [r["duration"] for r in runs if r["verified"]]
            ref = min(known) if known else None
            lines.append(f"\n## {name}  (budget {budget:.0f} s; thesis {THESIS.get(name, '-')})")
            opt = binding(arm, start, goal, obstacles)
            for d, motion, clears in opt:
                lines.append(f"   unobstructed {motion} optimum {d:.6f} s "
                             f"{'clears the obstacles' if clears else 'is blocked'}")
            if opt and opt[0][2]:
                verdict = "do not bind: the fastest unobstructed optimum clears them and is the answer"
            elif any(c for _d, _m, c in opt):
                verdict = ("block the fastest unobstructed optimum; a slower one clears them "
                           "(an upper bound on the answer)")
            else:
                verdict = "bind: they block every unobstructed local optimum"
            lines.append(f"   the obstacles {verdict}")
            if col:
                lines.append(f"   collocation (straight-line start, smoothed friction): "
                             f"{col[0]['duration']:.6f} s, snapped + polished "
                             f"{col[0].get('snapped_polished_s')}")
            lines.append(f"   reference: best verified over the seeds {ref}")
        else:
            ref = runs[0]["optimum"]
            lines.append(f"\n## {name}  (budget {budget:.0f} s; reference: the steering's optimum "
                         f"{ref:.6f} s; thesis {THESIS.get(name, '-')})")
        lines.append(f"   {'seed':>4s} {'to 1%':>7s} {'0.5%':>7s} {'0.2%':>7s} {'0.1%':>7s} "
                     f"{'@60s':>9s} {'final':>9s} {'gap %':>7s} {'planned':>9s} {'tree gap':>8s}"
                     "  class / source")
        for r in runs:
            tl = r.get("timeline") or []
            marks = [first_within(tl, ref, f) for f in MARKS] if ref else [None] * 4
            b60 = best_by(tl, 60.0)
            gap = None if r["duration"] is None or not ref else 100 * (r["duration"] / ref - 1)
            tg = None if r["planned"] is None or not ref else 100 * (r["planned"] / ref - 1)
            fmt = (lambda v, w=7, p=1: f"{v:>{w}.{p}f}" if v is not None else f"{'-':>{w}s}")
            lines.append(f"   {r['seed']:>4d} {''.join(fmt(m) + ' ' for m in marks)}"
                         f"{fmt(b60, 9, 5)} {fmt(r['duration'], 9, 5)} {fmt(gap, 7, 3)} "
                         f"{fmt(r['planned'], 9, 5)} {fmt(tg, 8, 2)}  {r['class']} / {r['source']}"
                         f"{stopped_early_note(r)}")
    text = "\n".join(lines)
    print(text)
    with open(os.path.join(out, "bench_defaults.txt"), "w") as f:
        f.write(text + "\n")


if __name__ == "__main__":
    main()
