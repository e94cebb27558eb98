"""Our planner beside OMPL's SST, same problem, same wall budget, one run (issue 13).

Per case and seed, ``resarm_drake.plan`` with the default settings runs
first; OMPL's ``control.SST`` (OMPL 1.7 Python bindings, ``pip install
'.[ompl]'``) then gets the same wall time (our run's whole wall time:
planning, polish and verification), on the same problem:

* state space: the planner's sampling region (``REGION_1DOF`` / ``REGION_RA2``)
  as a RealVectorStateSpace, plus elapsed time as a second subspace of weight
  1e-6 (so that SST's cost can be the duration; distances are those of the
  state);
* controls: motor torques uniform in +-Tmax, each held for 1 to 20
  propagation steps of 10 ms;
* state propagator: our compiled integrator (:meth:`SteeringBase.simulate`,
  the same dynamics, friction events and 1 ms steps the steering uses);
* validity: the joint limits, the sampling region and (ra2) the obstacles by
  :class:`~resarm_drake.collision.FastCollisionChecker` (the planner's own
  check, tested equal to Drake's geometry);
* goal: our scaled metric (velocity weight 0.1) within the planner's goal
  tolerance (1e-4), and, in a second row, within 0.05 (SST rarely comes within
  1e-4 of a point goal by random controls);
* objective: the duration (motion cost = elapsed-time difference); SST's
  other settings are OMPL's defaults (selection radius 0.2, pruning radius 0.1).

Both answers are re-simulated independently (DOP853 on the plant,
:func:`~resarm_drake.steering.verify.check_segments`) and each row prints the
duration, the gap to the arm's own unobstructed optimum (a lower bound with
the obstacle), the re-simulated goal error and the ratio of the gaps (SST's
over ours).  ra1 has no obstacle case: obstacles apply to the two-dof arm.

The SST side calls Python callbacks for every propagation and validity check,
so it runs slower per iteration than C++ SST would.

``--log DIR`` also writes the runs in OMPL's benchmark log format, one file
per case (:mod:`resarm_drake.ompl_log`; ``ompl_benchmark_statistics.py`` and
Planner Arena read them).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time

import numpy as np

import resarm_drake as rd
from resarm_drake.collision import FastCollisionChecker, Obstacle
from resarm_drake.planning.metrics import ScaledEuclidean
from resarm_drake.planning.presets import REGION_1DOF, REGION_RA2
from resarm_drake.steering.verify import check_segments

#: (case name, arm, obstacles)
CASES = (("ra1", "ra1", ()), ("ra2", "ra2", ()),
         ("ra2 obstacle (0.8, 0, 0.2)", "ra2", ((0.8, 0.0, 0.2),)))
#: SST's propagation step [s] and control durations [steps].
PROPAGATION_STEP = 0.01
CONTROL_STEPS = (1, 20)
#: Goal thresholds of the SST rows: the planner's goal tolerance, and a loose one.
LOOSE_THRESHOLD = 0.05
_SEEDED = []


def run_sst(arm, start, goal, obstacles, budget, seed, threshold):
    """OMPL SST on the problem for ``budget`` seconds; a dict with its best path."""
    from ompl import base as ob
    from ompl import control as oc
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    if not _SEEDED:
        # OMPL takes one seed per process, before its first random number: the later runs
        # draw from the same seeded sequence, so the script's order makes them repeatable
        ou.RNG.setSeed(int(seed) + 1)  # OMPL refuses seed 0
        _SEEDED.append(seed)
    n, nx = arm.ndof, 2 * arm.ndof
    lo, hi = (np.array(b, dtype=float) for b in (REGION_RA2 if n == 2 else REGION_1DOF))
    space = ob.CompoundStateSpace()
    xs = ob.RealVectorStateSpace(nx)
    b = ob.RealVectorBounds(nx)
    for i in range(nx):
        b.setLow(i, float(lo[i]))
        b.setHigh(i, float(hi[i]))
    xs.setBounds(b)
    ts = ob.RealVectorStateSpace(1)
    bt = ob.RealVectorBounds(1)
    bt.setLow(0.0)
    bt.setHigh(100.0)
    ts.setBounds(bt)
    space.addSubspace(xs, 1.0)
    space.addSubspace(ts, 1e-6)
    cspace = oc.RealVectorControlSpace(space, n)
    cb = ob.RealVectorBounds(n)
    for i, tm in enumerate(np.asarray(arm.torque_limits, dtype=float)):
        cb.setLow(i, -float(tm))
        cb.setHigh(i, float(tm))
    cspace.setBounds(cb)
    ss = oc.SimpleSetup(cspace)
    steer = rd.make_steering(arm, "bang-bang")  # its compiled integrator and time step
    checker = FastCollisionChecker(arm, obstacles) if obstacles else None
    qlo, qhi = arm.joint_lower, arm.joint_upper
    counts = {"propagations": 0, "checks": 0}

    def read(s):
        return np.array([s[0][i] for i in range(nx)])

    def valid(s):
        counts["checks"] += 1
        x = read(s)
        if np.any(x < lo) or np.any(x > hi) or np.any(x[:n] < qlo) or np.any(x[:n] > qhi):
            return False
        return checker is None or not checker.in_collision(x[:n])

    def propagate(s, u, duration, out):
        counts["propagations"] += 1
        tq = np.array([[u[i] for i in range(n)]])
        xf = steer.simulate(read(s), tq, [float(duration)])[0]
        for i in range(nx):
            out[0][i] = float(xf[i])
        out[1][0] = s[1][0] + duration

    ss.setStateValidityChecker(ob.StateValidityCheckerFn(valid))
    ss.setStatePropagator(oc.StatePropagatorFn(propagate))
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(PROPAGATION_STEP)
    si.setMinMaxControlDuration(*CONTROL_STEPS)
    metric = ScaledEuclidean(n, 0.1)
    goal_x = np.asarray(goal, dtype=float)

    class Goal(ob.GoalRegion):
        def __init__(self, si_):
            super().__init__(si_)
            self.setThreshold(threshold)

        def distanceGoal(self, s):
            return float(metric(read(s)[None, :], goal_x)[0])

    class Duration(ob.OptimizationObjective):
        def __init__(self, si_):
            super().__init__(si_)

        def stateCost(self, s):
            return ob.Cost(0.0)

        def motionCost(self, s1, s2):
            return ob.Cost(s2[1][0] - s1[1][0])

    s0 = ob.State(space)
    for i in range(nx):
        s0()[0][i] = float(start[i])
    s0()[1][0] = 0.0
    ss.setStartState(s0)
    ss.setGoal(Goal(si))
    ss.setOptimizationObjective(Duration(si))
    planner = oc.SST(si)
    ss.setPlanner(planner)
    ss.setup()
    t0 = time.perf_counter()
    history = []  # (time, best exact duration) whenever it improves, checked each second
    best = None
    while time.perf_counter() - t0 < budget:
        ss.solve(min(1.0, budget - (time.perf_counter() - t0)))
        if ss.haveExactSolutionPath():
            d = _path_duration(ss.getSolutionPath())
            if best is None or d < best - 1e-12:
                best = d
                history.append((time.perf_counter() - t0, d))
    wall = time.perf_counter() - t0
    out = {"wall_s": wall, "exact": ss.haveExactSolutionPath(), "history": history,
           "propagations": counts["propagations"], "checks": counts["checks"]}
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    out["vertices"] = pd.numVertices()
    if ss.haveSolutionPath():
        p = ss.getSolutionPath()
        segs = [(np.array([p.getControl(i)[j] for j in range(n)]), float(p.getControlDuration(i)))
                for i in range(p.getControlCount())]
        out["segments"] = segs
        out["duration"] = float(sum(d for _t, d in segs))
        last = read(p.getState(p.getStateCount() - 1))
        out["goal_distance"] = float(metric(last[None, :], goal_x)[0])
    return out


def _path_duration(p):
    return float(sum(p.getControlDuration(i) for i in range(p.getControlCount())))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--budget-ra1", type=float, default=30.0, help="our planner's budget [s]")
    ap.add_argument("--budget-ra2", type=float, default=60.0, help="our planner's budget [s]")
    ap.add_argument("--out", default="results/bench_vs_ompl")
    ap.add_argument("--log", default=None, metavar="DIR",
                    help="also write the runs in OMPL's benchmark log format, one file per case")
    ap.add_argument("--cases", nargs="+", default=[c[0] for c in CASES],
                    choices=[c[0] for c in CASES], help="which cases (default: all)")
    ap.add_argument("--thresholds", nargs="+", default=["tolerance", str(LOOSE_THRESHOLD)],
                    help="SST goal thresholds: 'tolerance' (the planner's) and / or numbers")
    ap.add_argument("--quick", action="store_true", help="ra1 only, 5 s, seed 0")
    ap.add_argument("--results", default=None, metavar="FILE",
                    help="also append the rows to FILE (CSV), e.g. "
                         "studies/results/bench_vs_ompl.csv, the published table's file")
    args = ap.parse_args(argv)
    import importlib.util
    if importlib.util.find_spec("ompl") is None:
        print("OMPL's Python bindings are missing: pip install '.[ompl]'", file=sys.stderr)
        return 2
    cases = CASES[:1] if args.quick else [c for c in CASES if c[0] in args.cases]
    if args.quick:
        args.seeds, args.budget_ra1 = [0], 5.0
    os.makedirs(args.out, exist_ok=True)
    rows, logs = [], {}
    for name, arm_name, obstacles in cases:
        arm = rd.load_arm(arm_name)
        opt = rd.make_steering(arm, "bang-bang")(arm.default_start, arm.default_goal).duration
        budget = args.budget_ra1 if arm_name == "ra1" else args.budget_ra2
        for seed in args.seeds:
            t0 = time.perf_counter()
            ours = rd.plan(arm_name, obstacles=list(obstacles), time_budget=budget, seed=seed)
            our_wall = time.perf_counter() - t0
            gap = 100.0 * (ours.duration / opt - 1.0) if ours.success else math.nan
            rows.append({"case": name, "seed": seed, "planner": "resarm_drake",
                         "goal_threshold": ours["goal_tolerance"], "wall_s": our_wall,
                         "duration": ours.duration if ours.success else None, "gap_pct": gap,
                         "resim_goal_error": ours.get("resim_goal_error"),
                         "verified": ours.verified, "vertices": ours["vertices"]})
            case_log = logs.setdefault(name, {"budget": our_wall, "planners": {}})
            case_log["planners"].setdefault("resarm_drake", []).append(
                {"time": our_wall, "solved": ours.success,
                 "best_cost": ours.duration if ours.success else None,
                 "graph_states": ours["vertices"], "iterations": ours["iterations"],
                 "progress": [(h[0], h[2]) for h in ours["history"]]})
            print(_fmt(rows[-1], opt, None), flush=True)
            for threshold in [ours["goal_tolerance"] if t == "tolerance" else float(t)
                              for t in args.thresholds]:
                sst = run_sst(arm, arm.default_start, arm.default_goal,
                              [Obstacle(*o) for o in obstacles], our_wall, seed, threshold)
                d = sst.get("duration") if sst["exact"] else None
                err = None
                if d is not None:
                    chk = check_segments(arm, arm.default_start, arm.default_goal,
                                         sst["segments"],
                                         obstacles=[Obstacle(*o) for o in obstacles] or None)
                    err = chk.resim_goal_error
                g = 100.0 * (d / opt - 1.0) if d is not None else math.nan
                rows.append({"case": name, "seed": seed, "planner": "ompl SST",
                             "goal_threshold": threshold, "wall_s": sst["wall_s"],
                             "duration": d, "gap_pct": g, "resim_goal_error": err,
                             "verified": None, "vertices": sst["vertices"],
                             "closest_goal_distance": sst.get("goal_distance")})
                case_log["planners"].setdefault(f"control_SST_goal_{threshold:g}", []).append(
                    {"time": sst["wall_s"], "solved": d is not None, "best_cost": d,
                     "graph_states": sst["vertices"], "iterations": None,
                     "progress": sst["history"]})
                print(_fmt(rows[-1], opt, gap), flush=True)
    with open(os.path.join(args.out, "bench_vs_ompl.csv"), "w", newline="") as f:
        keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[-1]).index(k)
                      if k in rows[-1] else 99)
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    if args.results:
        append_rows(args.results, rows)
    if args.log:
        from resarm_drake.ompl_log import write_benchmark_log
        os.makedirs(args.log, exist_ok=True)
        for k, (name, entry) in enumerate(logs.items()):
            path = os.path.join(args.log, f"case{k}.log")
            write_benchmark_log(path, f"resarm_drake vs OMPL SST: {name}", entry["planners"],
                                entry["budget"], seed=args.seeds[0],
                                setup=f"case {name}; seeds {args.seeds}; budgets: ours "
                                      f"{args.budget_ra1:g} s (ra1) / {args.budget_ra2:g} s (ra2)")
            print(f"OMPL benchmark log: {path}")
    return 0


#: the columns of the result file
FIELDS = ("case", "seed", "planner", "goal_threshold", "wall_s", "duration", "gap_pct",
          "resim_goal_error", "verified", "vertices", "closest_goal_distance")


def append_rows(path, rows):
    """Append the rows to the CSV at ``path`` (with the header when the file is new)."""
    new = not os.path.exists(path) or os.path.getsize(path) == 0
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, restval="", extrasaction="ignore",
                           lineterminator="\n")
        if new:
            w.writeheader()
        w.writerows(rows)


def load_runs(path):
    from docs_tables import read_csv
    return read_csv(path)


def markdown_table(rows):
    """One line per case and budget: our answer, then SST's at each goal threshold."""
    def number(x):
        return None if x in ("", None) else float(x)

    def pct(x):
        return f"{round(float(x), 2) + 0.0:+.2f} %"  # + 0.0: no "-0.00"

    runs = {}
    for r in rows:
        if r["planner"] == "resarm_drake":
            runs[(r["case"], r["seed"], r["wall_s"])] = {"ours": r, "sst": {}}
            key = (r["case"], r["seed"], r["wall_s"])
        else:
            runs[key]["sst"][float(r["goal_threshold"])] = r
    thresholds = sorted({t for run in runs.values() for t in run["sst"]})
    head = ["case", "wall time each [s]", "resarm_drake, default settings"] + \
        [f"OMPL SST, goal within {t:g}" for t in thresholds]
    body = []
    for (case, seed, wall), run in runs.items():
        o = run["ours"]
        cells = [f"{case} (seed {seed})", f"{float(wall):.1f}",
                 f"{float(o['duration']):.6f} s, {pct(o['gap_pct'])}, "
                 f"{'verified' if o['verified'] == 'True' else 'not verified'}, "
                 f"{o['vertices']} vertices"
                 if number(o["duration"]) else "no path"]
        for t in thresholds:
            r = run["sst"].get(t)
            if r is None:
                cells.append("-")
            elif number(r["duration"]):
                cells.append(f"{float(r['duration']):.6f} s, {pct(r['gap_pct'])} (ends "
                             f"{float(r['resim_goal_error']):.2g} from the goal), "
                             f"{r['vertices']} states")
            else:
                cells.append(f"no path (closest {float(r['closest_goal_distance']):.2g}), "
                             f"{r['vertices']} states")
        body.append(cells)
    from docs_tables import markdown
    return markdown(head, body)


def _fmt(r, opt, our_gap):
    d = "-" if r["duration"] is None else f"{r['duration']:.6f} s"
    g = "" if r["duration"] is None else f" ({r['gap_pct']:+.2f} % over {opt:.6f} s)"
    ratio = ""
    if our_gap is not None and r["duration"] is not None and our_gap > 0:
        ratio = f", gap ratio SST/ours {r['gap_pct'] / our_gap:.1f}"
    extra = ""
    if r.get("closest_goal_distance") is not None and r["duration"] is None:
        extra = f", closest approach to the goal {r['closest_goal_distance']:.3g}"
    err = "" if r["resim_goal_error"] is None else f", re-simulated goal error " \
                                                   f"{r['resim_goal_error']:.2g}"
    return (f"{r['case']:28s} seed {r['seed']} {r['planner']:13s} threshold "
            f"{r['goal_threshold']:<7g} {r['wall_s']:6.1f} s: {d}{g}{err}{ratio}{extra}, "
            f"{r['vertices']} vertices")


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # OMPL's Python bindings may crash while the interpreter tears them down: leave now
    os._exit(code)
