"""Meshcat animations of a result: the arm from its URDF visuals, the obstacles with
their safety margin, and the end-effector path.

The arm's motion is the independent re-simulation of the result's controls
(``resarm_drake.export.sample``, DOP853 on the plant), never the planner's
own states.  The arm is drawn by Drake's ``MeshcatVisualizer`` from the
URDF's visual geometry (illustration role) on a MultibodyPlant built by
``resarm_drake.arms.model.add_arm_to_plant``; the recording is published
as a Meshcat animation, and ``pydrake.geometry.Meshcat.StaticHtml`` turns
it into one self-contained HTML file (``resarm optimal|plan|collocate
--html FILE.html``; ``--meshcat`` serves it live instead).

Colours: links blue (``ARM_COLOR``), obstacles red with their margin as a
translucent ring, the end-effector path green.  The view is orthographic,
from above the plane of motion, with the base frame's x (front) up the picture
and y to the right, as in the PNG figures (``resarm_drake.plots``): the
scene is drawn mirrored (x and y swapped) under ``/drake/scene``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .collision import SAFETY_MARGIN, Obstacle
from .errors import ParameterError

#: Colours (RGBA) of the links, the obstacles, their margin and the end-effector path.
ARM_COLOR = (0.10, 0.30, 0.85, 1.0)
OBSTACLE_COLOR = (0.85, 0.15, 0.15, 1.0)
MARGIN_COLOR = (0.85, 0.15, 0.15, 0.25)
PATH_COLOR = (0.10, 0.65, 0.20, 1.0)
#: Frames per second of the recording (the re-simulation is sampled at this rate).
FPS = 60
#: Padding of the view around the arm's sweep and the obstacles [m].
VIEW_PADDING = 0.05
#: Everything is drawn under /drake/scene, mirrored by this matrix (x and y swapped), so that a
#: camera above the plane of motion (picture right = its x, up = its y, lit from above)
#: shows the base frame's y to the right and x up, as the PNG figures do.
_SCENE_MIRROR = ((0.0, 1.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0),
                 (0.0, 0.0, 0.0, 1.0))


def _result_parts(result, arm, start, segments):
    """(arm name or model, start state, segments) from a result or the explicit arguments."""
    from .controls import Controls

    if result is not None:
        if isinstance(result, Mapping):
            arm = arm if arm is not None else result.get("arm")
            if start is None:
                start = result.get("start")
            if segments is None:
                segments = result.get("segments")
                if segments is None and isinstance(result.get("planned"), dict):
                    segments = result["planned"].get("segments")
        else:  # a SteerResult or PlanResult-like object
            if start is None:
                start = getattr(result, "x_from", None)
                if start is None:
                    start = getattr(result, "start", None)
            if segments is None:
                segments = getattr(result, "segments", None)
            if arm is None:
                arm = getattr(result, "arm", None)
    if arm is None:
        raise ParameterError("animate needs the arm (a name or an ArmModel)")
    if isinstance(arm, str):
        from .arms import load_arm

        arm = load_arm(arm)
    if segments is None or len(segments) == 0:
        raise ParameterError("animate needs a result with segments (controls) to show")
    if start is None:
        start = arm.default_start
    start = arm.check_state(start, "start state")
    return arm, start, Controls.of(segments, arm.ndof)


def view_box(arm, X, obstacles=(), margin: float = SAFETY_MARGIN):
    """The square the view shows: (centre x, centre y, half width) [m] in the base frame,
    around the base, every link of states X and the obstacles with their margin."""
    pts = [np.zeros(2)]
    for x in X:
        pts.extend(arm.link_points(x[:arm.ndof]))
    P = np.array(pts)
    lo, hi = P.min(axis=0), P.max(axis=0)
    for o in obstacles:
        r = o.r + margin
        lo = np.minimum(lo, [o.x - r, o.y - r])
        hi = np.maximum(hi, [o.x + r, o.y + r])
    c = 0.5 * (lo + hi)
    return float(c[0]), float(c[1]), float(0.5 * np.max(hi - lo) + VIEW_PADDING)


def animate(result=None, *, arm=None, start=None, segments=None, obstacles=(),
            meshcat=None, html=None, margin: float = SAFETY_MARGIN, fps: int = FPS):
    """Animate a result in Meshcat; returns the ``pydrake.geometry.Meshcat`` instance.

    ``result``: a result of ``resarm_drake.plan``, ``resarm ... --json``
    output, a ``SteerResult`` or ``None`` with
    ``arm``, ``start`` and ``segments`` given.  ``obstacles``: Obstacle or (x,
    y, r) tuples (a plan result's own obstacles are used when none are given).
    ``meshcat``: an existing Meshcat to draw in (default: a new one, served at
    ``meshcat.web_url()`` while this process runs).  ``html``: also write the
    animation as one self-contained HTML file there (atomically).
    """
    from pydrake.geometry import (Cylinder, Meshcat, MeshcatVisualizer,
                                  MeshcatVisualizerParams, Rgba, Role)
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from .arms.model import add_arm_to_plant
    from .export import sample
    from .files import atomic_write_text
    from .planning.classes import end_effector

    arm, start, segs = _result_parts(result, arm, start, segments)
    if not obstacles and isinstance(result, Mapping) and result.get("obstacles"):
        obstacles = result["obstacles"]
    obstacles = [o if isinstance(o, Obstacle) else Obstacle(*o) for o in obstacles]
    if not (isinstance(fps, int) and 1 <= fps <= 1000):
        raise ParameterError(f"fps must be an integer in [1, 1000], got {fps!r}")
    if meshcat is None:
        meshcat = Meshcat()
    meshcat.Delete()
    meshcat.DeleteAddedControls()

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    add_arm_to_plant(plant, arm.params)
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.default_color = Rgba(*ARM_COLOR)
    params.prefix = "scene/arm"
    vis = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)

    for i, o in enumerate(obstacles):
        meshcat.SetObject(f"/drake/scene/obstacles/{i}/body", Cylinder(max(o.r, 1e-3), 0.02),
                          Rgba(*OBSTACLE_COLOR))
        meshcat.SetTransform(f"/drake/scene/obstacles/{i}/body", RigidTransform([o.x, o.y, 0.0]))
        meshcat.SetObject(f"/drake/scene/obstacles/{i}/margin", Cylinder(o.r + margin, 0.01),
                          Rgba(*MARGIN_COLOR))
        meshcat.SetTransform(f"/drake/scene/obstacles/{i}/margin",
                             RigidTransform([o.x, o.y, -0.02]))

    t, X, _tau = sample(arm, start, segs, dt=1.0 / fps)
    ee = end_effector(arm, X[:, :arm.ndof])
    # the path above the links (the camera looks down from +z), the base below them
    meshcat.SetLine("/drake/scene/path", np.vstack([ee.T, np.full(len(ee), 0.03)]), 3.0,
                    Rgba(*PATH_COLOR))
    meshcat.SetObject("/drake/scene/base", Cylinder(0.02, 0.01), Rgba(0.3, 0.3, 0.3, 1.0))
    meshcat.SetTransform("/drake/scene/base", RigidTransform([0.0, 0.0, -0.03]))
    # the scene is moved so that the view box's centre is at the origin, under the camera:
    # Set2dRenderMode's camera looks along its +y with its +z up, here down the world's -z
    # from 1 m above the plane (picture right = the mirrored scene's x = the base frame's y)
    cx, cy, half = view_box(arm, X, obstacles, margin)
    mirror = np.array(_SCENE_MIRROR)
    mirror[0, 3], mirror[1, 3] = -cy, -cx
    meshcat.SetTransform("/drake/scene", mirror)
    meshcat.Set2dRenderMode(RigidTransform(RotationMatrix.MakeXRotation(-np.pi / 2),
                                           [0.0, 0.0, 1.0]), -half, half, -half, half)

    vis.StartRecording(False)
    for ti, xi in zip(t, X):
        ctx.SetTime(float(ti))
        plant.SetPositions(pctx, xi[:arm.ndof])
        diagram.ForcedPublish(ctx)
    vis.StopRecording()
    vis.PublishRecording()
    if html is not None:
        atomic_write_text(html, meshcat.StaticHtml())
    return meshcat


__all__ = ["animate", "view_box"]


#: Real seconds one headless Chromium run may take; it normally takes 4-8 s on a 2-core machine.
CHROMIUM_WALL_S = 60
#: Chromium runs tried before ``screenshot`` gives up.  Headless Chromium with
#: ``--virtual-time-budget`` sometimes never exits (CI, 2026-12-17: one run hung 180 s) and
#: sometimes writes the screenshot and then hangs on shutdown, so each run is guarded, gets a
#: fresh profile, and the file it wrote decides, not its exit code.
CHROMIUM_ATTEMPTS = 3


def chromium_executable() -> str | None:
    """The headless-capable Chromium on PATH (Debian package ``chromium``), or None."""
    import shutil
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, size: int = 600, *, exe: str | None = None,
               wall_s: float = CHROMIUM_WALL_S, attempts: int = CHROMIUM_ATTEMPTS):
    """Headless Chromium's ``size`` x ``size`` screenshot of the animation file ``html`` at
    the end of its 5 s of virtual time, written to ``png``; returns the picture as an
    (size, size, 3) float array.

    Each try runs Chromium in its own session with a fresh profile, and kills the whole
    process group after ``wall_s`` real seconds.  A try counts when ``png`` reads back as a
    picture, whatever Chromium's exit status.  Raises ``ScreenshotError``
    (each try's status and the tail of its log) when no try gave one, or when Chromium is not
    installed.
    """
    import os
    import signal
    import subprocess
    import tempfile
    from pathlib import Path

    import matplotlib.image as mpimg

    from .errors import ScreenshotError
    exe = exe or chromium_executable()
    if exe is None:
        raise ScreenshotError("headless Chromium is not installed (apt-get install chromium)")
    html, png = Path(html).resolve(), Path(png).resolve()
    failures = []
    for attempt in range(attempts):
        png.unlink(missing_ok=True)
        with tempfile.TemporaryDirectory(prefix="resarm_chromium_", ignore_cleanup_errors=True) as profile, \
                tempfile.TemporaryFile() as log:
            cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu",
                   "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                   f"--user-data-dir={profile}", "--no-first-run",
                   "--no-default-browser-check", "--disable-dev-shm-usage",
                   f"--window-size={size},{size}", "--virtual-time-budget=5000",
                   f"--screenshot={png}", f"file://{html}"]
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=log,
                                    start_new_session=True)
            try:
                rc = proc.wait(timeout=wall_s)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                rc = f"killed after {wall_s:g} s"
            try:
                return mpimg.imread(str(png))[:, :, :3]
            except (OSError, ValueError, SyntaxError) as exc:  # no file, or a truncated one
                log.seek(0)
                tail = log.read()[-400:].decode(errors="replace").strip()
                failures.append(f"try {attempt + 1}: rc {rc}, {type(exc).__name__}: {exc}; "
                                f"{tail}")
    raise ScreenshotError(f"headless Chromium gave no screenshot of {html} in {attempts} "
                          "tries:\n" + "\n".join(failures))
