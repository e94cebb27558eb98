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
from .collocation import (FRICTION_WIDTH, LINEAR_STAGE_WIDTH, CollocationResult,
                          capsule_geometry)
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


#: Intervals whose defects form one constraint (one Python call per evaluation): ten cut
#: the calls tenfold while each block's dense Jacobian stays small.
CHUNK = 10


@njit(cache=True)
def _interval(z, k, n):
    """[T, x_k, u_k, x_k+1, u_k+1] of a block's variables z = [T, x_0, u_0, ..., x_c, u_c]."""
    w = 3 * n
    out = np.empty(1 + 2 * w)
    out[0] = z[0]
    out[1:] = z[1 + k * w:1 + (k + 2) * w]
    return out


@njit(cache=True)
def block_defects(z, n, intervals, P, width):
    """The defects (c * 2n,) of the c = (len z - 1) / 3n - 1 intervals of a block."""
    count = (z.size - 1) // (3 * n) - 1
    d = np.empty(count * 2 * n)
    for k in range(count):
        d[k * 2 * n:(k + 1) * 2 * n] = _defect(_interval(z, k, n), n, intervals, P, width)
    return d


@njit(cache=True)
def block_defects_and_jacobian(z, n, intervals, P, width):
    """(``block_defects``, their dense Jacobian in z)."""
    count = (z.size - 1) // (3 * n) - 1
    d = np.empty(count * 2 * n)
    jac = np.zeros((count * 2 * n, z.size))
    w = 3 * n
    for k in range(count):
        dk, jk = defect_and_jacobian(_interval(z, k, n), n, intervals, P, width)
        rows = slice(k * 2 * n, (k + 1) * 2 * n)
        d[rows] = dk
        jac[rows, 0] = jk[:, 0]
        jac[rows, 1 + k * w:1 + (k + 2) * w] = jk[:, 1:]
    return d, jac


def block_pattern(count: int, n: int) -> list:
    """Where ``block_defects_and_jacobian`` may be nonzero: each interval's rows on T and on
    its two knots' states and inputs."""
    w = 3 * n
    return [(k * 2 * n + r, c) for k in range(count) for r in range(2 * n)
            for c in [0, *range(1 + k * w, 1 + (k + 2) * w)]]


def add_defect_constraints(prog, T, X, U, P, width: float, chunk: int = CHUNK):
    """Hermite-Simpson defects = 0 on every interval, ``chunk`` intervals per constraint."""
    from .steering.solvers import add_sparse_constraint
    knots, n = U.shape
    intervals = knots - 1
    for k0 in range(0, intervals, chunk):
        k1 = min(k0 + chunk, intervals)
        z = np.concatenate([T, *[np.concatenate([X[k], U[k]]) for k in range(k0, k1 + 1)]])
        zero = np.zeros((k1 - k0) * 2 * n)
        add_sparse_constraint(
            prog, lambda v: block_defects_and_jacobian(v, n, intervals, P, width), zero, zero, z,
            block_pattern(k1 - k0, n), value=lambda v: block_defects(v, n, intervals, P, width))


def add_knot_clearance_constraints(prog, geometry, Q, chunk: int = CHUNK):
    """``capsule_clearance`` >= 0 at every knot's angles ``Q`` (knots, ndof of variables),
    ``chunk`` knots per constraint."""
    from .collocation import capsule_clearance
    from .steering.solvers import add_sparse_constraint
    knots, n = Q.shape
    m = capsule_clearance(geometry, np.zeros((1, n)))[0].shape[1]

    def evaluate(v):
        g, J = capsule_clearance(geometry, v.reshape(-1, n))
        c = g.shape[0]
        jac = np.zeros((c * m, c * n))
        for k in range(c):
            jac[k * m:(k + 1) * m, k * n:(k + 1) * n] = J[k]
        return g.reshape(-1), jac

    for k0 in range(0, knots, chunk):
        k1 = min(k0 + chunk, knots)
        c = k1 - k0
        pattern = [(k * m + r, k * n + j) for k in range(c) for r in range(m) for j in range(n)]
        add_sparse_constraint(prog, evaluate, np.zeros(c * m), np.full(c * m, np.inf),
                              Q[k0:k1].reshape(-1), pattern,
                              value=lambda v: capsule_clearance(geometry, v.reshape(-1, n))[0].reshape(-1))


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
    add_defect_constraints(prog, T, X, U, P, float(width))
    if obstacles:
        add_knot_clearance_constraints(prog, capsule_geometry(arm, obstacles), X[:, :n])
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
    n, P = arm.ndof, pack_params(arm.params)
    z = np.zeros(1 + 9 * n) + 0.1  # a block of two intervals
    block_defects_and_jacobian(z, n, 10, P, 1.0)
    block_defects(z, n, 10, P, 1.0)


__all__ = ["warm_up", "defect_and_jacobian", "fast_collocate", "smooth_field"]
