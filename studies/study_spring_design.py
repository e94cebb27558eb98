"""Which parallel spring makes the pick-and-place fastest: a grid of stiffness and pre-stress.

For each spring (stiffness k [N/m] x pre-stress f0 [N] around the thesis's 150 N/m and
6 N, and no spring at all) the one-dof and the two-dof Resonating Arm's time-optimal
pick-and-place between their default states is computed as ``rd.optimal`` does (the
bang-bang steering; on ra2 every three-switch candidate from 16 random starts, the
structure then refined past three switches by a snapped, polished collocation, and the
motion held at the top speeds where they bind) and re-simulated on the plant (DOP853);
only verified optima are reported.  With ``--obstacle`` the two-dof arm
also plans around the thesis's (0.8, 0, 0.2) obstacle with the default settings on each
point of a coarser grid.  The points are Dask jobs (:func:`resarm_drake.sweep.run_sweep`).

Writes ``<out>/spring_design.csv`` (one row per arm and spring) and the contour figure
``<out>/spring_design.png`` (the thesis's spring marked), and prints which spring is
fastest and by how much the thesis's is slower.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import os

import numpy as np

#: The thesis's spring (Appendix A): stiffness [N/m] and pre-stress [N].
THESIS_K, THESIS_F0 = 150.0, 6.0
#: The grid: shares of the thesis's values, from a quarter to 16 (past where the motors'
#: top speeds, the arm files' velocity limits, hold the one-dof arm's motion back).
SHARES = (0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0)
#: The coarser grid of the obstacle case.
OBSTACLE_SHARES = (0.5, 1.0, 2.0, 4.0, 8.0)
QUICK_SHARES = (0.5, 1.0, 1.5)
#: Bounds on the spring's peak torque over joint 1's range, as multiples of the thesis's
#: spring's (2.03 Nm, about half of motor 1's 3.99 Nm: the thesis sizes the motor at about
#: twice the spring, ch. 5).  A builder states such a bound (the spring's rated force, the
#: pulleys' and the cable's strength); 1 is "no stronger than the thesis's spring".
BOUND_SHARES = (1.0, 2.0, 4.0)
#: Stiffnesses tried along each bound (the fastest spring within a bound lies on it where
#: a stronger spring is faster): the pre-stress of each is the one at the bound.
BOUND_KS = (0.0, 37.5, 75.0, 150.0, 225.0, 300.0, 450.0, 600.0, 900.0, 1200.0)


def spring_arm_file(arm_name: str, k: float | None, f0: float | None, folder: str) -> str:
    """An arm file of the built-in arm with another spring (None: without one); a file, so
    that the planner's second process can load the same arm."""
    from resarm_drake.arms.armfile import dump_arm
    p = spring_params(arm_name, k, f0)
    return str(dump_arm(p, os.path.join(folder, f"{p.name}.yaml")))


def spring_params(arm_name: str, k: float | None, f0: float | None):
    """The built-in arm's parameters with another spring (None: without one)."""
    from resarm_drake.arms.armfile import ARMS
    base = ARMS[arm_name]
    if k is None:
        return dataclasses.replace(base, spring=None, name=f"{arm_name}-nospring")
    return dataclasses.replace(base, spring=dataclasses.replace(base.spring, k=k, f0=f0),
                               name=f"{arm_name}-k{round(10 * k)}-f{round(100 * f0)}")


def peak_spring_torque(params) -> float:
    """The spring's largest |torque| on joint 1 over joint 1's range [Nm] (what an arm
    file's ``spring.max_torque`` bounds)."""
    from resarm_drake.arms.armfile import peak_spring_torque as peak
    return peak(params)


def pre_stress_at_bound(arm_name: str, k: float, bound_nm: float):
    """The pre-stress f0 [N] at which the spring of stiffness ``k`` peaks at ``bound_nm``
    over joint 1's range (None where even f0 = 0 peaks above it).  The peak is convex in f0
    (a maximum of |linear functions|), so the root is the one crossing."""
    from scipy.optimize import brentq

    def over(f0):
        return peak_spring_torque(spring_params(arm_name, k, f0)) - bound_nm
    if over(0.0) > 0:
        return None
    hi = 1.0
    while over(hi) < 0:
        hi *= 2.0
    return brentq(over, 0.0, hi, xtol=1e-9)


def bound_job(arm_name, bound_nm, k):
    """One spring on a bound: the verified optimum of the spring of stiffness ``k`` whose
    peak torque is ``bound_nm``."""
    f0 = pre_stress_at_bound(arm_name, k, bound_nm)
    if f0 is None:
        return {"arm": arm_name, "bound_Nm": bound_nm, "k_N_per_m": k, "f0_N": None,
                "optimum_s": None, "reason": "stiffer than the bound at no pre-stress"}
    row = optimum_job(arm_name, k, f0, 0.0)
    row["bound_Nm"] = bound_nm
    return row


def refine_job(arm_name, bound_nm, k_lo, k_hi):
    """The fastest spring on a bound between two stiffnesses: the scan's best and its
    neighbours bracket it (time along a bound is unimodal on the scan); Brent's bounded
    search to 0.5 N/m.  The best evaluated spring's row, with ``search`` "refined"."""
    from scipy.optimize import minimize_scalar
    rows = []

    def time_of(k):
        row = bound_job(arm_name, bound_nm, float(k))
        rows.append(row)
        return row["optimum_s"] if row["optimum_s"] is not None else math.inf
    minimize_scalar(time_of, bounds=(k_lo, k_hi), method="bounded",
                    options={"xatol": 0.5, "maxiter": 20})
    best = min(rows, key=lambda r: r["optimum_s"] if r["optimum_s"] is not None else math.inf)
    return {**best, "search": "refined", "evaluations": len(rows)}


def optimum_job(arm_name, k, f0, obstacle_budget):
    """One point: the verified optimum (and, with a budget, the planned path around the
    obstacle) of the arm with spring (k, f0)."""
    import time

    import tempfile

    import resarm_drake as rd
    from resarm_drake.arms import load_arm
    from resarm_drake.steering import make_steering
    arm = load_arm(spring_arm_file(arm_name, k, f0, tempfile.mkdtemp(prefix="spring_")))
    t0 = time.perf_counter()
    # what `resarm optimal` does (two dofs: the structure refined past three switches, the
    # top speeds held), the two-dof steering with 16 random starts per candidate
    steer = make_steering(arm, "bang-bang", **({"all_optima": True, "multistart": 16}
                                                if arm.ndof == 2 else {}))
    answer = rd.optimal(arm, steer=steer)
    res, check = answer.result, answer.check
    row = {"arm": arm_name, "spring": "none" if k is None else "appendix A",
           "k_N_per_m": k, "f0_N": f0, "status": res.status.value,
           "optimum_s": res.duration if res.success and check.verified else None,
           "verified": bool(check.verified), "wall_s": time.perf_counter() - t0,
           # the spring's largest torque on joint 1 over its range, beside the motor's
           "peak_spring_torque_Nm": peak_spring_torque(arm.params),
           "motor_torque_Nm": float(arm.torque_limits[0]),
           "peak_speed_rad_s": max(check.peak_speeds) if check.peak_speeds else None,
           "top_speed_rad_s": float(np.min(np.abs(np.r_[arm.velocity_lower,
                                                        arm.velocity_upper]))),
           "speed_limited": bool(res.info.get("speed_limited", False)
                                 or "held" in res.info),
           "refined": "refined" in res.info,
           "switches": max(len(res.segments) - 1, 0) if res.success else None}
    if res.success and not check.verified:
        row["reason"] = ("found, not verified on the plant: "
                         + ("a speed above the top speed (peak "
                            f"{max(check.peak_speeds):.7f} rad/s)"
                            if not check.within_velocity_limits else
                            f"goal error {check.resim_goal_error:.2e}"))
    if not res.success:
        reached = [c for c in res.info.get("candidates", []) if c.get("reached")]
        row["reason"] = (f"{len(reached)} candidate(s) reached the goal, none within the joint "
                         f"and velocity limits" if reached else "nothing reached the goal")
    if obstacle_budget and arm.ndof == 2:
        import resarm_drake as rd
        plan = rd.plan(arm, obstacles=[(0.8, 0.0, 0.2)], seed=0, time_budget=obstacle_budget)
        row["obstacle_s"] = plan.duration if plan.success else None
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 3 x 3 grid, no obstacle")
    ap.add_argument("--obstacle", type=float, default=0.0, metavar="S",
                    help="also plan around (0.8, 0, 0.2) for S seconds per point (ra2)")
    ap.add_argument("--bounds", action="store_true",
                    help="instead of the grid: the fastest spring along each bound on the "
                         "spring's peak torque (BOUND_SHARES), written to spring_bounds.csv")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", default="results/spring_design")
    args = ap.parse_args(argv)
    from resarm_drake.sweep import run_sweep

    if args.bounds:
        return bounds_main(args, run_sweep)
    shares = QUICK_SHARES if args.quick else SHARES
    jobs = []
    for arm_name in ("ra1", "ra2"):
        jobs.append((arm_name, None, None, 0.0))
        for sk in shares:
            for sf in shares:
                if sk == 0.0:
                    continue  # a spring of no stiffness: the pre-stress alone (f0 > 0 only)
                jobs.append((arm_name, THESIS_K * sk, THESIS_F0 * sf,
                             args.obstacle if (sk in OBSTACLE_SHARES and
                                               sf in OBSTACLE_SHARES) else 0.0))
    rows = [r for r in run_sweep(optimum_job, jobs, workers=args.workers)
            if isinstance(r, dict)]
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "spring_design.csv"), "w", newline="") as f:
        keys = sorted({k for r in rows for k in r})
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    for arm_name in ("ra1", "ra2"):
        mine = [r for r in rows if r["arm"] == arm_name and r["optimum_s"] is not None]
        best = min(mine, key=lambda r: r["optimum_s"])
        thesis = [r for r in mine if r["k_N_per_m"] == THESIS_K and r["f0_N"] == THESIS_F0]
        none = [r for r in mine if r["spring"] == "none"]
        print(f"{arm_name}: fastest spring k {best['k_N_per_m']} N/m, f0 {best['f0_N']} N: "
              f"{best['optimum_s']:.6f} s (verified)")
        if thesis:
            t = thesis[0]["optimum_s"]
            print(f"  the thesis's spring (150 N/m, 6 N): {t:.6f} s, "
                  f"{100 * (t / best['optimum_s'] - 1):+.2f} % of the fastest")
        if none:
            print(f"  without a spring: {none[0]['optimum_s']:.6f} s")
        around = [r for r in rows if r["arm"] == arm_name and r.get("obstacle_s") is not None]
        if around:
            b = min(around, key=lambda r: r["obstacle_s"])
            t = [r["obstacle_s"] for r in around
                 if r["k_N_per_m"] == THESIS_K and r["f0_N"] == THESIS_F0]
            print(f"  around the (0.8, 0, 0.2) obstacle: fastest k {b['k_N_per_m']} N/m, f0 "
                  f"{b['f0_N']} N: {b['obstacle_s']:.6f} s (verified)"
                  + (f"; the thesis's spring {t[0]:.6f} s, {100 * (t[0] / b['obstacle_s'] - 1):+.2f} %"
                     if t else ""))
    _figure(rows, os.path.join(args.out, "spring_design.png"))
    print(os.path.join(args.out, "spring_design.csv"))
    return 0


def thesis_peak_torque(arm_name: str) -> float:
    return peak_spring_torque(spring_params(arm_name, THESIS_K, THESIS_F0))


def _brackets(rows) -> list:
    """(arm, bound, k_lo, k_hi) around each bound's fastest scanned spring: its neighbours
    on the scan (a bracket's end where the scan has none: the best itself)."""
    out = []
    for a, bound in sorted({(r["arm"], r["bound_Nm"]) for r in rows}):
        mine = sorted((r for r in rows if r["arm"] == a and r["bound_Nm"] == bound
                       and r["optimum_s"] is not None), key=lambda r: r["k_N_per_m"])
        if len(mine) < 2:
            continue
        i = min(range(len(mine)), key=lambda j: mine[j]["optimum_s"])
        out.append((a, bound, mine[max(i - 1, 0)]["k_N_per_m"],
                    mine[min(i + 1, len(mine) - 1)]["k_N_per_m"]))
    return out


def bounds_main(args, run_sweep) -> int:
    """``--bounds``: every ``BOUND_KS`` stiffness on every bound, per arm (``--quick``: ra1,
    the first bound, three stiffnesses); writes ``spring_bounds.csv`` and prints the
    fastest spring within each bound."""
    arms = ("ra1",) if args.quick else ("ra1", "ra2")
    shares, ks = (BOUND_SHARES[:1], BOUND_KS[1:4]) if args.quick else (BOUND_SHARES, BOUND_KS)
    jobs = [(a, share * thesis_peak_torque(a), k) for a in arms for share in shares for k in ks]
    rows = [{**r, "search": "scan"}
            for r in run_sweep(bound_job, jobs, workers=args.workers) if isinstance(r, dict)]
    rows += [r for r in run_sweep(refine_job, _brackets(rows), workers=args.workers)
             if isinstance(r, dict)]
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "spring_bounds.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=sorted({k for r in rows for k in r}))
        w.writeheader()
        w.writerows(rows)
    grid = os.path.join(args.out, "spring_design.csv")
    if os.path.exists(grid):  # the grid's figure with the bounds drawn on it
        _figure(load_runs(grid), os.path.join(args.out, "spring_design.png"), rows)
    for a in arms:
        for bound in sorted({r["bound_Nm"] for r in rows if r["arm"] == a}):
            b = fastest_within([r for r in rows if r["bound_Nm"] == bound], a, bound)
            if b is not None:
                print(f"{a}: peak spring torque <= {bound:.3f} Nm: fastest k {b['k_N_per_m']:g} "
                      f"N/m, f0 {b['f0_N']:.4f} N: {b['optimum_s']:.6f} s (verified)")
    print(path)
    return 0


def load_runs(path) -> list:
    """The rows of a saved ``spring_design.csv``, numbers as numbers (empty: None)."""
    from docs_tables import read_result_rows
    return read_result_rows(path)


def markdown_table(rows) -> str:
    """The published table (docs/arms.md is written from it): per arm (and around the
    obstacle) the verified optimal time [s] of every spring of the grid, stiffness across
    and pre-stress down; the thesis's spring in bold, the fastest marked *, "h" where the
    motion is held at the motors' top speed; "-" where no optimum was verified."""
    out = []
    cases = [("ra1", "optimum_s", "one dof (ra1)"), ("ra2", "optimum_s", "two dof (ra2)"),
             ("ra2", "obstacle_s", "two dof around the (0.8, 0, 0.2) obstacle")]
    for arm_name, key, title in cases:
        # every spring's optimum ("-" where none), but only the planned obstacle points
        pts = [r for r in rows if r["arm"] == arm_name and r["spring"] != "none"
               and (key == "optimum_s" or r.get(key) is not None)]
        if not pts:
            continue
        ks = sorted({r["k_N_per_m"] for r in pts})
        fs = sorted({r["f0_N"] for r in pts})
        at = {(r["k_N_per_m"], r["f0_N"]): r.get(key) for r in pts}
        # held at the motors' top speed (the optimum's speed-limited arcs)
        held = {(r["k_N_per_m"], r["f0_N"]): key == "optimum_s" and bool(r.get("speed_limited"))
                for r in pts}
        best = min(v for v in at.values() if v is not None)
        none = [r.get(key) for r in rows if r["arm"] == arm_name and r["spring"] == "none"]
        extra = f"; without a spring {none[0]:.6f} s" if none and none[0] is not None else ""
        out += [f"**{title}**{extra}", "",
                "| f0 [N] \\ k [N/m] | " + " | ".join(f"{k:g}" for k in ks) + " |",
                "|---" * (len(ks) + 1) + "|"]
        for f0 in fs:
            cells = []
            for k in ks:
                v = at.get((k, f0))
                c = "" if (k, f0) not in at else ("-" if v is None else f"{v:.6f}")
                if v is not None and held.get((k, f0)):
                    c += " h"
                if v is not None and v == best:
                    c += " *"
                if k == THESIS_K and f0 == THESIS_F0 and c:
                    c = f"**{c}**"
                cells.append(c)
            out.append(f"| {f0:g} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out).rstrip("\n")


def fastest_within(rows, arm_name, bound_nm):
    """The fastest verified spring of ``arm_name`` among ``rows`` whose peak torque is at
    most ``bound_nm`` (+1e-9 Nm for the root finding's tolerance; None when none is)."""
    pts = [r for r in rows if r["arm"] == arm_name and r.get("spring") != "none"
           and r.get("optimum_s") is not None and r["peak_spring_torque_Nm"] <= bound_nm + 1e-9]
    return min(pts, key=lambda r: r["optimum_s"]) if pts else None


def bounds_table(grid, along) -> str:
    """The published table of the design question (docs/arms.md): per arm and bound on the
    spring's peak torque (``BOUND_SHARES`` of the thesis's spring's), the fastest verified
    spring within it, of the grid (``grid``: spring_design.csv's rows) and of the springs
    on the bound (``along``: spring_bounds.csv's), and how much slower the thesis's is."""
    out = ["| arm | peak spring torque at most [Nm] | fastest of the grid: k [N/m], f0 [N], "
           "time [s] | fastest on the bound: k, f0, time | the thesis's spring |",
           "|---|---|---|---|---|"]
    for arm_name in ("ra1", "ra2"):
        thesis = [r for r in grid if r["arm"] == arm_name and r["k_N_per_m"] == THESIS_K
                  and r["f0_N"] == THESIS_F0]
        for bound in sorted({r["bound_Nm"] for r in along if r["arm"] == arm_name}):
            found = (fastest_within(grid, arm_name, bound),
                     fastest_within([r for r in along if r["bound_Nm"] == bound], arm_name,
                                    bound))
            cells = ["none verified" if b is None else
                     f"{b['k_N_per_m']:.4g}, {b['f0_N']:.4g}, {b['optimum_s']:.6f}"
                     + (" h" if b.get("speed_limited") else "") for b in found]
            best = [b for b in (found[0], fastest_within(along, arm_name, bound))
                    if b is not None]
            gap = ""
            if best and thesis and thesis[0]["optimum_s"] is not None:
                t, b = thesis[0], min(best, key=lambda r: r["optimum_s"])
                gap = (f"{100 * (t['optimum_s'] / b['optimum_s'] - 1):+.3f} %"
                       if t["peak_spring_torque_Nm"] <= bound + 1e-9 else "beyond the bound")
            out.append(f"| {arm_name} | {bound:.3f} | {cells[0]} | {cells[1]} | {gap} |")
    return "\n".join(out)


def _results(name):
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", name)


#: docs_tables.py's tables of this study beside ``markdown_table``: (page, renderer)
TABLES = {"spring_bounds": ("docs/arms.md", lambda: bounds_table(
    load_runs(_results("spring_design.csv")), load_runs(_results("spring_bounds.csv"))))}


def _figure(rows, path, bounds=()):
    """The contour figure of the grid's optima; with ``bounds`` (spring_bounds.csv's rows)
    also each bound's line of equal peak spring torque and the fastest spring on it."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10, 4.2))
    axes = fig.subplots(1, 2)
    for ax, arm_name in zip(axes, ("ra1", "ra2")):
        pts = [r for r in rows if r["arm"] == arm_name and r["spring"] != "none"
               and r["optimum_s"] is not None]
        if len(pts) >= 3:
            k = np.array([r["k_N_per_m"] for r in pts])
            f0 = np.array([r["f0_N"] for r in pts])
            t = np.array([r["optimum_s"] for r in pts])
            cs = ax.tricontourf(k, f0, t, levels=12, cmap="viridis")
            fig.colorbar(cs, ax=ax, label="optimal time [s]")
            ax.plot(k, f0, "k.", ms=3)
            b = int(np.argmin(t))
            ax.plot(k[b], f0[b], "w*", ms=12, label=f"fastest {t[b]:.4f} s")
            held = [r for r in pts if r.get("speed_limited")]
            if held:
                ax.plot([r["k_N_per_m"] for r in held], [r["f0_N"] for r in held], "wo",
                        ms=4, mfc="none", label="held at the top speed")
        _bounds_on(ax, [r for r in rows if r["arm"] == arm_name and r["spring"] != "none"],
                   [r for r in bounds if r["arm"] == arm_name])
        lost = [r for r in rows if r["arm"] == arm_name and r["spring"] != "none"
                and r["optimum_s"] is None]
        if lost:
            ax.plot([r["k_N_per_m"] for r in lost], [r["f0_N"] for r in lost], "rx", ms=5,
                    label="no verified motion (beyond the top speed)")
        ax.plot(THESIS_K, THESIS_F0, "r+", ms=14, mew=2, label="thesis's spring")
        none = [r for r in rows if r["arm"] == arm_name and r["spring"] == "none"]
        if none and none[0]["optimum_s"]:
            ax.set_title(f"{arm_name} (no spring: {none[0]['optimum_s']:.4f} s)", fontsize=9)
        ax.set_xlabel("stiffness k [N/m]")
        ax.set_ylabel("pre-stress f0 [N]")
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _bounds_on(ax, grid, bounds):
    """Each bound's line of equal peak spring torque over the grid, and its fastest spring."""
    if not bounds or len(grid) < 3:
        return
    k = np.array([r["k_N_per_m"] for r in grid])
    f0 = np.array([r["f0_N"] for r in grid])
    peak = np.array([r["peak_spring_torque_Nm"] for r in grid])
    levels = sorted({r["bound_Nm"] for r in bounds})
    lines = ax.tricontour(k, f0, peak, levels=levels, colors="w", linewidths=0.8,
                          linestyles="--")
    ax.clabel(lines, fmt=lambda v: f"{v:.2f} Nm", fontsize=6)
    for i, level in enumerate(levels):
        best = fastest_within([r for r in bounds if r["bound_Nm"] == level],
                              grid[0]["arm"], level)
        if best is not None:
            ax.plot(best["k_N_per_m"], best["f0_N"], "wD", ms=5,
                    label="fastest within each peak-torque bound" if i == 0 else None)


if __name__ == "__main__":
    raise SystemExit(main())
