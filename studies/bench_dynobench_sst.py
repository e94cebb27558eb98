"""OMPL's SST on Dynobench's acrobot problems: the peer run beside ``bench_dynobench.py``.

Per problem and seed, one process runs OMPL's ``control.SST`` (OMPL 1.7 Python bindings,
``pip install '.[ompl]'``) for the same wall budget as our planner's runs (60 s), on the same
model and checked the same way:

* state space: the two angles as SO(2) (Dynobench wraps them into [-pi, pi)), the two speeds
  within Dynobench's 8 rad/s, and the elapsed time as a subspace of weight 1e-6 (so that
  SST's cost can be the duration);
* controls: the elbow's torque uniform in +-10 Nm, each held for 1 to ``MAX_HOLD`` of
  Dynobench's 0.01 s steps;
* propagation: Dynobench's explicit Euler step (``resarm_drake.dynobench.rollout``'s, angles
  wrapped after each step);
* validity: the speed bounds and the link boxes clear of the obstacles (our exact distance
  between the rectangles, which equals Dynobench's FCL distance, ``tests/test_dynobench.py``);
* goal: Dynobench's acrobot distance within its checker's 3e-2;
* objective: the duration; SST's other settings are OMPL's defaults.

A path SST reports is expanded into one action per step, rolled out open loop from the start
and checked as our own solutions are (``resarm_drake.dynobench.check``), then by Dynobench's
model (``bench_dynobench.dynobench_check``).  Each run goes to ``OUT/bench_dynobench_sst.jsonl``
as it ends.  The callbacks are Python, so SST iterates slower than its C++ would.

    python studies/bench_dynobench_sst.py                 # five problems x seeds 0-2, 60 s
    python studies/bench_dynobench_sst.py --quick         # one problem, one seed, 5 s
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "studies"))
# the same problems, metrics and table as our planner's runs (docs/benchmarks.md)
from bench_dynobench import (PROBLEMS, envs_folder, load_runs, markdown_table,  # noqa: E402,F401
                             print_table, run_all, summary)

#: The longest hold of one control, in Dynobench's steps.
MAX_HOLD = 10


def run_sst(problem_file, seed: int, budget: float) -> dict:
    """SST on one problem for ``budget`` seconds (in this process: OMPL takes one seed per
    process); its best exact path's actions, rollout and checks, and its timeline."""
    from ompl import base as ob
    from ompl import control as oc
    from ompl import util as ou

    from resarm_drake import dynobench as db
    from resarm_drake.arms.fast import pack_params

    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(int(seed) + 1)  # OMPL refuses seed 0
    problem = db.read_problem(problem_file)
    arm = db.load_robot(problem)
    P = pack_params(arm.params)
    vmax, umax = float(arm.velocity_upper[0]), float(arm.torque_limits[1])
    lengths, obs = db.link_lengths(arm), db.obstacle_arrays(problem)

    space = ob.CompoundStateSpace()
    space.addSubspace(ob.SO2StateSpace(), 1.0)
    space.addSubspace(ob.SO2StateSpace(), 1.0)
    speeds = ob.RealVectorStateSpace(2)
    speeds.setBounds(-vmax, vmax)
    space.addSubspace(speeds, 0.2)  # Dynobench's weight of the speeds in its distance
    clock = ob.RealVectorStateSpace(1)
    clock.setBounds(0.0, 1000.0)
    space.addSubspace(clock, 1e-6)
    controls = oc.RealVectorControlSpace(space, 1)
    cb = ob.RealVectorBounds(1)
    cb.setLow(-umax)
    cb.setHigh(umax)
    controls.setBounds(cb)
    ss = oc.SimpleSetup(controls)

    def read(s):
        return np.array([s[0].value, s[1].value, s[2][0], s[2][1]])

    def valid(s):
        x = read(s)
        if np.any(np.abs(x[2:]) > vmax):
            return False
        return not len(obs) or db.link_boxes_clear(lengths, obs, [x]) > 0.0

    counts = {"propagations": 0}

    def propagate(s, u, duration, out):
        counts["propagations"] += 1
        steps = max(1, int(round(duration / db.DT)))
        x = db.rollout(P, read(s), np.full(steps, float(u[0])))[-1]
        out[0].value, out[1].value = float(x[0]), float(x[1])
        out[2][0], out[2][1] = float(x[2]), float(x[3])
        out[3][0] = s[3][0] + steps * db.DT

    ss.setStateValidityChecker(ob.StateValidityCheckerFn(valid))
    ss.setStatePropagator(oc.StatePropagatorFn(propagate))
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(db.DT)
    si.setMinMaxControlDuration(1, MAX_HOLD)
    goal = np.asarray(problem.goal, dtype=float)

    class Goal(ob.GoalRegion):
        def __init__(self, si_):
            super().__init__(si_)
            self.setThreshold(db.GOAL_TOL)

        def distanceGoal(self, s):
            return db.distance(read(s), goal)

    class Duration(ob.OptimizationObjective):
        def __init__(self, si_):
            super().__init__(si_)

        def stateCost(self, s):
            return ob.Cost(0.0)

        def motionCost(self, s1, s2):
            return ob.Cost(s2[3][0] - s1[3][0])

    start = ob.State(space)
    x0 = problem.start
    start()[0].value, start()[1].value = float(db.wrap(x0[0])), float(db.wrap(x0[1]))
    start()[2][0], start()[2][1] = float(x0[2]), float(x0[3])
    start()[3][0] = 0.0
    ss.setStartState(start)
    ss.setGoal(Goal(si))
    ss.setOptimizationObjective(Duration(si))
    planner = oc.SST(si)
    ss.setPlanner(planner)
    ss.setup()
    t0 = time.perf_counter()
    timeline, best = [], None
    while time.perf_counter() - t0 < budget:
        ss.solve(min(1.0, budget - (time.perf_counter() - t0)))
        if ss.haveExactSolutionPath():
            path = ss.getSolutionPath()
            actions = np.concatenate([
                np.full(max(1, int(round(path.getControlDuration(i) / db.DT))),
                        float(path.getControl(i)[0]))
                for i in range(path.getControlCount())])
            if best is None or len(actions) < len(best):
                best = actions
                timeline.append((time.perf_counter() - t0, db.duration_of(len(actions))))
    out = {"problem": problem.name, "seed": seed, "budget": budget,
           "wall_s": time.perf_counter() - t0, "timeline": timeline,
           "first_solution_s": timeline[0][0] if timeline else None,
           "propagations": counts["propagations"],
           "closest_goal_distance": float(ss.getProblemDefinition().getSolutionDifference())
           if ss.haveSolutionPath() else None}
    if best is None:
        out["status"] = "no_solution"
        return out
    states = db.rollout(P, problem.start, best)
    c = db.check(problem, arm, best, states)
    out.update(status="success" if c.feasible else "not_feasible_open_loop",
               duration=db.duration_of(len(best)), goal_distance=c.goal_distance,
               clearance_m=c.clearance_m, max_speed=c.max_speed)
    sol = db.Solution(problem, "success", best, states, c, [], None, out["wall_s"], timeline)
    with tempfile.TemporaryDirectory() as tmp:
        from bench_dynobench import dynobench_check
        out["dynobench"] = dynobench_check(problem_file, db.write_solution(sol, Path(tmp)
                                                                         / "solution.yaml"))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="folder of bench_dynobench_sst.jsonl")
    ap.add_argument("--envs", default=None, help="folder of the acrobot_v0 problem files")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--budget", type=float, default=60.0, help="seconds per run")
    ap.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=PROBLEMS)
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                    help="runs side by side (default: 2, or the cores if fewer)")
    ap.add_argument("--quick", action="store_true", help="one problem, one seed, 5 s")
    ap.add_argument("--one", nargs=3, metavar=("FILE", "SEED", "BUDGET"),
                    help=argparse.SUPPRESS)  # one run, in a process of its own
    args = ap.parse_args(argv)
    if args.one:
        print("RESULT " + json.dumps(run_sst(args.one[0], int(args.one[1]),
                                             float(args.one[2]))), flush=True)
        os._exit(0)  # OMPL's bindings can corrupt the heap while the interpreter tears down
    if args.quick:
        args.problems, args.seeds, args.budget = ["swing_down_easy"], [0], 5.0
    envs = envs_folder(args.envs)

    def one(name, seed):  # in a process of its own: OMPL takes one seed per process
        p = subprocess.run([sys.executable, __file__, "--one", str(envs / f"{name}.yaml"),
                            str(seed), str(args.budget)], capture_output=True, text=True,
                           timeout=args.budget + 300)
        line = next((x for x in p.stdout.splitlines() if x.startswith("RESULT ")), None)
        return json.loads(line[7:]) if line else {"status": "error",
                                                  "message": p.stderr.strip()[-300:]}
    rows = run_all(args, one, Path(args.out) / "bench_dynobench_sst.jsonl")
    print_table(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
