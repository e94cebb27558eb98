"""Beyond the thesis's envelope: the default steering against an independent search.

For springs the thesis's steering could not handle (stronger than the motor, and so stiff
that the arm must pump), and for start and goal pairs it was not tuned on, the default
``resarm optimal`` answer (bang-bang steering, default settings) is set beside an
independent multi-start switching-time search:

- structures of 2 to ``--arcs`` bang arcs of alternating sign, each first sign;
- ``--starts`` random duration vectors per structure (seeded) and the ``GRID_BEST``
  shortest points of a grid on the goal (``grid_starts``), each solved for minimum
  time by SciPy's SLSQP (not the project's SNOPT, Gauss-Newton or projected descent) on
  the compiled integrator at a quarter of the steering's step;
- every answer re-simulated on the Drake plant (DOP853, :func:`check_segments`) and only
  verified ones kept; the best is the independent value;
- DirectCollocation on the plant (smoothed friction, 121 knots, or 161 where SNOPT stops
  short at 121; its time is a discretized optimum, not a verified motion), the better of
  two starts: a straight line and the bang-bang optimum of the same arm without its top
  speeds (``UNLIMITED_SPEED``).  It stands in where the motion holds a top speed, which
  no bang-bang structure can.

Per case it prints and writes (``<out>/bench_envelope.csv``) the steering's duration,
switches, wall time (the steering and its verification: ``rd.optimal``, what ``resarm
optimal`` does once started) and verdict, the independent best and the gap.  Targets:
every case verified, within 0.1 % of the independent value, each call <= 5 s.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import tempfile
import time

import numpy as np

#: (arm, k [N/m], f0 [N], top speed [rad/s] (None: the arm's own), start, goal, kind): the
#: issue's springs on the default pair, pairs off the default, springs whose motion the
#: motors' top speed (ra1: 12.5 rad/s) holds back, and springs so stiff the arm must pump
#: (with motors of 40 rad/s: the pumped swing passes 27 rad/s).
CASES = [
    ("ra1", 300.0, 9.0, None, None, None, "stronger than the motor"),
    ("ra1", 450.0, 12.0, None, None, None, "stronger than the motor"),
    ("ra1", 225.0, 24.0, None, None, None, "stronger than the motor"),
    ("ra1", 300.0, 9.0, None, [-0.5, 0.0], [0.7, 2.0], "stronger, other pair"),
    ("ra1", 450.0, 12.0, None, [0.88, 0.0], [-0.88, 0.0], "stronger, reversed pair"),
    ("ra1", 600.0, 24.0, None, None, None, "held at the top speed"),
    ("ra1", 900.0, 24.0, None, None, None, "held at the top speed"),
    ("ra1", 150.0, 6.0, 8.0, None, None, "thesis spring, 8 rad/s motor"),
    ("ra1", 600.0, 24.0, 9.0, [-0.5, 0.0], [0.7, 2.0], "held, other pair"),
    ("ra1", 600.0, 24.0, 40.0, None, None, "4x, fast motors"),
    ("ra1", 900.0, 24.0, 40.0, None, None, "6x, fast motors"),
    ("ra1", 6000.0, 60.0, 40.0, None, None, "pumping"),
]
QUICK_CASES = [CASES[0]]
#: Knots of the collocation reference (DirectCollocation on the plant, smoothed friction):
#: the independent value where the motion holds a top speed, which no bang-bang structure
#: of the switching-time search can.  Where SNOPT stops short at the first (its "cannot be
#: improved" exit), the second.
COLLOCATION_KNOTS = (121, 161)
#: The top speed [rad/s] of the copy of an arm whose bang-bang optimum starts the second
#: collocation: far above any motion of these springs, so the copy's limits never bind.
UNLIMITED_SPEED = 1000.0


def spring_arm(name, k, f0, top, folder):
    import resarm_drake as rd
    from resarm_drake.arms.armfile import ARMS, dump_arm
    base = ARMS[name]
    p = dataclasses.replace(base, spring=dataclasses.replace(base.spring, k=k, f0=f0),
                            name=f"{name}-k{k:g}-f{f0:g}")
    if top is not None:
        p = dataclasses.replace(p, velocity_limits=((-top, top),) * p.ndof,
                                name=f"{p.name}-v{top:g}")
    return rd.load_arm(str(dump_arm(p, os.path.join(folder, f"{p.name}.yaml"))))


#: The grid of the search's second kind of start: the first n - 2 arcs' durations every
#: GRID_STEP_S up to GRID_SPAN_S, the last two solved for the goal by Newton's method.
GRID_STEP_S, GRID_SPAN_S = 0.02, 0.4
#: The grid points (shortest first) that SLSQP then minimizes from, per structure.
GRID_BEST = 3


def grid_starts(steer, x0, x1, tq, W):
    """Durations on the goal for the structure of torques ``tq``: the first n - 2 on a grid
    (``GRID_STEP_S``), the last two by Newton's method on the compiled integrator; the
    ``GRID_BEST`` shortest within the joint limits.  Where random starts miss a narrow
    basin (the pumping swing), every cell of the grid is tried."""
    import itertools
    n = len(tq)
    found = []
    for head in itertools.product(np.arange(0.0, GRID_SPAN_S + 1e-9, GRID_STEP_S),
                                  repeat=n - 2):
        t = np.r_[head, 0.1, 0.1]
        for _ in range(20):
            r = steer.fast.simulate(x0, tq, t, h_max=steer.h_max)
            res = W * (r.xf - x1)
            if float(res @ res) < 1e-20:
                break
            try:
                step = np.linalg.solve(W[:, None] * r.grad[:, -2:], res)
            except np.linalg.LinAlgError:
                break
            # within the SLSQP's bounds: a wild step would simulate seconds of motion
            t[-2:] = np.clip(t[-2:] - step, 0.0, 2.0)
        if float(res @ res) < 1e-14 and steer.limits_ok(r.qmin, r.qmax):
            found.append(t.copy())
    return sorted(found, key=np.sum)[:GRID_BEST]


def independent_search(arm, steer, x0, x1, max_arcs, starts, seed):
    """The best verified answer of SLSQP over every alternating structure of 2..max_arcs
    arcs, from random starts and from the best points of a grid (``grid_starts``):
    (duration, number of arcs, verified answers)."""
    from scipy.optimize import minimize

    from resarm_drake.steering.common import goal_distance, state_scale
    from resarm_drake.steering.verify import check_segments
    rng = np.random.default_rng(seed)
    tmax = float(arm.torque_limits[0])
    h = steer.h_max / 4.0
    W = state_scale(1)
    best, n_ok = (np.inf, 0), 0
    for n in range(2, max_arcs + 1):
        for first in (1.0, -1.0):
            tq = np.array([first * (-1.0) ** i * tmax for i in range(n)])

            def residual(t):
                r = steer.fast.simulate(x0, tq, np.maximum(t, 0.0), h_max=h)
                return W * (r.xf - x1)

            def jac(t):
                r = steer.fast.simulate(x0, tq, np.maximum(t, 0.0), h_max=h)
                return W[:, None] * r.grad
            # durations of a random split of a random total: a sum near the optimum's
            # (tenths of a second) more often than independent uniform arcs give
            randoms = [rng.dirichlet(np.ones(n)) * rng.uniform(0.2, 0.8) for _ in range(starts)]
            for t0 in randoms + grid_starts(steer, x0, x1, tq, W):
                sol = minimize(lambda t: float(np.sum(t)), t0, jac=lambda t: np.ones(n),
                               method="SLSQP", bounds=[(0.0, 2.0)] * n,
                               constraints=[{"type": "eq", "fun": residual, "jac": jac}],
                               options={"maxiter": 100, "ftol": 1e-12})
                t = np.maximum(sol.x, 0.0)
                r = steer.fast.simulate(x0, tq, t, h_max=h)
                if goal_distance(r.xf, x1) > 1e-7 or not steer.limits_ok(r.qmin, r.qmax):
                    continue
                if float(t.sum()) >= best[0] - 1e-9:
                    continue  # only a better answer needs the plant's verdict
                segs = [(np.array([u]), float(d)) for u, d in zip(tq, t) if d > 0.0]
                if check_segments(arm, x0, x1, segs).verified:
                    n_ok += 1
                    best = (float(t.sum()), len(segs))
    return best[0], best[1], n_ok


def collocation_reference(arm, x0, x1, folder, case):
    """The shortest successful collocation time of the two starts (module docstring) and
    its start (``linear`` or ``unlimited optimum``), or (None, None).  Where the top speed
    does not bind, the unlimited optimum is the steering's own answer: that start checks
    its local optimality only."""
    import resarm_drake as rd
    name, k, f0 = case[:3]
    free = rd.make_steering(spring_arm(name, k, f0, UNLIMITED_SPEED, folder))(x0, x1)
    times = []
    for init, initial, label in (("linear", None, "linear"),
                                 ("bang-bang", free, "unlimited optimum")):
        if initial is not None and not initial.success:
            continue
        for knots in COLLOCATION_KNOTS:
            col = rd.collocate(arm, x0, x1, init=init, initial=initial, knots=knots,
                               check=False)
            if col.success:
                times.append((col.duration, label))
                break
    return min(times, default=(None, None))


def run_case(case, max_arcs, starts, seed, folder):
    import resarm_drake as rd
    name, k, f0, top, start, goal, kind = case
    arm = spring_arm(name, k, f0, top, folder)
    steer = rd.make_steering(arm, "bang-bang")
    x0 = np.array(arm.default_start if start is None else start, dtype=float)
    x1 = np.array(arm.default_goal if goal is None else goal, dtype=float)
    rd.optimal(arm, steer=steer)  # the kernels loaded before timing
    # what `resarm optimal` does after its start: the steering and its verification
    t0 = time.perf_counter()
    answer = rd.optimal(arm, x0, x1, steer=steer)
    wall = time.perf_counter() - t0
    res = answer.result
    check = answer.check if res.success else None
    if res.info.get("speed_limited"):
        # a motion held at a top speed is no bang-bang structure: the search has nothing to
        # find (its answers exceed the speed); the collocation stands in
        ind, ind_arcs, n_ok = np.inf, 0, 0
    else:
        ind, ind_arcs, n_ok = independent_search(arm, steer, x0, x1, max_arcs, starts, seed)
    col_s, col_start = collocation_reference(arm, x0, x1, folder, case)
    ours = res.duration if res.success else None
    # the best independent value: the search's verified motions and the collocation's time
    refs = [(ind, "switching-time search")] if np.isfinite(ind) else []
    refs += [(col_s, "collocation")] if col_s is not None else []
    ref, ref_name = min(refs) if refs else (None, None)
    gap = None if ours is None or ref is None else 100.0 * (ours / ref - 1.0)
    return {"arm": name, "k_N_per_m": k, "f0_N": f0,
            "top_speed_rad_s": float(arm.velocity_upper[0]), "start": x0.tolist(),
            "goal": x1.tolist(), "kind": kind, "status": res.status.value, "duration_s": ours,
            "arcs": len(res.segments), "verified": bool(check and check.verified),
            "peak_speed_rad_s": max(check.peak_speeds) if check else None,
            "wall_s": wall, "independent_s": ind if np.isfinite(ind) else None,
            "independent_arcs": ind_arcs, "independent_verified_answers": n_ok,
            "collocation_s": col_s, "collocation_start": col_start, "gap_to": ref_name,
            "gap_pct": gap, "seed": seed, "starts": starts,
            "max_arcs": max_arcs}


def load_runs(path) -> list:
    """The rows of a saved ``bench_envelope.csv``, numbers as numbers (empty: None)."""
    from docs_tables import read_result_rows
    return read_result_rows(path)


def markdown_table(rows) -> str:
    """The published table (docs/benchmarks.md): one line per case."""
    def num(v, fmt):
        return "-" if v is None else format(v, fmt)
    lines = ["| spring k / f0 | top speed | pair | kind | status | ours [s] | arcs | wall [s] "
             "| search [s] | collocation [s] (start) | gap [%] |", "|" + "---|" * 11]
    for r in rows:
        lines.append(
            f"| {r['k_N_per_m']:g} / {r['f0_N']:g} | {r['top_speed_rad_s']:g} | "
            f"{r['start']} -> {r['goal']} | {r['kind']} | {r['status']}"
            f"{'' if r['verified'] else ' (NOT verified)'} | {num(r['duration_s'], '.6f')} | "
            f"{int(r['arcs'])} | {num(r['wall_s'], '.3f')} | {num(r['independent_s'], '.6f')} | "
            f"{num(r['collocation_s'], '.6f')}"
            f"{'' if r['collocation_s'] is None else ' (' + r['collocation_start'] + ')'} | "
            f"{num(r['gap_pct'], '+.4f')} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one case, two starts")
    ap.add_argument("--starts", type=int, default=3, help="random starts per structure")
    ap.add_argument("--arcs", type=int, default=4, help="most arcs of a structure")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="processes (default: one per core); a case's wall time is its own")
    ap.add_argument("--out", default="results")
    args = ap.parse_args(argv)
    cases = QUICK_CASES if args.quick else CASES
    starts, arcs = (2, 3) if args.quick else (args.starts, args.arcs)
    rows = []
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "bench_envelope.csv")
    print(f"{'spring':>12s} {'pair':>26s} {'kind':>28s} {'status':>8s} {'ours s':>10s} "
          f"{'arcs':>4s} {'wall s':>7s} {'search s':>10s} {'colloc. s':>10s} {'gap %':>9s}")
    from concurrent.futures import ProcessPoolExecutor
    with tempfile.TemporaryDirectory(prefix="envelope_") as folder, \
            ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool, \
            open(path, "w", newline="") as f:
        # the cases are independent: one process each, in order of the table; each row is
        # written as it comes (an interrupted run keeps the cases done)
        futures = [pool.submit(run_case, case, arcs, starts, args.seed, folder)
                   for case in cases]
        writer = None
        for future in futures:
            row = future.result()
            rows.append(row)
            if writer is None:
                writer = csv.DictWriter(f, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(row)
            f.flush()
            pair = f"{row['start']}->{row['goal']}"
            print(f"{row['k_N_per_m']:6g}/{row['f0_N']:<5g} {pair:>26s} {row['kind']:>28s} "
                  f"{row['status'][:8]:>8s} {row['duration_s'] or float('nan'):10.6f} "
                  f"{row['arcs']:4d} {row['wall_s']:7.3f} "
                  f"{row['independent_s'] or float('nan'):10.6f} "
                  f"{row['collocation_s'] or float('nan'):10.6f} "
                  f"{row['gap_pct'] if row['gap_pct'] is not None else float('nan'):+9.4f}"
                  f"{'' if row['verified'] else '  NOT verified'}", flush=True)
    ok = [r for r in rows if r["verified"] and r["gap_pct"] is not None]
    print(f"{len([r for r in rows if r['verified']])} of {len(rows)} verified; "
          f"largest gap {max((r['gap_pct'] for r in ok), default=float('nan')):+.4f} %; "
          f"slowest call {max(r['wall_s'] for r in rows):.2f} s; rows in {path}")
    print("targets: every case verified, within 0.1 % of the independent value, <= 5 s each")


if __name__ == "__main__":
    main()
