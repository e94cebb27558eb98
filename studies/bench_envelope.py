"""Beyond the thesis's envelope: the default steering against an independent search.

For springs the thesis's steering could not handle (stronger than the motor, and so stiff
that the arm must pump), and for start and goal pairs it was not tuned on, the default
``resarm optimal`` answer (bang-bang steering, default settings) is set beside an
independent multi-start switching-time search:

- one motor: every bang-bang structure of 2 (a passive elbow: 4) to ``--arcs`` arcs of
  alternating sign (``structures``); two motors: the structure of each collocation below,
  its input snapped to the torque limits (``snapped_structures``: both motors may switch
  at once, which the steering's candidates do not);
- ``--starts`` random duration vectors per structure (seeded) and the ``GRID_BEST``
  shortest points of a grid on the goal (``grid_starts``; a snapped structure: its
  durations and ``--starts`` perturbations of them), each solved for minimum
  time by SciPy's SLSQP (not the project's SNOPT, Gauss-Newton or projected descent) on
  the compiled integrator at a quarter of the steering's step;
- every answer re-simulated on the Drake plant (DOP853, :func:`check_segments`) and only
  verified ones kept; the best is the independent value;
- a minimum-time collocation (smoothed friction; its time is a discretized optimum, not a
  verified motion): one dof, DirectCollocation on the plant (121 knots, or 161 where
  SNOPT stops short at 121); two dofs, the compiled collocation at 241 knots and a
  friction width of 0.002 rad/s, or 61 (then 41) knots and 0.05 where that fails
  (``TWO_DOF_COLLOCATION``); the better of two starts: a
  straight line and the bang-bang optimum of the same arm without its top speeds
  (``UNLIMITED_SPEED``).  It stands in where the motion holds a top speed, which no
  bang-bang structure can.

Per case it prints and writes (``<out>/bench_envelope.csv``) the steering's duration,
switches, wall time (the call: the steering and its verification, ``rd.optimal``, what
``resarm optimal`` does once started; the process: a fresh ``resarm optimal``, imports
included, one at a time after the rest) and verdict, the independent best and the gap.
Targets: every case verified, within 0.1 % of the independent value, each ``resarm
optimal`` process <= 5 s.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import tempfile
import time

import numpy as np

#: (arm, k [N/m], f0 [N] (None: the arm's own spring), top speed [rad/s] (None: the arm's
#: own; a pair: per joint), start, goal, kind, change (None, or a key of ``CHANGES``)): the
#: issue's springs on the default pair, pairs off the default, springs whose motion the
#: motors' top speed (ra1: 12.5 rad/s) holds back, springs so stiff the arm must pump (with
#: motors of 40 rad/s: the pumped swing passes 27 rad/s), and on the two-dof arm the 4x
#: spring, top speeds that bind, a vertical arm and a passive elbow (its goal ``"built"``:
#: reached by construction, ``passive_goal``).
CASES = [
    ("ra1", 300.0, 9.0, None, None, None, "stronger than the motor", None),
    ("ra1", 450.0, 12.0, None, None, None, "stronger than the motor", None),
    ("ra1", 225.0, 24.0, None, None, None, "stronger than the motor", None),
    ("ra1", 300.0, 9.0, None, [-0.5, 0.0], [0.7, 2.0], "stronger, other pair", None),
    ("ra1", 450.0, 12.0, None, [0.88, 0.0], [-0.88, 0.0], "stronger, reversed pair", None),
    ("ra1", 600.0, 24.0, None, None, None, "held at the top speed", None),
    ("ra1", 900.0, 24.0, None, None, None, "held at the top speed", None),
    ("ra1", 150.0, 6.0, 8.0, None, None, "thesis spring, 8 rad/s motor", None),
    ("ra1", 600.0, 24.0, 9.0, [-0.5, 0.0], [0.7, 2.0], "held, other pair", None),
    ("ra1", 600.0, 24.0, 40.0, None, None, "4x, fast motors", None),
    ("ra1", 900.0, 24.0, 40.0, None, None, "6x, fast motors", None),
    ("ra1", 6000.0, 60.0, 40.0, None, None, "pumping", None),
    ("ra1", None, None, None, None, None, "vertical (gravity)", "vertical"),
    ("ra1", None, None, None, [0.88, 0.0], [-0.88, 0.0], "vertical, downwards", "vertical"),
    ("ra2", 600.0, 24.0, None, None, None, "two dofs, 4x spring", None),
    ("ra2", None, None, (6.0, 8.0), None, None, "two dofs, held at top speeds", None),
    ("ra2", None, None, (8.0, 6.0), None, None, "two dofs, held at top speeds", None),
    ("ra2", None, None, (10.0, 10.0), [-0.6, 0.8, 0.0, 0.0], [0.7, -0.5, 0.0, 0.0],
     "two dofs, held, other pair", None),
    ("ra2", None, None, None, None, None, "two dofs, vertical (gravity)", "vertical"),
    ("ra2", None, None, None, [-0.5, 0.0, 0.0, 0.0], "built", "two dofs, passive elbow",
     "passive elbow"),
]
QUICK_CASES = [CASES[0]]
#: Knots of the collocation reference (DirectCollocation on the plant, smoothed friction):
#: the independent value where the motion holds a top speed, which no bang-bang structure
#: of the switching-time search can.  Where SNOPT stops short at the first (its "cannot be
#: improved" exit), the second.
COLLOCATION_KNOTS = (121, 161)
#: Knots and friction width [rad/s] of the two-dof reference: the compiled collocation
#: (the project's compiled model, checked against the plant; not the steering or the polish;
#: DirectCollocation on the plant takes minutes a solve there), its Coulomb friction nearly
#: exact: on ra2's default pair, where no top speed binds, 0.521356 s against the steering's
#: verified 0.521375 s (at the width 0.05 of the one-dof reference: 0.520649 s, -0.14 %).
#: Where SNOPT finds none there, 61 knots at the width 0.05, then 41 (the passive elbow:
#: from a straight line SNOPT ends infeasible at 61-241 knots, near our answer's time).
TWO_DOF_COLLOCATION = ((241, 0.002), (61, 0.05), (41, 0.05))
#: The top speed [rad/s] of the copy of an arm whose bang-bang optimum starts the second
#: collocation: far above any motion of these springs, so the copy's limits never bind.
UNLIMITED_SPEED = 1000.0


def _vertical(p):
    return dataclasses.replace(p, gravity=9.81, name=f"{p.name}-vertical")


def _passive_elbow(p):
    from resarm_drake.arms.params import FrictionParams, MotorParams
    return dataclasses.replace(
        p, motors=(p.motors[0], MotorParams.none()),
        friction=(p.friction[0], FrictionParams(coulomb=0.0, viscous=0.0)),
        name=f"{p.name}-passive-elbow")


#: The changes of an arm beyond its spring and top speeds: gravity 9.81 m/s^2 in the arm's
#: plane; the elbow driven by no motor (no friction either).
CHANGES = {"vertical": _vertical, "passive elbow": _passive_elbow}


def spring_arm(name, k, f0, top, folder, change=None):
    """The built-in arm ``name`` with the spring (k, f0) (None: its own), every joint's top
    speed ``top`` (a number or one per joint; None: its own) and ``CHANGES[change]``, loaded
    from an arm file written to ``folder``."""
    import yaml

    import resarm_drake as rd
    from resarm_drake.arms.armfile import ARMS, arm_dict
    p = ARMS[name]
    if k is not None:
        p = dataclasses.replace(p, spring=dataclasses.replace(p.spring, k=k, f0=f0),
                                name=f"{name}-k{k:g}-f{f0:g}")
    if top is not None:
        tops = np.broadcast_to(np.asarray(top, dtype=float), (p.ndof,))
        p = dataclasses.replace(p, velocity_limits=tuple((-float(v), float(v)) for v in tops),
                                name=f"{p.name}-v" + "-".join(f"{v:g}" for v in tops))
    if change is not None:
        p = CHANGES[change](p)
    d = arm_dict(p)
    if change == "passive elbow":
        d.pop("urdf")  # the built-in URDF has the elbow's rotor; the generated one has none
    path = os.path.join(folder, f"{p.name}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(d, f, sort_keys=False)
    return rd.load_arm(path)


def passive_goal(arm, start):
    """A goal the shoulder alone reaches by construction, the passive elbow swinging
    freely: push, pull, push (0.12, 0.10, 0.06 s) from ``start``, re-simulated on the plant
    (DOP853)."""
    from resarm_drake.steering.verify import resimulate
    T = float(arm.torque_limits[0])
    built = [(np.array([T, 0.0]), 0.12), (np.array([-T, 0.0]), 0.10), (np.array([T, 0.0]), 0.06)]
    return resimulate(arm, np.asarray(start, dtype=float), built, max_step=1e-4).final_state


#: The grid of the search's second kind of start: the first n - 2 arcs' durations every
#: GRID_STEP_S up to GRID_SPAN_S, the last two solved for the goal by Newton's method.
GRID_STEP_S, GRID_SPAN_S = 0.02, 0.4
#: The grid points (shortest first) that SLSQP then minimizes from, per structure.
GRID_BEST = 3


def grid_starts(steer, x0, x1, tq, W):
    """Durations on the goal for the structure of torques ``tq`` (one row per arc): the
    first n - nx on a grid (``GRID_STEP_S``), the last nx (as many as the state has
    components) by Newton's method on the compiled integrator; the ``GRID_BEST`` shortest
    within the joint limits.  Where random starts miss a narrow basin (the pumping swing),
    every cell of the grid is tried."""
    import itertools
    n, nx = len(tq), x0.size
    found = []
    for head in itertools.product(np.arange(0.0, GRID_SPAN_S + 1e-9, GRID_STEP_S),
                                  repeat=n - nx):
        t = np.r_[head, np.full(nx, 0.1)]
        for _ in range(20):
            r = steer.fast.simulate(x0, tq, t, h_max=steer.h_max)
            res = W * (r.xf - x1)
            if float(res @ res) < 1e-20:
                break
            try:
                step = np.linalg.solve(W[:, None] * r.grad[:, -nx:], res)
            except np.linalg.LinAlgError:
                break
            # within the SLSQP's bounds: a wild step would simulate seconds of motion
            t[-nx:] = np.clip(t[-nx:] - step, 0.0, 2.0)
        if float(res @ res) < 1e-14 and steer.limits_ok(r.qmin, r.qmax):
            found.append(t.copy())
    return sorted(found, key=np.sum)[:GRID_BEST]


def structures(arm, max_arcs):
    """Every bang-bang structure of ``nx`` (the state's size: as many arcs as the goal has
    equations) to ``max_arcs`` arcs for an arm with one motor (one dof, or a passive elbow):
    each arc's torque at +-Tmax, alternating (0 on a passive joint).  Two motors: none
    (``snapped_structures`` gives theirs)."""
    import itertools
    tmax = np.asarray(arm.torque_limits, dtype=float)
    driven = [j for j in range(arm.ndof) if tmax[j] > 0.0]
    arcs = []
    for signs in itertools.product((1.0, -1.0), repeat=len(driven)):
        u = np.zeros(arm.ndof)
        u[driven] = np.asarray(signs) * tmax[driven]
        arcs.append(u)
    if len(driven) > 1:
        return []  # two motors: 4 * 3**(n - 1) structures of n arcs, too many to solve each
    out = []
    for n in range(min(2 * arm.ndof, max_arcs), max_arcs + 1):
        for seq in itertools.product(range(len(arcs)), repeat=n):
            if all(seq[i] != seq[i + 1] for i in range(n - 1)):
                out.append(np.array([arcs[i] for i in seq]))
    return out


def snapped_structures(arm, collocations):
    """Two motors: the bang-bang structure of each collocation's input (``snap_to_bang_bang``:
    each motor at the sign of its input, a new arc where either flips; both may switch at
    once, which the steering's 32 candidates, one motor at a time, do not) with its snapped
    durations, for the search to start from."""
    from resarm_drake.polish import snap_to_bang_bang
    out = []
    for col in collocations:
        segs = snap_to_bang_bang(col.times, col.inputs, arm.torque_limits)
        out.append((np.array([t for t, _d in segs]), np.array([d for _t, d in segs])))
    return out


def independent_search(arm, steer, x0, x1, max_arcs, starts, seed, snapped=()):
    """The best verified answer of SLSQP over every structure of ``structures`` from random
    starts and from the best points of a grid (``grid_starts``), and (two motors) over the
    ``snapped`` structures (``snapped_structures``) from their snapped durations and as many
    random perturbations of them: (duration, number of arcs, verified answers)."""
    from scipy.optimize import minimize

    from resarm_drake.steering.common import goal_distance, state_scale
    from resarm_drake.steering.verify import check_segments
    rng = np.random.default_rng(seed)
    h = steer.h_max / 4.0
    W = state_scale(arm.ndof)
    best, n_ok = (np.inf, 0), 0
    todo = [(tq, None) for tq in structures(arm, max_arcs)] + list(snapped)
    for tq, snapped_t in todo:
        n = len(tq)
        memo = {}

        def sim(t):  # the constraint's value and Jacobian from one simulation
            key = np.maximum(t, 0.0).tobytes()
            if key not in memo:
                memo.clear()
                memo[key] = steer.fast.simulate(x0, tq, np.maximum(t, 0.0), h_max=h)
            return memo[key]
        # durations of a random split of a random total: a sum near the optimum's (tenths
        # of a second) more often than independent uniform arcs give
        if snapped_t is None:
            t0s = [rng.dirichlet(np.ones(n)) * rng.uniform(0.2, 0.8) for _ in range(starts)]
            t0s += grid_starts(steer, x0, x1, tq, W)
        else:  # each arc's snapped duration, then perturbed by up to +-10 %
            t0s = [snapped_t] + [snapped_t * rng.uniform(0.9, 1.1, n) for _ in range(starts)]
        for t0 in t0s:
            sol = minimize(lambda t: float(np.sum(t)), t0, jac=lambda t: np.ones(n),
                           method="SLSQP", bounds=[(0.0, 2.0)] * n,
                           constraints=[{"type": "eq", "fun": lambda t: W * (sim(t).xf - x1),
                                         "jac": lambda t: W[:, None] * sim(t).grad}],
                           options={"maxiter": 100, "ftol": 1e-12})
            t = np.maximum(sol.x, 0.0)
            r = steer.fast.simulate(x0, tq, t, h_max=h)
            if goal_distance(r.xf, x1) > 1e-7 or not steer.limits_ok(r.qmin, r.qmax):
                continue
            if float(t.sum()) >= best[0] - 1e-9:
                continue  # only a better answer needs the plant's verdict
            segs = [(u.copy(), float(d)) for u, d in zip(tq, t) if d > 0.0]
            if check_segments(arm, x0, x1, segs).verified:
                n_ok += 1
                best = (float(t.sum()), len(segs))
    return best[0], best[1], n_ok


def collocation_reference(arm, x0, x1, folder, case):
    """The shortest successful collocation time of the two starts (module docstring), its
    start (``linear`` or ``unlimited optimum``) (or None, None) and (two dofs) the
    successful collocations.  Where the top speed
    does not bind, the unlimited optimum is the steering's own answer: that start checks
    its local optimality only.  One dof: DirectCollocation on the plant
    (``COLLOCATION_KNOTS``); two dofs: the compiled collocation (``TWO_DOF_COLLOCATION``)."""
    import resarm_drake as rd
    from resarm_drake.collocation import linear_guess
    from resarm_drake.fast_collocation import fast_collocate
    from resarm_drake.optimal_motion import collocation_guess
    name, k, f0, _top, _start, _goal, _kind, change = case
    free = rd.make_steering(spring_arm(name, k, f0, UNLIMITED_SPEED, folder, change))(x0, x1)
    times, solved = [], []
    for init, initial, label in (("linear", None, "linear"),
                                 ("bang-bang", free, "unlimited optimum")):
        if initial is not None and not initial.success:
            continue
        if arm.ndof == 2:
            for knots, width in TWO_DOF_COLLOCATION:
                guess = (linear_guess(x0, x1, knots) + (None,) if initial is None
                         else collocation_guess(arm, initial, knots))
                col = fast_collocate(arm, x0, x1, *guess, width=width)
                if col.success:
                    times.append((col.duration, label))
                    solved.append(col)
                    break
            continue
        for knots in COLLOCATION_KNOTS:
            col = rd.collocate(arm, x0, x1, init=init, initial=initial, knots=knots,
                               check=False)
            if col.success:
                times.append((col.duration, label))
                break
    return min(times, default=(None, None)) + (solved,)


def run_case(case, max_arcs, starts, seed, folder):
    """One row of the table (``main``), and the case's arm file (the row's process time is
    measured on it afterwards, ``process_time``)."""
    import resarm_drake as rd
    name, k, f0, top, start, goal, kind, change = case
    arm = spring_arm(name, k, f0, top, folder, change)
    steer = rd.make_steering(arm, "bang-bang")
    x0 = np.array(arm.default_start if start is None else start, dtype=float)
    x1 = (passive_goal(arm, x0) if goal == "built"
          else np.array(arm.default_goal if goal is None else goal, dtype=float))
    rd.optimal(arm, steer=steer)  # the kernels loaded before timing
    # what `resarm optimal` does after its start: the steering and its verification
    t0 = time.perf_counter()
    answer = rd.optimal(arm, x0, x1, steer=steer)
    wall = time.perf_counter() - t0
    res = answer.result
    check = answer.check if res.success else None
    col_s, col_start, collocations = collocation_reference(arm, x0, x1, folder, case)
    if res.info.get("speed_limited") or "held" in res.info:
        # a motion held at a top speed is no bang-bang structure: the search has nothing to
        # find (its answers exceed the speed); the collocation stands in
        ind, ind_arcs, n_ok = np.inf, 0, 0
    else:
        ind, ind_arcs, n_ok = independent_search(arm, steer, x0, x1, max_arcs, starts, seed,
                                                 snapped_structures(arm, collocations))
    ours = res.duration if res.success else None
    # the best independent value: the search's verified motions and the collocation's time
    refs = [(ind, "switching-time search")] if np.isfinite(ind) else []
    refs += [(col_s, "collocation")] if col_s is not None else []
    ref, ref_name = min(refs) if refs else (None, None)
    gap = None if ours is None or ref is None else 100.0 * (ours / ref - 1.0)
    spring = arm.params.spring
    row = {"arm": name, "k_N_per_m": spring.k if spring else None,
           "f0_N": spring.f0 if spring else None,
           "top_speed_rad_s": "/".join(f"{v:g}" for v in arm.velocity_upper),
           "change": change or "", "start": x0.tolist(), "goal": x1.tolist(), "kind": kind,
           "status": res.status.value, "duration_s": ours, "arcs": len(res.segments),
           "verified": bool(check and check.verified),
           "peak_speed_rad_s": max(check.peak_speeds) if check else None,
           "wall_s": wall, "process_s": None,
           "independent_s": ind if np.isfinite(ind) else None,
           "independent_arcs": ind_arcs, "independent_verified_answers": n_ok,
           "collocation_s": col_s, "collocation_start": col_start, "gap_to": ref_name,
           "gap_pct": gap, "seed": seed, "starts": starts, "max_arcs": max_arcs}
    return row, os.path.join(folder, f"{arm.name}.yaml")  # spring_arm's file


def process_time(arm_file, start, goal) -> float:
    """The wall time [s] of one ``resarm optimal --arm FILE --start .. --goal .. --json``
    process (imports, arm file, steering, verification, output), nothing else running."""
    import subprocess
    import sys
    cmd = [sys.executable, "-m", "resarm_drake", "optimal", "--arm", arm_file, "--json",
           "--start", *map(repr, start), "--goal", *map(repr, goal)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def load_runs(path) -> list:
    """The rows of a saved ``bench_envelope.csv``, numbers as numbers (empty: None)."""
    from docs_tables import read_result_rows
    return read_result_rows(path)


def markdown_table(rows) -> str:
    """The published table (docs/benchmarks.md): one line per case."""
    def num(v, fmt):
        return "-" if v is None else format(v, fmt)
    lines = ["| arm | spring k / f0 | top speed | pair | kind | status | ours [s] | arcs "
             "| call [s] | process [s] | search [s] | collocation [s] (start) | gap [%] |",
             "|" + "---|" * 13]
    for r in rows:
        top = r["top_speed_rad_s"]
        lines.append(
            f"| {r['arm']} | {num(r['k_N_per_m'], 'g')} / {num(r['f0_N'], 'g')} | "
            f"{top if isinstance(top, str) else format(top, 'g')} | "
            f"{r['start']} -> {r['goal']} | {r['kind']} | {r['status']}"
            f"{'' if r['verified'] else ' (NOT verified)'} | {num(r['duration_s'], '.6f')} | "
            f"{int(r['arcs'])} | {num(r['wall_s'], '.3f')} | {num(r['process_s'], '.2f')} | "
            f"{num(r['independent_s'], '.6f')} | {num(r['collocation_s'], '.6f')}"
            f"{'' if r['collocation_s'] is None else ' (' + r['collocation_start'] + ')'} | "
            f"{num(r['gap_pct'], '+.4f')} |")
    return "\n".join(lines)


def print_row(row):
    pair = f"{row['start']}->{row['goal']}"
    print(f"{row['arm']:>4s} {row['top_speed_rad_s']:>7s} {pair:>34s} {row['kind']:>30s} "
          f"{row['status'][:8]:>8s} {row['duration_s'] or float('nan'):10.6f} "
          f"{row['arcs']:4d} {row['wall_s']:7.3f} "
          f"{row['independent_s'] or float('nan'):10.6f} "
          f"{row['collocation_s'] or float('nan'):10.6f} "
          f"{row['gap_pct'] if row['gap_pct'] is not None else float('nan'):+9.4f}"
          f"{'' if row['verified'] else '  NOT verified'}", flush=True)


def write_rows(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one case, two starts")
    ap.add_argument("--starts", type=int, default=3, help="random starts per structure")
    ap.add_argument("--arcs", type=int, default=4, help="most arcs of a structure")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="processes (default: one per core); a case's wall time is its own")
    ap.add_argument("--cases", type=int, nargs="+", metavar="I",
                    help="only these cases (indices into CASES, from 0)")
    ap.add_argument("--out", default="results")
    args = ap.parse_args(argv)
    cases = QUICK_CASES if args.quick else CASES
    if args.cases:
        cases = [CASES[i] for i in args.cases]
    starts, arcs = (2, 3) if args.quick else (args.starts, args.arcs)
    rows, files = [], []
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "bench_envelope.csv")
    print(f"{'arm':>4s} {'top':>7s} {'pair':>34s} {'kind':>30s} {'status':>8s} {'ours s':>10s} "
          f"{'arcs':>4s} {'call s':>7s} {'search s':>10s} {'colloc. s':>10s} {'gap %':>9s}")
    from concurrent.futures import ProcessPoolExecutor
    with tempfile.TemporaryDirectory(prefix="envelope_") as folder:
        with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
            # the cases are independent: one process each, in order of the table; the rows
            # are written as they come (an interrupted run keeps the cases done)
            futures = [pool.submit(run_case, case, arcs, starts, args.seed, folder)
                       for case in cases]
            for future in futures:
                row, arm_file = future.result()
                rows.append(row)
                files.append(arm_file)
                write_rows(path, rows)
                print_row(row)
        # one process at a time, the pool gone: each a fresh `resarm optimal`
        for row, arm_file in zip(rows, files):
            row["process_s"] = process_time(arm_file, row["start"], row["goal"])
            write_rows(path, rows)
            print(f"{row['arm']} {row['kind']}: resarm optimal {row['process_s']:.2f} s",
                  flush=True)
    ok = [r for r in rows if r["verified"] and r["gap_pct"] is not None]
    print(f"{len([r for r in rows if r['verified']])} of {len(rows)} verified; "
          f"largest gap {max((r['gap_pct'] for r in ok), default=float('nan')):+.4f} %; "
          f"slowest call {max(r['wall_s'] for r in rows):.2f} s, slowest process "
          f"{max(r['process_s'] for r in rows):.2f} s; rows in {path}")
    print("targets: every case verified, within 0.1 % of the independent value, each "
          "`resarm optimal` <= 5 s")


if __name__ == "__main__":
    main()
