"""Minimum-time collocation on the compiled closed-form model: the route seeds' fast path.

The same transcription as ``resarm_drake.collocation.collocate`` (Hermite-Simpson
states, first-order-hold inputs, equal intervals, the duration as cost, SNOPT through
Drake's ``MathematicalProgram``) and the same smoothed-friction model, but the dynamics
come from the compiled closed forms of ``resarm_drake.arms.fast.kernels`` instead of
the Drake diagram converted to AutoDiffXd: each interval's defect and its Jacobian are one
compiled call.  ``smooth_field`` is checked against ``resarm_drake.collocation.
smooth_diagram``'s plant (``tests/test_fast_collocation.py``).  Its answers are seeds: they
are snapped to bang-bang, polished and verified on the true model before anything is
reported.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from .arms.fast.kernels import smooth_field
from .arms.fast.layout import pack_params
from .collocation import (FRICTION_WIDTH, KNOTS, LINEAR_STAGE_WIDTH, CollocationResult,
                          add_obstacle_constraints, obstacle_geometry)
from .errors import ParameterError
from .steering.solvers import snopt_options

#: Central-difference step of the defects' Jacobian (relative to max(1, |z|)): the
#: truncation error ~ step^2 and the rounding ~ 1e-16 / step are both below 1e-10,
#: far under SNOPT's tolerances here.
FD_STEP = 1e-6
#: Shortest and longest duration the program may take [s].
T_MIN, T_MAX = 1e-3, 5.0


@njit(cache=True)
def _defect(z, n, intervals, P, width):
    """Hermite-Simpson defect of one interval, z = [T, x_k, u_k, x_k+1, u_k+1]."""
    h = z[0] / intervals
    m = 2 * n
    x0 = z[1:1 + m]
    u0 = z[1 + m:1 + m + n]
    x1 = z[1 + m + n:1 + 2 * m + n]
    u1 = z[1 + 2 * m + n:1 + 2 * m + 2 * n]
    f0 = smooth_field(x0, u0, P, width)
    f1 = smooth_field(x1, u1, P, width)
    xc = 0.5 * (x0 + x1) + h / 8.0 * (f0 - f1)
    fc = smooth_field(xc, 0.5 * (u0 + u1), P, width)
    return x1 - x0 - h / 6.0 * (f0 + 4.0 * fc + f1)


@njit(cache=True)
def defect_and_jacobian(z, n, intervals, P, width):
    """(defect (2n,), d defect / d z (2n, len z)) by central differences."""
    d = _defect(z, n, intervals, P, width)
    jac = np.empty((d.size, z.size))
    zp = z.copy()
    for i in range(z.size):
        step = FD_STEP * max(1.0, abs(z[i]))
        zp[i] = z[i] + step
        hi = _defect(zp, n, intervals, P, width)
        zp[i] = z[i] - step
        lo = _defect(zp, n, intervals, P, width)
        zp[i] = z[i]
        jac[:, i] = (hi - lo) / (2.0 * step)
    return d, jac


def _defect_constraint(n, intervals, P, width):
    def evaluate(t):
        if t.dtype == object:
            from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
            d, jac = defect_and_jacobian(ExtractValue(t).reshape(-1), n, intervals, P, width)
            return InitializeAutoDiff(d, jac @ ExtractGradient(t)).reshape(-1)
        return _defect(np.asarray(t, dtype=float), n, intervals, P, width)
    return evaluate


def fast_collocate(arm, start, goal, ts, xs, us=None, width: float = FRICTION_WIDTH,
                   max_iterations: int = 3000, obstacles=()) -> CollocationResult:
    """Minimum-time trajectory from ``start`` to ``goal`` from the initial guess ``ts``,
    ``xs`` (knot times and states; ``len(ts)`` knots) and ``us`` (inputs, zero by default).

    Below ``LINEAR_STAGE_WIDTH`` a first stage at that
    width starts it (continuation in the friction width, as in ``collocate``).
    ``obstacles``: kept clear at every knot as in ``collocate``.  Returns a
    ``CollocationResult`` without the re-simulation
    (``segments`` unset): it is a seed.
    """
    from pydrake.solvers import MathematicalProgram, SnoptSolver

    t0 = time.perf_counter()
    ts = np.asarray(ts, dtype=float)
    xs = np.asarray(xs, dtype=float)
    knots, n = len(ts), arm.ndof
    if knots < 5 or xs.shape != (knots, 2 * n):
        raise ParameterError(f"the guess needs >= 5 knots of {2 * n} states, got {xs.shape}")
    us = np.zeros((knots, n)) if us is None else np.asarray(us, dtype=float)
    if width < LINEAR_STAGE_WIDTH:
        first = fast_collocate(arm, start, goal, ts, xs, us, LINEAR_STAGE_WIDTH, max_iterations,
                               obstacles)
        if np.all(np.isfinite(first.states)):
            ts, xs, us = first.times, first.states, first.inputs
    P = pack_params(arm.params)
    prog = MathematicalProgram()
    T = prog.NewContinuousVariables(1, "T")
    X = prog.NewContinuousVariables(knots, 2 * n, "x")
    U = prog.NewContinuousVariables(knots, n, "u")
    tmax = arm.torque_limits
    prog.AddBoundingBoxConstraint(T_MIN, T_MAX, T)
    for k in range(knots):
        prog.AddBoundingBoxConstraint(-tmax, tmax, U[k])
        prog.AddBoundingBoxConstraint(arm.joint_lower, arm.joint_upper, X[k, :n])
        prog.AddBoundingBoxConstraint(arm.velocity_lower, arm.velocity_upper, X[k, n:])
    prog.AddBoundingBoxConstraint(start, start, X[0])
    prog.AddBoundingBoxConstraint(goal, goal, X[-1])
    prog.AddLinearCost(T[0])
    defect = _defect_constraint(n, knots - 1, P, float(width))
    zero = np.zeros(2 * n)
    for k in range(knots - 1):
        prog.AddConstraint(defect, zero, zero, np.concatenate([T, X[k], U[k], X[k + 1], U[k + 1]]))
    if obstacles:
        geometry = obstacle_geometry(arm, obstacles)
        for k in range(knots):
            add_obstacle_constraints(prog, geometry, X[k, :n])
    duration = float(np.clip(ts[-1] - ts[0], T_MIN, T_MAX))
    prog.SetInitialGuess(T, [duration])
    grid = np.linspace(ts[0], ts[-1], knots)
    prog.SetInitialGuess(X, np.column_stack([np.interp(grid, ts, xs[:, i]) for i in range(2 * n)]))
    prog.SetInitialGuess(U, np.column_stack([np.interp(grid, ts, us[:, i]) for i in range(n)]))
    opts = snopt_options(1e-8, 1e-6, max_iterations, derivative_linesearch=False)
    result = SnoptSolver().Solve(prog, None, opts)
    info = int(getattr(result.get_solver_details(), "info", -1))
    duration = float(result.GetSolution(T)[0])
    return CollocationResult(
        success=bool(result.is_success()),
        solver_status=f"{result.get_solution_result().name} (SNOPT info {info})",
        duration=duration, times=np.linspace(0.0, duration, knots),
        states=np.asarray(result.GetSolution(X)).reshape(knots, 2 * n),
        inputs=np.asarray(result.GetSolution(U)).reshape(knots, n), knots=knots,
        friction_width=width, wall_s=time.perf_counter() - t0,
        off_limit_share=[], off_limit_share_any=float("nan"))


def warm_up(arm):
    """Compile (or load from numba's cache) the kernels for ``arm``'s number of dofs."""
    n = arm.ndof
    defect_and_jacobian(np.zeros(1 + 6 * n) + 0.1, n, 10, pack_params(arm.params), 1.0)


__all__ = ["warm_up", "defect_and_jacobian", "fast_collocate", "smooth_field"]
