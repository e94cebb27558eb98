"""Dynobench's acrobot problems with the defaults: ``resarm plan --problem`` per problem and
seed, Dynobench's metrics per problem, each solution checked by our open-loop rollout and by
Dynobench's own model (its pip package's ``stepOut``, ``distance`` and
``collision_distance``, in a process of its own).

    python studies/bench_dynobench.py                  # five problems x seeds 0-9, 60 s
    python studies/bench_dynobench.py --quick          # one problem, one seed, 5 s

The problem files are read from the installed ``dynobench`` package (``envs/acrobot_v0``) or
from ``--envs DIR``.  Each run goes to ``OUT/bench_dynobench.jsonl`` as it ends (an
interrupted study keeps them).  Around obstacles Dynobench's model also gives the
distance (FCL's) between its link boxes and the obstacles at every state.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ("swing_up_empty", "swing_up_obs", "swing_up_obs_hard", "swing_down_easy",
            "swing_down")
#: Seconds after which the cost of the best solution so far is reported (Dynobench's).
CHECKPOINTS = (1.0, 5.0, 10.0, 20.0)


def envs_folder(given):
    if given:
        return Path(given)
    try:
        import dynobench
    except ImportError:
        raise SystemExit("no problem files: install Dynobench's pip package (pip install "
                         "'.[test]') or give --envs DIR") from None
    return Path(dynobench.PKGDIR) / "envs" / "acrobot_v0"


def dynobench_check(problem_file, solution_file):
    """Dynobench's own model on our solution file: the largest jump between a state and
    Dynobench's step from the one before, and the last state's distance to the goal (None
    without the pip package)."""
    script = r"""
import json, sys
import numpy as np, yaml
try:
    import dynobench
except ImportError:
    print("RESULT null"); sys.exit(0)
P = dynobench.PKGDIR
problem, solution = sys.argv[1], sys.argv[2]
m = dynobench.robot_factory_with_env(P + "models/acrobot_v0.yaml", problem)
sol = yaml.safe_load(open(solution))
goal = np.array(yaml.safe_load(open(problem))["robots"][0]["goal"], dtype=float)
xs, us = np.array(sol["states"]), np.array(sol["actions"])
jump = 0.0
for k in range(len(us)):
    nxt = m.stepOut(xs[k], us[k], 0.01)
    jump = max(jump, float(np.max(np.abs(nxt - xs[k + 1]))))
col = dynobench.CollisionOut()
clearance = float("inf")
for x in xs:  # FCL's distance between the link boxes and the obstacles, at every state
    m.collision_distance(x, col)
    clearance = min(clearance, float(col.distance))
print("RESULT " + json.dumps({"max_jump": jump, "goal_distance": m.distance(xs[-1], goal),
                               "max_u": float(np.max(np.abs(us))),
                               "max_v": float(np.max(np.abs(xs[:, 2:]))),
                               "clearance": clearance if clearance < 1e300 else None}))
"""
    p = subprocess.run([sys.executable, "-c", script, str(problem_file), str(solution_file)],
                       capture_output=True, text=True, timeout=300)
    line = next((x for x in p.stdout.splitlines() if x.startswith("RESULT ")), "RESULT null")
    return json.loads(line[7:])


def run_one(problem_file, seed, budget, folder):
    """One ``resarm plan --problem`` run; its JSON with Dynobench's check beside."""
    folder.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "resarm_drake.cli", "plan", "--problem", str(problem_file),
           "--seed", str(seed), "--time-budget", str(budget), "--json", "--out", str(folder)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=budget + 600)
    try:
        out = json.loads(p.stdout)
    except json.JSONDecodeError:
        message = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "no output"
        return {"status": "not_modelled" if "not modelled" in message else "error",
                "message": message[:200]}
    if out.get("solution"):
        out["dynobench"] = dynobench_check(problem_file, out["solution"])
    out.pop("actions", None)
    return out


def cost_at(run, t):
    costs = [c for when, c in run.get("timeline") or [] if when <= t]
    return min(costs) if costs else None


def summary(rows):
    """Per problem: p, the time to the first solution and the first and final costs (median
    and range over the seeds), the cost at each checkpoint (median of the seeds solved by
    then), and how many solutions Dynobench's model accepts (its checker's 1e-2 and 3e-2)."""
    out = []
    names = dict.fromkeys(r["problem_name"] for r in rows)
    for name in sorted(names, key=lambda n: PROBLEMS.index(n) if n in PROBLEMS else len(PROBLEMS)):
        rs = [r for r in rows if r["problem_name"] == name]
        solved = [r for r in rs if r.get("status") == "success"]
        line = {"problem": name, "runs": len(rs), "p": len(solved) / len(rs),
                "status": ",".join(sorted({r.get("status", "?") for r in rs}))}
        if solved:
            first = [r["first_solution_s"] for r in solved]
            final = [r["duration"] for r in solved]
            firsts = [r["timeline"][0][1] for r in solved]
            line.update(first_s=(statistics.median(first), min(first), max(first)),
                        first_cost=statistics.median(firsts),
                        final_cost=(statistics.median(final), min(final), max(final)))
            for t in CHECKPOINTS:
                at = [c for c in (cost_at(r, t) for r in solved) if c is not None]
                line[f"cost_{t:g}s"] = statistics.median(at) if at else None
            dyn = [r.get("dynobench") for r in solved]
            line["dynobench_ok"] = sum(1 for d in dyn if d and d["max_jump"] <= 1e-2
                                       and d["goal_distance"] <= 3e-2
                                       and d["max_u"] <= 10 + 1e-2 and d["max_v"] <= 8 + 1e-2
                                       and (d.get("clearance") is None
                                            or d["clearance"] > 0.0))
        out.append(line)
    return out


#: The best published median final costs [s] as issue 41 reads the extended results table
#: of Ortiz-Haro et al. (2024, arXiv 2311.03553) for these instances: check them against
#: the paper before citing them.
PUBLISHED = {"swing_up_empty": 3.4, "swing_up_obs": 3.6, "swing_up_obs_hard": 3.2,
             "swing_down_easy": 2.2, "swing_down": 3.2}


def load_runs(path):
    """The runs of a bench_dynobench.jsonl."""
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def markdown_table(rows) -> str:
    """The published table (docs/benchmarks.md is written from it), per problem."""
    sys.path.insert(0, str(ROOT / "studies"))
    from docs_tables import markdown
    out = []
    for ln in summary(rows):
        pub = PUBLISHED.get(ln["problem"])
        if "first_s" not in ln:
            out.append([ln["problem"], ln["runs"], f"{ln['p']:.1f}", "-", "-", "-",
                        " / ".join("-" for _ in CHECKPOINTS), "-",
                        "-" if pub is None else f"{pub:g}", ln["status"].replace("_", " ")])
            continue
        f, c = ln["first_s"], ln["final_cost"]
        at = " / ".join("-" if ln[f"cost_{t:g}s"] is None else f"{ln[f'cost_{t:g}s']:.2f}"
                        for t in CHECKPOINTS)
        out.append([ln["problem"], ln["runs"], f"{ln['p']:.1f}",
                    f"{f[0]:.1f} ({f[1]:.1f}-{f[2]:.1f})", f"{ln['first_cost']:.2f}",
                    f"{c[0]:.2f} ({c[1]:.2f}-{c[2]:.2f})", at,
                    f"{ln['dynobench_ok']}/{round(ln['p'] * ln['runs'])}",
                    "-" if pub is None else f"{pub:g}", ""])
    return markdown(["problem", "runs", "p", "first solution [s], median (range)",
                     "first cost [s]", "final cost [s], median (range)",
                     "cost at 1 / 5 / 10 / 20 s", "Dynobench's model accepts",
                     "best published median [s]", "note"], out)


def poses_figure(problem_file, solution_file, path, every: int = 12):
    """The arm's poses (every ``every`` steps, darker later) among the problem's obstacles,
    with the elbow's and the tip's paths: what a swing-up around boxes looks like."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    import yaml
    from matplotlib.patches import Rectangle
    sol = yaml.safe_load(open(solution_file))
    env = yaml.safe_load(open(problem_file))["environment"]
    xs = np.array(sol["states"])
    q1, q12 = xs[:, 0], xs[:, 0] + xs[:, 1]
    elbow = np.c_[np.sin(q1), -np.cos(q1)]  # 1 m links, q1 from straight down
    tip = elbow + np.c_[np.sin(q12), -np.cos(q12)]
    fig, ax = plt.subplots(figsize=(6, 6))
    for o in env.get("obstacles") or []:
        (cx, cy), (sx, sy) = o["center"], o["size"]
        ax.add_patch(Rectangle((cx - sx / 2, cy - sy / 2), sx, sy, color="0.4"))
    for k in range(0, len(xs), every):
        shade = str(0.85 - 0.75 * k / max(1, len(xs) - 1))
        ax.plot([0, elbow[k, 0], tip[k, 0]], [0, elbow[k, 1], tip[k, 1]], color=shade, lw=1)
    ax.plot(tip[:, 0], tip[:, 1], color="C0", lw=1, label="tip")
    ax.plot(elbow[:, 0], elbow[:, 1], color="C1", lw=1, label="elbow")
    ax.plot([0, elbow[-1, 0], tip[-1, 0]], [0, elbow[-1, 1], tip[-1, 1]], color="C3", lw=2,
            label="goal pose")
    ax.set_aspect("equal")
    ax.set_xlim(-2.3, 2.3)
    ax.set_ylim(-2.3, 2.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower right")
    ax.set_title(f"{Path(problem_file).stem}: {0.01 * (len(xs) - 1):.2f} s, a pose every "
                 f"{0.01 * every:.2f} s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figure(problem_file, solution_file, path):
    """The motion of one solution: angles, speeds and the elbow's torque against time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    import yaml
    sol = yaml.safe_load(open(solution_file))
    xs, us = np.array(sol["states"]), np.array(sol["actions"])[:, 0]
    t = 0.01 * np.arange(len(xs))
    fig, ax = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(t, np.unwrap(xs[:, 0]), label="q1 (from straight down)")
    ax[0].plot(t, np.unwrap(xs[:, 1]), label="q2 (elbow)")
    ax[0].set_ylabel("angle [rad]")
    ax[0].legend(loc="best")
    ax[1].plot(t, xs[:, 2], label="q1'")
    ax[1].plot(t, xs[:, 3], label="q2'")
    ax[1].axhline(8, color="k", lw=0.5, ls="--")
    ax[1].axhline(-8, color="k", lw=0.5, ls="--")
    ax[1].set_ylabel("speed [rad/s]")
    ax[1].legend(loc="best")
    ax[2].step(t[:-1], us, where="post", color="C3")
    ax[2].set_ylabel("elbow torque [Nm]")
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(f"{Path(problem_file).stem}: {0.01 * len(us):.2f} s, "
                    f"{len(us)} steps of 0.01 s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def print_table(lines):
    print(f"{'problem':20s} {'p':>4s} {'first [s]':>18s} {'first cost':>10s} "
          f"{'final cost [s]':>22s} " + " ".join(f"{f'@{t:g}s':>6s}" for t in CHECKPOINTS)
          + "  dynobench ok")
    for ln in lines:
        if "first_s" not in ln:
            print(f"{ln['problem']:20s} {ln['p']:4.2f}  ({ln['status']})")
            continue
        f, c = ln["first_s"], ln["final_cost"]
        at = " ".join("     -" if ln[f"cost_{t:g}s"] is None else f"{ln[f'cost_{t:g}s']:6.2f}"
                      for t in CHECKPOINTS)
        print(f"{ln['problem']:20s} {ln['p']:4.2f} {f[0]:6.1f} ({f[1]:.1f}-{f[2]:.1f}) "
              f"{ln['first_cost']:10.2f} {c[0]:8.2f} ({c[1]:.2f}-{c[2]:.2f})      {at}  "
              f"{ln['dynobench_ok']}/{round(ln['p'] * ln['runs'])}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="folder of bench_dynobench.jsonl")
    ap.add_argument("--envs", default=None, help="folder of the acrobot_v0 problem files")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--budget", type=float, default=60.0, help="seconds per run")
    ap.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=PROBLEMS)
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                    help="runs side by side (default: 2, or the cores if fewer)")
    ap.add_argument("--quick", action="store_true", help="one problem, one seed, 5 s")
    args = ap.parse_args(argv)
    if args.quick:
        args.problems, args.seeds, args.budget = ["swing_down_easy"], [0], 5.0
    envs = envs_folder(args.envs)
    with tempfile.TemporaryDirectory(prefix="resarm-dynobench-") as tmp:
        rows = run_all(args, lambda name, seed: run_one(envs / f"{name}.yaml", seed,
                                                        args.budget, Path(tmp) / f"{name}-{seed}"),
                       Path(args.out) / "bench_dynobench.jsonl")
    print_table(summary(rows))
    return 0


def run_all(args, run, log) -> list:
    """``run(problem name, seed)`` for every problem and seed of ``args``, ``args.workers``
    side by side (each run is a process of its own), each run's row appended to ``log`` as
    it ends (an interrupted study keeps them) and printed; the rows."""
    from concurrent.futures import ThreadPoolExecutor
    os.makedirs(log.parent, exist_ok=True)

    def one(job):
        name, seed = job
        row = run(name, seed)
        row.update(problem_name=name, seed=seed, budget=args.budget, workers=args.workers)
        return row
    rows = []
    jobs = [(name, seed) for name in args.problems for seed in args.seeds]
    with open(log, "a") as f, ThreadPoolExecutor(max_workers=args.workers) as pool:
        for row in pool.map(one, jobs):
            rows.append(row)
            f.write(json.dumps(row) + "\n")
            f.flush()
            print(f"{row['problem_name']} seed {row['seed']}: {row.get('status')} "
                  f"{row.get('duration')} s (first after {row.get('first_solution_s')} s)",
                  flush=True)
    return rows


if __name__ == "__main__":
    sys.exit(main())
