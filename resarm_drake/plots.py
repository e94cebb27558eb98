"""Matplotlib figures, built with the object-oriented API.

Nothing here selects a backend or touches pyplot's global state: each
figure is a ``matplotlib.figure.Figure`` of its own (saved through the
Agg canvas that ``Figure.savefig`` uses by default), so the functions work
the same in a script, a notebook or a GUI session.  Every function returns
its Figure (the run-folder functions their files' paths), saves it when
given a path, and the single-panel ones draw into a caller's ``ax=``
instead of a new figure (``plot_cost_history``, ``plot_workspace``).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from .files import save_figure


def _subplots(*args, figsize, **kw):
    """(Figure, axes) like ``pyplot.subplots``, without pyplot."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kw)


def _save(fig, path, dpi):
    if path is not None:
        save_figure(fig, path, dpi=dpi)


def plot_optimal_1dof(arm, fast, result, path, title=None):
    """State-space trajectory with the maximum-effort curves (thesis Figs. 4.4, 5.2).

    Left: (theta, omega) plane with the trajectory, the maximum acceleration
    curve from the start and the maximum deceleration curve into the goal,
    the switch point and the joint limits.  Right: angle, speed and torque
    against time.
    """
    tmax = float(arm.torque_limits[0])
    lo, hi = float(arm.joint_lower[0]), float(arm.joint_upper[0])
    fig, (ax, axt) = _subplots(1, 2, figsize=(12, 4.8))
    for u, x0, back, style, label in (
            (tmax, result.x_from, False, "C0--", "maximum acceleration (+Tmax) from start"),
            (-tmax, result.x_to, True, "C2--", "maximum deceleration (-Tmax) into goal"),
            (-tmax, result.x_from, False, "C0:", "-Tmax from start"),
            (tmax, result.x_to, True, "C2:", "+Tmax into goal")):
        _t, xs = fast.trace(x0, u, backward=back, t_max=1.0, theta_bounds=(lo - 0.05, hi + 0.05),
                            omega_bound=60.0)
        ax.plot(xs[:, 0], xs[:, 1], style, lw=1.2, label=label)
    if result.states.size:
        ax.plot(result.states[:, 0], result.states[:, 1], "m-", lw=2.5, label="time-optimal trajectory")
    for xs in result.info.get("switch_states", []):
        ax.plot(xs[0], xs[1], "ko", ms=6)
        ax.annotate(f"switch ({xs[0]:.3f} rad, {xs[1]:.2f} rad/s)", (xs[0], xs[1]),
                    textcoords="offset points", xytext=(8, 6), fontsize=8)
    ax.plot(*result.x_from, "bs", label="start")
    ax.plot(*result.x_to, "r*", ms=12, label="goal")
    for q in (lo, hi):
        ax.axvline(q, color="grey", lw=0.8)
    ax.set_xlabel(r"$\theta$ [rad]")
    ax.set_ylabel(r"$\omega$ [rad/s]")
    ax.set_xlim(lo - 0.1, hi + 0.1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or f"{arm.name}: {result.duration:.4f} s")

    if result.states.size:
        axt.plot(result.times, result.states[:, 0], label=r"$\theta$ [rad]")
        axt.plot(result.times, result.states[:, 1] / 10.0, label=r"$\omega$ / 10 [rad/s]")
        t_edges = np.concatenate([[0.0], np.cumsum(result.durations)])
        tq = result.torques[:, 0]
        axt.step(t_edges, np.concatenate([tq, tq[-1:]]) / tmax, where="post",
                 label=r"torque / $T_{max}$")
    axt.set_xlabel("t [s]")
    axt.grid(alpha=0.3)
    axt.legend(fontsize=8)
    axt.set_title("states and torque against time")
    fig.tight_layout()
    _save(fig, path, 120)
    return fig


def plot_plan_1dof(arm, steer, planner, optimum, check, folder):
    """Figures of a one-dof RRT* run (thesis Figs. 3.2 / 4.5 / 4.6); returns their paths."""
    from pathlib import Path

    folder = Path(folder)
    X = planner.states
    res = planner.result()
    paths = {}
    fig, ax = _subplots(figsize=(7, 5))
    segs = [(X[p], X[v]) for v, p in enumerate(planner.parent) if p >= 0]
    if segs:
        from matplotlib.collections import LineCollection
        lines = [[(a[0], a[1]), (b[0], b[1])] for a, b in segs]
        ax.add_collection(LineCollection(lines, colors="0.6", linewidths=0.4))
    ax.plot(X[:, 0], X[:, 1], ".", color="C3", ms=2, label=f"{planner.n} vertices")
    if optimum.success:
        ax.plot(optimum.states[:, 0], optimum.states[:, 1], "g-", lw=2, label=f"optimum {optimum.duration:.4f} s")
    if check is not None and check.simulation is not None:
        sim = check.simulation
        ax.plot(sim.states[:, 0], sim.states[:, 1], "m-", lw=2, label=f"best found {res.duration:.4f} s")
    ax.plot(*planner.start, "bs", label="start")
    ax.plot(*planner.goal, "r*", ms=12, label="goal")
    ax.set_xlabel(r"$\theta$ [rad]")
    ax.set_ylabel(r"$\omega$ [rad/s]")
    ax.set_xlim(arm.joint_lower[0] - 0.05, arm.joint_upper[0] + 0.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{arm.name}: RRT* tree after {planner.iteration} iterations")
    fig.tight_layout()
    paths["tree"] = str(folder / "tree.png")
    save_figure(fig, paths["tree"], dpi=120)

    paths["cost"] = str(folder / "cost_history.png")
    plot_cost_history(res, optimum, paths["cost"], "optimum")
    return paths


def plot_cost_history(res, optimum=None, path=None, label="optimum", ax=None):
    """Best cost against wall time (thesis Fig. 4.6 / 6.11b), the reference as a line.

    ``res``: anything with a ``history`` of [wall s, iteration, cost] rows (the tree's
    result); ``optimum``: a SteerResult drawn as the reference.  Returns the Figure.
    """
    if ax is None:
        fig, ax = _subplots(figsize=(7, 4))
    else:
        fig = ax.figure
    if res.history:
        h = np.array(res.history)
        ax.step(h[:, 0], h[:, 2], where="post", label="best found")
    if optimum is not None and optimum.success:
        ax.axhline(optimum.duration, color="r", label=f"{label} {optimum.duration:.4f} s")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("trajectory duration [s]")
    ax.set_xscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("best cost over time")
    fig.tight_layout()
    _save(fig, path, 120)
    return fig


def plot_motion_2dof(arm, result, path=None, title=None, others=()):
    """States and torques against time and the arm's motion in the workspace (Figs. 6.3-6.6).

    ``others``: further (label, SteerResult) drawn as thin lines in the time
    panels (e.g. the other local optimum, or a collocation solution).
    """
    fig = Figure(figsize=(13, 8))
    ax_q = fig.add_subplot(2, 2, 1)
    ax_w = fig.add_subplot(2, 2, 3, sharex=ax_q)
    ax_u = ax_w.twinx()
    ax_ws = fig.add_subplot(1, 2, 2)
    t, x = result.times, result.states
    for i, c in enumerate(("C0", "C1")):
        ax_q.plot(t, x[:, i], c, lw=2, label=rf"$\theta_{i + 1}$")
        ax_w.plot(t, x[:, 2 + i], c, lw=2, label=rf"$\omega_{i + 1}$")
        ax_q.axhline(arm.joint_lower[i], color=c, ls=":", lw=0.8)
        ax_q.axhline(arm.joint_upper[i], color=c, ls=":", lw=0.8)
    for label, other in others:
        for i, c in enumerate(("C0", "C1")):
            ax_q.plot(other.times, other.states[:, i], c, lw=0.8, ls="--",
                      label=f"{label}" if i == 0 else None)
    tmax = arm.torque_limits
    edges = np.concatenate([[0.0], np.cumsum(result.durations)])
    tq = result.torques
    for i, c in enumerate(("C2", "C3")):
        ax_u.step(edges, np.concatenate([tq[:, i], tq[-1:, i]]) / tmax[i], where="post", color=c,
                  lw=1.2, label=rf"$T_{{m,{i + 1}}}/T_{{max,{i + 1}}}$")
    ax_u.set_ylim(-1.3, 1.3)
    ax_u.set_ylabel("torque / Tmax")
    ax_q.set_ylabel("angle [rad]")
    ax_w.set_ylabel("speed [rad/s]")
    ax_w.set_xlabel("t [s]")
    ax_q.legend(fontsize=8)
    h1, l1 = ax_w.get_legend_handles_labels()
    h2, l2 = ax_u.get_legend_handles_labels()
    ax_w.legend(h1 + h2, l1 + l2, fontsize=8, loc="best")
    ax_q.grid(alpha=0.3)
    ax_w.grid(alpha=0.3)
    ax_q.set_title(title or f"{arm.name}: {result.duration:.4f} s")
    # workspace: x to the front, y to the right (thesis convention), drawn with y horizontal
    k = len(t)
    picks = np.unique(np.linspace(0, k - 1, 12).astype(int))
    tips = np.array([arm.link_points(s[:2]) for s in x])
    ax_ws.plot(tips[:, 1, 1], tips[:, 1, 0], "C0-", lw=1, label="elbow path")
    ax_ws.plot(tips[:, 2, 1], tips[:, 2, 0], "C3-", lw=1, label="end-effector path")
    for n, i in enumerate(picks):
        pts = tips[i]
        a = 0.25 + 0.75 * n / max(1, len(picks) - 1)
        ax_ws.plot(pts[:, 1], pts[:, 0], "k-o", lw=2, ms=3, alpha=a)
    ax_ws.plot([0], [0], "ks", ms=8)
    ax_ws.set_aspect("equal")
    ax_ws.set_xlabel("y [m] (right)")
    ax_ws.set_ylabel("x [m] (front)")
    ax_ws.grid(alpha=0.3)
    ax_ws.legend(fontsize=8, loc="lower left")
    ax_ws.set_title("motion in the workspace (darker = later)")
    fig.tight_layout()
    _save(fig, path, 110)
    return fig


def plot_collocation(arm, res, bang_bang, path=None):
    """Collocation states and torques against time, the bang-bang optimum dashed (Fig. 6.7)."""
    fig, (ax_x, ax_u) = _subplots(2, 1, figsize=(9, 7), sharex=True)
    n = arm.ndof
    names = [rf"$\theta_{i + 1}$" for i in range(n)] + [rf"$\omega_{i + 1}$/10" for i in range(n)]
    scale = np.r_[np.ones(n), np.full(n, 0.1)]
    for i in range(2 * n):
        ax_x.plot(res.times, res.states[:, i] * scale[i], f"C{i}-", lw=2,
                  label=f"{names[i]} collocation")
        if bang_bang is not None:
            ax_x.plot(bang_bang.times, bang_bang.states[:, i] * scale[i], f"C{i}--", lw=1)
    ax_x.set_ylabel("angle [rad], speed / 10 [rad/s]")
    ax_x.legend(fontsize=8, ncol=2)
    ax_x.grid(alpha=0.3)
    title = f"collocation {res.duration:.4f} s ({res.knots} knots)"
    if bang_bang is not None:
        title += f", bang-bang {bang_bang.duration:.4f} s (dashed)"
    ax_x.set_title(title)
    for i in range(n):
        ax_u.plot(res.times, res.inputs[:, i] / arm.torque_limits[i], f"C{i}-o", ms=3,
                  label=f"motor {i + 1} collocation")
        if bang_bang is not None:
            edges = np.concatenate([[0.0], np.cumsum(bang_bang.durations)])
            tq = bang_bang.torques[:, i] / arm.torque_limits[i]
            ax_u.step(edges, np.concatenate([tq, tq[-1:]]), where="post", color=f"C{i}", ls="--",
                      lw=1, label=f"motor {i + 1} bang-bang")
    for v in (0.95, -0.95):
        ax_u.axhline(v, color="grey", lw=0.6, ls=":")
    ax_u.set_ylabel("torque / Tmax")
    ax_u.set_xlabel("t [s]")
    ax_u.legend(fontsize=8)
    ax_u.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path, 110)
    return fig


def plot_plan_2dof(arm, planner, optimum, check, folder, obstacles=(), reported=None,
                   cspace=None, routes=()):
    """Figures of a two-dof RRT* run (thesis Figs. 6.26-6.33); returns their paths.

    ``reported``: (label, simulation, segments, duration) of the reported path
    when it is not the tree's (the polished one); it is drawn in configuration
    space beside the tree's best, and ``motion.png`` / ``workspace.png`` show it.

    ``cspace.png``: the tree and the best path in configuration space over the
    configuration-space map (``cspace``: a ``CSpaceMap``,
    with its ``routes``; built here when not given);
    ``motion.png``: states and torques against time and the arm's motion in
    the workspace with the obstacles; ``cost_history.png``.
    """
    from pathlib import Path

    from matplotlib.collections import LineCollection

    from .export import Trajectory

    folder = Path(folder)
    paths = {}
    X = planner.states
    res = planner.result()
    fig, ax = _subplots(figsize=(7.5, 6))
    if cspace is not None:
        draw_cspace_map(ax, cspace, routes)
    elif obstacles:
        from .planning.cspace import build_map
        draw_cspace_map(ax, build_map(arm, obstacles))
    segs = [[X[p][:2], X[v][:2]] for v, p in enumerate(planner.parent) if p >= 0]
    ax.add_collection(LineCollection(segs, colors="C0", linewidths=0.3, alpha=0.5))
    ax.plot(X[:, 0], X[:, 1], ".", color="C0", ms=2, label=f"{planner.n} vertices")
    if optimum is not None and optimum.success:
        ax.plot(optimum.states[:, 0], optimum.states[:, 1], "g--", lw=1.5,
                label=f"optimum without obstacles {optimum.duration:.4f} s")
    if check is not None and check.simulation is not None:
        sim = check.simulation
        ax.plot(sim.states[:, 0], sim.states[:, 1], "m-", lw=2.5,
                label=f"tree's best {res.duration:.4f} s")
    if reported is not None:
        ax.plot(reported[1].states[:, 0], reported[1].states[:, 1], "-", color="C1", lw=2.5,
                label=f"{reported[0]} {reported[3]:.4f} s")
    ax.plot(*planner.start[:2], "bs", label="start")
    ax.plot(*planner.goal[:2], "r*", ms=12, label="goal")
    ax.set_xlim(arm.joint_lower[0], arm.joint_upper[0])
    ax.set_ylim(arm.joint_lower[1], arm.joint_upper[1])
    ax.set_xlabel(r"$\theta_1$ [rad]")
    ax.set_ylabel(r"$\theta_2$ [rad]")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    ax.set_title(f"{arm.name}: RRT* after {planner.iteration} iterations (configuration space)")
    fig.tight_layout()
    paths["cspace"] = str(folder / "cspace.png")
    save_figure(fig, paths["cspace"], dpi=110)

    if (check is not None and check.simulation is not None) or reported is not None:
        if reported is not None:
            name, sim, segs, dur = reported
        else:
            name, sim, segs, dur = "best path", check.simulation, res.segments, res.duration
        tr = Trajectory.resimulated(arm, None, segs, duration=dur, simulation=sim)
        paths["motion"] = str(folder / "motion.png")
        plot_motion_2dof(arm, tr, paths["motion"], title=f"{arm.name}: {name} {dur:.4f} s")
        plot_workspace(arm, tr, obstacles, str(folder / "workspace.png"))
        paths["workspace"] = str(folder / "workspace.png")

    paths["cost"] = str(folder / "cost_history.png")
    plot_cost_history(res, optimum, paths["cost"],
                                       "optimum without obstacles")
    return paths


def draw_cspace_map(ax, cspace, routes=(), certificate=None):
    """The map's cells on ``ax`` (blocked dark, boundary light, free white) with its routes."""
    from matplotlib.colors import ListedColormap
    cls = cspace.classes.T.astype(float)
    ax.imshow(cls, origin="lower", extent=(cspace.lower[0], cspace.upper[0], cspace.lower[1],
                                           cspace.upper[1]),
              cmap=ListedColormap(["0.55", "0.85", "1.0"]), vmin=-1, vmax=1, aspect="auto",
              interpolation="nearest")
    ax.plot([], [], "s", color="0.55", label="surely blocked (obstacle + margin)")
    ax.plot([], [], "s", color="0.85", label=f"boundary (within {1e3 * cspace.bound:.1f} mm)")
    for k, r in enumerate(routes):
        ax.plot(r.q[:, 0], r.q[:, 1], ":", color=f"C{(k + 2) % 10}", lw=1.5,
                label=f"route {k + 1} ({', '.join(r.sides) or 'direct'})")
    if certificate is not None:
        ax.set_title("no motion exists: start and goal in separate components", fontsize=9)


def plot_cspace(arm, cspace, start, goal, routes=(), certificate=None, path=None, paths=()):
    """The configuration-space map alone (``cspace.png`` of a run that did not plan, e.g.
    one with a certificate that no motion exists); ``paths``: (label, q (m, 2)) to draw."""
    fig, ax = _subplots(figsize=(7.5, 6))
    draw_cspace_map(ax, cspace, routes, certificate)
    for k, (label, q) in enumerate(paths):
        ax.plot(q[:, 0], q[:, 1], "-", color=("m", "C1")[k % 2], lw=2.5, label=label)
    ax.plot(start[0], start[1], "bs", label="start")
    ax.plot(goal[0], goal[1], "r*", ms=12, label="goal")
    ax.set_xlim(cspace.lower[0], cspace.upper[0])
    ax.set_ylim(cspace.lower[1], cspace.upper[1])
    ax.set_xlabel(r"$\theta_1$ [rad]")
    ax.set_ylabel(r"$\theta_2$ [rad]")
    ax.legend(fontsize=7, loc="lower right")
    if certificate is None:
        ax.set_title(f"{arm.name}: configuration-space map, {len(routes)} route(s)", fontsize=9)
    fig.tight_layout()
    _save(fig, path, 110)
    return fig


def plot_workspace(arm, tr, obstacles=(), path=None, ax=None, frames: int = 14):
    """The arm's motion in the workspace with the obstacles and their safety margins.

    ``tr``: anything with ``states`` (rows [q..., w...]) and ``duration`` (a
    SteerResult or a re-simulation).  Returns the Figure.
    """
    if ax is None:
        fig, ax = _subplots(figsize=(6.5, 6))
    else:
        fig = ax.figure
    _draw_workspace(ax, arm, tr, obstacles, frames)
    ax.set_title(f"workspace motion, {tr.duration:.4f} s (darker = later)")
    fig.tight_layout()
    _save(fig, path, 110)
    return fig


def _draw_workspace(ax, arm, tr, obstacles, frames: int = 14):
    """Arm poses along ``tr.states`` (darker = later), elbow and tip paths, obstacles + margins."""
    from .collision import SAFETY_MARGIN
    tips = np.array([arm.link_points(s[:2]) for s in tr.states])
    for o in obstacles:
        ax.add_patch(Circle((o.y, o.x), o.r, color="C3", alpha=0.6))
        ax.add_patch(Circle((o.y, o.x), o.r + SAFETY_MARGIN, color="C3", alpha=0.2))
    picks = np.unique(np.linspace(0, len(tips) - 1, frames).astype(int))
    for n, i in enumerate(picks):
        a = 0.25 + 0.75 * n / max(1, len(picks) - 1)
        ax.plot(tips[i][:, 1], tips[i][:, 0], "k-o", lw=2, ms=3, alpha=a)
    ax.plot(tips[:, 1, 1], tips[:, 1, 0], "C0-", lw=1, label="elbow")
    ax.plot(tips[:, 2, 1], tips[:, 2, 0], "C3-", lw=1, label="end effector")
    ax.set_aspect("equal")
    ax.set_xlabel("y [m] (right)")
    ax.set_ylabel("x [m] (front)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def plot_bench_ra2(arm, cases, optimum, path):
    """The ra2 planner benchmark: best cost over time per case and seed, and each case's best path.

    ``cases``: ``{name: (obstacles, thesis_best or None, [run dict, ...])}`` with the
    run dicts of ``resarm_drake.planning.jobs.plan_ra2``.  Top row: best
    cost against wall time (one line per seed; the thesis's 43-hour result
    dashed, the optimum without obstacles dotted).  Bottom row: the best
    run's path re-simulated on the plant (1 ms steps) in the workspace.
    """
    from .export import Trajectory

    n = len(cases)
    fig, axes = _subplots(2, n, figsize=(4.2 * n, 8.2), squeeze=False)
    for j, (name, (obstacles, thesis, runs)) in enumerate(cases.items()):
        ax = axes[0, j]
        for r in runs:
            if r["history"]:
                h = np.array(r["history"])
                w = np.r_[h[:, 0], r["wall_s"]]
                ax.step(w, np.r_[h[:, 2], h[-1, 2]], where="post", label=f"seed {r['seed']}")
        if thesis is not None:
            ax.axhline(thesis, color="k", ls="--", lw=1, label=f"thesis {thesis:.4f} s (43 h)")
        ax.axhline(optimum, color="r", ls=":", lw=1, label=f"no obstacle {optimum:.4f} s")
        ax.set_xscale("log")
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("best duration [s]")
        ax.set_title(name)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
        done = [r for r in runs if r["best_s"] is not None]
        ax = axes[1, j]
        if not done:
            ax.set_axis_off()
            continue
        best = min(done, key=lambda r: r["best_s"])
        tr = Trajectory.resimulated(arm, arm.default_start, best["segments"],  # either form
                                    duration=best["best_s"])
        _draw_workspace(ax, arm, tr, obstacles, frames=10)
        ax.set_title(f"best {best['best_s']:.4f} s, {best.get('motion', '')} (seed {best['seed']})",
                     fontsize=9)
    fig.tight_layout()
    _save(fig, path, 100)
    return fig
