"""Dynobench problems in, Dynobench solutions out: the acrobot of its benchmark.

Dynobench (github quimortiz/dynobench; Ortiz-Haro, Hönig, Toussaint et al., "iDb-A*",
arXiv 2311.03553) poses kinodynamic problems as YAML files: an environment (bounds,
obstacles) and a robot (type, start, goal).  A solution is a list of states and one action
per step of ``dt`` = 0.01 s, and the model it must satisfy is Dynobench's own: explicit
Euler, ``x+ = x + dt f(x, u)``, the angles wrapped into [-pi, pi] after each step.
Its checker accepts a solution whose states follow that step within 1e-2, whose actions
and speeds keep their bounds within 1e-2 and whose last state lies within 3e-2 of the goal
(the robot's own distance: for the acrobot 0.5 |dq1| + 0.5 |dq2| + 0.2 |dv|, angles on
the circle).

Here ``acrobot_v0`` is the arm file ``arms/files/acrobot_v0.yaml`` (its plant equals
Dynobench's equations of motion, ``tests/test_acrobot.py``).  ``solve`` finds the
fewest steps that reach the goal: a direct transcription of the Euler model (SNOPT), its
step count lowered while a solution exists, each solution warm-starting the next.  What it
reports is the open-loop Euler rollout of its actions from the start, checked against
every bound and the goal as Dynobench's checker checks it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from .arms.fast.kernels import smooth_field
from .errors import ParameterError

#: Dynobench's step [s] (Acrobot_params::dt).
DT = 0.01
#: Dynobench's feasibility thresholds (motions.hpp, Feasibility_thresholds).
TRAJ_TOL, GOAL_TOL, BOUND_TOL = 1e-2, 3e-2, 1e-2
#: The robot types this project models, and the arm file of each.
ROBOTS = {"acrobot_v0": "acrobot_v0.yaml"}
#: The transcription's goal box: each angle within GOAL_ANGLE [rad] and each speed within
#: GOAL_SPEED [rad/s] of the goal, a Dynobench distance of at most 0.0157, so that the
#: open-loop rollout of the actions keeps well within GOAL_TOL.
GOAL_ANGLE, GOAL_SPEED = 0.01, 0.02
#: The first transcription's number of steps is drawn from this range (seconds / DT) by the
#: seed: the straight-line guess over that time (from which SNOPT finds the swing).
FIRST_DURATION_S = (3.8, 4.4)
#: Steps taken off a feasible transcription before the next try (halved on a failure).
FIRST_STEP_DOWN = 40
#: The transcription's SNOPT settings: a feasibility problem (any solution of a step count
#: serves), so a loose optimality tolerance; the torque cost's weight (0: none).
OPTIMALITY_TOL, TORQUE_COST, DERIVATIVE_LINESEARCH = 1e-2, 0.0, True
#: Speeds are kept this far [rad/s] inside their bound in the transcription, so that the
#: actions' open-loop rollout (which differs from the transcription's states by its
#: defects) keeps within the bound itself.
SPEED_MARGIN = 1e-3


@dataclass
class Problem:
    """A Dynobench problem file: its name, robot type, start and goal (Dynobench's state:
    for the acrobot q1 from straight down, q2 relative, then the speeds), environment
    bounds and obstacles (``{"type", "center", "size"}``)."""

    name: str
    robot: str
    start: np.ndarray
    goal: np.ndarray
    bounds: tuple
    obstacles: list = field(default_factory=list)
    path: str = ""


def _numbers(where, raw, size=None):
    if not isinstance(raw, (list, tuple)) or (size is not None and len(raw) != size) or \
            not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in raw):
        want = "numbers" if size is None else f"{size} numbers"
        raise ParameterError(f"{where} must be a list of {want}, got {raw!r}")
    out = np.array(raw, dtype=float)
    if not np.all(np.isfinite(out)):
        raise ParameterError(f"{where} must be finite, got {raw!r}")
    return out


def read_problem(path) -> Problem:
    """A Dynobench problem file (one robot); a one-line ParameterError naming the field
    that is missing or wrong."""
    from .arms.armfile import read_yaml_file
    data = read_yaml_file(path, "problem")
    where = f"problem {path}"
    if not isinstance(data, dict):
        raise ParameterError(f"{where}: a mapping of name, environment and robots expected")
    env, robots = data.get("environment"), data.get("robots")
    if not isinstance(env, dict):
        raise ParameterError(f"{where}: missing field 'environment'")
    if not isinstance(robots, list) or len(robots) != 1 or not isinstance(robots[0], dict):
        raise ParameterError(f"{where}: 'robots' must list one robot")
    robot = robots[0]
    kind = robot.get("type")
    if kind not in ROBOTS:
        raise ParameterError(f"{where}: robot type {kind!r} is not modelled here "
                             f"(known: {', '.join(ROBOTS)})")
    lo = _numbers(f"{where}: environment.min", env.get("min"))
    hi = _numbers(f"{where}: environment.max", env.get("max"), len(lo))
    obstacles = []
    for k, obs in enumerate(env.get("obstacles") or []):
        if not isinstance(obs, dict) or obs.get("type") not in ("box", "sphere"):
            raise ParameterError(f"{where}: environment.obstacles[{k}] must be a box or a "
                                 f"sphere, got {obs!r}")
        # the arm's plane: a box's centre and sides, a sphere's centre and radius
        size = _numbers(f"{where}: obstacles[{k}].size", obs.get("size"),
                        2 if obs["type"] == "box" else 1)
        if np.any(size <= 0.0):
            raise ParameterError(f"{where}: obstacles[{k}].size must be positive, got "
                                 f"{obs.get('size')!r}")
        obstacles.append({"type": obs["type"],
                          "center": _numbers(f"{where}: obstacles[{k}].center",
                                             obs.get("center"), 2),
                          "size": size})
    start = _numbers(f"{where}: robots[0].start", robot.get("start"), 4)
    goal = _numbers(f"{where}: robots[0].goal", robot.get("goal"), 4)
    name = data.get("name", Path(path).stem)
    return Problem(name=str(name), robot=kind, start=start, goal=goal, bounds=(lo, hi),
                   obstacles=obstacles, path=str(path))


def load_robot(problem: Problem):
    """The arm model of a problem's robot type."""
    from .arms import load_arm
    from .arms.armfile import FILES
    return load_arm(str(FILES / ROBOTS[problem.robot]))


# -------------------------------------------------------------- Dynobench's model
def wrap(angle):
    """An angle into [-pi, pi) (Dynobench's wrap_angle)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def field_dynobench(x, u, P):
    """d/dt of Dynobench's acrobot state [q1 from down, q2, w1, w2] under the elbow's
    torque u: the arm file's closed form (``smooth_field``; the acrobot has no friction to
    smooth), angle shifted."""
    y = x.copy()
    y[0] -= 0.5 * math.pi
    return smooth_field(y, np.array([0.0, u]), P, 1.0)


@njit(cache=True)
def _defect(z, P, dt):
    """Euler defect of one step of ``dt``, z = [x_k (4), u_k, x_k+1 (4)] (angles unwrapped)."""
    return z[5:9] - z[0:4] - dt * field_dynobench(z[0:4], z[4], P)


#: Central-difference step of the defects' Jacobian (relative to max(1, |z|)).
FD_STEP = 1e-6


@njit(cache=True)
def _defect_and_jacobian(z, P, dt):
    d = _defect(z, P, dt)
    jac = np.empty((4, 9))
    zp = z.copy()
    for i in range(9):
        h = FD_STEP * max(1.0, abs(z[i]))
        zp[i] = z[i] + h
        hi = _defect(zp, P, dt)
        zp[i] = z[i] - h
        lo = _defect(zp, P, dt)
        zp[i] = z[i]
        jac[:, i] = (hi - lo) / (2.0 * h)
    return d, jac


@njit(cache=True)
def _block_defects(z, P, dt, m):
    """The Euler defects of ``m`` consecutive steps, z = [x_0, u_0, x_1, u_1, ..., x_m]
    (step i reads z[5 i : 5 i + 9])."""
    out = np.empty(4 * m)
    for i in range(m):
        out[4 * i:4 * i + 4] = _defect(z[5 * i:5 * i + 9], P, dt)
    return out


@njit(cache=True)
def _block_defects_and_jacobian(z, P, dt, m):
    """``_block_defects`` and their Jacobian (4 m, 5 m + 4), nonzero on ``_block_pattern``."""
    out = np.empty(4 * m)
    jac = np.zeros((4 * m, 5 * m + 4))
    for i in range(m):
        d, j = _defect_and_jacobian(z[5 * i:5 * i + 9], P, dt)
        out[4 * i:4 * i + 4] = d
        jac[4 * i:4 * i + 4, 5 * i:5 * i + 9] = j
    return out, jac


def _block_pattern(m: int) -> list:
    return [(4 * i + r, 5 * i + c) for i in range(m) for r in range(4) for c in range(9)]


#: Steps per defect constraint: one Python call per block and evaluation, the sparsity
#: pattern keeping SNOPT's Jacobian as sparse as one constraint per step.
BLOCK = 10


# -------------------------------------------------------------- obstacles
#: Dynobench's acrobot links are boxes of the link's length and this width [m] (acrobot.cpp),
#: each centred on its link's axis.  A box lies inside the capsule of half its width around
#: its axis, so points along each axis CLEARANCE_SPACING [m] apart that keep that half width,
#: half their spacing and CLEARANCE_MARGIN [m] clear of an obstacle keep the box clear.
LINK_WIDTH = 0.1
CLEARANCE_SPACING = 0.05
CLEARANCE_MARGIN = 0.01


def obstacle_arrays(problem: Problem):
    """The problem's obstacles as rows (kind: 0 a box, 1 a sphere; centre x, y; a box's
    half sides x, y, a sphere's radius in both), in the plane of the arm."""
    rows = []
    for o in problem.obstacles:
        c, size = o["center"], o["size"]
        if o["type"] == "box":
            rows.append([0.0, c[0], c[1], 0.5 * size[0], 0.5 * size[1]])
        else:
            rows.append([1.0, c[0], c[1], size[0], size[0]])
    return np.array(rows, dtype=float).reshape(-1, 5)


@njit(cache=True)
def _signed_distance(px, py, o):
    """Signed distance [m] of the point (px, py) from obstacle row ``o`` (negative inside),
    and its gradient in the point."""
    dx, dy = px - o[1], py - o[2]
    if o[0] == 1.0:  # a sphere (a disc in the arm's plane)
        n = math.hypot(dx, dy)
        if n == 0.0:
            return -o[3], 1.0, 0.0
        return n - o[3], dx / n, dy / n
    ex, ey = abs(dx) - o[3], abs(dy) - o[4]
    sx, sy = (1.0 if dx >= 0.0 else -1.0), (1.0 if dy >= 0.0 else -1.0)
    if ex > 0.0 or ey > 0.0:
        qx, qy = max(ex, 0.0), max(ey, 0.0)
        n = math.hypot(qx, qy)
        return n, sx * qx / n, sy * qy / n
    if ex >= ey:  # inside: the nearest side
        return ex, sx, 0.0
    return ey, 0.0, sy


@njit(cache=True)
def _block_clearance(z, lengths, obs, m, points):
    """Per state of ``z`` = [x_0, ..., x_m-1] (4 each, Dynobench's angles), link and
    obstacle: the smallest signed distance of the link's axis points less what they must
    keep, and its gradient in (q1, q2): (values (m * 2 * n_obs,), Jacobian (that, 4 m))."""
    no = obs.shape[0]
    keep = 0.5 * LINK_WIDTH + 0.5 * CLEARANCE_SPACING + CLEARANCE_MARGIN
    out = np.empty(m * 2 * no)
    jac = np.zeros((m * 2 * no, 4 * m))
    for k in range(m):
        q1, q2 = z[4 * k], z[4 * k + 1]
        d1x, d1y = math.sin(q1), -math.cos(q1)  # link 1's axis (q1 from straight down)
        d2x, d2y = math.sin(q1 + q2), -math.cos(q1 + q2)
        ex, ey = lengths[0] * d1x, lengths[0] * d1y  # the elbow
        for link in range(2):
            for j in range(no):
                best, g1, g2 = 1e300, 0.0, 0.0
                for i in range(points + 1):
                    a = lengths[link] * i / points
                    if link == 0:
                        px, py = a * d1x, a * d1y
                        j1x, j1y, j2x, j2y = -a * d1y, a * d1x, 0.0, 0.0
                    else:
                        px, py = ex + a * d2x, ey + a * d2y
                        j2x, j2y = -a * d2y, a * d2x
                        j1x, j1y = -lengths[0] * d1y + j2x, lengths[0] * d1x + j2y
                    d, gx, gy = _signed_distance(px, py, obs[j])
                    if d < best:
                        best = d
                        g1, g2 = gx * j1x + gy * j1y, gx * j2x + gy * j2y
                r = (k * 2 + link) * no + j
                out[r] = best - keep
                jac[r, 4 * k] = g1
                jac[r, 4 * k + 1] = g2
    return out, jac


def _clearance_pattern(m: int, no: int) -> list:
    return [((k * 2 + link) * no + j, 4 * k + c) for k in range(m) for link in range(2)
            for j in range(no) for c in range(2)]


def link_lengths(arm) -> np.ndarray:
    return np.array([lk.length for lk in arm.params.links], dtype=float)


def _axis_points(lengths) -> int:
    return int(math.ceil(max(lengths) / CLEARANCE_SPACING))


def link_boxes_clear(lengths, obs, states) -> float:
    """The smallest distance [m] between Dynobench's link boxes (``LINK_WIDTH`` wide) and
    the obstacles over ``states`` (negative where one overlaps), exact for boxes by the
    separating axes of the two rectangles; a sphere by its centre's distance from the
    link's box."""
    worst = math.inf
    for x in np.asarray(states, dtype=float):
        q1, q2 = x[0], x[1]
        u1 = np.array([math.sin(q1), -math.cos(q1)])
        u2 = np.array([math.sin(q1 + q2), -math.cos(q1 + q2)])
        pivots = [np.zeros(2), lengths[0] * u1]
        for link, u in enumerate((u1, u2)):
            centre = pivots[link] + 0.5 * lengths[link] * u
            half = np.array([0.5 * lengths[link], 0.5 * LINK_WIDTH])
            frame = np.column_stack([u, [-u[1], u[0]]])  # columns: along, across
            for o in obs:
                worst = min(worst, _rectangle_distance(centre, frame, half, o))
    return worst


def _point_to_rectangle(p, centre, frame, half) -> float:
    """Distance [m] of point ``p`` from the rectangle (0 inside)."""
    e = np.abs(frame.T @ (p - centre)) - half
    return float(np.linalg.norm(np.maximum(e, 0.0)))


def _rectangle_distance(centre, frame, half, o) -> float:
    """Distance [m] between the rectangle (``centre``, axes the columns of ``frame``, half
    sides ``half``) and obstacle row ``o``: exact when apart; negative when they overlap
    (for a box, the least overlap along a separating axis)."""
    if o[0] == 1.0:  # a disc: its centre's signed distance from the rectangle, less its radius
        e = np.abs(frame.T @ (np.array([o[1], o[2]]) - centre)) - half
        outside = np.linalg.norm(np.maximum(e, 0.0))
        return float(outside - o[3]) if outside > 0 else float(np.max(e) - o[3])
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]).T
    ob_centre, ob_half, eye = np.array([o[1], o[2]]), np.array([o[3], o[4]]), np.eye(2)
    corners_a = centre[:, None] + (frame * half) @ signs
    corners_b = ob_centre[:, None] + ob_half[:, None] * signs
    # two rectangles overlap exactly when no edge normal of either separates them
    gap = -math.inf
    for axis in (frame[:, 0], frame[:, 1], eye[0], eye[1]):
        pa, pb = axis @ corners_a, axis @ corners_b
        gap = max(gap, pb.min() - pa.max(), pa.min() - pb.max())
    if gap <= 0.0:
        return float(gap)
    # apart: the nearest points include a corner of one of them
    return min(min(_point_to_rectangle(p, ob_centre, eye, ob_half) for p in corners_a.T),
               min(_point_to_rectangle(p, centre, frame, half) for p in corners_b.T))


def rollout(P, start, actions) -> np.ndarray:
    """Dynobench's Euler steps from ``start`` under ``actions`` (one torque per step),
    angles wrapped after each step: the states (len(actions) + 1, 4)."""
    x = np.array(start, dtype=float)
    out = [x.copy()]
    for u in np.asarray(actions, dtype=float).reshape(-1):
        x = x + DT * field_dynobench(x, float(u), P)
        x[0], x[1] = wrap(x[0]), wrap(x[1])
        out.append(x.copy())
    return np.array(out)


def duration_of(steps: int) -> float:
    """The duration [s] of ``steps`` steps (Dynobench's cost), without the float product's
    last bit."""
    return round(DT * steps, 9)


def distance(x, y) -> float:
    """Dynobench's acrobot distance: 0.5 |dq1| + 0.5 |dq2| (on the circle) + 0.2 |dv|."""
    d = [abs(wrap(x[i] - y[i])) for i in range(2)]
    return 0.5 * d[0] + 0.5 * d[1] + 0.2 * float(np.linalg.norm(np.asarray(x[2:]) - y[2:]))


@dataclass
class Check:
    """The open-loop check of a solution, against Dynobench's thresholds."""

    goal_distance: float
    max_speed: float  # [rad/s]
    max_torque: float  # [Nm]
    feasible: bool
    #: the smallest distance [m] of the link boxes from an obstacle over the states (None:
    #: the problem has none)
    clearance_m: float | None = None


def check(problem: Problem, arm, actions, states=None) -> Check:
    """The actions' open-loop Euler rollout from the start (``states``: that rollout, when
    the caller has it): within the speed and torque bounds (Dynobench's 1e-2 slack not
    used: the bounds themselves), every state's link boxes clear of the obstacles
    (``link_boxes_clear``) and within GOAL_TOL of the goal."""
    if states is None:
        from .arms.fast import pack_params
        states = rollout(pack_params(arm.params), problem.start, actions)
    vmax = float(arm.velocity_upper[0])
    umax = float(arm.torque_limits[1])
    speed = float(np.max(np.abs(states[:, 2:])))
    torque = float(np.max(np.abs(actions))) if len(actions) else 0.0
    goal = distance(states[-1], problem.goal)
    clear = None
    if problem.obstacles:
        clear = link_boxes_clear(link_lengths(arm), obstacle_arrays(problem), states)
    ok = (goal <= GOAL_TOL and speed <= vmax + 1e-9 and torque <= umax + 1e-12
          and (clear is None or clear > 0.0))
    return Check(goal, speed, torque, bool(ok), clear)


# -------------------------------------------------------------- the transcription
def _transcription(P, start, goal, steps, guess_x, guess_u, vmax, umax, max_iterations,
                   dt=DT, obs=None, lengths=None):
    """SNOPT on the Euler transcription with ``steps`` steps of ``dt`` from the guess, every
    state's links clear of the obstacle rows ``obs`` (``obstacle_arrays``; links of
    ``lengths``); returns (success, states (steps + 1, 4), actions (steps,))."""
    from pydrake.solvers import MathematicalProgram, SnoptSolver

    from .steering.solvers import add_sparse_constraint, snopt_options

    prog = MathematicalProgram()
    X = prog.NewContinuousVariables(steps + 1, 4, "x")
    U = prog.NewContinuousVariables(steps, 1, "u")

    for k in range(steps):
        prog.AddBoundingBoxConstraint(-umax, umax, U[k])
        prog.AddBoundingBoxConstraint(-vmax + SPEED_MARGIN, vmax - SPEED_MARGIN, X[k + 1, 2:])
    # the defects in blocks of BLOCK steps, each with its sparsity pattern (without one, a
    # block's Jacobian reads as dense and the swing-up's first solve was 5x slower)
    for k0 in range(0, steps, BLOCK):
        m = min(BLOCK, steps - k0)
        z = np.concatenate([v for k in range(k0, k0 + m) for v in (X[k], U[k])] + [X[k0 + m]])
        add_sparse_constraint(prog, lambda v, m=m: _block_defects_and_jacobian(v, P, dt, m),
                              np.zeros(4 * m), np.zeros(4 * m), z, _block_pattern(m),
                              value=lambda v, m=m: _block_defects(v, P, dt, m))
    if obs is not None and len(obs):
        no, points = len(obs), _axis_points(lengths)
        for k0 in range(1, steps + 1, BLOCK):
            m = min(BLOCK, steps + 1 - k0)
            z = np.concatenate([X[k] for k in range(k0, k0 + m)])
            add_sparse_constraint(
                prog, lambda v, m=m: _block_clearance(v, lengths, obs, m, points),
                np.zeros(2 * m * no), np.full(2 * m * no, np.inf), z, _clearance_pattern(m, no),
                value=lambda v, m=m: _block_clearance(v, lengths, obs, m, points)[0])
    prog.AddBoundingBoxConstraint(start, start, X[0])
    box = np.array([GOAL_ANGLE, GOAL_ANGLE, GOAL_SPEED, GOAL_SPEED])
    prog.AddBoundingBoxConstraint(goal - box, goal + box, X[steps])
    if TORQUE_COST:
        prog.AddQuadraticCost(TORQUE_COST * np.eye(steps), np.zeros(steps), U[:, 0])
    prog.SetInitialGuess(X, guess_x)
    prog.SetInitialGuess(U, guess_u.reshape(steps, 1))
    opts = snopt_options(1e-8, OPTIMALITY_TOL, max_iterations,
                         derivative_linesearch=DERIVATIVE_LINESEARCH)
    result = SnoptSolver().Solve(prog, None, opts)
    return (bool(result.is_success()), np.asarray(result.GetSolution(X)),
            np.asarray(result.GetSolution(U)).reshape(-1))


#: The first program of a descent runs on steps this many times Dynobench's, then on steps
#: of each next factor, each from the last answer (resampled), and last on Dynobench's own:
#: coarser models of the same motion, with fewer variables.  From a straight line over
#: 3.85-4.37 s on the three problems without obstacles (9 cases), 4 -> 2 -> 1 solved every
#: one in 2.7-4.9 s, 2 -> 1 in 4.1-12.2 s (both with a test run beside them).
COARSE = (4, 2)


def _first_solution(P, start, goal, steps, guess_x, guess_u, vmax, umax, max_iterations,
                    dt=DT, obs=None, lengths=None):
    """A descent's first program: on the coarse steps of each ``COARSE`` factor from the
    guess, then on steps of ``dt`` (Dynobench's), each from the last answer (or the guess,
    where none succeeded); arguments as ``_transcription``'s."""
    for factor in COARSE:
        coarse = max(2, steps // factor)
        cx, cu = _resample(guess_x, guess_u, coarse)
        ok, X, U = _transcription(P, start, goal, coarse, cx, cu, vmax, umax, max_iterations,
                                  dt * steps / coarse, obs, lengths)
        if ok:
            guess_x, guess_u = _resample(X, U, steps)
    return _transcription(P, start, goal, steps, guess_x, guess_u, vmax, umax, max_iterations,
                          dt, obs, lengths)


def _nearest_goal(start, goal):
    """The goal's angles unwrapped to lie nearest the start's (the transcription's angles
    do not wrap)."""
    g = np.array(goal, dtype=float)
    for i in range(2):
        g[i] = start[i] + wrap(g[i] - start[i])
    return g


def _resample(states, actions, steps):
    old = np.linspace(0.0, 1.0, len(states))
    new = np.linspace(0.0, 1.0, steps + 1)
    xs = np.column_stack([np.interp(new, old, states[:, i]) for i in range(4)])
    us = np.interp(new[:-1], old[:-1], actions)
    return xs, us


@dataclass
class Solution:
    """``solve``'s answer: the best feasible actions and their rollout, what was tried."""

    problem: Problem
    status: str  # "success" or "no_solution"
    actions: np.ndarray | None
    states: np.ndarray | None
    check: Check | None
    tried: list  # (steps, feasible, wall [s]) in order
    first_s: float | None  # [s] to the first solution
    wall_s: float
    timeline: list  # (time [s], cost [s]) of each improvement

    @property
    def cost(self) -> float | None:
        """The duration [s]: Dynobench's cost."""
        return None if self.actions is None else duration_of(len(self.actions))

    def to_json(self) -> dict:
        return {"problem": self.problem.name, "robot": self.problem.robot,
                "start": self.problem.start.tolist(), "goal": self.problem.goal.tolist(),
                "status": self.status, "verified": self.status == "success",
                "duration": self.cost, "steps": None if self.actions is None
                else len(self.actions), "first_solution_s": self.first_s,
                "wall_s": self.wall_s, "timeline": self.timeline,
                "tried": [{"steps": s, "feasible": f, "wall_s": w} for s, f, w in self.tried],
                "goal_distance": None if self.check is None else self.check.goal_distance,
                "max_speed": None if self.check is None else self.check.max_speed,
                "clearance_m": None if self.check is None else self.check.clearance_m,
                "actions": None if self.actions is None else
                [[float(u)] for u in self.actions]}


def warm_up():
    """Load what a transcription uses (SNOPT, the compiled defects and clearances): the
    warm-up of the programs' ``ChildWorker`` (``WORKER_WARM_UP``)."""
    from pydrake.solvers import SnoptSolver

    from .arms.fast import pack_params
    SnoptSolver()
    P = pack_params(load_robot(Problem("", "acrobot_v0", np.zeros(4), np.zeros(4),
                                       ((), ()))).params)
    _block_defects_and_jacobian(np.zeros(9), P, DT, 1)
    _block_defects(np.zeros(9), P, DT, 1)
    far = np.array([[0.0, 50.0, 50.0, 0.1, 0.1], [1.0, -50.0, 50.0, 0.1, 0.1]])
    _block_clearance(np.zeros(4), np.ones(2), far, 1, 2)


#: The warm-up of the programs' child process (``ChildWorker(WORKER_WARM_UP)``).
WORKER_WARM_UP = "resarm_drake.dynobench:warm_up"


def solve(problem: Problem, time_budget: float = 60.0, seed: int = 0,
          should_stop=None, progress=None, worker=None) -> Solution:
    """The fewest Euler steps from the problem's start to its goal, within ``time_budget``
    seconds.  A descent: a transcription from a straight line over a seeded duration (on
    coarse steps first, ``_first_solution``), then fewer steps while one is feasible (a
    failure halves the step down), each from that descent's last solution.  When a descent
    has its fewest steps, the budget left goes to another from another seeded duration.
    Every solution is the open-loop rollout of its actions, checked (``check``).
    ``worker``: the ``ChildWorker(WORKER_WARM_UP)`` the programs run in, started by the
    caller before it imported this module so that the two imports overlap (ended here);
    None: one is started here."""
    from .arms.fast import pack_params
    arm = load_robot(problem)
    P = pack_params(arm.params)
    vmax, umax = float(arm.velocity_upper[0]), float(arm.torque_limits[1])
    stop = should_stop or (lambda: False)
    t0 = time.perf_counter()
    end = t0 + float(time_budget)
    rng = np.random.default_rng(seed)
    goal = _nearest_goal(problem.start, problem.goal)

    from .interrupts import ChildWorker
    with worker if worker is not None else ChildWorker(WORKER_WARM_UP) as worker:
        return _descend(problem, arm, P, vmax, umax, stop, t0, end, rng, goal, worker,
                        progress)


def _descend(problem, arm, P, vmax, umax, stop, t0, end, rng, goal, worker, progress):
    """``solve``'s descents, each program in ``worker`` (one child process for all)."""
    def straight_line(steps):
        s = np.linspace(0.0, 1.0, steps + 1)
        xs = problem.start + np.outer(s, goal - problem.start)
        xs[:, 2:] = (goal[:2] - problem.start[:2]) / (steps * DT)
        return xs, np.zeros(steps)

    steps = int(round(rng.uniform(*FIRST_DURATION_S) / DT))
    xs, us = straight_line(steps)
    obs, lengths = obstacle_arrays(problem), link_lengths(arm)
    obstacle_args = (DT, obs, lengths) if len(obs) else ()
    best = None  # (actions, states, check): the fewest steps of every descent
    cur = None  # (actions, states) of this descent: its fewest steps so far
    tried, timeline, first = [], [], None
    down, fail = FIRST_STEP_DOWN, None
    while not stop():
        if end - time.perf_counter() <= 0.5:
            break
        ta = time.perf_counter()
        # SNOPT cannot be told a deadline (its "Time limit" is not read here): each program
        # runs in a child process that the budget's end, or a stop, ends at once (one
        # process for every program: a fresh one costs seconds of imports)
        program = _first_solution if cur is None else _transcription
        answer = worker.call(program, (P, problem.start, goal, steps, xs, us, vmax, umax,
                                       3000) + obstacle_args,
                             stop=lambda: stop() or time.perf_counter() >= end)
        if answer is None:
            tried.append((steps, False, time.perf_counter() - ta))
            break
        ok, X, U = answer
        states = rollout(P, problem.start, U) if ok else None
        c = check(problem, arm, U, states) if ok else None
        feasible = bool(ok and c.feasible)
        tried.append((steps, feasible, time.perf_counter() - ta))
        if progress:
            progress(steps, feasible, time.perf_counter() - t0)
        if feasible:
            cur = (U, X)
            if best is None or len(U) < len(best[0]):
                best = (U, states, c)
                timeline.append((time.perf_counter() - t0, duration_of(len(U))))
                first = first if first is not None else time.perf_counter() - t0
            if fail is not None and steps <= fail:
                fail = None  # a count that failed from another warm start is feasible
            nxt = steps - down
            if fail is not None and nxt <= fail:
                nxt = (steps + fail) // 2
            if nxt < steps and nxt > 1:
                xs, us = _resample(X, U, nxt)
                steps = nxt
                continue
        elif cur is None:
            steps += FIRST_STEP_DOWN  # more time from the straight line
            xs, us = straight_line(steps)
            continue
        else:
            fail = steps
            good = len(cur[0])
            if good - fail > 1:
                steps = (good + fail) // 2
                down = max(1, down // 2)
                xs, us = _resample(cur[1], cur[0], steps)  # from this descent's best
                continue
        # this descent has its fewest steps: the budget left goes to another, from a
        # straight line over another seeded duration
        cur, down, fail = None, FIRST_STEP_DOWN, None
        steps = int(round(rng.uniform(*FIRST_DURATION_S) / DT))
        xs, us = straight_line(steps)
    wall = time.perf_counter() - t0
    if best is None:
        return Solution(problem, "no_solution", None, None, None, tried, None, wall, timeline)
    return Solution(problem, "success", best[0], best[1], best[2], tried, first, wall,
                    timeline)


def write_solution(solution: Solution, path) -> Path:
    """The solution in Dynobench's format (states and actions, every number at full
    precision, so that an open-loop rerun of the actions gives the states back)."""
    path = Path(path)
    lines = [f"# {solution.problem.name}: {len(solution.actions)} steps of {DT} s",
             f"cost: {solution.cost!r}", f"num_states: {len(solution.states)}", "states:"]
    lines += ["  - [" + ", ".join(repr(float(v)) for v in x) + "]" for x in solution.states]
    lines.append("actions:")
    lines += [f"  - [{float(u)!r}]" for u in solution.actions]
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    return path


def read_solution(path):
    """(states (m + 1, 4), actions (m, 1)) of a Dynobench solution file."""
    import yaml
    data = yaml.safe_load(Path(path).read_text())
    return np.array(data["states"], dtype=float), np.array(data["actions"], dtype=float)


__all__ = ["DT", "GOAL_TOL", "Problem", "Solution", "check", "distance", "read_problem",
           "read_solution", "rollout", "solve", "write_solution"]
