"""The README's figures under docs/, regenerated from the real components.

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
import shutil
import subprocess

import resarm_drake as rd
from resarm_drake.plots import plot_motion_2dof, plot_optimal_1dof, plot_workspace

OBSTACLE = (0.8, 0.0, 0.2)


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
        best.animate(html=html)
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if exe:
            subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu",
                            "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                            "--window-size=640,640", "--virtual-time-budget=5000",
                            f"--screenshot={os.path.abspath(out('meshcat_ra2_obstacle.png'))}",
                            f"file://{html}"], check=True, capture_output=True, timeout=180)
        else:
            print("chromium is not installed: no Meshcat screenshot")
        os.remove(html)  # 2 MB; the README shows the screenshot
    for name in sorted(os.listdir(args.out)):
        if name.endswith(".png"):
            print(out(name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
