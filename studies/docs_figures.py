"""The README's figures under docs/, regenerated from the real components.

* ``spring_fig2_3.png``: the parallel spring's potential energy and torque against the joint-1
  angle (thesis Fig. 2.3), from the model's own spring functions (Appendix A, eq. A.7);
* ``ra1_optimal.png``: the one-dof optimum in state space (``resarm optimal --arm ra1 --plot``);
* ``ra2_optimal.png``: the two-dof push optimum, states, torques and workspace motion;
* ``ra2_plan_workspace.png``: the default planner's best path around the (0.8, 0) obstacle
  of thesis 6.9 (``resarm plan --arm ra2 --obstacle 0.8 0 0.2``, 60 s), re-simulated;
* ``meshcat_ra2_obstacle.png``: the same path's Meshcat animation (``--html``) as headless
  Chromium renders it at its end (needs the ``chromium`` Debian package).

``--quick`` plans for 10 s and writes to ``--out`` (the smoke test).
"""

from __future__ import annotations

import argparse
import os

import resarm_drake as rd
from resarm_drake import animation as anim
from resarm_drake.plots import plot_motion_2dof, plot_optimal_1dof, plot_workspace

OBSTACLE = (0.8, 0.0, 0.2)


def plot_spring(arm, path):
    """Thesis Fig. 2.3: a) the spring's potential energy, b) its torque on joint 1, over the
    joint range."""
    import numpy as np
    from matplotlib.figure import Figure

    from resarm_drake.arms.spring import spring_energy, spring_torque
    sp = arm.params.spring
    th = np.linspace(arm.joint_lower[0], arm.joint_upper[0], 401)
    fig = Figure(figsize=(10, 3.8))
    a, b = fig.subplots(1, 2)
    a.plot(th, [spring_energy(t, sp) for t in th])
    a.set_xlabel(r"$\theta_1$ [rad]"); a.set_ylabel("potential energy [J]"); a.grid(alpha=0.3)
    a.set_title("a) spring potential energy")
    b.plot(th, [spring_torque(t, sp) for t in th])
    b.axhline(0.0, color="k", lw=0.6)
    b.set_xlabel(r"$\theta_1$ [rad]"); b.set_ylabel("torque on joint 1 [Nm]"); b.grid(alpha=0.3)
    b.set_title("b) spring torque")
    fig.suptitle("parallel spring mechanism (thesis Fig. 2.3, Appendix A)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


#: A narrow-passage scene: two obstacles whose C-space regions leave one winding channel.
CHANNEL = [(0.6, 0.25, 0.1), (0.6, -0.25, 0.1)]


def plot_channel(arm, budget, path):
    """The configuration-space map of the channel scene, its route and the reported path."""
    from resarm_drake.arms.simulate import resimulate
    from resarm_drake.planning.cspace import map_and_certificate
    from resarm_drake.plots import plot_cspace
    from resarm_drake.scene import Scene
    s, g = arm.default_start, arm.default_goal
    cspace, _cert = map_and_certificate(Scene(arm, s, g, CHANNEL))
    routes = cspace.routes(s, g)
    best = rd.plan("ra2", obstacles=CHANNEL, time_budget=max(budget, 30.0), seed=0)
    print(f"channel plan: {best.status.value}, {best.duration} s, verified {best.verified}")
    paths = []
    if best.success:
        sim = resimulate(arm, s, best.segments, max_step=1e-3)
        paths.append((f"reported {best.duration:.4f} s (verified)", sim.states[:, :2]))
    plot_cspace(arm, cspace, s, g, routes, path=path, paths=paths)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs")
    ap.add_argument("--budget", type=float, default=60.0, help="planner budget [s]")
    ap.add_argument("--quick", action="store_true", help="10 s plan")
    args = ap.parse_args(argv)
    if args.quick:
        args.budget = 10.0
    os.makedirs(args.out, exist_ok=True)
    out = lambda name: os.path.join(args.out, name)  # noqa: E731

    ra1 = rd.load_arm("ra1")
    plot_spring(ra1, out("spring_fig2_3.png"))
    st1 = rd.make_steering(ra1, "bang-bang")
    r1 = st1(ra1.default_start, ra1.default_goal)
    plot_optimal_1dof(ra1, st1.fast, r1, out("ra1_optimal.png"),
                      title=f"ra1 optimum {r1.duration:.6f} s")
    ra2 = rd.load_arm("ra2")
    r2 = rd.make_steering(ra2, "bang-bang")(ra2.default_start, ra2.default_goal)
    plot_motion_2dof(ra2, r2, out("ra2_optimal.png"),
                     title=f"ra2 push optimum {r2.duration:.6f} s")
    best = rd.plan("ra2", obstacles=[OBSTACLE], time_budget=args.budget, seed=0)
    print(f"plan: {best.status.value}, {best.duration} s, verified {best.verified}")
    if best.success:
        from resarm_drake.collision import Obstacle
        from resarm_drake.export import Trajectory
        plot_workspace(ra2, Trajectory.resimulated(ra2, best.start, best.segments,
                                                   duration=best.duration),
                       [Obstacle(*OBSTACLE)], out("ra2_plan_workspace.png"))
        html = os.path.abspath(out("ra2_plan.html"))
        rd.animate(best, html=html)
        png = out("meshcat_ra2_obstacle.png")
        if anim.chromium_executable():
            anim.screenshot(html, png, 640)  # guarded tries; ScreenshotError if none worked
        else:
            print("chromium is not installed: no Meshcat screenshot")
        os.remove(html)  # 2 MB; the README shows the screenshot
    plot_channel(ra2, args.budget, out("cspace_channel.png"))
    for name in sorted(os.listdir(args.out)):
        if name.endswith(".png"):
            print(out(name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
